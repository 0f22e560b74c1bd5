"""The generalist: one learned offset policy for the whole family, over training runs, against the fixed rho
(issue 24).

    python scripts/sweep.py --out sweeps/family_ppo --algo ppo --tasks PoleFamily-v0 --seeds 0 1 2 3 4 \\
        --steps 250000 --eval-episodes 10 --baselines --serial --cpus-per-trial 2   # the runs, ~11 min each
    python scripts/generalist.py baselines [--seeds 50] [--workers 2]   # the fixed baselines' episodes only
    python scripts/generalist.py table [--runs sweeps/family_ppo] [--seeds 50] [--workers 2]
    python scripts/generalist.py ship [--runs sweeps/family_ppo] [--to models/family_ppo]
    python scripts/generalist.py replot
    python scripts/generalist.py shares [--split train]   # how often the split draws each kind of context
    python scripts/generalist.py held-out [--runs sweeps/family_ppo] [--seeds 20]   # the pipe tasks, never trained on

The runs are the training trials of a sweep (``snake_gym.sweep``: resumable, a trial per training seed) of
``SnakeGym/PoleFamily-v0``'s training distribution with the shipped ``ppo.yml`` entry (untuned: residual on
the best single fixed rho, :func:`baselines.family_fixed_offsets`).

``table`` evaluates, on evaluation seeds 100000 up (never a training seed, below 1000, or a selection seed,
1000-99999), every run and the fixed baselines of ``baselines/fixed_selection.json`` (each selection run's
winner is a run of its baseline), as columns of one score matrix per policy:

* the six named contexts (``--seeds`` episodes each, 50 by default);
* each at twice its duration, with MuJoCo's step at 1.25 ms instead of 2.5, and under domain randomisation
  (``--variant-seeds`` each);
* ``--split-seeds`` draws of each of the family's splits: ``train`` (the distribution trained on, on
  evaluation seeds) and the held-out ``test_interpolation`` and ``test_extrapolation``.

The per-task fixed rho (told its task) has entries on its own context's columns only.  The paper's three
controllers and the five shipped specialists (one run each, nothing selected or one training run) are
evaluated on the named contexts with ``--other-seeds`` (the first of the named seeds).  Every evaluation is
journalled (``docs/evaluation/.journal/generalist-*``), so an interrupted ``table`` resumes, and
``baselines`` runs the baselines' episodes alone (while the trainings run, say), for ``table`` to take.

It writes ``docs/evaluation/generalist.{md,json}`` (every run's success and mean return per column, the
aggregates with 95 % stratified bootstrap intervals over runs, probabilities of improvement, per-context
intervals from a two-level bootstrap over runs and their episodes, the targets of issue 24 as measured), and
the plots ``generalist_profile.png`` (performance profiles) and ``generalist_runs.png`` (each run's success per
context).  ``ship`` copies the run of the median aggregate score (mean success over the named contexts, then
the normalised return) into ``models/`` with every run's headline figures in its metadata.

``held-out`` evaluates the runs on the tasks the family never draws (the pipe tasks, ``SnakeGym/Pipe*``: the
robot inside a pipe), against the family rho's selection winners, each task's grid-tuned best fixed rho and the
paper's three controllers, on the same seeds, and writes ``docs/evaluation/generalist_held_out.{md,json}``.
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

import snake_gym
from baselines import PAPER_BASELINES, best_fixed_offsets, tuned_fixed_offsets
from baselines.selection import point_key, point_name, policy_of
from snake_gym import stats
from snake_gym.atomic_files import save_figure, write_bytes, write_text
from snake_gym.envs.context import NAMED_CONTEXTS, PIPE_CONTEXT_NAMES, POLE_CONTEXT_NAMES
from snake_gym.evaluation import (
    EpisodeJournal,
    Task,
    code_digest,
    evaluate,
    evaluation_seeds,
)
from snake_gym.learned import find_learned_policies
from snake_gym.provenance import commit, describe, stack
from snake_gym.training import SHIPPED_FILES, check_shippable

SELECTION = ROOT / "baselines" / "fixed_selection.json"
OUT = ROOT / "docs" / "evaluation"
RUNS = ROOT / "sweeps" / "family_ppo"
SHIP = ROOT / "models" / "family_ppo"
GENERALIST = "learned: family PPO"
FAMILY_NAME, PER_TASK_NAME = "fixed rho (family)", "fixed rho (per task)"
#: The specialists: shipped policies trained on one task (the generalist's own folder is not one).
SPECIALISTS = ("climb_ppo", "held_ppo", "taper_ppo", "widening_ppo", "widening_taper_ppo")
#: The column groups, in the tables' order.
GROUPS = ("named", "named x2", "physics step 1.25 ms", "domain randomisation", "train", "test_interpolation",
          "test_extrapolation")
VARIANTS = {"named x2": None, "physics step 1.25 ms": {"physics_dt": 0.00125},
            "domain randomisation": {"domain_randomization": True}}
SPLITS = ("train", "test_interpolation", "test_extrapolation")
#: The named contexts the family's training split covers (round a pole), and those it never draws (inside a pipe).
POLE_CONTEXTS, HELD_OUT_CONTEXTS = list(POLE_CONTEXT_NAMES), list(PIPE_CONTEXT_NAMES)


# --------------------------------------------------------------------------------------------- the runs
def training_runs(folders) -> list[dict]:
    """The finished training trials of the family in one or more sweep folders, by training seed: ``{"seed",
    "trial", "model", "training"}`` (the trial's model folder under ``models/``, the training's metadata).
    Several folders let runs added later (another sitting, other code) join the first ones.

    Raises:
        SystemExit: no finished training trial of the family there, or one training seed twice.
    """
    folders = [Path(folders)] if isinstance(folders, (str, Path)) else [Path(f) for f in folders]
    runs = []
    for folder, path in ((f, p) for f in folders for p in sorted((f / "trials").glob("*.json"))):
        entry = json.loads(path.read_text())
        config = entry.get("config", {})
        if config.get("kind") != "train" or config.get("env_id") != snake_gym.FAMILY_ID or entry.get("status") != "done":
            continue
        model = folder / "models" / path.stem
        if not (model / "model.zip").is_file():
            continue
        runs.append({"seed": config["seed"], "trial": path.stem, "model": model,
                     "training": entry.get("training") or json.loads((model / "metadata.json").read_text())})
    if not runs:
        raise SystemExit(f"{', '.join(map(str, folders))}: no finished training trial of {snake_gym.FAMILY_ID} "
                         "(run the sweep first: this script's docstring)")
    seeds = [r["seed"] for r in runs]
    if len(set(seeds)) != len(seeds):
        raise SystemExit(f"training seeds {sorted(seeds)}: a seed twice among the folders' runs")
    return sorted(runs, key=lambda r: r["seed"])


def columns(args) -> list[tuple[str, Task, list[int], str | None, str]]:
    """``(name, Task, seeds, named context or None, group)`` per column of the score matrix."""
    named = {name: snake_gym.task_id(name) for name in args.contexts}
    out = [(name, Task(name, env_id), evaluation_seeds(args.seeds), name, "named") for name, env_id in named.items()]
    for group, kwargs in VARIANTS.items():
        suffix = " x2" if group == "named x2" else f" ({group})"
        for name, env_id in named.items():
            if kwargs is None:
                kwargs_here = {"episode_duration": 2 * NAMED_CONTEXTS[name].fixed_worlds()[0].duration_s}
            else:
                kwargs_here = dict(kwargs)
            out.append((name + suffix, Task(name + suffix, env_id, kwargs_here), evaluation_seeds(args.variant_seeds),
                        name, group))
    for split in args.splits:
        out.append((split, Task(split, snake_gym.FAMILY_ID, {"contexts": split}), evaluation_seeds(args.split_seeds),
                    None, split))
    return out


def _run_journalled(label: str, policies: dict, tasks: list, seeds: list, args, fingerprint_extra) -> list:
    # One journal per code version (the digest of snake_gym and baselines in its name): changed code runs the
    # episodes again in a journal of its own rather than meeting the old one's fingerprint.
    code = code_digest()
    journal_path = args.out / ".journal" / f"generalist-{label}-{code}.journal"
    fingerprint = {"policies": sorted(policies), "extra": fingerprint_extra,
                   "tasks": [(t.name, t.env_id, sorted(t.kwargs.items())) for t in tasks], "seeds": seeds,
                   "code": code}
    started = time.perf_counter()
    with EpisodeJournal(journal_path, fingerprint) as journal:
        done = len(journal.entries)
        results = evaluate(policies, tasks, seeds, n_workers=args.workers, journal=journal)
    print(f"  {label}: {len(policies)} policies x {len(tasks)} columns x {len(seeds)} seeds "
          f"({done} from the journal, {time.perf_counter() - started:.0f} s)", flush=True)
    return results


def evaluate_all(args, cols, runs) -> tuple[dict, dict]:
    """Every policy's episodes, ``{(policy, column): [records]}``, and each baseline's runs,
    ``{row: [policy name per run, or a function column -> policy name (None: no entry)]}``."""
    selection = json.loads(args.selection.read_text())
    episodes: dict[tuple[str, str], list] = {}

    def add(results):
        for r in results:
            episodes.setdefault((r.policy, r.task), []).append(r.record)

    by_seeds: dict[tuple, list] = {}
    for c in cols:
        by_seeds.setdefault(tuple(c[2]), []).append(c)
    rows: dict[str, list] = {}
    if runs:
        learned = []
        for run in runs:  # a journal per run: a run added later is evaluated alone
            name = f"family PPO seed {run['seed']}"
            factory = find_learned_policies(run["model"].parent)[run["model"].name]
            for seeds, group_cols in by_seeds.items():
                add(_run_journalled(f"learned-seed{run['seed']}-{len(seeds)}", {name: factory},
                                    [c[1] for c in group_cols], list(seeds), args, _files_digest(run["model"])))
            learned.append(name)
        rows[GENERALIST] = [lambda name, named, p=p: p for p in learned]
    family_points = [point_key(run["winner"]) for run in selection["family"]["runs"]]
    fixed = {point_name(p): policy_of(p) for p in dict.fromkeys(family_points)}
    for seeds, group_cols in by_seeds.items():
        add(_run_journalled(f"family-{len(seeds)}", fixed, [c[1] for c in group_cols], list(seeds), args, None))
    rows[FAMILY_NAME] = [lambda name, named, p=p: point_name(p) for p in family_points]
    per_task = {}
    for env_id, entry in selection["per_task"].items():
        context = snake_gym.task_name(env_id)
        per_task[context] = [point_key(run["winner"]) for run in entry["runs"]]
        policies = {f"{context}|{point_name(p)}": policy_of(p) for p in dict.fromkeys(per_task[context])}
        for seeds, group_cols in by_seeds.items():
            mine = [c[1] for c in group_cols if c[3] == context]
            if mine:
                add(_run_journalled(f"per-task-{context}-{len(seeds)}", policies, mine, list(seeds), args, None))
    n_runs = {len(points) for points in per_task.values()}
    if len(n_runs) != 1:
        raise SystemExit(f"{args.selection}: the per-task selections have different numbers of runs; finish "
                         "`scripts/fixed_baselines.py select` first")
    n_runs = n_runs.pop()
    rows[PER_TASK_NAME] = [lambda name, named, k=k: None if named is None else f"{named}|{point_name(per_task[named][k])}"
                           for k in range(n_runs)]
    if args.other_seeds:
        others = {name: make() for name, make in PAPER_BASELINES.items()}
        found = find_learned_policies(args.models)
        others |= {f"learned: {n}": found[n] for n in SPECIALISTS if n in found}
        named_cols = [c for c in cols if c[4] == "named"]
        add(_run_journalled(f"others-{args.other_seeds}", others, [c[1] for c in named_cols],
                            named_cols[0][2][:args.other_seeds], args,
                            {n: _files_digest(Path(args.models) / n.removeprefix("learned: "))
                             for n in others if n.startswith("learned: ")}))
        for name in others:
            rows[name] = [lambda c, named, name=name: name if (name, c) in episodes else None]
    return episodes, rows


def _files_digest(folder: Path) -> str:
    import hashlib

    h = hashlib.sha256()
    for path in sorted(folder.glob("*")):
        if path.is_file() and path.suffix in (".zip", ".pkl", ".json"):
            h.update(path.name.encode())
            h.update(path.read_bytes())
    return h.hexdigest()[:16]


# --------------------------------------------------------------------------------------------- the figures
def matrices(cols, episodes, rows, metric) -> dict[str, np.ndarray]:
    """``{row: runs x columns}`` of ``metric``'s mean over each run's episodes (NaN: no entry)."""
    out = {}
    for row, run_policies in rows.items():
        m = np.full((len(run_policies), len(cols)), np.nan)
        for i, policy_for in enumerate(run_policies):
            for j, (name, _, _, named, _) in enumerate(cols):
                policy = policy_for(name, named)
                if policy is not None and (policy, name) in episodes:
                    m[i, j] = float(np.mean([metric(r) for r in episodes[(policy, name)]]))
        out[row] = m
    return out


def per_run_episodes(cols, episodes, rows, row, j, metric) -> list[np.ndarray] | None:
    name, _, _, named, _ = cols[j]
    out = []
    for policy_for in rows[row]:
        policy = policy_for(name, named)
        if policy is None or (policy, name) not in episodes:
            return None
        out.append(np.array([metric(r) for r in episodes[(policy, name)]], dtype=float))
    return out


def fmt(triple, digits=2) -> str:
    e, lo, hi = triple
    return f"{e:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def baselines_only(args) -> None:
    """The baselines' episodes into the journals, for a later ``table`` (no table is written)."""
    evaluate_all(args, columns(args), [])


