"""The strongest fixed-offset baseline per task: a grid search over (rho_A, rho_phi) and both phase references.

    python scripts/tune_fixed_offsets.py [--seeds 6] [--tasks ID ...] [--out baselines/fixed_offsets.json] [--verify]

A learned policy must beat the best fixed rho, not only the paper's choice.  For every registered task at its
defaults this runs :class:`baselines.FixedOffsets` at every grid point (``rho_phi`` is a phase offset with
``phase_reference="estimate"``, a phase step per 50 ms period with ``"command"``: 0.5-4 rad/s) on tuning seeds
1000, 1001, ... (disjoint from the evaluation seeds, which start at 100000), on all cores, keeps the grid point
of the highest mean return (``best``) and the one of the highest success rate, the higher return breaking ties
(``most_successful``: were the reward and the task's success criterion to disagree, the two would differ;
under the v1 reward they coincide on every task, where the v0 reward's did not on PoleHeld and the widening),
and writes every grid point's returns and successes, the winners, the seeds, the command, the commit and the
machine (``stack``) to a JSON file that :func:`baselines.best_fixed_offsets` loads by task id.  ``--tasks``
tunes only the ids named and merges them into the existing file (the other tasks' entries, and the record of
the command and commit that produced them, are kept; each task's entry names its own command and commit).
``--verify`` tunes nothing: it reruns every task's two winners on the file's seeds and says whether each
episode is identical, or within the reproducibility contract (docs/reproducibility.md); when all are
identical it records this machine under ``verified_on``.  The search itself is :mod:`baselines.tuning`.
"""

from __future__ import annotations

import argparse
import functools
import os
import shlex
import sys
from pathlib import Path

import snake_gym
from baselines.tuning import TuningError, tune, verify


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
    log = functools.partial(print, flush=True)
    if args.verify:
        verify(Path(args.out), args.workers, log=log)
        return
    command = shlex.join(["python", "scripts/tune_fixed_offsets.py", *(argv if argv is not None else sys.argv[1:])])
    try:
        tune(Path(args.out), args.tasks or list(snake_gym.TASK_IDS), seeds=args.seeds, workers=args.workers,
             merge=args.tasks is not None, command=command, log=log)
    except TuningError as e:
        raise SystemExit(str(e)) from None


if __name__ == "__main__":
    main()
