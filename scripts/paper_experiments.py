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
import time
from pathlib import Path

import numpy as np

from snake_gym.atomic_files import save_figure
from snake_gym.provenance import commit, describe, stack
from snake_gym.controllers import CurvatureCompliance, OpenLoop, PositionCompliance
from snake_gym.experiments import (
    HOLD_DURATION_S,
    HOLD_START_S,
    PAPER_POLE_DIAMETERS_M,
    TRANSITION_NU,
    TRANSITION_STEP_M,
    climb_speed,
    climbing_sim,
    fell_at,
    hold_sim,
    phase_rate,
    pipe_sim,
    rollout,
    transition_sim,
)
from snake_gym.gait import wrap_angle
from snake_gym.hand import HumanHand
from snake_gym.kinematics import helix_for_pole
from snake_gym.robot import SnakeRobotConfig


def reachable(diameter: float, nu: float, robot: SnakeRobotConfig) -> float | None:
    try:
        return helix_for_pole(diameter, robot.module_length_m, robot.module_radius_m, nu=nu).amplitude
    except ValueError:
        return None


def climbing_table(seeds) -> None:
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


def after_release(run, release_s: float) -> str:
    """What the robot did after the hand let go: when it fell, or how fast it climbed from 1 s after."""
    if run.fell.any():
        return f"fell off at {fell_at(run):.1f} s"
    return f"climbs {climb_speed(run, release_s + 1.0) * 100:.2f} cm/s"


def held(run, margin_s: float = 0.0) -> np.ndarray:
    """Samples while the hand holds (from ``margin_s`` after it closes)."""
    return (run.t >= HOLD_START_S + margin_s) & (run.t < HOLD_START_S + HOLD_DURATION_S)


def start_phase(seed: int) -> float:
    """Placement phase of start ``seed``: 0, pi/3, 2 pi/3, ... (the motion repeats with period pi in phi0)."""
    return seed * np.pi / 3


def fmt(values, digits=2) -> str:
    values = np.asarray(values, dtype=float)
    if values.size == 1:
        return f"{values[0]:.{digits}f}"
    return f"{values.mean():.{digits}f} [{values.min():.{digits}f}, {values.max():.{digits}f}]"


def transition(out: Path | None, seeds, plt) -> None:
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


#: The controllers held in experiment IV-B, against the vise and the hand.
HOLD_CONTROLLERS = {
    "position, rho_phi = 0.05": lambda: PositionCompliance(0.1, 0.05),
    "open loop": lambda: OpenLoop(1.0, 0.1),
    "curvature, open-loop phi": lambda: CurvatureCompliance(0.1, 1.0),
}