def table(args) -> None:
    started = time.perf_counter()
    cols = columns(args)
    runs = training_runs(args.runs)
    print(f"{len(runs)} training runs in {', '.join(map(str, args.runs))}; {len(cols)} columns", flush=True)
    episodes, rows = evaluate_all(args, cols, runs)
    names = [c[0] for c in cols]
    groups = [g for g in GROUPS if any(c[4] == g for c in cols)]
    success = matrices(cols, episodes, rows, lambda r: float(r.success))
    returns = matrices(cols, episodes, rows, lambda r: r.episode_return)
    tuned = tuned_fixed_offsets()["tasks"]
    named_j = [j for j, c in enumerate(cols) if c[4] == "named"]
    worst = np.array([min(r["mean_return"] for r in tuned[cols[j][1].env_id]["grid"]) for j in named_j])
    best = returns[PER_TASK_NAME][0, named_j]
    normalised = {row: stats.normalised(np.nan_to_num(m[:, named_j], nan=0.0), worst, best)
                  for row, m in returns.items() if not np.isnan(m[:, named_j]).any()}
    rng = np.random.default_rng(args.bootstrap_seed)
    record = {"command": "python scripts/generalist.py " + shlex.join(sys.argv[1:]), "commit": commit(),
              "stack": stack(), "date": time.strftime("%Y-%m-%d"), "columns": names,
              "groups": {c[0]: c[4] for c in cols}, "seeds": {c[0]: [c[2][0], c[2][-1]] for c in cols},
              "other_seeds": args.other_seeds, "bootstrap_seed": args.bootstrap_seed,
              "runs": {row: len(fs) for row, fs in rows.items()},
              "training_runs": [{"seed": r["seed"], "trial": r["trial"], "steps": r["training"].get("steps"),
                                 "wall_s": r["training"].get("wall_s"), "commit": r["training"].get("commit"),
                                 "model_digest": _files_digest(r["model"])} for r in runs],
              "success": {row: m.tolist() for row, m in success.items()},
              "mean_return": {row: m.tolist() for row, m in returns.items()},
              "normalised_return_named": {row: m.tolist() for row, m in normalised.items()}}
    if "PoleHeld" in names:
        held = names.index("PoleHeld")
        peak = matrices(cols, episodes, rows, lambda r: r.peak_hold_force_n)
        record["peak_hold_force_n_poleheld"] = {row: m[:, held].tolist() for row, m in peak.items()
                                                if not np.isnan(m[:, held]).any()}
    summary = {}
    lines = ["# The generalist over training runs (issue 24)", "",
             (f"Made by `{record['command']}` at {record['commit'][:12]} on {record['date']}, on "
             f"{describe(record['stack'])}."), "",
             (f"{len(runs)} PPO training runs on `SnakeGym/PoleFamily-v0`'s training distribution (seeds "
             f"{', '.join(str(r['seed']) for r in runs)}), each evaluated on evaluation seeds 100000 up: "
             f"{args.seeds} per named context, {args.variant_seeds} per named context at twice its duration, "
             f"with a 1.25 ms physics step and under domain randomisation, {args.split_seeds} draws of each "
             "family split.  A run of a fixed baseline is one selection run's winner "
             "(`baselines/fixed_selection.json`); the paper's controllers and the specialists are one run each "
             f"and were evaluated on the named contexts only ({args.other_seeds} seeds)."), "",
             "## Success rate by group (IQM; mean), 95 % stratified bootstrap intervals over runs", "",
             "| policy | runs | " + " | ".join(groups) + " |", "|---|---|" + "---|" * len(groups)]
    for row, m in success.items():
        cells = []
        for g in groups:
            sub = m[:, [j for j, c in enumerate(cols) if c[4] == g]]
            if np.isnan(sub).any():
                cells.append("")
                continue
            q = stats.interval(sub, stats.iqm, rng=rng)
            mu = stats.interval(sub, stats.mean, rng=rng)
            summary.setdefault(row, {})[g] = {"iqm": q, "mean": mu}
            cells.append(f"{fmt(q)}; {fmt(mu)}")
        lines.append(f"| {row} | {len(rows[row])} | " + " | ".join(cells) + " |")
    lines += ["", ("Normalised return on the six named contexts (0: the grid's worst point there, 1: the per-task "
              "fixed rho's first selection on these seeds), IQM and mean:"), "", "| policy | IQM | mean |",
              "|---|---|---|"]
    for row, m in normalised.items():
        q, mu = stats.interval(m, stats.iqm, rng=rng), stats.interval(m, stats.mean, rng=rng)
        summary.setdefault(row, {})["normalised_return_named"] = {"iqm": q, "mean": mu}
        lines.append(f"| {row} | {fmt(q)} | {fmt(mu)} |")
    if GENERALIST in success:
        lines += ["", (f"Probability that the {GENERALIST} improves on each baseline in success rate, with its 95 % "
                  "stratified bootstrap interval (over the contexts of the group both have):"), "",
                  "| against | " + " | ".join(groups) + " |", "|---|" + "---|" * len(groups)]
        for row in success:
            if row == GENERALIST:
                continue
            cells = []
            for g in groups:
                js = [j for j, c in enumerate(cols) if c[4] == g and not np.isnan(success[row][:, j]).any()]
                if not js:
                    cells.append("")
                    continue
                p = stats.improvement_interval(success[GENERALIST][:, js], success[row][:, js], rng=rng)
                summary.setdefault(GENERALIST, {}).setdefault("improvement", {})[f"{row}, {g}"] = p
                cells.append(fmt(p))
            lines.append(f"| {row} | " + " | ".join(cells) + " |")
    # Per context: the mean over runs with a two-level (runs, then episodes) bootstrap interval.
    per_context = {}
    lines += ["", "## Success per context", "", ("Mean over runs of each run's success rate, 95 % two-level bootstrap "
              "interval (runs, then each run's episodes); in parentheses the lowest and highest run."), "",
              "| context | " + " | ".join(success) + " |", "|---|" + "---|" * len(success)]
    for j, name in enumerate(names):
        cells = []
        for row in success:
            by_run = per_run_episodes(cols, episodes, rows, row, j, lambda r: float(r.success))
            if by_run is None:
                cells.append("")
                continue
            t = stats.nested_interval(by_run, rng=rng)
            per_context.setdefault(row, {})[name] = t
            spread = (f" ({min(g.mean() for g in by_run):.2f}-{max(g.mean() for g in by_run):.2f})"
                      if len(by_run) > 1 else "")
            cells.append(fmt(t) + spread)
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    record["per_context"] = per_context
    record["summary"] = summary
    if GENERALIST in success:
        lines += ["", *targets(record, cols, episodes, rows, rng)]
    record["wall_s"] = time.perf_counter() - started
    lines[2] = lines[2].rstrip(".") + f" ({record['wall_s']:.0f} s)."
    args.out.mkdir(parents=True, exist_ok=True)
    write_text(args.out / "generalist.md", "\n".join(lines) + "\n")
    write_text(args.out / "generalist.json", json.dumps(record, indent=1) + "\n")
    plots(record, args.out)
    print("\n".join(lines))


