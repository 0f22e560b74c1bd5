"""Compare baselines and learned policies on the tasks, on the same seeds: tables, plots, videos.

    python scripts/evaluate.py [--full | --all] [--seeds N] [--workers N | --threads N] [--out DIR] [--video]

The main job of the project.  By default it runs **the headline comparison**: the generalist (the learned
policy of the task family, ``models/`` folders whose ``metadata.json`` names the family, but those a later one
superseded: ``snake_gym.comparison.names.SHIPPED_GENERALISTS``), the scheduled rho, the best single fixed rho (``fixed rho (family)``: one setting for every task, :func:`baselines.family_fixed_offsets`),
the per-task fixed rho (``most successful fixed rho``: each task's own grid winner by success) and the paper's
three controllers, on the nine named tasks at their defaults, with :data:`HEADLINE_SEEDS` seeds a cell, into
``docs/evaluation/headline/``, without the fixed-offset fronts.  ``--full`` runs everything: every policy
(the specialists off their tasks too), the named tasks and each pole task at twice its duration, 50 seeds,
the fronts, into ``docs/evaluation/full/``; ``--all`` is ``--full`` at 10 seeds into ``docs/evaluation/``.
Both compare the headline's policies too.  The policies, by their one name each, and the tasks are
:mod:`snake_gym.comparison`'s (:func:`~snake_gym.comparison.names.headline_policies`,
:func:`~snake_gym.comparison.names.main_job_policies`, :func:`~snake_gym.comparison.columns.main_job_tasks`).
``--seeds``, ``--tasks``, ``--policies`` and ``--out`` override any of these.

What ``--full`` and ``--all`` compare.  Policies: the paper's three controllers (open loop, IV-A curvature compliance,
IV-B curvature + position compliance, at the paper's offsets), the strongest fixed offsets per task
(:func:`baselines.best_fixed_offsets`, tuned on seeds 1000-1005: ``best fixed rho`` by return, ``most
successful fixed rho`` by success rate and then return), and every learned policy found under
``models/`` (:mod:`snake_gym.learned`).  Tasks: the nine named tasks at their defaults (six on a pole, three
inside a pipe), and each pole task at twice its duration (``PoleClimb-v2 x2``: a policy that reaches the goal and
lets go later fails there).  Seeds: the
evaluation seeds 100000, 100001, ... (:func:`snake_gym.evaluation.evaluation_seeds`), disjoint from tuning and
training.  Episodes run on all cores (:func:`snake_gym.evaluation.evaluate`: worker processes, or with
``--threads`` threads of one process, whose results are the same).  The comparison page of the docs
(``docs/comparison.md``) gives the measured times.

Progress goes to stderr: a bar on a terminal, and where stderr is not one (a log file, CI, ``nohup``) a line
each time another tenth of the episodes is done, with the time elapsed and an estimate of the rest
(:mod:`snake_gym.progress`).

It prints one table per task (mean with a 95 % bootstrap interval, the return's interquartile mean, success
and fall rates, climb speed, time to success, energy per metre, peak torque, and on PoleHeld the force and
torque the hand felt and the slip in its grip) and writes to ``--out``:

* ``summary.md``, ``summary.csv``, ``summary.json`` (every metric of every cell, with its interval; the
  success rate's Wilson interval; the generalist against the best single fixed rho and against IV-A, paired
  seed by seed on each task, with each task's verdict: :mod:`snake_gym.comparison.paired`) and
  ``episodes.csv`` (one row per episode);
* ``bars.png``: return, success rate and climb speed per task and policy, with the intervals;
* ``front_held.png``: on PoleHeld, climb speed against the peak force the hand felt, the fixed-offset grid
  drawn as a front (``--grid-seeds`` episodes a point) and each policy as a point; ``front_climb.png`` the
  same on PoleClimb against the motor energy per metre climbed;
* ``traces_transition.png``, ``traces_widening.png`` and ``traces_held.png``: estimated and commanded
  amplitude through the narrowing (like the paper's Fig. 5) and the widening step, and phase, height and
  holding force through the hold (like Fig. 6), one line per policy, from the first seed;
* ``learning_curves.png`` where a learned policy's folder has a ``learning_curve.csv``;
* with ``--video``: ``videos/<policy>__<task>.mp4``, one episode each from the first seed (needs
  ``pip install -e '.[video]'``; rendering is headless, ``MUJOCO_GL=egl``).

Every file is written to a temporary name and renamed into place (:mod:`snake_gym.atomic_files`), so none is
ever half-written.  Interrupted (Ctrl-C, a killed process), a run keeps what it finished: each episode is
added to ``--out``'s ``.journal/`` folder as it ends (:class:`snake_gym.evaluation.EpisodeJournal`), and the
same command run again resumes from there, running only the episodes that are missing, with the same results
as an uninterrupted run.  The journal is deleted once every file is written; one written for other policies,
tasks, seeds, learned models or code is refused (``--restart`` discards it).
"""

