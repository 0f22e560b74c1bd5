"""The generalist: one learned offset policy for the whole family, over training runs, against the fixed rho
(issue 24).

    python scripts/sweep.py --out sweeps/family_ppo --algo ppo --tasks PoleFamily-v1 --seeds 0 1 2 3 4 \\
        --steps 250000 --eval-episodes 10 --baselines --serial --cpus-per-trial 2   # the runs, ~11 min each
    python scripts/generalist.py baselines [--seeds 50] [--workers 2]   # the fixed baselines' episodes only
    python scripts/generalist.py table [--runs sweeps/family_ppo] [--seeds 50] [--workers 2]
    python scripts/generalist.py validate [--runs sweeps/family_ppo] [--episodes 30]   # the validation split
    python scripts/generalist.py ship [--runs sweeps/family_ppo] [--to models/family_ppo]
    python scripts/generalist.py replot [--table generalist|learners]
    python scripts/generalist.py shares [--split train]   # how often the split draws each kind of context
    python scripts/generalist.py held-out [--runs sweeps/family_ppo] [--seeds 20]   # the pipe tasks, never trained on
    python scripts/generalist.py learners --variant VARIANT [--runs sweeps/learners]   # issue 38's final runs
    python scripts/generalist.py validate|ship --variant VARIANT [--runs sweeps/learners] [--to models/VARIANT]

The runs are the training trials of a sweep (``snake_gym.sweep``: resumable, a trial per training seed) of
``SnakeGym/PoleFamily-v1``'s training distribution with the shipped ``ppo.yml`` entry (untuned: residual on
the best single fixed rho, :func:`baselines.family_fixed_offsets`).

``table`` evaluates, on evaluation seeds 100000 up (never a training seed, below 1000, or a selection seed,
1000-99999), every run, the fixed baselines of ``baselines/fixed_selection.json`` (each selection run's
winner is a run of its baseline) and the scheduled rho's finished fits under ``--schedule-fits`` (each fit's
law a run of the row ``scheduled rho``; issue 36), as columns of one score matrix per policy:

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
context).  ``validate`` plays every run on the family's ``validation`` split (its poles and its pipes apart,
``--episodes`` validation seeds each, 50000 up: :mod:`snake_gym.comparison.validation`) and writes
``docs/evaluation/generalist_validation.json``; ``ship`` reads only that record and copies the run of the
median validation success (the return breaking ties) into ``models/`` with every run's validation figures in
its metadata.  No choice reads an evaluation seed.

``held-out`` evaluates the runs on the tasks the family never draws (the pipe tasks, ``SnakeGym/Pipe*``: the
robot inside a pipe), against the family rho's selection winners, each task's grid-tuned best fixed rho and the
paper's three controllers, on the same seeds, and writes ``docs/evaluation/generalist_held_out.{md,json}``.

``learners`` is issue 38's table (``docs/evaluation/learners.{md,json}``, ``learners_profile.png`` and
``learners_runs.png``): the learners' campaign's final runs (the trials of ``--variant`` in its store,
``sweeps/learners``), on the six pole contexts and the three pipe ones (the v1 family trains on both), their
variants and the four splits (``test_pipe`` among them), against the same baselines as ``table`` and, on every
column, IV-A and the generalist shipped before (``models/family_ppo``, one run), with the targets of
:mod:`snake_gym.comparison.learner_targets` and the campaign's compute from its store's status.
``learners --baselines-only`` evaluates every row but the runs' (most of the table's episodes) into its journals
while the runs still train, for ``learners`` to take.

This is the command line; the comparison is :mod:`snake_gym.comparison` (:mod:`snake_gym.comparison.generalist`).
The generalist's row is ``learned: family_ppo``; a record that calls it ``learned: family PPO`` (made before
the names were one) is read under that name by ``ship`` and ``replot``.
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
from baselines import tuned_fixed_offsets  # noqa: E402
from snake_gym.atomic_files import write_bytes, write_text  # noqa: E402
from snake_gym.comparison import generalist, validation  # noqa: E402
from snake_gym.comparison.columns import SPLITS, VARIANTS, columns  # noqa: E402
from snake_gym.comparison.fixed import scheduled_runs  # noqa: E402
from snake_gym.comparison.names import GENERALIST_FOLDER, current_names  # noqa: E402
from snake_gym.comparison.runs import training_runs  # noqa: E402
from snake_gym.comparison.scores import run_episodes  # noqa: E402
from snake_gym.envs.context import PIPE_CONTEXT_NAMES, POLE_CONTEXT_NAMES  # noqa: E402
from snake_gym.evaluation import Task, evaluation_seeds  # noqa: E402
from snake_gym.provenance import commit, describe, stack  # noqa: E402
from snake_gym.training import SHIPPED_FILES, check_shippable  # noqa: E402

SELECTION = ROOT / "baselines" / "fixed_selection.json"
OUT = ROOT / "docs" / "evaluation"
RUNS = ROOT / "sweeps" / "family_ppo"
#: The learners' campaign's store (``scripts/campaign.py``): where a ``--variant``'s runs are.
CAMPAIGN_STORE = ROOT / "sweeps" / "learners"
SHIP = ROOT / "models" / GENERALIST_FOLDER
#: The named contexts the family's training split covers (round a pole), and those it never draws (inside a pipe).
POLE_CONTEXTS, HELD_OUT_CONTEXTS = list(POLE_CONTEXT_NAMES), list(PIPE_CONTEXT_NAMES)


def _columns(args):
    return columns(args.contexts, named_seeds=args.seeds, variants=tuple(VARIANTS), variant_seeds=args.variant_seeds,
                   splits=args.splits, split_seeds=args.split_seeds)


def _evaluate_all(args, cols, runs):
    return generalist.evaluate_all(cols, runs, json.loads(args.selection.read_text()), journals=args.out / ".journal",
                                   workers=args.workers, other_seeds=args.other_seeds, models=Path(args.models),
                                   source=args.selection, scheduled=scheduled_runs(args.schedule_fits))


def _command() -> str:
    return shlex.join(["python", "scripts/generalist.py", *sys.argv[1:]])


def baselines_only(args) -> None:
    """The baselines' episodes into the journals, for a later ``table`` (no table is written)."""
    _evaluate_all(args, _columns(args), [])


