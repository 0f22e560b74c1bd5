"""Experiment IV-A (curvature compliance on constant poles and through changes of diameter), the same inside
pipes, and the checks."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from snake_gym.atomic_files import save_figure
from snake_gym.controllers import CurvatureCompliance, OpenLoop, PositionCompliance
from snake_gym.experiments import (
    PAPER_POLE_DIAMETERS_M,
    TRANSITION_NU,
    TRANSITION_STEP_M,
    climb_speed,
    climbing_sim,
    pipe_sim,
    rollout,
    transition_sim,
)
from snake_gym.gait import wrap_angle
from snake_gym.paper import fmt, reachable, start_phase
from snake_gym.robot import SnakeRobotConfig


def climbing_table(seeds) -> None:
    """IV-A's table: curvature compliance on the paper's poles, without squeeze, and a still grip's creep."""
    print("\n## IV-A: curvature compliance on constant poles (8 s runs, speeds fitted over t > 2 s; mean [min, max] over starts)\n")
    print("| pole | wrap A, nu (rad, rad/joint) | climb, rho_A=0.1 (cm/s) | rho_A=0: height change (m) | "
          "creep, phi rate 0 (mm/s) | median normal force, last start (N) | max motor torque, last start (N m) | "
          "real-time factor |")
    print("|---|---|---|---|---|---|---|---|")
    for d in PAPER_POLE_DIAMETERS_M:
        speeds, loose_dz, creeps = [], [], []
        for seed in seeds:
            sim = climbing_sim(d, phi0=start_phase(seed))
            run = rollout(sim, CurvatureCompliance(0.1, 1.0), 8.0, seed=seed)
            speeds.append(climb_speed(run, 2.0))
            loose = rollout(sim, CurvatureCompliance(0.0, 1.0), 8.0, seed=seed)
            loose_dz.append(loose.com_height_m[-1] - loose.com_height_m[0])
            still = rollout(sim, CurvatureCompliance(0.1, 0.0), 10.0, seed=seed)
            creeps.append(climb_speed(still, 2.0))
        a = climbing_sim(d).placement.alpha
        print(f"| {d * 100:.1f} cm | {a[1]:.2f}, {a[2]:.3f} | {fmt(np.array(speeds) * 100)} | {fmt(loose_dz, 2)} | "
              f"{fmt(np.array(creeps) * 1000, 3)} | {np.median(run.contact_normal_force_n):.0f} | "
              f"{run.max_abs_torque_nm.max():.1f} | {8.0 / run.wall_s:.0f}x |")


#: The inner diameters of the pipe table (m): 24-32 cm the default robot grips at every start phase; at 34 one
#: phase of 12 slides 25 mm in the settle (``snake_gym.kinematics.PIPE_GRIP_RANGE_M``).
PIPE_DIAMETERS_M = (0.24, 0.26, 0.30, 0.34)