from __future__ import annotations

import argparse
import os
import shlex
import shutil
import sys
import time
from pathlib import Path

if "--video" in sys.argv:  # before MuJoCo is imported: headless rendering
    os.environ.setdefault("MUJOCO_GL", "egl")

import snake_gym  # noqa: E402
from baselines import FixedOffsets, tuned_fixed_offsets  # noqa: E402
from snake_gym.atomic_files import write_text  # noqa: E402
from snake_gym.comparison import main_job_tasks  # noqa: E402
from snake_gym.comparison.names import headline_policies, main_job_policies  # noqa: E402
from snake_gym.comparison.paired import paired_comparisons, paired_section  # noqa: E402
from snake_gym.comparison.runs import describe_entry, evaluation_fingerprint  # noqa: E402
from snake_gym.evaluation import (  # noqa: E402
    EpisodeJournal,
    evaluate,
    evaluation_seeds,
    summarize,
)
from snake_gym.learned import LEARNED_PREFIX, trained_on  # noqa: E402
from snake_gym.progress import progress  # noqa: E402
from snake_gym.provenance import commit, describe, stack  # noqa: E402
from snake_gym.report import (  # noqa: E402
    FRONTS,
    bar_plot,
    front_plot,
    learning_curve_plot,
    markdown_tables,
    success_table,
    trace_plots,
    video_module,
    videos,
    write_files,
)