def _write_table(args, record, cols, episodes, rows, started: float, prefix: str) -> None:
    """A table over runs from its record: the report (its derived figures), then ``--out``'s
    ``<prefix>.md``, ``<prefix>.json`` and plots, and the report on stdout."""
    lines = generalist.report(record, (args.seeds, args.variant_seeds, args.split_seeds), tuned_fixed_offsets(),
                              by_run=lambda row, j: run_episodes(cols, episodes, rows, row, j))
    record["wall_s"] = time.perf_counter() - started
    lines[2] = lines[2].rstrip(".") + f" ({record['wall_s']:.0f} s)."
    args.out.mkdir(parents=True, exist_ok=True)
    write_text(args.out / f"{prefix}.md", "\n".join(lines) + "\n")
    write_text(args.out / f"{prefix}.json", json.dumps(record, indent=1) + "\n")
    generalist.plots(record, args.out, prefix=prefix)
    print("\n".join(lines))


def table(args) -> None:
    started = time.perf_counter()
    cols = _columns(args)
    runs = training_runs(args.runs)
    print(f"{len(runs)} training runs in {', '.join(map(str, args.runs))}; {len(cols)} columns", flush=True)
    episodes, rows = _evaluate_all(args, cols, runs)
    record = generalist.make_record(cols, episodes, rows, runs, command="python scripts/generalist.py "
                                    + shlex.join(sys.argv[1:]), bootstrap_seed=args.bootstrap_seed,
                                    other_seeds=args.other_seeds)
    _write_table(args, record, cols, episodes, rows, started, "generalist")