def pipe_table(seeds) -> None:
    """IV-A's table inside constant pipes, with position compliance and open loop beside it."""
    print("\n## Inside a pipe: the paper's controllers on constant pipes (8 s runs, speeds fitted over t > 2 s; "
          "mean [min, max] over starts; inside, rho_A > 0 presses outward and a positive phi rate climbs, the "
          "command law applying the signs)\n")
    print("| inner diameter | wrap A, nu (rad, rad/joint) | curvature, rho_A=0.1 (cm/s) | rho_A=0: height change (m) | "
          "creep, phi rate 0 (mm/s) | position, rho_phi=0.05 (cm/s) | open loop, 1 rad/s (cm/s) | falls (of 5 x starts) | "
          "median normal force, curvature (N) | max motor torque, curvature (N m) | real-time factor |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for d in PIPE_DIAMETERS_M:
        speeds, loose_dz, creeps, position, open_loop, falls, forces, torques, factors = ([] for _ in range(9))
        for seed in seeds:
            sim = pipe_sim(d, phi0=start_phase(seed))
            run = rollout(sim, CurvatureCompliance(0.1, 1.0), 8.0, seed=seed)
            speeds.append(climb_speed(run, 2.0))
            forces.append(np.median(run.contact_normal_force_n))
            torques.append(run.max_abs_torque_nm.max())
            factors.append(8.0 / run.wall_s)
            loose = rollout(sim, CurvatureCompliance(0.0, 1.0), 8.0, seed=seed)
            loose_dz.append(loose.com_height_m[-1] - loose.com_height_m[0])
            still = rollout(sim, CurvatureCompliance(0.1, 0.0), 10.0, seed=seed)
            creeps.append(climb_speed(still, 2.0))
            pos = rollout(sim, PositionCompliance(0.1, 0.05), 8.0, seed=seed)
            position.append(climb_speed(pos, 2.0))
            loop = rollout(sim, OpenLoop(1.0, 0.1), 8.0, seed=seed)
            open_loop.append(climb_speed(loop, 2.0))
            falls.append(sum(bool(r.fell.any()) for r in (run, loose, still, pos, loop)))
        a = pipe_sim(d).placement.alpha
        print(f"| {d * 100:.0f} cm | {a[1]:.2f}, {a[2]:.3f} | {fmt(np.array(speeds) * 100)} | {fmt(loose_dz, 2)} | "
              f"{fmt(np.array(creeps) * 1000, 3)} | {fmt(np.array(position) * 100)} | {fmt(np.array(open_loop) * 100)} | "
              f"{sum(falls)} of {5 * len(seeds)} | {np.median(forces):.0f} | {max(torques):.1f} | {np.mean(factors):.0f}x |")


def pipe_changes(seeds) -> None:
    """Curvature and position compliance through changes of bore, both ways (30 s runs)."""
    print(f"\n## Inside a pipe: changes of inner diameter starting at {TRANSITION_STEP_M} m (30 s runs, nu = 0.20; "
          "past = the centre of mass passed the change's top)\n")
    print("| pipe | controller | start | final height (m) | highest (m) | past | A_est start -> end (rad) |")
    print("|---|---|---|---|---|---|---|")
    controllers = {"curvature, rho_A = 0.1": lambda: CurvatureCompliance(0.1, 1.0),
                   "position, rho_phi = 0.05": lambda: PositionCompliance(0.1, 0.05)}
    for below, above in ((0.30, 0.24), (0.24, 0.30)):
        for profile in ("step", "taper"):
            for name, make in controllers.items():
                for seed in seeds:
                    sim = pipe_sim(below, change_to_m=above, profile=profile, phi0=start_phase(seed))
                    run = rollout(sim, make(), 30.0, seed=seed)
                    top = max(sim.config.pole.height_m[1:-1])
                    a0 = np.mean(run.alpha_est[(run.t > 1) & (run.t < 5), 1])
                    a1 = np.mean(run.alpha_est[run.t > 25, 1])
                    print(f"| {below * 100:.0f} -> {above * 100:.0f} cm {profile} | {name} | {seed} | "
                          f"{run.com_height_m[-1]:.2f} | {run.com_height_m.max():.2f} | "
                          f"{'yes' if run.com_height_m.max() >= top else 'no'} | {a0:.3f} -> {a1:.3f} |")


def transition(out: Path | None, seeds, plt) -> None:
    """IV-A through changes of diameter both ways (a step and a taper), and ``fig5_transition.png`` in ``out``
    (with ``plt``)."""
    robot = SnakeRobotConfig()
    window = [nu for nu in np.arange(0.30, 0.45, 0.005)
              if reachable(0.10, nu, robot) is not None and reachable(0.05, nu, robot) is not None]
    print(f"\n## IV-A: changes of diameter starting at {TRANSITION_STEP_M} m (40 s runs)\n")
    print(f"nu at which both diameters can be wrapped within the joint range: {min(window):.3f}-{max(window):.3f} "
          f"rad/joint; used: {TRANSITION_NU} (10 cm at A = {reachable(0.10, TRANSITION_NU, robot):.3f}, 5 cm at "
          f"A = {reachable(0.05, TRANSITION_NU, robot):.3f})")
    print("\n| pole | start | final height (m) | highest (m) | speed 2-12 s (cm/s) | speed 30-40 s (cm/s) | "
          "A_est start -> end (rad) |")
    print("|---|---|---|---|---|---|---|")
    runs = []
    cases = [("10 -> 5 cm step", 0.10, 0.05, "step", seeds), ("10 -> 5 cm taper", 0.10, 0.05, "taper", seeds),
             ("5 -> 10 cm step", 0.05, 0.10, "step", seeds), ("5 -> 10 cm taper", 0.05, 0.10, "taper", seeds)]
    for label, below, above, profile, case_seeds in cases:
        for seed in case_seeds:
            sim = transition_sim(below, above, profile=profile, phi0=start_phase(seed))
            run = rollout(sim, CurvatureCompliance(0.1, 1.0), 40.0, seed=seed)
            runs.append(run)
            a0 = np.mean(run.alpha_est[(run.t > 1) & (run.t < 5), 1])
            a1 = np.mean(run.alpha_est[run.t > 35, 1])
            print(f"| {label} | {seed} | {run.com_height_m[-1]:.2f} | {run.com_height_m.max():.2f} | "
                  f"{climb_speed(run, 2, 12) * 100:.2f} | {climb_speed(run, 30, 40) * 100:.2f} | "
                  f"{a0:.3f} -> {a1:.3f} |")
    if plt is not None:
        run = runs[0]
        fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
        ax1.plot(run.t, run.alpha_est[:, 1], "r-", label="estimated A")
        ax1.plot(run.t, run.alpha_cmd[:, 1], "g--", label="commanded A")
        ax1.axhline(np.pi / 2, color="k", lw=0.5, ls=":", label="joint limit")
        ax1.set_ylabel("amplitude (rad)")
        ax1.legend(loc="lower right")
        ax1.set_title("Curvature compliance through a 10 cm -> 5 cm step (cf. paper Fig. 5)")
        ax2.plot(run.t, run.com_height_m, "b-", label="centre of mass")
        ax2.axhline(TRANSITION_STEP_M, color="k", lw=0.8, ls="--", label="step")
        ax2.set_ylabel("height (m)")
        ax2.set_xlabel("time (s)")
        ax2.legend(loc="lower right")
        fig.tight_layout()
        save_figure(fig, out / "fig5_transition.png", dpi=110)
        plt.close(fig)


def checks() -> None:
    """The filter against the gait fitted to the true joint angles, and the climb at four physics steps."""
    print("\n## Checks on a 10 cm pole, curvature compliance\n")
    sim = climbing_sim(0.10)
    run = rollout(sim, CurvatureCompliance(0.1, 1.0), 10.0, seed=0, fit_every=1)
    ok = run.t > 1.0
    err = run.alpha_est[ok] - run.alpha_fit[ok]
    err[:, 0] = wrap_angle(err[:, 0])
    rms, worst = np.sqrt(np.mean(err**2, axis=0)), np.abs(err).max(axis=0)
    print(f"EKF against the gait fitted to the true joint angles (t > 1 s): rms phi {rms[0]:.4f} rad, "
          f"A {rms[1]:.4f} rad, nu {rms[2]:.4f} rad/joint; max {worst[0]:.4f}, {worst[1]:.4f}, {worst[2]:.4f}; "
          f"mean NIS {np.mean(run.nis[ok]):.0f} (16 for a shape that is exactly a helix gait)")
    print("\n| physics step (ms) | climb speed (cm/s) | wall time per simulated second (s) |")
    print("|---|---|---|")
    for dt in (0.005, 0.0025, 0.002, 0.001):
        sim = climbing_sim(0.10, physics_dt_s=dt)
        run = rollout(sim, CurvatureCompliance(0.1, 1.0), 10.0, seed=0)
        print(f"| {dt * 1000:g} | {climb_speed(run, 2.0) * 100:.3f} | {run.wall_s / 10.0:.3f} |")


__all__ = ["PIPE_DIAMETERS_M", "checks", "climbing_table", "pipe_changes", "pipe_table", "transition"]