def hold(out: Path | None, seeds, plt) -> None:
    t0, t1 = HOLD_START_S, HOLD_START_S + HOLD_DURATION_S
    duration = t1 + 5.0
    print(f"\n## IV-B: held by a vise (link 0, position and orientation) from {t0:.0f} to {t1:.0f} s on a 10 cm pole\n")
    print("| controller | start | free phi rate (rad/s) | held phi rate (rad/s) | height change held (mm) | "
          "hold force max (N) | hold torque max (N m) | after release |")
    print("|---|---|---|---|---|---|---|---|")
    first = {}
    for name, make in HOLD_CONTROLLERS.items():
        for seed in seeds:
            sim = hold_sim(0.10, phi0=start_phase(seed))
            run = rollout(sim, make(), duration, seed=seed)
            first.setdefault(name, run)
            after = after_release(run, t1)
            print(f"| {name} | {seed} | {phase_rate(run, 1.0, t0):.2f} | {phase_rate(run, t0 + 0.5, t1):.3f} | "
                  f"{np.ptp(run.com_height_m[held(run)]) * 1000:.1f} | {run.hold_force_n.max():.0f} | "
                  f"{np.nanmax(run.hold_torque_nm):.0f} | {after} |")
    print("\nrho_phi sweep (start 0): free climb, and the hand's force and torque while held\n")
    print("| rho_phi (rad) | free climb (cm/s) | held phi rate (rad/s) | hold force median (N) | "
          "hold torque median (N m) |")
    print("|---|---|---|---|---|")
    sim = hold_sim(0.10)
    for rho in (0.02, 0.05, 0.1, 0.2, 0.314):
        run = rollout(sim, PositionCompliance(0.1, rho), duration, seed=0)
        window = held(run, 0.5)
        print(f"| {rho:.3f} | {climb_speed(run, 1.0, t0) * 100:.2f} | {phase_rate(run, t0 + 0.5, t1):.3f} | "
              f"{np.median(run.hold_force_n[window]):.0f} | {np.median(run.hold_torque_nm[window]):.0f} |")
    print("\nServo gain (start 0): a softer servo pushes the hand less, and climbs slower\n")
    print("| kp (N m/rad) | curvature compliance climb (cm/s) | position compliance climb (cm/s) | "
          "held phi rate (rad/s) | hold force median (N) | hold torque median (N m) |")
    print("|---|---|---|---|---|---|")
    for kp in (5.0, 10.0, 20.0):
        robot = SnakeRobotConfig(kp_nm_per_rad=kp)
        free = rollout(climbing_sim(0.10, robot=robot), CurvatureCompliance(0.1, 1.0), 8.0, seed=0)
        run = rollout(hold_sim(0.10, robot=robot), PositionCompliance(0.1, 0.05), duration, seed=0)
        window = held(run, 0.5)
        print(f"| {kp:g} | {climb_speed(free, 2.0) * 100:.2f} | {climb_speed(run, 1.0, t0) * 100:.2f} | "
              f"{phase_rate(run, t0 + 0.5, t1):.3f} | {np.median(run.hold_force_n[window]):.0f} | "
              f"{np.median(run.hold_torque_nm[window]):.0f} |")
    print("\nWhere and how the hand holds (start 0, position compliance rho_phi = 0.05 against open loop)\n")
    print("| held link, grip | controller | held phi rate (rad/s) | height change held (mm) | hold force max (N) | "
          "height start -> end (m) |")
    print("|---|---|---|---|---|---|")
    for link, grip in ((0, "vise"), (8, "vise"), (16, "vise"), (0, "translation"), (8, "translation")):
        variant = hold_sim(0.10, link=link, grip=grip)
        for name, make in (("position", lambda: PositionCompliance(0.1, 0.05)), ("open loop", lambda: OpenLoop(1.0, 0.1))):
            run = rollout(variant, make(), duration, seed=0)
            print(f"| {link}, {grip} | {name} | {phase_rate(run, t0 + 0.5, t1):.3f} | "
                  f"{np.ptp(run.com_height_m[held(run)]) * 1000:.1f} | {run.hold_force_n.max():.0f} | "
                  f"{run.com_height_m[0]:.2f} -> {run.com_height_m[-1]:.2f} |")
    if plt is not None:
        fig6(plt, first, out / "fig6_hold.png", "Held by a vise from 4 to 7 s (grey) (cf. paper Fig. 6)",
             twist=False)


#: ISO/TS 15066:2016, Annex A: the largest quasi-static contact force (N) its body model allows on the hand
#: and fingers, for collaborative robots (as tabulated in the standard's body-region table).
ISO_TS_15066_HAND_N = 140.0
#: What "stopped by hand" is taken to mean here: while held the robot advances under 1 cm and its phase under
#: 0.05 rad/s (the free climb is 0.3-1.0 rad/s), and the module neither slips 1 cm nor turns 0.2 rad in the grip.
STOPPED_CLIMB_M, STOPPED_PHI_RATE, STOPPED_SLIP_M, STOPPED_TWIST_RAD = 0.01, 0.05, 0.01, 0.2


def stopped(run) -> bool:
    window = held(run, 0.5)
    return bool(np.ptp(run.com_height_m[held(run)]) < STOPPED_CLIMB_M
                and abs(phase_rate(run, HOLD_START_S + 0.5, HOLD_START_S + HOLD_DURATION_S)) < STOPPED_PHI_RATE
                and np.abs(run.hold_slip_m[window]).max() < STOPPED_SLIP_M
                and np.abs(run.hold_twist_rad[window]).max() < STOPPED_TWIST_RAD)