def learners(args) -> None:
    """Issue 38's table: the campaign's final runs (``--variant``'s trials in ``--runs``) against the fixed
    baselines, the scheduled rho, IV-A and the generalist shipped before (both on every column), on the round
    poles and the pipes, their variants and the four splits, with issue 38's targets."""
    from baselines import PAPER_BASELINES
    from snake_gym.comparison.names import GENERALIST
    from snake_gym.learned import learned_name, named_learned_policies
    from snake_gym.sweep.campaign import finished, stale_trials, status
    from snake_gym.sweep.store import TrialStore

    started = time.perf_counter()
    cols = _columns(args)
    store = TrialStore(args.runs[0])
    # none the files no longer make; none at all for --baselines-only (the runs may not be done yet)
    runs = [] if args.baselines_only else training_runs(args.runs, variant=args.variant, exclude=stale_trials(store))
    name = args.name or learned_name(args.variant)
    everywhere = {"IV-A curvature compliance": PAPER_BASELINES["IV-A curvature compliance"]()}
    found = named_learned_policies(Path(args.models))
    if GENERALIST in found:  # the generalist shipped before keeps its row
        everywhere[GENERALIST] = found[GENERALIST]
    else:
        print(f"warning: no {GENERALIST} under {args.models}: the table has no row of the generalist shipped before",
              file=sys.stderr)
    if name in everywhere or name == GENERALIST:
        raise SystemExit(f"--name {name!r} is a row of its own here ({', '.join(everywhere)}): name the runs otherwise")
    print(f"{len(runs)} runs of {args.variant} in {', '.join(map(str, args.runs))}; {len(cols)} columns; every "
          f"column also for {', '.join(everywhere)}", flush=True)
    # Journals of their own: the same labels as table's (the family rho's, the fits') over other columns.
    episodes, rows = generalist.evaluate_all(cols, runs, json.loads(args.selection.read_text()),
                                             journals=args.out / ".journal" / "learners", workers=args.workers,
                                             other_seeds=args.other_seeds, models=Path(args.models),
                                             source=args.selection, scheduled=scheduled_runs(args.schedule_fits),
                                             name=name, everywhere=everywhere)
    if args.baselines_only:
        print(f"the baselines' episodes are in {args.out / '.journal' / 'learners'} ({time.perf_counter() - started:.0f} s); "
              "no table written: `learners` without --baselines-only takes them from there", flush=True)
        return
    record = generalist.make_record(cols, episodes, rows, runs, command=_command(), bootstrap_seed=args.bootstrap_seed,
                                    other_seeds=args.other_seeds, name=name, everywhere=list(everywhere),
                                    targets_of="learners")
    state = status(store)  # the status page's figures: the campaign's trials, and those under way
    cpus = sorted({f"{e['stack']['cpu']['model']} x {e['stack']['cpu']['usable']} CPUs"
                   for entries in finished(store).values() for e in entries if (e.get("stack") or {}).get("cpu")})
    record["campaign"] = {"store": str(args.runs[0]), "compute_s": state["compute_s"], "trials": state["trials_done"],
                          "machine": ", ".join(cpus)}
    _write_table(args, record, cols, episodes, rows, started, "learners")


def held_out(args) -> None:
    """The runs, the family rho's winners, each task's best fixed rho and the paper's three on the held-out tasks."""
    started = time.perf_counter()
    runs = training_runs(args.runs)
    selection = json.loads(args.selection.read_text())
    tasks = [Task(name, snake_gym.task_id(name)) for name in args.contexts]
    seeds = evaluation_seeds(args.seeds)
    episodes, learned, others = generalist.evaluate_held_out(runs, selection, tasks, seeds, journals=args.out / ".journal",
                                                             workers=args.workers)
    rows = generalist.held_out_rows(episodes, learned + others, tasks)
    lines = generalist.held_out_lines(rows, learned, tasks, seeds, len(runs))
    lines.append(f"`{_command()}` at commit {commit()[:12]}, {time.perf_counter() - started:.0f} s, on "
                 f"{describe(stack())}.")
    record = {"command": _command(), "commit": commit(), "stack": stack(), "seeds": seeds,
              "runs": [{"seed": r["seed"], "trial": r["trial"]} for r in runs], "rows": rows,
              "wall_s": time.perf_counter() - started}
    args.out.mkdir(parents=True, exist_ok=True)
    write_text(args.out / "generalist_held_out.md", "\n".join(lines) + "\n")
    write_text(args.out / "generalist_held_out.json", json.dumps(record, indent=1) + "\n")
    print("\n".join(lines))


def replot(args) -> None:
    """The plots of ``--table``'s record again (``generalist.json``, or the learners' ``learners.json``)."""
    source = args.out / f"{args.table}.json"
    if not source.is_file():
        raise SystemExit(f"no {source}: run `python scripts/generalist.py {args.table}` first")
    generalist.plots(current_names(json.loads(source.read_text())), args.out, prefix=args.table)
    print(f"wrote {args.out / (args.table + '_profile.png')} and {args.table}_runs.png")