ROOT = Path(__file__).resolve().parents[1]
#: The named tasks at their defaults, and those followed by each pole task at twice its duration (a standard row:
#: a policy that climbs past the goal and lets go later fails there; :func:`snake_gym.comparison.main_job_tasks`).
NAMED_TASKS, TASKS = main_job_tasks()
#: The folder in ``--out`` where a run keeps its finished episodes until every file is written.
JOURNALS = ".journal"
#: Episodes a cell in the headline comparison (the default run): what fits the main job in about 5 minutes
#: with its install on 2 cores (docs/comparison.md gives the time measured).
HEADLINE_SEEDS = 5
#: Where each run writes unless ``--out`` says: the headline, ``--all`` and ``--full``.
OUT = {"headline": ROOT / "docs" / "evaluation" / "headline", "all": ROOT / "docs" / "evaluation",
       "full": ROOT / "docs" / "evaluation" / "full"}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    scope = parser.add_mutually_exclusive_group()
    scope.add_argument("--full", action="store_true",
                       help="everything: every policy on every task (and twice as long), 50 seeds, the fronts")
    scope.add_argument("--all", action="store_true", help="every policy on every task at 10 seeds, the fronts")
    parser.add_argument("--seeds", type=int, default=None,
                        help=f"episodes per policy and task (default {HEADLINE_SEEDS}; --all 10, --full 50)")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="processes (default: all cores)")
    parser.add_argument("--threads", type=int, default=1,
                        help="run the episodes on this many threads of one process instead of --workers processes "
                             "(the same results; faster for fixed-offset policies, slower for learned ones)")
    parser.add_argument("--grid-seeds", type=int, default=None,
                        help="episodes per fixed-offset grid point of the fronts (0: no fronts; default 0, "
                             "with --all or --full 2)")
    parser.add_argument("--models", default=str(ROOT / "models"), help="folder of learned policies")
    parser.add_argument("--out", help="the folder written (default docs/evaluation/headline; --all "
                                      "docs/evaluation, --full docs/evaluation/full)")
    parser.add_argument("--video", action="store_true", help="an mp4 per policy and task (first seed)")
    parser.add_argument("--no-plots", action="store_true")
    parser.add_argument("--tasks", nargs="+", metavar="TASK",
                        help=f"a subset of the scope's tasks: the headline's {[t.name for t in NAMED_TASKS]}; "
                             "--all and --full add the twice-duration rows ('PoleClimb-v2 x2', ...)")
    parser.add_argument("--policies", nargs="+", metavar="POLICY", help="a subset of the policies, by name")
    parser.add_argument("--restart", action="store_true",
                        help="discard the episodes an interrupted run of the same evaluation left in --out")
    args = parser.parse_args(argv)
    run = "full" if args.full else "all" if args.all else "headline"
    n_seeds = args.seeds if args.seeds is not None else {"headline": HEADLINE_SEEDS, "all": 10, "full": 50}[run]
    grid_seeds = args.grid_seeds if args.grid_seeds is not None else 0 if run == "headline" else 2
    if n_seeds < 1 or args.workers < 1 or args.threads < 1 or grid_seeds < 0:
        parser.error("--seeds, --workers and --threads must be >= 1, --grid-seeds >= 0")
    parallel = {"n_threads": args.threads} if args.threads > 1 else {"n_workers": args.workers}
    where = f"{args.threads} threads" if args.threads > 1 else f"{args.workers} worker(s)"
    if args.video:
        video_module()  # fail now, not after the evaluation
    out = Path(args.out) if args.out else OUT[run]
    entries = (headline_policies if run == "headline" else main_job_policies)(Path(args.models))
    tasks = NAMED_TASKS if run == "headline" else TASKS
    if args.tasks:
        unknown = sorted(set(args.tasks) - {t.name for t in tasks})
        if unknown:
            more = "" if run != "headline" else " (the twice-duration rows with --all or --full)"
            parser.error(f"unknown task(s) {unknown}; the tasks are {[t.name for t in tasks]}{more}")
        tasks = [t for t in tasks if t.name in args.tasks]
    if args.policies:
        unknown = sorted(set(args.policies) - set(entries))
        if unknown:
            more = "" if run != "headline" else " (every policy with --all or --full)"
            parser.error(f"unknown polic(ies) {unknown}; the policies are {list(entries)}{more}")
        entries = {n: e for n, e in entries.items() if n in args.policies}
    names = list(entries)
    out.mkdir(parents=True, exist_ok=True)
    seeds = evaluation_seeds(n_seeds)
    wall = time.perf_counter()
    total = len(names) * len(tasks) * n_seeds
    print(f"{len(names)} policies x {len(tasks)} tasks x {n_seeds} seeds = {total} episodes on {where}", flush=True)
    journals = out / JOURNALS
    if args.restart and journals.is_dir():
        shutil.rmtree(journals)
    run_fingerprint = evaluation_fingerprint(entries, tasks, seeds, grid_seeds, ROOT)

    def journal(name: str) -> EpisodeJournal:
        try:
            j = EpisodeJournal(journals / f"{name}.journal", run_fingerprint)
        except ValueError as err:
            parser.error(f"{err}, or pass --restart")
        if j.entries:
            print(f"resuming: {len(j.entries)} {name} episodes done by an interrupted run are in {j.path}",
                  flush=True)
        return j

    with journal("episodes") as j, progress(total, "episodes", initial=len(j.entries)) as bar:
        resumed = len(j.entries)
        results = evaluate(entries, tasks, seeds, **parallel, trace_seeds=seeds[:1], progress=bar.update_to,
                           journal=j)
    grid_results = []
    front_tasks = [t for t in tasks if t.name in FRONTS]
    if grid_seeds and not args.no_plots and front_tasks:
        grid = tuned_fixed_offsets()["grid"]
        grid_policies = {f"{ref}:{a}:{p}": FixedOffsets(a, p, phase_reference=ref)
                         for ref, values in grid["rho_phi"].items() for a in grid["rho_a"] for p in values}
        with (journal("grid") as j,
              progress(len(grid_policies) * len(front_tasks) * grid_seeds, "fixed-offset grid episodes",
                       initial=len(j.entries)) as bar):
            grid_results = evaluate(grid_policies, front_tasks, seeds[:grid_seeds], **parallel,
                                    progress=bar.update_to, journal=j)
    summary = {name: {task.name: summarize([r.record for r in results if r.policy == name and r.task == task.name])
                      for task in tasks} for name in names}
    episodes_s = time.perf_counter() - wall
    meta = {"command": shlex.join(["python", "scripts/evaluate.py", *(argv if argv is not None else sys.argv[1:])]),
            "seeds": seeds, "episodes_per_cell": n_seeds, "policies": {n: describe_entry(e, ROOT) for n, e in entries.items()},
            "tasks": {t.name: {"env_id": t.env_id, "kwargs": t.kwargs} for t in tasks}, "workers": 1 if args.threads > 1 else args.workers,
            "threads": args.threads, "cpu_count": os.cpu_count(), "wall_s": round(episodes_s, 1), "snake_gym": snake_gym.__version__,
            "resumed_episodes": resumed, "commit": commit(), "stack": stack()}
    tables = markdown_tables(summary, names, tasks, n_seeds)
    headline = success_table(summary, names, [t.name for t in tasks])
    paired = paired_comparisons(results, names, [t.name for t in tasks])
    pairs = f"## Paired comparisons\n\n{paired_section(paired)}\n" if paired else ""
    learned = {n: trained_on(e.args[0]) for n, e in entries.items() if n.startswith(LEARNED_PREFIX)}
    meta["learned"] = learned
    if learned:
        pairs += "## Learned policies\n\n" + "".join(f"- `{n}`: {text}.\n" for n, text in learned.items()) + "\n"
    write_text(out / "summary.md", f"# Evaluation\n\n`{meta['command']}`, {episodes_s:.0f} s on {where}, "
                                    f"at commit {meta['commit'][:12]}.\n\nMachine and versions: "
                                    f"{describe(meta['stack'])}.\n\n## Success\n\nSuccess % [95 % Wilson "
                                    f"interval] over {n_seeds} episodes a cell:\n\n{headline}\n{pairs}"
                                    f"## Every metric\n\n{tables}")
    write_files(out, results, summary, names, tasks, meta, paired=paired)
    print(tables)
    written = ["summary.md", "summary.csv", "summary.json", "episodes.csv"]
    if not args.no_plots:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        bar_plot(plt, summary, names, tasks, out / "bars.png")
        written += ["bars.png"] + trace_plots(plt, results, names, out)
        for task in front_tasks if grid_results else []:
            path = f"front_{task.name.split('-')[0].removeprefix('Pole').lower()}.png"
            front_plot(plt, task.name, grid_results, summary, names, out / path)
            written.append(path)
        compared = {n.removeprefix(LEARNED_PREFIX) for n in names if n.startswith(LEARNED_PREFIX)}
        if learning_curve_plot(plt, Path(args.models), out / "learning_curves.png", only=compared):
            written.append("learning_curves.png")
    if args.video:
        written += [str(p.relative_to(out)) for p in videos(entries, tasks, seeds[0], out)]
    shutil.rmtree(journals, ignore_errors=True)  # everything is written: nothing left to resume
    print(f"({time.perf_counter() - wall:.0f} s in all; wrote {', '.join(written)} in {out})")


if __name__ == "__main__":
    main()
