"""The paper's experiments on the simulated robot, as printed tables and plots like the paper's
(``scripts/paper_experiments.py`` runs them; :mod:`snake_gym.experiments` holds the rollouts and set-ups).

* :mod:`snake_gym.paper.climbing`: experiment IV-A (curvature compliance on constant poles, through changes of
  diameter), inside pipes, and the checks (the filter against the fitted gait, the physics step);
* :mod:`snake_gym.paper.holding`: experiment IV-B (position compliance held by a vise and by a person's hand).

This module holds what both use: where start ``k`` is placed, how a spread is printed, and what the hold did.
Every number the tables print is measured in that run.
"""

from __future__ import annotations

import numpy as np

from snake_gym.experiments import (
    HOLD_DURATION_S,
    HOLD_START_S,
    climb_speed,
    fell_at,
    phase_rate,
)
from snake_gym.kinematics import helix_for_pole
from snake_gym.robot import SnakeRobotConfig


def reachable(diameter: float, nu: float, robot: SnakeRobotConfig) -> float | None:
    """The amplitude (rad) that wraps a pole of ``diameter`` (m) at ``nu`` (rad/joint), or None where none does."""
    try:
        return helix_for_pole(diameter, robot.module_length_m, robot.module_radius_m, nu=nu).amplitude
    except ValueError:
        return None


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
    """A value, or the mean [min, max] of several, with ``digits`` decimals."""
    values = np.asarray(values, dtype=float)
    if values.size == 1:
        return f"{values[0]:.{digits}f}"
    return f"{values.mean():.{digits}f} [{values.min():.{digits}f}, {values.max():.{digits}f}]"


#: What "stopped by hand" is taken to mean here: while held the robot advances under 1 cm and its phase under
#: 0.05 rad/s (the free climb is 0.3-1.0 rad/s), and the module neither slips 1 cm nor turns 0.2 rad in the grip.
STOPPED_CLIMB_M, STOPPED_PHI_RATE, STOPPED_SLIP_M, STOPPED_TWIST_RAD = 0.01, 0.05, 0.01, 0.2


def stopped(run) -> bool:
    """Whether the hand stopped the robot while it held (the thresholds above)."""
    window = held(run, 0.5)
    return bool(np.ptp(run.com_height_m[held(run)]) < STOPPED_CLIMB_M
                and abs(phase_rate(run, HOLD_START_S + 0.5, HOLD_START_S + HOLD_DURATION_S)) < STOPPED_PHI_RATE
                and np.abs(run.hold_slip_m[window]).max() < STOPPED_SLIP_M
                and np.abs(run.hold_twist_rad[window]).max() < STOPPED_TWIST_RAD)


__all__ = ["STOPPED_CLIMB_M", "STOPPED_PHI_RATE", "STOPPED_SLIP_M", "STOPPED_TWIST_RAD", "after_release", "fmt", "held",
           "reachable", "start_phase", "stopped"]
