"""Sweep trainings (algorithm x task x seed x hyperparameters) and the fixed-offset grid on Ray, merged into the
evaluation's tables.

    python scripts/sweep.py --out sweeps/NAME [--algo ppo ...] [--tasks PoleClimb-v2 ...] [--seeds 0 1 ...]
                            [--steps N] [--hp KEY=V1,V2 ...] [--eval-episodes 10] [--baselines NAME ...]
                            [--grid [--grid-seeds 6] [--grid-points REF:RHO_A:RHO_PHI ...]]
                            [--cpus-per-trial 1] [--gpus-per-trial 0] [--retries 2]
                            [--address ADDRESS] [--num-cpus N] [--ship-code] [--runtime-env JSON]
                            [--serial [--resumable]] [--restart] [--keep-other-code] [--eval-split validation]

Needs the ``ray`` extra (``pip install -e '.[ray]'``), except with ``--serial``.  The code is
:mod:`snake_gym.sweep` (its docstring is the manual: what a trial is, where trials run, how a sweep resumes
and what it writes).  In short:

* each training trial trains with :func:`snake_gym.training.train` (``scripts/train.py``'s code) on the
  hyperparameters of ``snake_gym/hyperparams/<algo>.yml`` for its task, with the ``--hp`` values over them (every
  combination of them is a variant; ``env_kwargs.NAME=...`` sets an environment argument), and evaluates the
  final model on ``--eval-episodes`` evaluation seeds; ``--baselines`` (by default the best fixed rho) are
  evaluated on the same seeds, a trial per baseline and task, and sit beside the trained policies in the
  tables; ``--grid`` adds a trial per point of the fixed-offset
  grid (or of ``--grid-points``) and task, on ``--grid-seeds`` tuning seeds;
* Ray: a local instance is started for the sweep unless ``--address`` (or ``RAY_ADDRESS``) names a cluster
  (``auto``: the one ``ray start --head`` runs on this machine); each trial reserves ``--cpus-per-trial``
  CPUs and ``--gpus-per-trial`` GPUs, and Ray runs as many at once as fit; ``--serial`` runs them one after
  another in this process instead;
* a progress bar over the trials, and a line per finished, retried or failed trial;
* interrupted (Ctrl-C, a killed driver), the same command resumes: the finished trials are kept in
  ``--out/trials`` and skipped; a failing trial is retried ``--retries`` times, then reported, and the sweep
  goes on (the exit status is 1 when any trial failed); with ``--serial --resumable`` a training trial trains
  in ``--out/partial/<trial>/`` with a checkpoint every tenth of its steps, and one cut short goes on from its
  newest checkpoint (a sweep longer than a sitting: commit ``partial/`` with the rest);
* ``--out`` gets ``summary.md``, ``summary.csv``, ``summary.json``, ``episodes.csv``, ``bars.png`` (the
  evaluation's files, a row per baseline and trained policy), ``trials.csv`` (every trial's configuration and figures),
  ``models/<trial>/`` (evaluate them with ``scripts/evaluate.py --models <out>/models``) and, with ``--grid``,
  ``fixed_offsets.json`` (``scripts/tune_fixed_offsets.py``'s format).
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import signal
import sys
import threading
from pathlib import Path

from snake_gym.sweep import (SweepError, baseline_policies, baseline_trials, grid_trials, parse_hp, parse_points,
                             run_sweep, training_trials)
from snake_gym.training import ALGOS

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", required=True, help="the sweep's folder (a sweep run again here resumes)")
    parser.add_argument("--algo", nargs="+", choices=ALGOS, default=[], help="algorithms to train (none: only --grid)")
    parser.add_argument("--tasks", nargs="+", default=["PoleClimb-v2"], help="task names or ids")
    parser.add_argument("--seeds", nargs="+", type=int, default=[0], help="training seeds, 0-89")
    parser.add_argument("--steps", type=int, default=100_000, help="environment steps per training")
    parser.add_argument("--hp", nargs="+", default=[], metavar="KEY=V1,V2",
                        help="hyperparameter values over the YAML's (each combination a variant); values are "
                             "Python literals; env_kwargs.NAME=... for an environment argument")
    parser.add_argument("--conf", help="rl-zoo3 YAML (default snake_gym/hyperparams/<algo>.yml)")
    parser.add_argument("--eval-episodes", type=int, default=10, help="evaluation episodes per trained model")
    parser.add_argument("--eval-freq", type=int, help="the training's evaluations every N steps (default: steps/5)")
    parser.add_argument("--n-envs", type=int, help="environments per training (default: the YAML's)")
    parser.add_argument("--baselines", nargs="*", metavar="NAME",
                        help="baselines to evaluate beside the trained policies, on the same seeds (default: "
                             "'best fixed rho' with --algo; none without; --baselines alone: none); any of "
                             f"{list(baseline_policies())}")
    parser.add_argument("--grid", action="store_true", help="add the fixed-offset grid's trials on --tasks")
    parser.add_argument("--grid-seeds", type=int, default=6, help="tuning seeds per grid point (default 6)")
    parser.add_argument("--grid-points", nargs="+", metavar="REF:RHO_A:RHO_PHI",
                        help="these grid points instead of the whole grid (e.g. estimate:0.1:0.05)")
    parser.add_argument("--cpus-per-trial", type=int, default=1)
    parser.add_argument("--gpus-per-trial", type=float, default=0)
    parser.add_argument("--retries", type=int, default=2, help="submissions of a failed trial after its first")
    parser.add_argument("--address", help="Ray cluster to join (default: $RAY_ADDRESS, else a local Ray); "
                                          "'auto': the one started on this machine with ray start")
    parser.add_argument("--num-cpus", type=int, help="CPUs of the local Ray (default: all)")
    parser.add_argument("--ship-code", action="store_true",
                        help="send this snake_gym and baselines to the workers (runtime_env py_modules)")
    parser.add_argument("--runtime-env", help="more of Ray's runtime_env, as JSON (e.g. '{\"pip\": [...]}')")
    parser.add_argument("--serial", action="store_true", help="no Ray: the trials one after another here")
    parser.add_argument("--resumable", action="store_true",
                        help="with --serial: train in --out/partial/<trial>/ with checkpoints, and go on from one "
                             "that a cut-short sweep left there")
    parser.add_argument("--restart", action="store_true", help="discard the finished trials in --out first")
    parser.add_argument("--keep-other-code", action="store_true",
                        help="keep finished trials that ran other code (a campaign over sittings; trials.csv says "
                             "which code each ran)")
    parser.add_argument("--eval-split", choices=("evaluation", "validation"), default="evaluation",
                        help="evaluate a trained model on the task's evaluation seeds, or on the family's "
                             "validation split (poles and pipes, validation seeds): a screening's figures")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar (the lines stay)")
    args = parser.parse_args(argv)
    if not args.algo and not args.grid and not args.baselines:
        parser.error("nothing to sweep: give --algo, --grid, --baselines or a mix")
    if args.resumable and not args.serial:
        parser.error("--resumable needs --serial (a trial's checkpoints stay on this machine)")
    try:
        overrides = parse_hp(args.hp)
        trials = []
        names = args.baselines if args.baselines is not None else (
            ["best fixed rho"] if args.algo and args.eval_split == "evaluation" else [])
        if names and args.eval_split == "validation":
            raise ValueError("--baselines play evaluation seeds; a --eval-split validation sweep reads none")
        if names:
            trials += baseline_trials(names, args.tasks, args.eval_episodes)
        if args.algo:
            trials += training_trials(args.algo, args.tasks, args.seeds, args.steps, overrides, conf=args.conf,
                                      eval_episodes=args.eval_episodes, eval_freq=args.eval_freq,
                                      n_envs=args.n_envs, eval_split=args.eval_split)
        if args.grid:
            trials += grid_trials(args.tasks, args.grid_seeds, parse_points(args.grid_points))
        runtime_env = json.loads(args.runtime_env) if args.runtime_env else None
    except (ValueError, json.JSONDecodeError) as err:
        parser.error(str(err))
    command = shlex.join(["python", "scripts/sweep.py", *(argv if argv is not None else sys.argv[1:])])
    print(f"{len(trials)} trials into {args.out}", flush=True)
    # Ctrl-C (SIGINT) interrupts and keeps what finished, also where the shell that started the sweep ignores
    # SIGINT (a background job of a non-interactive shell inherits it ignored, and Python then never raises
    # KeyboardInterrupt): ``kill -INT`` stops a background sweep as Ctrl-C stops one in the foreground.
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        result = run_sweep(trials, args.out, backend="serial" if args.serial else "ray", address=args.address,
                           num_cpus=args.num_cpus, cpus_per_trial=args.cpus_per_trial,
                           gpus_per_trial=args.gpus_per_trial, retries=args.retries, ship_code=args.ship_code,
                           runtime_env=runtime_env, restart=args.restart, keep_other_code=args.keep_other_code,
                           progress=not args.no_progress, resumable=args.resumable,
                           meta={"command": command, "cpu_count": os.cpu_count()})
    except SweepError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"\ninterrupted; the finished trials are kept in {Path(args.out) / 'trials'}: run the same command "
              "again to resume", file=sys.stderr, flush=True)
        return 130
    print((Path(args.out) / "summary.md").read_text())
    print(f"{len(result['ran'])} trial(s) run in {result['wall_s']:.0f} s, {len(result['skipped'])} skipped "
          f"(finished before), {len(result['failed'])} failed; wrote {args.out}")
    return 1 if result["failed"] else 0


if __name__ == "__main__":
    sys.exit(main())
