"""The strongest fixed-offset baseline per task: a grid search over (rho_A, rho_phi) and both phase references.

    python scripts/tune_fixed_offsets.py [--seeds 6] [--tasks ID ...] [--out baselines/fixed_offsets.json] [--verify]

A learned policy must beat the best fixed rho, not only the paper's choice.  For every registered task at its
defaults this runs :class:`baselines.FixedOffsets` at every grid point (``rho_phi`` is a phase offset with
``phase_reference="estimate"``, a phase step per 50 ms period with ``"command"``: 0.5-4 rad/s) on tuning seeds
1000, 1001, ... (disjoint from the evaluation seeds, which start at 100000), on all cores
(:func:`snake_gym.evaluation.evaluate`), keeps the grid point of the highest
mean return (``best``) and the one of the highest success rate, the higher return breaking ties
(``most_successful``: were the reward and the task's success criterion to disagree, the two would differ;
under the v1 reward they coincide on every task, where the v0 reward's did not on PoleHeld and the widening), and writes every grid point's returns and successes, the winners, the seeds, the
command and the commit to a JSON file that :func:`baselines.best_fixed_offsets` loads by task id.  ``--tasks`` tunes only the ids
named and merges them into the existing file (the other tasks' entries, and the record of the command and
commit that produced them, are kept; each task's entry names its own command and commit).  The file records
the machine and versions it was made with (``stack``).  ``--verify`` tunes nothing: it reruns every task's two
winners on the file's seeds and says whether each episode is identical, or within the reproducibility
contract (docs/reproducibility.md); when all are identical it records this machine under ``verified_on``.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import shlex
import sys
import time
from pathlib import Path

import numpy as np

import snake_gym
from baselines import TUNING_GRID, FixedOffsets, grid_winners, tuning_grid
from snake_gym.atomic_files import write_text
from snake_gym.evaluation import TUNING_SEED_START, evaluate
from snake_gym.provenance import commit, stack
from snake_gym.reproducibility import RETURN_TOLERANCE

RHO_A, RHO_PHI = TUNING_GRID["rho_a"], TUNING_GRID["rho_phi"]
#: Tuning seeds start here (evaluation seeds start at EVALUATION_SEED_START, 100000).
FIRST_TUNING_SEED = TUNING_SEED_START


def verify(out: Path, workers: int) -> None:
    """Rerun the winners of ``out`` on its seeds: does the file hold on this machine and these versions?"""
    record = json.loads(out.read_text())
    rows = {f"{task}|{which}": entry[which] for task, entry in record["tasks"].items()
            for which in ("best", "most_successful")}
    moved = []
    for key, row in rows.items():
        task = key.split("|")[0]
        policy = FixedOffsets(row["rho_a"], row["rho_phi"], phase_reference=row["phase_reference"])
        records = [r.record for r in evaluate({key: policy}, [task], record["seeds"], n_workers=workers)]
        returns, successes = [r.episode_return for r in records], [bool(r.success) for r in records]
        same = returns == row["returns"] and successes == row["successes"]
        change = max(abs(a - b) for a, b in zip(returns, row["returns"]))
        within = successes == row["successes"] and change <= RETURN_TOLERANCE
        print(f"{key}: " + ("identical" if same else f"differs, {'within' if within else 'OUTSIDE'} the "
                            f"reproducibility contract (successes {'the same' if successes == row['successes'] else 'differ'}, "
                            f"largest change of a return {change:.3g})"), flush=True)
        if not same:
            moved.append(key)
    if moved:
        print(f"{len(moved)} of {len(rows)} winners differ on this machine and these versions ("
              f"docs/reproducibility.md): {out} is not changed")
        return
    record["verified_on"] = {"date": datetime.date.today().isoformat(), "commit": commit(), "stack": stack(),
                             "what": "every task's best and most successful grid point rerun on the file's "
                                     "seeds (python scripts/tune_fixed_offsets.py --verify): every episode's "
                                     "return and success identical"}
    write_text(out, json.dumps(record, indent=1) + "\n")
    print(f"all {len(rows)} winners identical: recorded this machine in {out} under 'verified_on'")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=6, help="tuning seeds per grid point")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="processes (default: all cores)")
    parser.add_argument("--tasks", nargs="+", choices=sorted(snake_gym.TASK_IDS), default=None,
                        help="tune only these ids, merged into the existing --out file (default: every id)")
    parser.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "baselines" / "fixed_offsets.json"))
    parser.add_argument("--verify", action="store_true",
                        help="tune nothing: rerun every task's two winners on the file's seeds and say whether "
                             "each episode is identical; if all are, record this machine under 'verified_on'")
    args = parser.parse_args(argv)
    if args.verify:
        verify(Path(args.out), args.workers)
        return
    seeds = list(range(FIRST_TUNING_SEED, FIRST_TUNING_SEED + args.seeds))
    wall = time.perf_counter()
    out = Path(args.out)
    command = shlex.join(["python", "scripts/tune_fixed_offsets.py", *(argv if argv is not None else sys.argv[1:])])
    provenance = {"command": command, "commit": commit(), "date": datetime.date.today().isoformat(), "stack": stack()}
    result = {**provenance, "seeds": seeds, "grid": {"rho_a": RHO_A, "rho_phi": RHO_PHI}, "tasks": {}}
    if args.tasks is not None:
        if not out.exists():
            raise SystemExit(f"--tasks merges into an existing file; {out} does not exist (run without --tasks)")
        previous = json.loads(out.read_text())
        if previous["seeds"] != seeds or previous["grid"] != json.loads(json.dumps(result["grid"])):
            raise SystemExit(f"{out} was tuned on seeds {previous['seeds']} and grid {previous['grid']}; "
                             "merge only the same seeds and grid (or re-tune every task)")
        result = previous
    for task in args.tasks or snake_gym.TASK_IDS:
        points = list(tuning_grid())
        policies = {f"{ref}:{a}:{p}": FixedOffsets(a, p, phase_reference=ref) for ref, a, p in points}
        results = evaluate(policies, [task], seeds, n_workers=args.workers)
        rows = []
        for (reference, rho_a, rho_phi), name in zip(points, policies):
            records = [r.record for r in results if r.policy == name]
            returns = [r.episode_return for r in records]
            rows.append({"phase_reference": reference, "rho_a": rho_a, "rho_phi": rho_phi,
                         "returns": returns, "mean_return": float(np.mean(returns)),
                         "successes": [bool(r.success) for r in records],
                         "success_rate": float(np.mean([r.success for r in records]))})
        best, most_successful = grid_winners(rows)
        result["tasks"][task] = {"best": best, "most_successful": most_successful, "grid": rows,
                                 **({"tuned_by": provenance} if args.tasks else {})}
        print(f"{task}: best {best['phase_reference']} rho_a = {best['rho_a']}, rho_phi = {best['rho_phi']}, "
              f"mean return {best['mean_return']:.1f}, success {best['success_rate']:.0%}; most successful "
              f"{most_successful['phase_reference']} rho_a = {most_successful['rho_a']}, rho_phi = "
              f"{most_successful['rho_phi']}, success {most_successful['success_rate']:.0%}, mean return "
              f"{most_successful['mean_return']:.1f} ({time.perf_counter() - wall:.0f} s)", flush=True)
    if args.tasks is None:
        result["wall_s"] = time.perf_counter() - wall
        result["cpu_count"] = os.cpu_count()
    else:
        provenance["wall_s"] = time.perf_counter() - wall  # the entries tuned in this run share it
    write_text(out, json.dumps(result, indent=1) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
