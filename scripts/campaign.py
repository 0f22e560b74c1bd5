"""Issue 38's campaign of learners, a stage at a time, resumable across sittings.

    python scripts/campaign.py run [--stage screen|curriculum|tune|final] [--store sweeps/learners] [--max-trials N]
                                   [--variant NAME ...] [--seeds K ...]
    python scripts/campaign.py status [--store sweeps/learners]   # writes docs/evaluation/campaign.{md,json}
    python scripts/campaign.py references [--workers 2]   # the bar: the fixed baselines on the same validation

The stages, their variants and their rules are :mod:`snake_gym.sweep.campaign`'s.  ``run`` runs the stage's
trials that the store has not finished and no other process runs, one after another in this process on every
core (a trial: one training of 1M steps, then its validation episodes), seed by seed; ``--max-trials`` stops
after that many (a sitting's share).  A trial trains in the store's ``partial/<id>/`` with a checkpoint every
tenth of its steps (100k for 1M), and one cut short (the sitting ended) goes on from its newest checkpoint at
the next ``run`` (``run_sweep``'s ``resumable``); the finished ones are kept in the store (``trials/*.json``
and ``models/``).

Several ``run`` processes on one machine may share a store: each claims the trial it runs
(``TrialStore.claim``) and takes the next one that no live process holds, so two processes of one stage run
its trials side by side (the final stage's five runs on two cores; or the tuning, whose next trial is asked
for with those under way as running trials: ``tune_next``).  ``--variant`` and ``--seeds`` narrow a process
to some of a stage's trials.  The store's sweep tables (``trials.csv``, ``summary.*``) are those of the last
trial a ``run`` ran; ``status`` is the campaign's whole view.  All of it is small: commit ``trials/``,
``models/`` and ``partial/`` between sittings (``.gitignore`` leaves out an off-policy learner's replay
buffer, tens of MB: without it, elsewhere, that trial starts again; and the claims' lock files).
Trials that ran other code than this are kept (the campaign outlives the code of one sitting; each trial
records its own code digest and commit).  ``status`` writes what ran, what is left and the compute so far,
with the references' rows (``references``: the family's fixed rho, IV-A and the scheduled rho on the trials'
validation episodes, ``docs/evaluation/campaign_references.json``).
Run it from a checkout whose code does not change while it runs (a clone at a commit, with
``PYTHONPATH=<clone>``): a trial imports some modules only when it reaches them.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from snake_gym.atomic_files import write_text  # noqa: E402
from snake_gym.sweep import SweepError, run_sweep  # noqa: E402
from snake_gym.sweep.campaign import (STAGES, STORE, pending_tuning, stage_trials, status,  # noqa: E402
                                      status_markdown, status_plot)
from snake_gym.sweep.store import TrialHeld, TrialStore  # noqa: E402
from snake_gym.sweep.trials import trial_id  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a stage's unfinished trials")
    run.add_argument("--stage", default="screen", choices=STAGES)
    run.add_argument("--max-trials", type=int, help="stop after this many trials (default: all that are left)")
    run.add_argument("--variant", nargs="+", help="only these variants' trials (a short sitting's choice)")
    run.add_argument("--seeds", nargs="+", type=int, help="only these training seeds' trials (processes sharing "
                     "the store take each trial once anyway: its claim)")
    state = sub.add_parser("status", help="what ran, what is left, the compute so far")
    refs = sub.add_parser("references", help="the fixed baselines on the trials' validation episodes")
    refs.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="evaluation processes")
    for p in (run, state, refs):
        p.add_argument("--store", default=str(ROOT / STORE), help="the campaign's sweep store")
        p.add_argument("--docs", default=str(ROOT / "docs" / "evaluation"), help="where status writes")
    args = parser.parse_args(argv)
    store = TrialStore(args.store)
    if args.command == "run":
        if args.seeds is not None and args.stage == "tune":
            parser.error("--seeds: the tune stage's trials are asked for one at a time, on one seed")
        ran = 0
        while args.max_trials is None or ran < args.max_trials:
            with contextlib.ExitStack() as claimed:
                with store.choosing():  # choose and claim under the store's lock: another process's claims count
                    try:  # the tune stage asks for one trial at a time, from the trials finished and under way
                        trials = stage_trials(args.stage, store)
                        busy = pending_tuning(store) if args.stage == "tune" and not trials else []
                    except ValueError as err:
                        parser.error(str(err))
                    if args.seeds is not None:
                        unknown = sorted(set(args.seeds) - {t["seed"] for t in trials})
                        if unknown:
                            parser.error(f"stage {args.stage} has no trial of seed {', '.join(map(str, unknown))} "
                                         f"(its seeds: {', '.join(map(str, sorted({t['seed'] for t in trials})))})")
                    asked = [t for t in trials if (args.variant is None or t["variant"] in args.variant)
                             and (args.seeds is None or t["seed"] in args.seeds)]
                    # the locks before the entries: a trial finishing meanwhile is then held or done
                    held = {trial_id(t) for t in asked if store.held(trial_id(t))}
                    done = {tid for tid, e in store.entries().items() if e.get("status") == "done"}
                    todo = [t for t in asked if trial_id(t) not in done]
                    free = [t for t in todo if trial_id(t) not in held]
                    if not free:
                        print(f"stage {args.stage}: the {len(todo) + len(busy)} trial(s) left are under way in other "
                              f"processes" if todo or busy else f"stage {args.stage}: every trial is finished in "
                              f"{args.store}")
                        break
                    trial = free[0]
                    try:
                        claimed.enter_context(store.claim(trial_id(trial), trial))
                    except TrialHeld:  # taken since the look (a process outside the store's lock): choose again
                        continue
                print(f"stage {args.stage}: {len(free)} trial(s) free to run; trial {trial_id(trial)}", flush=True)
                try:
                    result = run_sweep([trial], args.store, backend="serial", cpus_per_trial=os.cpu_count() or 1,
                                       keep_other_code=True, progress=False, resumable=True, meta={"command": " ".join(
                                           ["python", "scripts/campaign.py", *(argv or sys.argv[1:])])})
                except SweepError as err:
                    print(f"error: {err}", file=sys.stderr)
                    return 2
                except KeyboardInterrupt:
                    print("\ninterrupted: the finished trials are kept; run again to resume", file=sys.stderr)
                    return 130
            if result["failed"]:
                return 1
            ran += 1
    docs = Path(args.docs)
    docs.mkdir(parents=True, exist_ok=True)
    if args.command == "references":
        from snake_gym.provenance import commit, describe, stack
        from snake_gym.sweep.campaign import VALIDATION_EPISODES, reference_scores

        record = {"scores": reference_scores(n_workers=args.workers), "episodes": VALIDATION_EPISODES,
                  "machine": describe(stack()), "commit": commit()}
        write_text(docs / "campaign_references.json", json.dumps(record, indent=1) + "\n")
    references_file = docs / "campaign_references.json"
    references = json.loads(references_file.read_text()) if references_file.is_file() else None
    state = status(store)
    write_text(docs / "campaign.json", json.dumps(state, indent=1) + "\n")
    write_text(docs / "campaign.md", "# The learners' campaign (issue 38)\n\nMade by `python scripts/campaign.py "
               "status`; the stages and rules are `snake_gym.sweep.campaign`'s.\n\n"
               "![Validation success of every variant's seeds and of the tuning's trials, with the references]"
               "(campaign.png)\n\n" + status_markdown(state, references))
    status_plot(state, references, docs / "campaign.png")
    print(status_markdown(state, references))
    return 0


if __name__ == "__main__":
    sys.exit(main())