def targets(record, cols, episodes, rows, rng) -> list[str]:
    """Issue 24's targets, each as measured and met or not."""
    pc, summary = record["per_context"], record["summary"]
    g, fam, per = GENERALIST, FAMILY_NAME, PER_TASK_NAME
    named = [c[0] for c in cols if c[4] == "named"]
    out = ["## The targets of issue 24, as measured", "", "| target | measured | met |", "|---|---|---|"]
    results = {}

    def row(text, measured, ok):
        results[text] = bool(ok)
        out.append(f"| {text} | {measured} | {'yes' if ok else '**no**'} |")

    overlap = [n for n in named if pc[g][n][2] >= pc[fam][n][1]]
    row("success at least the best single fixed rho's on every named context (intervals overlapping or above)",
        "; ".join(f"{n} {pc[g][n][0]:.2f} vs {pc[fam][n][0]:.2f}" for n in named), len(overlap) == len(named))
    p = summary[g]["improvement"][f"{fam}, named"]
    row("P(improvement) over the best single fixed rho on the named contexts >= 0.7, interval's lower end > 0.5",
        fmt(p), p[0] >= 0.7 and p[1] > 0.5)
    inside = [n for n in named if pc[g][n][0] >= pc[per][n][1]]
    need = min(4, len(named))
    row(f"within (or above) the per-task fixed rho's interval on >= {need} of {len(named)} named contexts",
        f"{len(inside)} of {len(named)} ({', '.join(inside) or 'none'})", len(inside) >= need)
    test = {s: (summary[g][s]["mean"], summary[fam][s]["mean"]) for s in ("test_interpolation", "test_extrapolation")
            if s in summary[g]}
    if test:
        row("on the held-out test splits, success at least the best single fixed rho's (intervals overlapping "
            "or above)", "; ".join(f"{s}: {fmt(a)} vs {fmt(b)}" for s, (a, b) in test.items()),
            all(a[2] >= b[1] for a, b in test.values()))
    if test and "train" in summary[g]:
        train = summary[g]["train"]["mean"][0]
        out.append(f"| (reported) the gap from the training distribution to the test splits | train {train:.2f}; "
                   + "; ".join(f"{s} {a[0]:.2f} ({a[0] - train:+.2f})" for s, (a, _) in test.items()) + " | |")
    normal, double = summary[g]["named"]["mean"][0], summary[g]["named x2"]["mean"][0]
    row("at twice the duration, success at most 5 points below its own at the normal duration",
        f"{double:.2f} against {normal:.2f} ({100 * (double - normal):+.0f} points)", double >= normal - 0.05)
    force = record.get("peak_hold_force_n_poleheld", {})
    if g in force and per in force:
        gf, pf = float(np.mean(force[g])), float(np.mean(force[per]))
        gs, ps = pc[g]["PoleHeld"][0], pc[per]["PoleHeld"][0]
        row("on PoleHeld, peak force felt <= 0.7x the most successful fixed rho's at equal or better success",
            f"{gf:.1f} N against {pf:.1f} N ({gf / pf:.2f}x), success {gs:.2f} against {ps:.2f}",
            gf <= 0.7 * pf and gs >= ps - 1e-12)
    budgets = [r for r in record["training_runs"]]
    wall = [b["wall_s"] for b in budgets if b.get("wall_s")]
    row("training budget per run within 1 hour on 2 cores",
        f"{budgets[0]['steps']} steps, {min(wall):.0f}-{max(wall):.0f} s a run" if wall else "n/a",
        bool(wall) and max(wall) <= 3600)
    record["targets"] = results
    return out


