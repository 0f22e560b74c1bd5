"""Benchmark: what the simulated robot costs, from raw MuJoCo stepping to the full closed loop.

    python scripts/bench_sim.py [--seconds 10] [--repeats 3]

On the wrapped robot on a 10 cm pole, climbing under curvature compliance, prints per simulated second
(median over repeats, one core):

* raw ``mujoco.mj_step`` under the same rolling command (what MuJoCo alone costs),
* ``SnakePoleSim.step`` with a fixed gait command (MuJoCo plus our control period, clipping, noise),
* ``SnakePoleSim.truth`` once per control period (contact forces, energy, ...),
* the whole paper loop: sim + EKF + controller + truth (``snake_gym.experiments.rollout``),
* the Gymnasium environment ``SnakeGym/PoleClimb-v0`` under the paper's constant action (``env.step``:
  sim + EKF + truth + reward + observation), unwrapped and through ``gym.make``'s wrappers,

and the real-time factor of each.  Figures are machine dependent.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import mujoco
import numpy as np

import snake_gym

from snake_gym.controllers import CurvatureCompliance
from snake_gym.experiments import climbing_sim, rollout


def median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated seconds per measurement")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)

    print(f"{'physics step':>12s} {'what':40s} {'wall s per sim s':>16s} {'real-time factor':>16s}")
    for dt in (0.002, 0.005):
        sim = climbing_sim(0.10, physics_dt_s=dt)
        n_ctrl = int(round(args.seconds / sim.config.control_dt_s))
        alpha = sim.placement.alpha + np.array([0.0, 0.1, 0.0])

        commands = sim.gait.angles(alpha + np.outer(np.arange(1, n_ctrl + 1) * 0.05, [1.0, 0.0, 0.0]))

        def raw():  # the same rolling command, written straight into MuJoCo
            sim.reset(seed=0)
            for k in range(n_ctrl):
                sim.data.ctrl[:] = commands[k]
                mujoco.mj_step(sim.model, sim.data, nstep=sim.config.n_substeps)

        def stepped():
            sim.reset(seed=0)
            a = alpha.copy()
            for _ in range(n_ctrl):
                a[0] += 0.05
                sim.step(a)

        def truths():
            for _ in range(n_ctrl):
                sim.truth()

        env = gym.make("SnakeGym/PoleClimb-v0", episode_duration=args.seconds + 1.0)
        env.unwrapped.sim = sim  # the same world at this physics step
        action = env.unwrapped.action_from_offsets(snake_gym.PAPER_RHO_A, snake_gym.PAPER_RHO_PHI)

        def env_steps(e):
            e.reset(seed=0, options={"start_phase": 0.0})
            for _ in range(n_ctrl):
                e.step(action)

        settle = median_time(lambda: sim.reset(seed=0), args.repeats)
        rows = [
            ("raw mujoco.mj_step", median_time(raw, args.repeats) - settle),
            ("SnakePoleSim.step (gait command)", median_time(stepped, args.repeats) - settle),
            ("SnakePoleSim.truth (per control period)", median_time(truths, args.repeats)),
            ("closed loop: sim + EKF + controller + truth",
             median_time(lambda: rollout(sim, CurvatureCompliance(0.1, 1.0), args.seconds, seed=0), args.repeats)
             - settle),
            ("env.step, unwrapped", median_time(lambda: env_steps(env.unwrapped), args.repeats) - settle),
            ("env.step through gym.make's wrappers", median_time(lambda: env_steps(env), args.repeats) - settle),
        ]
        for name, wall in rows:
            per = wall / args.seconds
            print(f"{dt * 1000:10.1f}ms {name:40s} {per:16.4f} {1.0 / per:15.1f}x")
        print(f"{'':12s} {'(reset incl. 1 s settle, not counted)':40s} {settle:16.4f}")


if __name__ == "__main__":
    main()
