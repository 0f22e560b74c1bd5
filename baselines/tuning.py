"""The strongest fixed-offset baseline per task: the grid search behind ``baselines/fixed_offsets.json``
(``scripts/tune_fixed_offsets.py`` is its command line).

For every task this runs :class:`baselines.FixedOffsets` at every point of :data:`baselines.TUNING_GRID`
(both phase references) on the tuning seeds 1000, 1001, ... (disjoint from the evaluation seeds, which start at
100000) with :func:`snake_gym.evaluation.evaluate`, and keeps the point of the highest mean return (``best``)
and the one of the highest success rate, the higher return breaking ties (``most_successful``,
:func:`baselines.grid_winners`).  :func:`tune` writes every grid point's returns and successes, the winners,
the seeds, the command, the commit and the machine (``stack``); with ``tasks`` it tunes only those and merges
them into the existing file, each re-tuned entry naming its own command and commit (``tuned_by``).
:func:`verify` tunes nothing: it reruns every task's two winners on the file's seeds and says whether each
episode is identical, or within the reproducibility contract (docs/reproducibility.md).

Both take the evaluation as an argument (``evaluate=``, with :func:`snake_gym.evaluation.evaluate`'s
signature), so the bookkeeping can be tested without the physics.
"""

from __future__ import annotations

import datetime
import json
import os
import time
from pathlib import Path

import numpy as np

from baselines import FixedOffsets, TUNING_GRID, grid_winners, tuning_grid
from snake_gym.atomic_files import write_text
from snake_gym.evaluation import TUNING_SEED_START, evaluate as evaluate_episodes
from snake_gym.provenance import commit, stack
from snake_gym.reproducibility import RETURN_TOLERANCE


class TuningError(ValueError):
    """A tuning that cannot be done as asked (a merge into a missing file, or over other seeds or grid)."""


def tuning_seeds(n: int) -> list[int]:
    """The first ``n`` tuning seeds (from :data:`snake_gym.evaluation.TUNING_SEED_START`, 1000)."""
    return list(range(TUNING_SEED_START, TUNING_SEED_START + n))


def grid_rows(task: str, seeds: list[int], workers: int, evaluate=evaluate_episodes) -> list[dict]:
    """Every grid point's returns and successes on ``task`` over ``seeds``, in :func:`baselines.tuning_grid`'s
    order."""
    points = list(tuning_grid())
    policies = {f"{ref}:{a}:{p}": FixedOffsets(a, p, phase_reference=ref) for ref, a, p in points}
    results = evaluate(policies, [task], seeds, n_workers=workers)
    rows = []
    for (reference, rho_a, rho_phi), name in zip(points, policies):
        records = [r.record for r in results if r.policy == name]
        returns = [r.episode_return for r in records]
        rows.append({"phase_reference": reference, "rho_a": rho_a, "rho_phi": rho_phi,
                     "returns": returns, "mean_return": float(np.mean(returns)),
                     "successes": [bool(r.success) for r in records],
                     "success_rate": float(np.mean([r.success for r in records]))})
    return rows


def tune(out: Path, tasks: list[str], *, seeds: int = 6, workers: int = 1, merge: bool = False,
         command: str = "python scripts/tune_fixed_offsets.py", evaluate=evaluate_episodes, log=print) -> dict:
    """Tune ``tasks`` and write the record to ``out`` (returned too).  ``merge``: ``out`` exists, tuned on the
    same seeds and grid; only ``tasks`` are replaced in it, each with ``tuned_by`` (its command, commit, date,
    stack and the run's ``wall_s``), every other entry and the file's own provenance kept.

    Raises:
        TuningError: ``merge`` into a file that does not exist, or that was tuned on other seeds or grid.
    """
    out = Path(out)
    wall = time.perf_counter()
    provenance = {"command": command, "commit": commit(), "date": datetime.date.today().isoformat(), "stack": stack()}
    grid = {"rho_a": TUNING_GRID["rho_a"], "rho_phi": TUNING_GRID["rho_phi"]}
    result = {**provenance, "seeds": tuning_seeds(seeds), "grid": grid, "tasks": {}}
    if merge:
        if not out.exists():
            raise TuningError(f"--tasks merges into an existing file; {out} does not exist (run without --tasks)")
        previous = json.loads(out.read_text())
        if previous["seeds"] != result["seeds"] or previous["grid"] != json.loads(json.dumps(grid)):
            raise TuningError(f"{out} was tuned on seeds {previous['seeds']} and grid {previous['grid']}; "
                              "merge only the same seeds and grid (or re-tune every task)")
        result = previous
    for task in tasks:
        rows = grid_rows(task, result["seeds"], workers, evaluate)
        best, most = grid_winners(rows)
        result["tasks"][task] = {"best": best, "most_successful": most, "grid": rows,
                                 **({"tuned_by": provenance} if merge else {})}
        log(f"{task}: best {best['phase_reference']} rho_a = {best['rho_a']}, rho_phi = {best['rho_phi']}, "
            f"mean return {best['mean_return']:.1f}, success {best['success_rate']:.0%}; most successful "
            f"{most['phase_reference']} rho_a = {most['rho_a']}, rho_phi = {most['rho_phi']}, success "
            f"{most['success_rate']:.0%}, mean return {most['mean_return']:.1f} "
            f"({time.perf_counter() - wall:.0f} s)")
    if merge:
        provenance["wall_s"] = time.perf_counter() - wall  # the entries tuned in this run share it
    else:
        result["wall_s"] = time.perf_counter() - wall
        result["cpu_count"] = os.cpu_count()
    write_text(out, json.dumps(result, indent=1) + "\n")
    log(f"wrote {out}")
    return result


def verify(out: Path, workers: int = 1, evaluate=evaluate_episodes, log=print) -> bool:
    """Rerun the winners of ``out`` on its seeds: does the file hold on this machine and these versions?  Says
    so per winner; when every episode is identical, records this machine under ``verified_on`` and returns
    True, else leaves the file as it is and returns False."""
    out = Path(out)
    record = json.loads(out.read_text())
    rows = {f"{task}|{which}": entry[which] for task, entry in record["tasks"].items()
            for which in ("best", "most_successful")}
    moved = []
    for key, row in rows.items():
        task = key.split("|")[0]
        policy = FixedOffsets(row["rho_a"], row["rho_phi"], phase_reference=row["phase_reference"])
        records = [r.record for r in evaluate({key: policy}, [task], record["seeds"], n_workers=workers)]
        returns, successes = [r.episode_return for r in records], [bool(r.success) for r in records]
        same_successes = successes == row["successes"]
        change = max(abs(a - b) for a, b in zip(returns, row["returns"]))
        within = same_successes and change <= RETURN_TOLERANCE
        if returns == row["returns"] and same_successes:
            log(f"{key}: identical")
        else:
            moved.append(key)
            log(f"{key}: differs, {'within' if within else 'OUTSIDE'} the reproducibility contract (successes "
                f"{'the same' if same_successes else 'differ'}, largest change of a return {change:.3g})")
    if moved:
        log(f"{len(moved)} of {len(rows)} winners differ on this machine and these versions "
            f"(docs/reproducibility.md): {out} is not changed")
        return False
    record["verified_on"] = {"date": datetime.date.today().isoformat(), "commit": commit(), "stack": stack(),
                             "what": "every task's best and most successful grid point rerun on the file's "
                                     "seeds (python scripts/tune_fixed_offsets.py --verify): every episode's "
                                     "return and success identical"}
    write_text(out, json.dumps(record, indent=1) + "\n")
    log(f"all {len(rows)} winners identical: recorded this machine in {out} under 'verified_on'")
    return True
