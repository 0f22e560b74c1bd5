"""Benchmark: the CPU time of one placement (the helix map's root search, each step a helix fit), which an
environment pays once per diameter, ``nu`` and start phase (it checks all 12 start phases when it is built).

    python probes/placement_cost.py

Solves the map afresh (not the remembered ``snake_gym.placement.wrap_for``) for 11 pole diameters of 5-15 cm and
5 pipe bores of 24-32 cm, each at the 12 start phases ``k pi / 12``, with the default robot's modules, and
prints the mean process CPU time per placement.  Figures are machine dependent; docs/speed.md quotes the ones
measured on the project's machine.
"""

from __future__ import annotations

import time

import numpy as np

from snake_gym.kinematics import helix_for_pipe, helix_for_pole
from snake_gym.robot import SnakeRobotConfig


def main() -> None:
    robot = SnakeRobotConfig()
    sizes = [(helix_for_pole, d) for d in np.linspace(0.05, 0.15, 11)]
    sizes += [(helix_for_pipe, d) for d in np.linspace(0.24, 0.32, 5)]
    t0 = time.process_time()
    n = 0
    for solve, diameter in sizes:
        for k in range(12):
            solve(float(diameter), robot.module_length_m, robot.module_radius_m, n_joints=robot.n_joints,
                  phi=k * np.pi / 12)
            n += 1
    per = (time.process_time() - t0) / n
    print(f"{n} placements: {1e3 * per:.1f} ms of CPU each")


if __name__ == "__main__":
    main()
