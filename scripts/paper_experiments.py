"""Run the paper's experiments on the simulated robot, print the figures, and save plots like the paper's.

    python scripts/paper_experiments.py [--out docs/figures] [--seeds 3]

* Experiment IV-A: curvature compliance (rho_A = 0.1 rad, open-loop phi rate 1 rad/s) on 5, 7.5, 10 and 15 cm
  poles; the same without squeeze (rho_A = 0); the creep of a still grip; the 10 cm -> 5 cm narrowing step
  (``fig5_transition.png``: estimated and commanded amplitude through it), the same as a gradual taper, and
  the widening 5 cm -> 10 cm step and taper.
* Experiment IV-B: position compliance (rho_A = 0.1, rho_phi = 0.05 rad) held by the hand for 3 s, against open
  loop and curvature compliance (``fig6_hold.png``: height, phase and holding force over time), and a sweep of
  rho_phi.
* Inside a pipe (not in the paper, which names pipes as future work): the same controllers on constant pipes of
  24-34 cm inner diameter (the robot grips at every start phase up to 32), with the no-squeeze control, and through changes of bore both ways
  (``--pipes-only`` runs these alone).
* Checks: the EKF against the gait fitted to the true joint angles, the physics step, wall time.

Takes about 150 s on one core (the pipe experiments about 80 of them).  Every number it prints is measured in that run.  Start ``k`` (``--seeds``)
places the robot at temporal position ``k pi/3`` with encoder-noise seed ``k``: the physics is deterministic,
so the spread over starts shows how much the result depends on where the modules sit on the helix at the
start, and on the noise.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from snake_gym.paper.climbing import (  # noqa: E402
    checks,
    climbing_table,
    pipe_changes,
    pipe_table,
    transition,
)
from snake_gym.paper.holding import hold, human_hand  # noqa: E402
from snake_gym.provenance import commit, describe, stack  # noqa: E402


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default="docs/figures", help="folder for the plots")
    parser.add_argument("--seeds", type=int, default=3,
                        help="starts per experiment: start k has encoder-noise seed k and placement phase k pi/3")
    parser.add_argument("--no-plots", action="store_true")
    parser.add_argument("--pipes-only", action="store_true", help="run only the experiments inside a pipe")
    args = parser.parse_args(argv)
    plt = None
    out = Path(args.out)
    if not args.no_plots:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt  # noqa: F811

        out.mkdir(parents=True, exist_ok=True)
    seeds = list(range(args.seeds))
    wall = time.perf_counter()
    if args.pipes_only:
        pipe_table(seeds)
        pipe_changes(seeds)
        print(f"\n(total {time.perf_counter() - wall:.0f} s)")
        print(f"Measured at commit {commit()[:12]} on {describe(stack())}")
        return
    climbing_table(seeds)
    transition(out, seeds, plt)
    hold(out, seeds, plt)
    human_hand(out, seeds, plt)
    pipe_table(seeds)
    pipe_changes(seeds)
    checks()
    print(f"\n(total {time.perf_counter() - wall:.0f} s; plots in {out}/)" if plt else "")
    print(f"Measured at commit {commit()[:12]} on {describe(stack())}")


if __name__ == "__main__":
    main()