#: How the campaign's final configuration was chosen, in a shipped model's metadata.
CAMPAIGN_TUNING = ("the learners' campaign (snake_gym.sweep.campaign; its store sweeps/learners, its state "
                   "docs/evaluation/campaign.md): four learners screened, the best with a curriculum, then tuned by "
                   "Optuna's TPE, every choice on the validation split")


def _validation_file(args) -> Path:
    """``validate``'s record: ``generalist_validation.json``, or ``<variant>_validation.json`` for a campaign's."""
    return args.out / (f"{args.variant}_validation.json" if args.variant else "generalist_validation.json")


def validate(args) -> None:
    """Every run on the validation split, into ``--out``'s ``generalist_validation.json`` (with ``--variant``,
    ``<variant>_validation.json``)."""
    from snake_gym.learned import learned_name

    started = time.perf_counter()
    runs = training_runs(args.runs, variant=args.variant)
    scores = validation.evaluate_validation(runs, args.episodes, journals=args.out / ".journal", workers=args.workers,
                                            label=("validation-" + "".join(ch if ch.isalnum() else "-"
                                                                           for ch in args.variant))
                                            if args.variant else "validation",
                                            row=learned_name(args.variant) if args.variant else None)
    record = validation.validation_record("python scripts/generalist.py " + shlex.join(sys.argv[1:]), scores, "runs",
                                          args.episodes, time.perf_counter() - started)
    args.out.mkdir(parents=True, exist_ok=True)
    write_text(_validation_file(args), json.dumps(record, indent=1) + "\n")
    for s in scores:
        print(validation.summary_line(f"seed {s['seed']}", s))


def ship(args) -> None:
    """The run of the median validation success into ``--to``, with every run's validation figures."""
    path = _validation_file(args)
    if not path.is_file():
        raise SystemExit(f"{path} does not exist: run `validate` first (ship reads the validation split only; a "
                         "campaign's runs: both with the same --variant)")
    record = json.loads(path.read_text())
    runs = training_runs(args.runs, variant=args.variant)
    if not validation.same_runs(runs, record):
        raise SystemExit(f"{', '.join(map(str, args.runs))} hold other runs (or other models) than {path} was "
                         "made from: run `validate` again")
    if args.to is None:
        args.to = SHIP if args.variant is None else ROOT / "models" / args.variant
    median = validation.median_run(record["runs"])
    chosen = runs[median]
    meta = json.loads((chosen["model"] / "metadata.json").read_text())
    check_shippable(args.to, meta.get("commit", ""))
    campaign = {}
    if args.variant:  # a campaign's runs: its own validation record, and its tuning
        where = path.resolve()
        campaign = {"tuning": CAMPAIGN_TUNING,
                    "file": where.relative_to(ROOT).as_posix() if where.is_relative_to(ROOT) else str(where)}
    meta["generalist"] = validation.shipped_record(record, runs, median, **campaign)
    args.to.mkdir(parents=True, exist_ok=True)
    for name in SHIPPED_FILES:  # each file whole or not at all, metadata last; none left from an earlier ship
        if name != "metadata.json" and (chosen["model"] / name).is_file():
            write_bytes(args.to / name, (chosen["model"] / name).read_bytes())
        elif name != "metadata.json":
            (args.to / name).unlink(missing_ok=True)
    write_text(args.to / "metadata.json", json.dumps(meta, indent=1) + "\n")
    print(f"shipped seed {chosen['seed']} ({chosen['trial']}) to {args.to}: validation success "
          f"{record['runs'][median]['success']:.3f} (runs: "
          + ", ".join(f"{r['seed']}: {r['success']:.3f}" for r in record["runs"]) + ")")
    from snake_gym.comparison.names import SHIPPED_GENERALISTS

    if args.to.parent.resolve() == (ROOT / "models").resolve() and args.to.name not in SHIPPED_GENERALISTS:
        print(f"the headline's generalist is still {SHIPPED_GENERALISTS[-1]!r}: to make this one the headline's, "
              f"append {args.to.name!r} to snake_gym.comparison.names.SHIPPED_GENERALISTS and run the main job "
              "again (scripts/evaluate.py)")


