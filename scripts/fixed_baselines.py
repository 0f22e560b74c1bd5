"""Fixed baselines selected fairly, and the table that compares them over runs (issue 22).

    python scripts/fixed_baselines.py select [--episodes 16] [--workers 2]   # ~20 min on 2 cores
    python scripts/fixed_baselines.py table [--seeds 10] [--test-seeds 20]   # ~2 h on 2 cores (7000 s, nine contexts)
    python scripts/fixed_baselines.py render                                 # the report again from its record

``select`` makes the selections of :mod:`baselines.selection` and writes them, run by run (an interrupted
``select`` resumes at the next run), to ``baselines/fixed_selection.json``: for the best single fixed rho,
every run searches the whole grid on ``--episodes`` draws of ``SnakeGym/PoleFamily-v1``'s ``train`` (the
training distribution: poles and pipes) of its own; for the per-task fixed rho, run 0 is the shipped grid
search (``baselines/fixed_offsets.json``) and runs 1-4 search the whole grid again on each named task, 6 seeds
of their own each.  ``--family-only`` stops after the family's runs.  The record gives each baseline's
winners' spread over its runs (:func:`baselines.selection.winners_spread`).

``table`` evaluates every selection run's winner, the paper's three controllers (one run each: nothing is
selected), the learned policies under ``--models`` (one training run each) and the scheduled rho's finished fits
under ``--schedule-fits`` (each fit's law a run), on evaluation seeds 100000, 100001, ... (disjoint from every
selection seed): the nine named contexts and each at twice its duration (``--seeds`` episodes each), and the
family's three test splits, ``test_interpolation``, ``test_extrapolation`` and ``test_pipe`` (``--test-seeds``
draws each; a record made before issue 36 has the first two only).  It writes ``docs/evaluation/fixed_baselines.{md,json}`` and the performance
profile ``docs/evaluation/fixed_baselines_profile.png``: success rate first, then normalised return, as IQM and
mean over ``runs x contexts`` with 95 % stratified bootstrap intervals over runs (:mod:`snake_gym.stats`), and
the grid table of each named context (return and success side by side: does the return rank as success does?).
``table --extend docs/evaluation/fixed_baselines.json`` makes the same table without playing again what a record
of it made on the same stack holds (:func:`snake_gym.comparison.fixed.known_cells`): a row of as many runs (the
fixed rows with the same winners), on a column of the same seeds.  It plays only the rest (a new row such as
the scheduled rho's fits, a new column such as ``test_pipe``), after playing one cell of each row it takes
again and refusing if that cell is not the record's to the last bit (a changed physics or policy).  Its record
says which cells it took from which record; a table extended is tested equal, cell for cell, to the same
table made whole.  After a change of the physics, run it whole.
``table``'s episodes go to journals in ``--out``'s ``.journal/`` as they end (one per evaluation, named by
what its episodes depend on: :func:`snake_gym.comparison.fixed.journal_path`), so that a table interrupted
(a session's end) resumes when run again with the same arguments; they are deleted once its files are written.
The tables are :mod:`snake_gym.comparison.fixed`; this is their command line.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import snake_gym  # noqa: E402
from baselines import PAPER_BASELINES, tuned_fixed_offsets, tuning_grid  # noqa: E402
from baselines.selection import (  # noqa: E402
    SELECTION_RUNS,
    WHOLE_GRID,
    check_independent,
    point_name,
    policy_of,
    selection_seeds,
    winner,
    winners_spread,
)
from snake_gym.atomic_files import write_text  # noqa: E402
from snake_gym.comparison import fixed  # noqa: E402
from snake_gym.envs.context import NAMED_CONTEXTS  # noqa: E402
from snake_gym.evaluation import Task, evaluate  # noqa: E402
from snake_gym.learned import named_learned_policies, trained_on  # noqa: E402
from snake_gym.provenance import commit, stack  # noqa: E402

SELECTION = ROOT / "baselines" / "fixed_selection.json"
OUT = ROOT / "docs" / "evaluation"
FAMILY_TASK = Task("PoleFamily-v1 (train)", snake_gym.FAMILY_ID)
#: The per-task selection's episodes per grid point and task (as the grid search's).
PER_TASK_SEEDS = 6
#: The named contexts covered by default: all nine, round a pole and inside a pipe (the family's ``train`` draws
#: both since ``PoleFamily-v1``).
TASKS = list(NAMED_CONTEXTS)


def named_tasks() -> dict[str, str]:
    """Named context -> its id, for the contexts this run covers."""
    return {name: snake_gym.task_id(name) for name in TASKS}


def rows_of(results, points) -> list[dict]:
    rows = []
    for point in points:
        records = [r.record for r in results if r.policy == point_name(point)]
        rows.append({"phase_reference": point[0], "rho_a": point[1], "rho_phi": point[2],
                     "returns": [r.episode_return for r in records],
                     "successes": [bool(r.success) for r in records],
                     "mean_return": float(np.mean([r.episode_return for r in records])),
                     "success_rate": float(np.mean([r.success for r in records]))})
    return rows


def search(points, task: Task, seeds, workers: int) -> list[dict]:
    policies = {point_name(p): policy_of(p) for p in points}
    return rows_of(evaluate(policies, [task], seeds, n_workers=workers), points)


def select(args) -> None:
    record = json.loads(args.selection.read_text()) if args.selection.exists() else {}
    record.setdefault("family", {"runs": []})
    record.setdefault("per_task", {})
    provenance = {"command": "python scripts/fixed_baselines.py " + shlex.join(sys.argv[1:]), "commit": commit(),
                  "stack": stack(), "date": time.strftime("%Y-%m-%d")}
    record.setdefault("made_by", []).append(provenance)
    grid = list(tuning_grid())[:args.points]
    family = record["family"]
    family["episodes_per_point"] = args.episodes
    try:
        check_independent(family["runs"], f"{args.selection} (family)")
        for entry in record["per_task"].values():
            check_independent(entry["runs"], str(args.selection))
    except ValueError as err:
        raise SystemExit(str(err)) from None
    for run in range(len(family["runs"]), args.runs):
        started = time.perf_counter()
        points, seeds = grid, selection_seeds(run, args.episodes)
        rows = search(points, FAMILY_TASK, seeds, args.workers)
        best = winner(rows)
        family["runs"].append({
            "run": run, "seeds": [seeds[0], seeds[-1]], "searched": WHOLE_GRID,
            "budget": {"points": len(points), "episodes_per_point": args.episodes,
                       "episodes": len(points) * args.episodes},
            "winner": {k: best[k] for k in ("phase_reference", "rho_a", "rho_phi", "success_rate", "mean_return")},
            "rows": rows, "wall_s": time.perf_counter() - started})
        family["spread"] = winners_spread(family["runs"])
        write_text(args.selection, json.dumps(record, indent=1) + "\n")
        print(f"family run {run}: {point_name(best)}, success {best['success_rate']:.0%}, return "
              f"{best['mean_return']:.1f} ({len(points)} points x {args.episodes}, "
              f"{time.perf_counter() - started:.0f} s)", flush=True)
    if args.family_only:
        print(f"wrote {args.selection} (the family's runs only)")
        return
    tuned = tuned_fixed_offsets()
    for name, env_id in named_tasks().items():
        entry = record["per_task"].setdefault(env_id, {"runs": []})
        if not entry["runs"]:
            grid_entry = tuned["tasks"][env_id]
            best = grid_entry["most_successful"]
            entry["runs"].append({
                "run": 0, "seeds": [tuned["seeds"][0], tuned["seeds"][-1]],
                "searched": f"{WHOLE_GRID} (baselines/fixed_offsets.json)",
                "budget": {"points": len(grid_entry["grid"]), "episodes_per_point": len(tuned["seeds"]),
                           "episodes": len(grid_entry["grid"]) * len(tuned["seeds"])},
                "winner": {k: best[k] for k in ("phase_reference", "rho_a", "rho_phi", "success_rate",
                                                "mean_return")}})
            write_text(args.selection, json.dumps(record, indent=1) + "\n")  # run 0 kept, whatever follows
        for run in range(len(entry["runs"]), args.runs):
            started = time.perf_counter()
            points, seeds = grid, selection_seeds(run, args.per_task_seeds)
            rows = search(points, Task(name, env_id), seeds, args.workers)
            best = winner(rows)
            entry["runs"].append({
                "run": run, "seeds": [seeds[0], seeds[-1]], "searched": WHOLE_GRID,
                "budget": {"points": len(points), "episodes_per_point": args.per_task_seeds,
                           "episodes": len(points) * args.per_task_seeds},
                "winner": {k: best[k] for k in ("phase_reference", "rho_a", "rho_phi", "success_rate",
                                                "mean_return")},
                "rows": rows, "wall_s": time.perf_counter() - started})
            entry["spread"] = winners_spread(entry["runs"])
            write_text(args.selection, json.dumps(record, indent=1) + "\n")
            print(f"{name} run {run}: {point_name(best)}, success {best['success_rate']:.0%} "
                  f"({time.perf_counter() - started:.0f} s)", flush=True)
    print(f"wrote {args.selection}")


# --------------------------------------------------------------------------------------------- the table
def table(args) -> None:
    started = time.perf_counter()
    selection = fixed.selection_for(json.loads(args.selection.read_text()), TASKS)
    n_runs = len(selection["family"]["runs"])
    if any(len(e["runs"]) != n_runs for e in selection["per_task"].values()):
        raise SystemExit(f"{args.selection}: the per-task selections do not all have {n_runs} runs; finish "
                         "`select` first")
    cols = fixed.fixed_columns(TASKS, args.seeds, args.test_seeds)
    found = named_learned_policies(args.models)
    others = {name: make() for name, make in PAPER_BASELINES.items()} | found
    scheduled = fixed.scheduled_runs(args.schedule_fits)
    known, base = {}, None
    if args.extend is not None:
        if not args.extend.is_file():
            raise SystemExit(f"{args.extend} does not exist: nothing to extend (run `table` without --extend)")
        base = json.loads(args.extend.read_text())
        _, rows = fixed.table_rows(selection, others, scheduled)
        known = fixed.known_cells(base, cols, rows, selection, stack())
        policies = fixed.table_policies(selection, others, scheduled)
        checked = fixed.spot_check(base, known, cols, rows, policies, args.workers)
        print(f"extending {args.extend}: {sum(map(len, known.values()))} cells of {len(known)} rows taken from it, "
              f"one cell of each played again and found the same ({time.perf_counter() - started:.0f} s)", flush=True)
    journals = args.out / ".journal"
    episodes, rows = fixed.evaluate_table(cols, selection, others, args.workers, started, scheduled=scheduled,
                                          known=known, journals=journals)
    out = fixed.make_record(cols, episodes, rows, selection, command="python scripts/fixed_baselines.py "
                            + shlex.join(sys.argv[1:]), bootstrap_seed=args.bootstrap_seed,
                            learned={name: trained_on(entry.args[0]) for name, entry in found.items()})
    if base is not None:
        fixed.merge_known(out, base, known)
        out["extends"] = [*base.get("extends", []), {k: base[k] for k in ("command", "commit", "date", "wall_s")}]
        out["taken"] = {"cells": known, "checked": checked}
    out["wall_s"] = time.perf_counter() - started
    text = fixed.markdown(out, selection, tuned_fixed_offsets(), out["wall_s"])
    args.out.mkdir(parents=True, exist_ok=True)
    write_text(args.out / "fixed_baselines.md", text)
    write_text(args.out / "fixed_baselines.json", json.dumps(out, indent=1) + "\n")
    fixed.profile(out, args.out / "fixed_baselines_profile.png")
    for path in journals.glob("fixed-*.journal"):  # every file written: the journals have served
        path.unlink()
    print(text, end="")


def render(args) -> None:
    """The report again from ``--out``'s ``fixed_baselines.json`` (no episode is run): after a change of the
    report's text, the record's derived figures and the Markdown as the library now makes them."""
    path = args.out / "fixed_baselines.json"
    if not path.is_file():
        raise SystemExit(f"{path} does not exist: run `table` first")
    out = json.loads(path.read_text())
    text = fixed.markdown(out, json.loads(args.selection.read_text()), tuned_fixed_offsets(), out["wall_s"])
    write_text(args.out / "fixed_baselines.md", text)
    write_text(path, json.dumps(out, indent=1) + "\n")
    print(f"wrote {args.out / 'fixed_baselines.md'} and {path}")


def replot(args) -> None:
    """The profile again from ``fixed_baselines.json`` (no episode is run)."""
    fixed.profile(json.loads((args.out / "fixed_baselines.json").read_text()), args.out / "fixed_baselines_profile.png")
    print(f"wrote {args.out / 'fixed_baselines_profile.png'}")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    s = sub.add_parser("select", help="the selections, into baselines/fixed_selection.json")
    s.add_argument("--episodes", type=int, default=16, help="family draws per grid point and run")
    s.add_argument("--family-only", action="store_true", help="only the family's runs (the per-task runs later)")
    t = sub.add_parser("table", help="evaluate the selections and write docs/evaluation/fixed_baselines.*")
    t.add_argument("--seeds", type=int, default=10, help="evaluation seeds per named context (and x2)")
    t.add_argument("--test-seeds", type=int, default=20, help="evaluation draws per test split")
    t.add_argument("--bootstrap-seed", type=int, default=0)
    t.add_argument("--extend", type=Path, default=None, metavar="RECORD",
                   help="a record of this table (its fixed_baselines.json) made on this stack: take its cells "
                        "and play only those it lacks (new rows, new columns), after playing one cell of each "
                        "row again to check it")
    t.add_argument("--schedule-fits", type=Path, default=ROOT / "docs" / "sweeps" / "schedule_fits",
                   help="the scheduled rho's fits (each finished fit's law a run of its row; none: no row)")
    r = sub.add_parser("replot", help="the profile again from --out's fixed_baselines.json")
    r.add_argument("--out", type=Path, default=OUT)
    m = sub.add_parser("render", help="the report again from --out's fixed_baselines.json (no episode)")
    m.add_argument("--out", type=Path, default=OUT)
    m.add_argument("--selection", type=Path, default=SELECTION, help="the selections' record")
    t.add_argument("--out", type=Path, default=OUT, help="folder for the table, its record and the profile")
    t.add_argument("--models", type=Path, default=ROOT / "models",
                   help="learned policies to add, one run each (an empty folder: none)")
    s.add_argument("--runs", type=int, default=SELECTION_RUNS, help="selection runs per baseline")
    s.add_argument("--per-task-seeds", type=int, default=PER_TASK_SEEDS,
                   help="seeds per point and task in the per-task runs after the first")
    s.add_argument("--points", type=int, default=None, help=argparse.SUPPRESS)  # the grid's first N (tests)
    for p in (s, t):
        p.add_argument("--workers", type=int, default=os.cpu_count() or 1)
        p.add_argument("--selection", type=Path, default=SELECTION, help="the selections' record")
        p.add_argument("--tasks", nargs="+", choices=list(NAMED_CONTEXTS), default=list(NAMED_CONTEXTS),
                       help="the named contexts covered (default all nine)")
    args = parser.parse_args(argv)
    TASKS[:] = getattr(args, "tasks", TASKS)
    {"select": select, "table": table, "replot": replot, "render": render}[args.command](args)


if __name__ == "__main__":
    main()
