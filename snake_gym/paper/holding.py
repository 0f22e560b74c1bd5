"""Experiment IV-B: position compliance held by a vise, and by a person's hand, against open loop and
curvature compliance (``fig6_hold.png``, ``fig6_hold_hand.png``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from snake_gym.atomic_files import save_figure
from snake_gym.controllers import CurvatureCompliance, OpenLoop, PositionCompliance
from snake_gym.experiments import (
    HOLD_DURATION_S,
    HOLD_START_S,
    climb_speed,
    climbing_sim,
    hold_sim,
    phase_rate,
    rollout,
)
from snake_gym.hand import HumanHand
from snake_gym.paper import (
    STOPPED_CLIMB_M,
    STOPPED_PHI_RATE,
    STOPPED_SLIP_M,
    STOPPED_TWIST_RAD,
    after_release,
    held,
    start_phase,
    stopped,
)
from snake_gym.robot import SnakeRobotConfig

#: The controllers held in experiment IV-B, against the vise and the hand.
HOLD_CONTROLLERS = {
    "position, rho_phi = 0.05": lambda: PositionCompliance(0.1, 0.05),
    "open loop": lambda: OpenLoop(1.0, 0.1),
    "curvature, open-loop phi": lambda: CurvatureCompliance(0.1, 1.0),
}


def hold(out: Path | None, seeds, plt) -> None:
    """IV-B against the vise: the controllers, a sweep of rho_phi, the servo gain, where and how it holds; and
    ``fig6_hold.png`` in ``out`` (with ``plt``)."""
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



__all__ = ["HOLD_CONTROLLERS", "fig6", "hold", "human_hand"]
