"""Fixed baselines selected fairly, and the table that compares them over runs (issue 22).

    python scripts/fixed_baselines.py select [--episodes 16] [--workers 2]   # ~20 min on 2 cores
    python scripts/fixed_baselines.py table [--seeds 10] [--test-seeds 20]   # ~12 min on 2 cores

``select`` makes the selections of :mod:`baselines.selection` and writes them, run by run (an interrupted
``select`` resumes at the next run), to ``baselines/fixed_selection.json``: for the best single fixed rho,
run 0 searches the whole grid on ``--episodes`` draws of ``SnakeGym/PoleFamily-v0`` (the training
distribution), runs 1-4 the neighbourhood of run 0's winner on their own draws; for the per-task fixed rho,
run 0 is the shipped grid search (``baselines/fixed_offsets.json``) and runs 1-4 search the neighbourhood of
its winner on each named task, 6 seeds each.

``table`` evaluates every selection run's winner, the paper's three controllers (one run each: nothing is
selected) and the learned policies under ``--models`` (one training run each), on evaluation seeds 100000, 100001, ... (disjoint from every selection seed): the six named
contexts and each at twice its duration (``--seeds`` episodes each), and the family's two test splits
(``--test-seeds`` draws each).  It writes ``docs/evaluation/fixed_baselines.{md,json}`` and the performance
profile ``docs/evaluation/fixed_baselines_profile.png``: success rate first, then normalised return, as IQM and
mean over ``runs x contexts`` with 95 % stratified bootstrap intervals over runs (:mod:`snake_gym.stats`), and
the grid table of each named context (return and success side by side: does the return rank as success does?).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shlex
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import snake_gym
from baselines import PAPER_BASELINES, tuned_fixed_offsets, tuning_grid
from baselines.selection import (
    SELECTION_RUNS,
    neighbourhood,
    point_key,
    point_name,
    policy_of,
    selection_seeds,
    winner,
)
from snake_gym import stats
from snake_gym.atomic_files import save_figure, write_text
from snake_gym.envs.context import NAMED_CONTEXTS, POLE_CONTEXT_NAMES
from snake_gym.evaluation import Task, evaluate, evaluation_seeds
from snake_gym.learned import find_learned_policies
from snake_gym.provenance import commit, describe, stack

SELECTION = ROOT / "baselines" / "fixed_selection.json"
OUT = ROOT / "docs" / "evaluation"
FAMILY_TASK = Task("PoleFamily-v0 (train)", snake_gym.FAMILY_ID)
#: The per-task selection's episodes per grid point and task (as the grid search's).
PER_TASK_SEEDS = 6
FAMILY_NAME, PER_TASK_NAME = "fixed rho (family)", "fixed rho (per task)"


#: The named contexts the run covers (``--tasks``; all six by default).
#: The named contexts covered by default: the six round a pole, which the family's splits are made of (the pipe
#: tasks may be named with ``--tasks``; their per-task selection runs have not been made).
TASKS = list(POLE_CONTEXT_NAMES)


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
    for run in range(len(family["runs"]), args.runs):
        started = time.perf_counter()
        points = grid if run == 0 else [p for p in neighbourhood(family["runs"][0]["winner"]) if p in grid]
        seeds = selection_seeds(run, args.episodes)
        rows = search(points, FAMILY_TASK, seeds, args.workers)
        best = winner(rows)
        family["runs"].append({
            "run": run, "seeds": [seeds[0], seeds[-1]], "searched": "the grid" if run == 0 else
            f"the neighbourhood of run 0's winner {point_name(family['runs'][0]['winner'])}",
            "budget": {"points": len(points), "episodes_per_point": args.episodes,
                       "episodes": len(points) * args.episodes},
            "winner": {k: best[k] for k in ("phase_reference", "rho_a", "rho_phi", "success_rate", "mean_return")},
            "rows": rows, "wall_s": time.perf_counter() - started})
        write_text(args.selection, json.dumps(record, indent=1) + "\n")
        print(f"family run {run}: {point_name(best)}, success {best['success_rate']:.0%}, return "
              f"{best['mean_return']:.1f} ({len(points)} points x {args.episodes}, "
              f"{time.perf_counter() - started:.0f} s)", flush=True)
    tuned = tuned_fixed_offsets()
    for name, env_id in named_tasks().items():
        entry = record["per_task"].setdefault(env_id, {"runs": []})
        if not entry["runs"]:
            grid_entry = tuned["tasks"][env_id]
            best = grid_entry["most_successful"]
            entry["runs"].append({
                "run": 0, "seeds": [tuned["seeds"][0], tuned["seeds"][-1]],
                "searched": "the grid (baselines/fixed_offsets.json)",
                "budget": {"points": len(grid_entry["grid"]), "episodes_per_point": len(tuned["seeds"]),
                           "episodes": len(grid_entry["grid"]) * len(tuned["seeds"])},
                "winner": {k: best[k] for k in ("phase_reference", "rho_a", "rho_phi", "success_rate",
                                                "mean_return")}})
        for run in range(len(entry["runs"]), args.runs):
            started = time.perf_counter()
            points = neighbourhood(entry["runs"][0]["winner"])[:args.points]
            seeds = selection_seeds(run, args.per_task_seeds)
            rows = search(points, Task(name, env_id), seeds, args.workers)
            best = winner(rows)
            entry["runs"].append({
                "run": run, "seeds": [seeds[0], seeds[-1]],
                "searched": f"the neighbourhood of run 0's winner {point_name(entry['runs'][0]['winner'])}",
                "budget": {"points": len(points), "episodes_per_point": args.per_task_seeds,
                           "episodes": len(points) * args.per_task_seeds},
                "winner": {k: best[k] for k in ("phase_reference", "rho_a", "rho_phi", "success_rate",
                                                "mean_return")},
                "rows": rows, "wall_s": time.perf_counter() - started})
            write_text(args.selection, json.dumps(record, indent=1) + "\n")
            print(f"{name} run {run}: {point_name(best)}, success {best['success_rate']:.0%} "
                  f"({time.perf_counter() - started:.0f} s)", flush=True)
    print(f"wrote {args.selection}")


# --------------------------------------------------------------------------------------------- the table
def columns(n_seeds: int, n_test: int):
    """``(name, Task, seeds, named context or None)`` per column of the score matrix."""
    out = []
    for name, env_id in named_tasks().items():
        out.append((name, Task(name, env_id), evaluation_seeds(n_seeds), name))
    for name, env_id in named_tasks().items():
        duration = 2 * NAMED_CONTEXTS[name].fixed_worlds()[0].duration_s
        out.append((f"{name} x2", Task(f"{name} x2", env_id, {"episode_duration": duration}),
                    evaluation_seeds(n_seeds), name))
    for split in ("test_interpolation", "test_extrapolation"):
        out.append((split, Task(split, snake_gym.FAMILY_ID, {"contexts": split}), evaluation_seeds(n_test), None))
    return out


GROUPS = {"named": lambda c: not c.endswith(" x2") and not c.startswith("test"),
          "named x2": lambda c: c.endswith(" x2"), "test splits": lambda c: c.startswith("test"),
          "test_interpolation": lambda c: c == "test_interpolation",
          "test_extrapolation": lambda c: c == "test_extrapolation"}


def table(args) -> None:
    started = time.perf_counter()
    selection = json.loads(args.selection.read_text())
    selection["per_task"] = {k: v for k, v in selection["per_task"].items() if k in named_tasks().values()}
    n_runs = len(selection["family"]["runs"])
    if any(len(e["runs"]) != n_runs for e in selection["per_task"].values()):
        raise SystemExit(f"{args.selection}: the per-task selections do not all have {n_runs} runs; finish "
                         "`select` first")
    cols = columns(args.seeds, args.test_seeds)
    family_points = [point_key(run["winner"]) for run in selection["family"]["runs"]]
    paper = {name: make() for name, make in PAPER_BASELINES.items()}
    learned = {f"learned: {name}": factory for name, factory in find_learned_policies(args.models).items()}
    everywhere = {point_name(p): policy_of(p) for p in dict.fromkeys(family_points)} | paper | learned
    # episodes[(policy, column)] -> records
    episodes: dict[tuple[str, str], list] = {}
    for seeds_kind in sorted({len(c[2]) for c in cols}):
        tasks = [c[1] for c in cols if len(c[2]) == seeds_kind]
        seeds = next(c[2] for c in cols if len(c[2]) == seeds_kind)
        for r in evaluate(everywhere, tasks, seeds, n_workers=args.workers):
            episodes.setdefault((r.policy, r.task), []).append(r.record)
        print(f"evaluated {len(everywhere)} policies on {len(tasks)} columns ({time.perf_counter() - started:.0f} s)",
              flush=True)
    per_task_points = {}
    for env_id, entry in selection["per_task"].items():
        name = snake_gym.task_name(env_id)
        points = list(dict.fromkeys(point_key(run["winner"]) for run in entry["runs"]))
        per_task_points[name] = [point_key(run["winner"]) for run in entry["runs"]]
        tasks = [c[1] for c in cols if c[3] == name]
        policies = {f"{name}|{point_name(p)}": policy_of(p) for p in points}
        for r in evaluate(policies, tasks, evaluation_seeds(args.seeds), n_workers=args.workers):
            episodes.setdefault((r.policy, r.task), []).append(r.record)
    print(f"evaluated the per-task winners ({time.perf_counter() - started:.0f} s)", flush=True)

    names = [c[0] for c in cols]

    def matrix(run_policies, metric) -> np.ndarray:
        """runs x columns of ``metric`` over the episodes; NaN where the run has no policy for a column."""
        m = np.full((len(run_policies), len(cols)), np.nan)
        for i, policy_for in enumerate(run_policies):
            for j, (name, task, _, named) in enumerate(cols):
                policy = policy_for(name, named)
                if policy is not None:
                    m[i, j] = float(np.mean([metric(r) for r in episodes[(policy, task.name)]]))
        return m

    runs = {FAMILY_NAME: [lambda c, n, p=p: point_name(p) for p in family_points],
            PER_TASK_NAME: [lambda c, n, k=k: (None if n is None else f"{n}|{point_name(per_task_points[n][k])}")
                            for k in range(n_runs)],
            **{name: [lambda c, n, name=name: name] for name in (*paper, *learned)}}
    success = {name: matrix(fs, lambda r: float(r.success)) for name, fs in runs.items()}
    returns = {name: matrix(fs, lambda r: r.episode_return) for name, fs in runs.items()}
    # Normalised return on the named contexts: 0 the grid's worst point (its mean over the grid search's seeds),
    # 1 the per-task fixed rho (its run-0 winner's mean on the evaluation seeds).
    tuned = tuned_fixed_offsets()["tasks"]
    named_cols = [j for j, c in enumerate(cols) if GROUPS["named"](c[0])]
    worst = np.array([min(r["mean_return"] for r in tuned[named_tasks()[cols[j][0]]]["grid"]) for j in named_cols])
    best = returns[PER_TASK_NAME][0, named_cols]
    normalised = {name: stats.normalised(m[:, named_cols], worst, best) for name, m in returns.items()}

    rng = np.random.default_rng(args.bootstrap_seed)
    out = {"command": "python scripts/fixed_baselines.py " + shlex.join(sys.argv[1:]), "commit": commit(),
           "stack": stack(), "date": time.strftime("%Y-%m-%d"), "columns": names,
           "seeds": {c[0]: [c[2][0], c[2][-1]] for c in cols}, "bootstrap_seed": args.bootstrap_seed,
           "runs": {name: len(fs) for name, fs in runs.items()},
           "success": {name: m.tolist() for name, m in success.items()},
           "mean_return": {name: m.tolist() for name, m in returns.items()},
           "normalised_return_named": {name: m.tolist() for name, m in normalised.items()},
           "winners": {FAMILY_NAME: [point_name(p) for p in family_points],
                       PER_TASK_NAME: {n: [point_name(p) for p in ps] for n, ps in per_task_points.items()}}}
    lines = ["# Fixed baselines over runs", "",
             f"Made by `{out['command']}` at {out['commit'][:12]} on {out['date']} "
             f"({time.perf_counter() - started:.0f} s), on {describe(out['stack'])}.", "",
             "Success rate per `runs x contexts` (a run: one selection of a fixed baseline; the paper's "
             "controllers are not selected, and each shipped learned policy is one training run, so they have "
             "one run and a point interval), with 95 % stratified "
             "bootstrap intervals over runs (`snake_gym.stats`). Evaluation seeds "
             f"{cols[0][2][0]}-{cols[0][2][-1]} on each named context and at twice its duration, "
             f"{cols[-1][2][0]}-{cols[-1][2][-1]} on each test split; every selection seed is below 100000. "
             "The per-task fixed rho is told its task, so it has no entry on the test splits.", ""]
    groups = ("named", "named x2", "test_interpolation", "test_extrapolation")
    lines += ["| baseline | runs | " + " | ".join(f"success, {g} (IQM; mean)" for g in groups) + " |",
              "|---|---|" + "---|" * len(groups)]
    summary = {}
    for name, m in success.items():
        cells = []
        for g in groups:
            cols_g = [j for j, c in enumerate(cols) if GROUPS[g](c[0])]
            sub = m[:, cols_g]
            if np.isnan(sub).any():
                cells.append("n/a")
                continue
            q, ql, qh = stats.interval(sub, stats.iqm, rng=rng)
            mu, ml, mh = stats.interval(sub, stats.mean, rng=rng)
            summary.setdefault(name, {})[g] = {"iqm": [q, ql, qh], "mean": [mu, ml, mh]}
            cells.append(f"{q:.2f} [{ql:.2f}, {qh:.2f}]; {mu:.2f} [{ml:.2f}, {mh:.2f}]")
        lines.append(f"| {name} | {len(runs[name])} | " + " | ".join(cells) + " |")
    lines += ["", "Normalised return on the six named contexts (0: the grid's worst point there, 1: the per-task "
              "fixed rho's first selection), IQM and mean with the same intervals:", "",
              "| baseline | IQM | mean |", "|---|---|---|"]
    for name, m in normalised.items():
        q, ql, qh = stats.interval(m, stats.iqm, rng=rng)
        mu, ml, mh = stats.interval(m, stats.mean, rng=rng)
        summary.setdefault(name, {})["normalised_return_named"] = {"iqm": [q, ql, qh], "mean": [mu, ml, mh]}
        lines.append(f"| {name} | {q:.2f} [{ql:.2f}, {qh:.2f}] | {mu:.2f} [{ml:.2f}, {mh:.2f}] |")
    lines += ["", f"Probability that the {FAMILY_NAME} improves on each other baseline in success rate, over "
              "the named contexts, with its 95 % stratified bootstrap interval:", "",
              "| against | P(family > it), named | P(family > it), named x2 |", "|---|---|---|"]
    for name in success:
        if name == FAMILY_NAME:
            continue
        cells = []
        for g in ("named", "named x2"):
            cols_g = [j for j, c in enumerate(cols) if GROUPS[g](c[0])]
            p, pl, ph = stats.improvement_interval(success[FAMILY_NAME][:, cols_g], success[name][:, cols_g], rng=rng)
            summary.setdefault(FAMILY_NAME, {}).setdefault("improvement", {})[f"{name}, {g}"] = [p, pl, ph]
            cells.append(f"{p:.2f} [{pl:.2f}, {ph:.2f}]")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines += ["", "Success rate per context (mean over runs; in brackets the lowest and highest run):", "",
              "| baseline | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    for name, m in success.items():
        cells = ["" if np.isnan(m[:, j]).any() else
                 (f"{m[:, j].mean():.2f}" + (f" [{m[:, j].min():.1f}-{m[:, j].max():.1f}]" if len(m) > 1 else ""))
                 for j in range(len(cols))]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines += ["", "The selections (`baselines/fixed_selection.json`): each run's winner and its budget.", "",
              "| baseline | run | searched | budget (points x episodes) | winner | its success, return |",
              "|---|---|---|---|---|---|"]
    for run in selection["family"]["runs"]:
        lines.append(_selection_row(FAMILY_NAME, run))
    for env_id, entry in selection["per_task"].items():
        for run in entry["runs"]:
            lines.append(_selection_row(f"{PER_TASK_NAME}: {env_id.split('/')[1]}", run))
    lines += ["", grid_agreement(), ""]
    out["summary"] = summary
    out["wall_s"] = time.perf_counter() - started
    args.out.mkdir(parents=True, exist_ok=True)
    write_text(args.out / "fixed_baselines.md", "\n".join(lines) + "\n")
    write_text(args.out / "fixed_baselines.json", json.dumps(out, indent=1) + "\n")
    profile(success, names, args.out / "fixed_baselines_profile.png", np.random.default_rng(args.bootstrap_seed + 1))
    print("\n".join(lines))


def _selection_row(name: str, run: dict) -> str:
    b, w = run["budget"], run["winner"]
    return (f"| {name} | {run['run']} | {run['searched']} | {b['points']} x {b['episodes_per_point']} = "
            f"{b['episodes']} | {point_name(w)} | {w['success_rate']:.2f}, {w['mean_return']:.1f} |")


def wilson(successes: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """The Wilson score interval of a success rate (95 %)."""
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


def grid_agreement() -> str:
    """Per named context, the grid point of the highest mean return against the most successful one (the
    shipped grid search's rows): does the return rank as success does?"""
    tuned = tuned_fixed_offsets()
    lines = ["## Does the return rank as success does?", "",
             f"The grid search (`baselines/fixed_offsets.json`: {len(tuned['seeds'])} seeds per point, "
             f"{tuned['seeds'][0]}-{tuned['seeds'][-1]}): on each named context the point of the highest mean "
             "return, and the most successful point with its 95 % Wilson interval; the reward agrees with success "
             "when the first's success rate lies in the second's interval.", "",
             "| context | highest return: point, return, success | most successful: point, success [interval], "
             "return | agrees |", "|---|---|---|---|"]
    for env_id, entry in tuned["tasks"].items():
        best, most = entry["best"], entry["most_successful"]
        n = len(most["successes"])
        low, high = wilson(sum(most["successes"]), n)
        agrees = low - 1e-12 <= best["success_rate"] <= high + 1e-12
        lines.append(f"| {env_id.split('/')[1]} | {point_name(best)}, {best['mean_return']:.1f}, "
                     f"{best['success_rate']:.2f} | {point_name(most)}, {most['success_rate']:.2f} "
                     f"[{low:.2f}, {high:.2f}], {most['mean_return']:.1f} | {'yes' if agrees else 'NO'} |")
    lines += ["", "Every grid point, return and success side by side:", ""]
    tasks = list(tuned["tasks"])
    lines += ["| point | " + " | ".join(t.split("/")[1] for t in tasks) + " |", "|---|" + "---|" * len(tasks)]
    for k, row in enumerate(tuned["tasks"][tasks[0]]["grid"]):
        cells = [f"{tuned['tasks'][t]['grid'][k]['mean_return']:.0f}, {tuned['tasks'][t]['grid'][k]['success_rate']:.2f}"
                 for t in tasks]
        lines.append(f"| {point_name(row)} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def profile(success: dict, names: list[str], path: Path, rng) -> None:
    """``fixed_baselines_profile.png``: each baseline's performance profile of success rates over its
    ``runs x contexts`` (the contexts it has an entry on: the per-task rho has none on the test splits), with
    a 95 % stratified bootstrap band."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    taus = np.linspace(0, 1, 101)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for name, m in success.items():
        m = np.asarray(m, dtype=float)
        cols = [j for j in range(m.shape[1]) if not np.isnan(m[:, j]).any()]
        curve, low, high = stats.profile_band(m[:, cols], taus, rng=rng, n_resamples=500)
        ax.step(taus, curve, where="post", label=f"{name} ({m.shape[0]} x {len(cols)})")
        ax.fill_between(taus, low, high, step="post", alpha=0.15)
    ax.set_xlabel("success rate tau")
    ax.set_ylabel("fraction of runs x contexts above tau")
    ax.set_title(f"Performance profiles over {len(names)} contexts (named, x2, test splits)")
    ax.legend(fontsize=6)
    save_figure(fig, path)
    plt.close(fig)


def replot(args) -> None:
    """The profile again from ``fixed_baselines.json`` (no episode is run)."""
    record = json.loads((args.out / "fixed_baselines.json").read_text())
    profile(record["success"], record["columns"], args.out / "fixed_baselines_profile.png",
            np.random.default_rng(record["bootstrap_seed"] + 1))
    print(f"wrote {args.out / 'fixed_baselines_profile.png'}")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    s = sub.add_parser("select", help="the selections, into baselines/fixed_selection.json")
    s.add_argument("--episodes", type=int, default=16, help="family draws per grid point and run")
    t = sub.add_parser("table", help="evaluate the selections and write docs/evaluation/fixed_baselines.*")
    t.add_argument("--seeds", type=int, default=10, help="evaluation seeds per named context (and x2)")
    t.add_argument("--test-seeds", type=int, default=20, help="evaluation draws per test split")
    t.add_argument("--bootstrap-seed", type=int, default=0)
    r = sub.add_parser("replot", help="the profile again from --out's fixed_baselines.json")
    r.add_argument("--out", type=Path, default=OUT)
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
        p.add_argument("--tasks", nargs="+", choices=list(NAMED_CONTEXTS), default=list(POLE_CONTEXT_NAMES),
                       help="the named contexts covered (default the six pole tasks)")
    args = parser.parse_args(argv)
    TASKS[:] = getattr(args, "tasks", TASKS)
    {"select": select, "table": table, "replot": replot}[args.command](args)


if __name__ == "__main__":
    main()