def shares(args) -> None:
    """How often a split draws each kind of context (``--draws`` draws from a generator seeded ``--seed``, as an
    environment draws them): how much of the training the named contexts' kinds get."""
    counts = generalist.kind_counts(args.split, args.draws, np.random.default_rng(args.seed))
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
    t.add_argument("--schedule-fits", type=Path, default=ROOT / "docs" / "sweeps" / "schedule_fits",
                   help="the scheduled rho's fits (each finished fit's law a run of its row; an empty folder: no row)")
    s = sub.add_parser("ship", help="the run of the median validation success into models/")
    s.add_argument("--to", type=Path, default=None,
                   help="where (default: models/family_ppo, or models/<variant> with --variant)")
    v = sub.add_parser("validate", help="every run on the validation split: docs/evaluation/generalist_validation.json")
    v.add_argument("--episodes", type=int, default=validation.VALIDATION_EPISODES,
                   help="validation seeds per part (poles, pipes) and run")
    v.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    r = sub.add_parser("replot", help="the plots again from generalist.json (or learners.json)")
    r.add_argument("--table", choices=("generalist", "learners"), default="generalist",
                   help="whose record: table's (generalist.json) or learners' (learners.json)")
    b = sub.add_parser("baselines", help="only the baselines' episodes, into the journals (table takes them)")
    h = sub.add_parser("held-out", help="the runs and the baselines on the tasks the family never draws (the pipes)")
    h.add_argument("--seeds", type=int, default=20, help="evaluation seeds per task")
    h.add_argument("--contexts", nargs="+", choices=HELD_OUT_CONTEXTS, default=HELD_OUT_CONTEXTS)
    h.add_argument("--selection", type=Path, default=SELECTION)
    h.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    lr = sub.add_parser("learners", help="issue 38's table: the campaign's final runs, on poles and pipes, with "
                                         "its targets (docs/evaluation/learners.*)")
    lr.add_argument("--variant", required=True, help="the campaign variant whose runs these are (e.g. ppo_final)")
    lr.add_argument("--name", help="the runs' row (default: learned: <variant>)")
    lr.add_argument("--baselines-only", action="store_true",
                    help="only every row but the runs, into the journals (while the runs still train); "
                         "no table is written")
    for option in t._actions[1:]:
        if option.dest == "contexts":
            lr.add_argument("--contexts", nargs="+", choices=POLE_CONTEXTS + HELD_OUT_CONTEXTS,
                            default=POLE_CONTEXTS + HELD_OUT_CONTEXTS,
                            help="the named contexts (default: the six pole tasks and the three pipe tasks)")
        elif option.dest not in ("help",):
            lr._add_action(option)
    k = sub.add_parser("shares", help="how often a family split draws each kind of context")
    k.add_argument("--split", choices=SPLITS, default="train")
    k.add_argument("--draws", type=int, default=20_000)
    k.add_argument("--seed", type=int, default=0)
    for option in t._actions[1:]:
        if option.dest not in ("help",):
            b._add_action(option)
    for p in (t, s, r, b, h, v, lr):
        p.add_argument("--out", type=Path, default=OUT)
    for p in (t, h):
        p.add_argument("--runs", type=Path, nargs="+", default=[RUNS],
                       help="the sweep folder(s) of the training runs")
    for p in (s, v):
        p.add_argument("--runs", type=Path, nargs="+", default=None,
                       help="the sweep folder(s) of the training runs (default: sweeps/family_ppo, or with "
                            "--variant the campaign's store, sweeps/learners)")
        p.add_argument("--variant", help="only this campaign variant's runs (e.g. the learners' final runs); its "
                                         "own validation record")
    lr.add_argument("--runs", type=Path, nargs="+", default=[CAMPAIGN_STORE],
                    help="the campaign's store (but its trials that the campaign's files no longer make; its status "
                         "gives the campaign's compute), then any folders of more runs")
    args = parser.parse_args(argv)
    if args.command in ("ship", "validate") and args.runs is None:
        args.runs = [RUNS] if args.variant is None else [CAMPAIGN_STORE]
    {"table": table, "ship": ship, "validate": validate, "replot": replot, "baselines": baselines_only, "shares": shares,
     "held-out": held_out, "learners": learners}[args.command](args)


if __name__ == "__main__":
    main()