def plots(record, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rng = np.random.default_rng(record["bootstrap_seed"] + 1)
    names = record["columns"]
    taus = np.linspace(0, 1, 101)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.set_prop_cycle(color=plt.cm.tab20.colors[::2] + plt.cm.tab20.colors[1::2])  # 20 colours, none twice
    for row, m in record["success"].items():
        m = np.asarray(m, dtype=float)
        js = [j for j in range(m.shape[1]) if not np.isnan(m[:, j]).any()
              and record["groups"][names[j]] == "named"]
        curve, low, high = stats.profile_band(m[:, js], taus, rng=rng, n_resamples=500)
        ax.step(taus, curve, where="post", label=f"{row} ({m.shape[0]} x {len(js)})", lw=2.2 if row == GENERALIST else 1)
        ax.fill_between(taus, low, high, step="post", alpha=0.15)
    ax.set_xlabel("success rate tau")
    ax.set_ylabel("fraction of runs x named contexts above tau")
    ax.set_title("Performance profiles on the six named contexts")
    ax.legend(fontsize=6)
    save_figure(fig, out / "generalist_profile.png")
    plt.close(fig)
    m = np.asarray(record["success"][GENERALIST], dtype=float)
    fam = np.asarray(record["success"][FAMILY_NAME], dtype=float)
    grid = np.vstack([m, fam.mean(axis=0, keepdims=True)])
    labels = [f"family PPO, seed {run['seed']}" for run in record["training_runs"]]
    labels.append(f"{FAMILY_NAME}, mean of {len(fam)}")
    fig, ax = plt.subplots(figsize=(12, 0.45 * len(labels) + 2.6))
    ax.imshow(grid, cmap="RdYlGn", vmin=0, vmax=1, aspect="auto")
    for (i, j), v in np.ndenumerate(grid):
        ax.text(j, i, f"{v:.2f}".lstrip("0") if v < 1 else "1", ha="center", va="center", fontsize=6)
    ax.set_xticks(np.arange(len(names)), names, rotation=70, ha="right", fontsize=6)
    ax.set_yticks(np.arange(len(labels)), labels, fontsize=7)
    ax.set_title("Each training run's success rate per context (and the family's fixed rho)")
    fig.tight_layout()
    save_figure(fig, out / "generalist_runs.png")
    plt.close(fig)


def held_out(args) -> None:
    """The runs, the family rho's winners, each task's best fixed rho and the paper's three on the held-out tasks."""
    started = time.perf_counter()
    runs = training_runs(args.runs)
    selection = json.loads(args.selection.read_text())
    tasks = [Task(name, snake_gym.task_id(name)) for name in args.contexts]
    seeds = evaluation_seeds(args.seeds)
    # The journals' labels name what changes their fingerprint (seeds, tasks), so that a rerun with other
    # options journals apart rather than meeting another evaluation's journal.
    import hashlib

    which = f"{len(seeds)}-" + hashlib.sha256(" ".join(t.name for t in tasks).encode()).hexdigest()[:8]
    episodes: dict[tuple[str, str], list] = {}
    for run in runs:
        name = f"family PPO seed {run['seed']}"
        factory = find_learned_policies(run["model"].parent)[run["model"].name]
        for r in _run_journalled(f"held-out-learned-seed{run['seed']}-{which}", {name: factory}, tasks, seeds, args,
                                 _files_digest(run["model"])):
            episodes.setdefault((r.policy, r.task), []).append(r.record)
    family_points = [point_key(run["winner"]) for run in selection["family"]["runs"]]
    others = {f"{FAMILY_NAME}: {point_name(p)}": policy_of(p) for p in dict.fromkeys(family_points)}
    others["best fixed rho (per task grid)"] = best_fixed_offsets  # a factory: the task's own grid winner
    others.update({name: make() for name, make in PAPER_BASELINES.items()})
    policies = hashlib.sha256(" ".join(sorted(others)).encode()).hexdigest()[:8]
    for r in _run_journalled(f"held-out-baselines-{which}-{policies}", others, tasks, seeds, args, None):
        episodes.setdefault((r.policy, r.task), []).append(r.record)
    learned = [f"family PPO seed {run['seed']}" for run in runs]
    rows = {}
    for policy in learned + list(others):
        rows[policy] = {t.name: {"success": float(np.mean([e.success for e in episodes[(policy, t.name)]])),
                                 "mean_return": float(np.mean([e.episode_return for e in episodes[(policy, t.name)]]))}
                        for t in tasks}
    lines = ["# The generalist on tasks it never trained on: inside a pipe", "",
             f"{len(runs)} training runs of `{snake_gym.FAMILY_ID}` (poles only) and the fixed baselines, "
             f"{len(seeds)} evaluation seeds per task (from {seeds[0]}); success rate, mean return in brackets. "
             "The family rho's rows are its selection runs' winners (each chosen on poles); the per-task grid's "
             "best fixed rho was tuned on each pipe task itself (`baselines/fixed_offsets.json`).", "",
             "| policy | " + " | ".join(t.name for t in tasks) + " |", "|---|" + "---|" * len(tasks)]
    for policy, cells in rows.items():
        lines.append(f"| {policy} | " + " | ".join(f"{c['success']:.2f} ({c['mean_return']:.0f})"
                                                    for c in cells.values()) + " |")
    success = np.array([[rows[p][t.name]["success"] for t in tasks] for p in learned])
    lines += ["", f"The runs: mean success {success.mean():.2f} over the tasks (per run "
              f"{', '.join(f'{v:.2f}' for v in success.mean(axis=1))}).", "",
              f"`{shlex.join(['python', 'scripts/generalist.py', *sys.argv[1:]])}` at commit {commit()[:12]}, "
              f"{time.perf_counter() - started:.0f} s, on {describe(stack())}."]
    record = {"command": shlex.join(["python", "scripts/generalist.py", *sys.argv[1:]]), "commit": commit(),
              "stack": stack(), "seeds": seeds, "runs": [{"seed": r["seed"], "trial": r["trial"]} for r in runs],
              "rows": rows, "wall_s": time.perf_counter() - started}
    args.out.mkdir(parents=True, exist_ok=True)
    write_text(args.out / "generalist_held_out.md", "\n".join(lines) + "\n")
    write_text(args.out / "generalist_held_out.json", json.dumps(record, indent=1) + "\n")
    print("\n".join(lines))


def replot(args) -> None:
    plots(json.loads((args.out / "generalist.json").read_text()), args.out)
    print(f"wrote {args.out / 'generalist_profile.png'} and generalist_runs.png")


# --------------------------------------------------------------------------------------------- shipping
def median_run(scores, tie_breaks) -> int:
    """The index of the run of the median score (the lower median for an even count), ``tie_breaks`` (the
    normalised return) ordering equal scores, then the index."""
    order = sorted(range(len(scores)), key=lambda i: (scores[i], tie_breaks[i], i))
    return order[(len(order) - 1) // 2]


def ship(args) -> None:
    """The run of the median aggregate score into ``--to``, with every run's headline figures."""
    record = json.loads((args.out / "generalist.json").read_text())
    runs = training_runs(args.runs)
    success = np.asarray(record["success"][GENERALIST], dtype=float)
    normalised = np.asarray(record["normalised_return_named"][GENERALIST], dtype=float)
    named = [j for j, n in enumerate(record["columns"]) if record["groups"][n] == "named"]
    recorded = record["training_runs"]
    same = [(r["seed"], r["trial"]) for r in runs] == [(r["seed"], r["trial"]) for r in recorded] and all(
        "model_digest" not in e or e["model_digest"] == _files_digest(r["model"]) for r, e in zip(runs, recorded))
    if not same:
        raise SystemExit(f"{', '.join(map(str, args.runs))} hold other runs (or other models) than "
                         f"{args.out / 'generalist.json'} was made from: run `table` again")
    median = median_run([success[i, named].mean() for i in range(len(runs))],
                        [normalised[i].mean() for i in range(len(runs))])
    chosen = runs[median]
    headline = [{"seed": r["seed"], "trial": r["trial"], "success_named": float(success[i, named].mean()),
                 "normalised_return_named": float(normalised[i].mean()),
                 **{g: float(np.mean(success[i, [j for j, n in enumerate(record["columns"])
                                                  if record["groups"][n] == g]]))
                    for g in GROUPS if g in record["groups"].values()}}
                for i, r in enumerate(runs)]
    meta = json.loads((chosen["model"] / "metadata.json").read_text())
    check_shippable(args.to, meta.get("commit", ""))
    meta["generalist"] = {
        "rule": "the run of the median aggregate score over the training runs: mean success over the named "
                "contexts, the mean normalised return breaking ties (scripts/generalist.py ship)",
        "chosen_seed": chosen["seed"], "trial": chosen["trial"], "runs": headline,
        "budget": {"steps_per_run": [r["training"].get("steps") for r in runs],
                   "wall_s_per_run": [r["training"].get("wall_s") for r in runs],
                   "hyperparameter_tuning": "none: the PoleFamily-v0 entry of snake_gym/hyperparams/ppo.yml as "
                                            "written, one configuration"},
        "evaluation": {"file": "docs/evaluation/generalist.json", "commit": record["commit"],
                       "command": record["command"]}}
    args.to.mkdir(parents=True, exist_ok=True)
    for name in SHIPPED_FILES:  # each file whole or not at all, metadata last; none left from an earlier ship
        if name != "metadata.json" and (chosen["model"] / name).is_file():
            write_bytes(args.to / name, (chosen["model"] / name).read_bytes())
        elif name != "metadata.json":
            (args.to / name).unlink(missing_ok=True)
    write_text(args.to / "metadata.json", json.dumps(meta, indent=1) + "\n")
    print(f"shipped seed {chosen['seed']} ({chosen['trial']}) to {args.to}: success on the named contexts "
          f"{headline[median]['success_named']:.2f} (runs: "
          + ", ".join(f"{h['seed']}: {h['success_named']:.2f}" for h in headline) + ")")


def shares(args) -> None:
    """How often a split draws each kind of context (``--draws`` draws from a generator seeded ``--seed``, as an
    environment draws them): how much of the training the named contexts' kinds get."""
    import collections

    from snake_gym.envs.context import FAMILY_SPLITS

    rng = np.random.default_rng(args.seed)
    counts = collections.Counter()
    for _ in range(args.draws):
        context = FAMILY_SPLITS[args.split].sample(rng)
        kind = context.kind
        if context.changes:
            first, last = context.diameters[0], context.diameters[-1]
            kind += " widening" if last > first else " narrowing"
            if last > first and round(first, 4) == 0.05:
                kind += " from 5 cm" + (" by >= 5 cm" if last - first >= 0.05 - 1e-9 else "")
        counts[kind] += 1
    print(f"{args.draws} draws of {args.split!r} (seed {args.seed}):")
    for kind, n in sorted(counts.items()):
        print(f"  {kind:40s} {n / args.draws:6.3f}")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    t = sub.add_parser("table", help="evaluate the runs and the baselines; write docs/evaluation/generalist.*")
    t.add_argument("--seeds", type=int, default=50, help="evaluation seeds per named context")
    t.add_argument("--variant-seeds", type=int, default=10,
                   help="seeds per named context at twice its duration, at 1.25 ms and under domain randomisation")
    t.add_argument("--split-seeds", type=int, default=30, help="draws of each family split")
    t.add_argument("--other-seeds", type=int, default=10,
                   help="seeds per named context for the paper's controllers and the specialists (0: none)")
    t.add_argument("--models", type=Path, default=ROOT / "models", help="where the specialists are")
    t.add_argument("--selection", type=Path, default=SELECTION)
    t.add_argument("--bootstrap-seed", type=int, default=0)
    t.add_argument("--contexts", nargs="+", choices=POLE_CONTEXTS, default=POLE_CONTEXTS,
                   help="the named contexts (default all six pole tasks; the pipe tasks are held-out's)")
    t.add_argument("--splits", nargs="*", choices=SPLITS, default=list(SPLITS), help="the family's splits (default all)")
    t.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    s = sub.add_parser("ship", help="the median run into models/")
    s.add_argument("--to", type=Path, default=SHIP)
    r = sub.add_parser("replot", help="the plots again from generalist.json")
    b = sub.add_parser("baselines", help="only the baselines' episodes, into the journals (table takes them)")
    h = sub.add_parser("held-out", help="the runs and the baselines on the tasks the family never draws (the pipes)")
    h.add_argument("--seeds", type=int, default=20, help="evaluation seeds per task")
    h.add_argument("--contexts", nargs="+", choices=HELD_OUT_CONTEXTS, default=HELD_OUT_CONTEXTS)
    h.add_argument("--selection", type=Path, default=SELECTION)
    h.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    k = sub.add_parser("shares", help="how often a family split draws each kind of context")
    k.add_argument("--split", choices=SPLITS, default="train")
    k.add_argument("--draws", type=int, default=20_000)
    k.add_argument("--seed", type=int, default=0)
    for option in t._actions[1:]:
        if option.dest not in ("help",):
            b._add_action(option)
    for p in (t, s, r, b, h):
        p.add_argument("--out", type=Path, default=OUT)
    for p in (t, s, h):
        p.add_argument("--runs", type=Path, nargs="+", default=[RUNS],
                       help="the sweep folder(s) of the training runs")
    args = parser.parse_args(argv)
    {"table": table, "ship": ship, "replot": replot, "baselines": baselines_only, "shares": shares,
     "held-out": held_out}[args.command](args)


if __name__ == "__main__":
    main()