def human_hand(out: Path | None, seeds, plt) -> None:
    """Experiment IV-B against a person's hand (snake_gym/hand.py) instead of the vise."""
    t0, t1 = HOLD_START_S, HOLD_START_S + HOLD_DURATION_S
    duration = t1 + 5.0
    hand = HumanHand()
    print(f"\n## IV-B against a person's hand (link 0, {hand.squeeze_n:g} N squeeze, skin friction "
          f"{hand.skin_friction:g}, arm {hand.arm_stiffness_n_per_m:g} N/m) from {t0:.0f} to {t1:.0f} s\n")
    print(f"Stopped: while held the robot climbs under {STOPPED_CLIMB_M * 100:g} cm, its phase moves under "
          f"{STOPPED_PHI_RATE} rad/s, and the module slips under {STOPPED_SLIP_M * 100:g} cm and turns under "
          f"{STOPPED_TWIST_RAD} rad in the grip.  The hand can hold {hand.axial_grip_n():.0f} N along the module "
          f"and {hand.twist_grip_nm(SnakeRobotConfig().module_radius_m):.2f} N m about it.\n")
    print("| controller | start | held phi rate (rad/s) | height change held (mm) | turned in grip (rad) | "
          "slipped in grip (mm) | force felt max / median (N) | torque felt max (N m) | stopped | after release |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    first = {}
    for name, make in HOLD_CONTROLLERS.items():
        for seed in seeds:
            run = rollout(hold_sim(0.10, grip="hand", phi0=start_phase(seed)), make(), duration, seed=seed)
            first.setdefault(name, run)
            window = held(run)
            after = after_release(run, t1)
            print(f"| {name} | {seed} | {phase_rate(run, t0 + 0.5, t1):.3f} | "
                  f"{np.ptp(run.com_height_m[window]) * 1000:.1f} | {np.abs(run.hold_twist_rad[window]).max():.2f} | "
                  f"{np.abs(run.hold_slip_m[window]).max() * 1000:.1f} | {run.hold_force_n[window].max():.0f} / "
                  f"{np.median(run.hold_force_n[held(run, 0.5)]):.0f} | {run.hold_torque_nm[window].max():.1f} | "
                  f"{'yes' if stopped(run) else 'no'} | {after} |")
    print("\nrho_phi and squeeze (start 0, position compliance): what it takes to stop the robot by hand\n")
    print("| squeeze (N) | wrist (N m/rad) | rho_phi (rad) | held phi rate (rad/s) | height change held (mm) | "
          "turned in grip (rad) | force felt max (N) | torque felt max (N m) | arm pushed (mm) | stopped |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    # The default hand; a near-maximal squeeze; and that squeeze with a braced wrist (an assumption, 5x).
    for squeeze, wrist in ((100.0, 10.0), (300.0, 10.0), (300.0, 50.0)):
        for rho in (0.02, 0.05, 0.1, 0.314):
            sim = hold_sim(0.10, grip="hand", hand=HumanHand(squeeze_n=squeeze, wrist_stiffness_nm_per_rad=wrist))
            run = rollout(sim, PositionCompliance(0.1, rho), duration, seed=0)
            window = held(run)
            print(f"| {squeeze:g} | {wrist:g} | {rho:.3f} | {phase_rate(run, t0 + 0.5, t1):.3f} | "
                  f"{np.ptp(run.com_height_m[window]) * 1000:.1f} | {np.abs(run.hold_twist_rad[window]).max():.2f} | "
                  f"{run.hold_force_n[window].max():.0f} | {run.hold_torque_nm[window].max():.1f} | "
                  f"{run.arm_displacement_m[window].max() * 1000:.0f} | {'yes' if stopped(run) else 'no'} |")
    if plt is not None:
        fig6(plt, first, out / "fig6_hold_hand.png",
             f"Held by a person's hand ({hand.squeeze_n:g} N squeeze) from 4 to 7 s (grey)", twist=True)


def fig6(plt, runs: dict, path: Path, title: str, twist: bool) -> None:
    """Height, phase and the force on the hand over time for each controller (paper Fig. 6); with ``twist``
    also how far the module turned in the grip."""
    fig, axes = plt.subplots(3 + twist, 1, figsize=(7, 7 + 2 * twist), sharex=True)
    for (name, run), style in zip(runs.items(), ("b-", "r--", "m-.")):
        axes[0].plot(run.t, run.com_height_m, style, label=name)
        axes[1].plot(run.t, run.alpha_est[:, 0], style, label=name)
        axes[2].plot(run.t, run.hold_force_n, style, label=name)
        if twist:
            axes[3].plot(run.t, run.hold_twist_rad, style, label=name)
    for ax in axes:
        ax.axvspan(HOLD_START_S, HOLD_START_S + HOLD_DURATION_S, color="0.9")
    axes[0].set_ylabel("height (m)")
    axes[0].legend(loc="lower left", fontsize=8)
    axes[0].set_title(title)
    axes[1].set_ylabel("estimated phi (rad)")
    axes[2].set_ylabel("force on the hand (N)")
    if twist:
        axes[3].set_ylabel("turned in the grip (rad)")
    axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)


def checks() -> None:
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
