"""Closed-loop rollouts of a gait-space controller on the simulated robot, and the paper's experiment set-ups.

:func:`rollout` runs the loop the paper's robot runs at 20 Hz (measured joint angles -> :class:`GaitEKF` ->
controller's offsets -> commanded gait -> servos; :mod:`snake_gym.control_loop`, the environments' loop too)
and records what a figure or a test needs.  :func:`climb_speed`
and friends turn a record into the numbers the docs report.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from snake_gym.control_loop import GaitControlLoop
from snake_gym.estimation.ekf import GaitEKF
from snake_gym.estimation.fit import fit_gait
from snake_gym.hand import HumanHand
from snake_gym.pole import PipeProfile, PoleProfile
from snake_gym.setups import (  # noqa: F401  (re-exported for the experiment scripts)
    HOLD_DURATION_S,
    HOLD_START_S,
    PAPER_POLE_DIAMETERS_M,
    TAPER_LENGTH_M,
    TRANSITION_NU,
    TRANSITION_START_HEIGHT_M,
    TRANSITION_STEP_M,
)
from snake_gym.sim import HoldConfig, SimConfig, SnakePoleSim


@dataclass(frozen=True)
class Rollout:
    """A recorded closed-loop run; arrays are per control step (``K`` of them).

    Attributes:
        t: time (s), ``(K,)``.
        com_height_m: ``(K,)``.
        alpha_est: EKF estimate ``(K, 3)``; alpha_cmd: commanded gait ``(K, 3)``.
        alpha_fit: gait fitted to the *true* joint angles ``(K, 3)`` (NaN where not computed).
        nis: ``(K,)``.
        hold_force_n, hold_torque_nm, contact_normal_force_n, mechanical_energy_j: ``(K,)``.
        max_abs_torque_nm: largest motor torque of any joint, ``(K,)``.
        max_penetration_m: ``(K,)``.
        hold_displacement_m: how far the held point moved from where the hand closed, ``(K,)``.
        hold_slip_m, hold_twist_rad, arm_displacement_m: slip of the module in a ``"hand"`` grip along and about
            its axis, and how far the person's palm was pushed, ``(K,)`` (0 for a vise).
        fell: the robot has fallen by then (the environments' definition,
            :data:`~snake_gym.control_loop.LOST_GRIP_S`), ``(K,)`` bool.
        failed: the physics diverged or the filter failed, and the run stopped there (NaN after it).
        wall_s: wall-clock time the rollout took (s).
    """

    t: np.ndarray
    com_height_m: np.ndarray
    alpha_est: np.ndarray
    alpha_cmd: np.ndarray
    alpha_fit: np.ndarray
    nis: np.ndarray
    hold_force_n: np.ndarray
    contact_normal_force_n: np.ndarray
    mechanical_energy_j: np.ndarray
    max_abs_torque_nm: np.ndarray
    max_penetration_m: np.ndarray
    hold_displacement_m: np.ndarray
    hold_torque_nm: np.ndarray
    hold_slip_m: np.ndarray
    hold_twist_rad: np.ndarray
    arm_displacement_m: np.ndarray
    fell: np.ndarray
    failed: bool
    wall_s: float


def rollout(sim: SnakePoleSim, controller, duration_s: float, *, ekf: GaitEKF | None = None,
            seed: int | None = None, fit_every: int = 0) -> Rollout:
    """Reset ``sim`` and run ``controller`` on the EKF's estimate for ``duration_s`` seconds.

    The loop is :class:`~snake_gym.control_loop.GaitControlLoop`, the environments' own: the filter (by default
    from the simulator's encoder noise) starts at the placement gait with zero rates, and the controller's
    offsets go through the one command law.  The run goes on after a fall (``fell`` marks it) and stops early,
    leaving NaN, if the physics diverges or the filter fails (``failed``).  ``fit_every = k > 0`` also fits the
    gait to the true joint angles every ``k`` steps (for scoring the estimator; it costs about 1.2 ms a fit,
    ``probes/bench_ekf.py``).
    """
    wall0 = time.perf_counter()
    dt = sim.config.control_dt_s
    loop = GaitControlLoop(sim, phase_reference=controller.phase_reference,
                           amplitude_reference=controller.amplitude_reference, ekf=ekf)
    est = loop.reset(seed=seed)
    n = int(round(duration_s / dt))
    rec = {name: np.full(n, np.nan) for name in _SCALAR_SERIES}
    rec.update({name: np.full((n, 3), np.nan) for name in ("alpha_est", "alpha_cmd", "alpha_fit")})
    rec["fell"] = np.zeros(n, dtype=bool)
    failed = False
    for k in range(n):
        step = loop.step(*controller.offsets(est, dt))
        if step.failed:
            failed = True
            break
        est, truth = step.estimate, step.truth
        for name in _TRUTH_SERIES:
            rec[name][k] = getattr(truth, name)
        rec["t"][k], rec["com_height_m"][k], rec["nis"][k] = truth.time_s, truth.com_height_m, est.nis
        rec["max_abs_torque_nm"][k] = np.abs(truth.joint_torque_nm).max()
        rec["mechanical_energy_j"][k] = truth.mechanical_energy_j
        rec["alpha_est"][k], rec["alpha_cmd"][k] = est.alpha, step.alpha_cmd
        rec["fell"][k] = step.fell or (k > 0 and rec["fell"][k - 1])
        if fit_every and k % fit_every == 0:
            rec["alpha_fit"][k] = fit_gait(sim.gait, truth.joint_angles_rad).alpha
    return Rollout(**rec, failed=failed, wall_s=time.perf_counter() - wall0)


#: SimTruth fields a Rollout records as they are.
_TRUTH_SERIES = ("hold_force_n", "hold_torque_nm", "hold_displacement_m", "contact_normal_force_n",
                 "max_penetration_m", "hold_slip_m", "hold_twist_rad", "arm_displacement_m")
_SCALAR_SERIES = ("t", "com_height_m", "nis", "max_abs_torque_nm", "mechanical_energy_j") + _TRUTH_SERIES


def _slope(t: np.ndarray, y: np.ndarray, t_from: float, t_to: float) -> float:
    window = (t >= t_from) & (t <= t_to)
    if window.sum() < 2:
        raise ValueError(f"fewer than two samples between {t_from} and {t_to} s")
    return float(np.polyfit(t[window], y[window], 1)[0])


def fell_at(run: Rollout) -> float:
    """Time (s) the robot fell (:attr:`Rollout.fell`), NaN if it did not."""
    return float(run.t[np.argmax(run.fell)]) if run.fell.any() else float("nan")


def climb_speed(run: Rollout, t_from: float = 0.0, t_to: float = np.inf) -> float:
    """Least-squares slope of the centre-of-mass height (m/s) between two times."""
    return _slope(run.t, run.com_height_m, t_from, t_to)


# ---------------------------------------------------------------------------------------------- the paper's set
# The set-ups' numbers live in snake_gym.setups (the environments build the same ones); imported here so that
# the experiments' users find them beside the builders below.


def climbing_sim(pole_diameter_m: float, seed: int = 0, **config) -> SnakePoleSim:
    """The default robot on a constant pole; ``config`` overrides :class:`~snake_gym.sim.SimConfig` fields."""
    return SnakePoleSim(SimConfig(pole=PoleProfile.constant(pole_diameter_m), **config), seed=seed)


def transition_sim(diameter_below_m: float = 0.10, diameter_above_m: float = 0.05, profile: str = "step",
                   seed: int = 0, **config) -> SnakePoleSim:
    """The default robot below a change of diameter starting at :data:`TRANSITION_STEP_M`, placed with
    :data:`TRANSITION_NU`: a ``"step"`` (2 cm shoulder) or a ``"taper"`` over :data:`TAPER_LENGTH_M`."""
    config.setdefault("nu", TRANSITION_NU)
    config.setdefault("start_height_m", TRANSITION_START_HEIGHT_M)
    if profile == "step":
        pole = PoleProfile.step(diameter_below_m, diameter_above_m, TRANSITION_STEP_M)
    elif profile == "taper":
        pole = PoleProfile.taper(diameter_below_m, diameter_above_m, TRANSITION_STEP_M,
                                 TRANSITION_STEP_M + TAPER_LENGTH_M)
    else:
        raise ValueError(f"profile must be 'step' or 'taper', got {profile!r}")
    return SnakePoleSim(SimConfig(pole=pole, **config), seed=seed)


def hold_sim(pole_diameter_m: float = 0.10, seed: int = 0, link: int = 0, grip: str = "vise",
             hand: HumanHand | None = None, **config) -> SnakePoleSim:
    """The default robot on a constant pole, held (by default at link 0, by the vise) from
    :data:`HOLD_START_S` for :data:`HOLD_DURATION_S`; ``grip="hand"`` holds it with ``hand`` (default
    :class:`~snake_gym.hand.HumanHand`)."""
    hold = HoldConfig(link=link, grip=grip, start_s=HOLD_START_S, duration_s=HOLD_DURATION_S,
                      hand=hand if hand is not None else HumanHand())
    return SnakePoleSim(SimConfig(pole=PoleProfile.constant(pole_diameter_m), hold=hold, **config), seed=seed)


def pipe_sim(inner_diameter_m: float, seed: int = 0, *, change_to_m: float | None = None, profile: str = "step",
             **config) -> SnakePoleSim:
    """The default robot inside a pipe of ``inner_diameter_m``, 4 m tall; with ``change_to_m``, a change of bore to
    that diameter starting at :data:`TRANSITION_STEP_M` (a ``"step"`` or a ``"taper"`` over
    :data:`TAPER_LENGTH_M`), the robot starting below it at ``nu`` 0.20 (the pipe tasks' ``PIPE_TRANSITION_NU``)
    unless ``config`` says otherwise."""
    if change_to_m is None:
        pipe = PipeProfile.constant(inner_diameter_m, 4.0)
    else:
        config.setdefault("nu", 0.20)
        config.setdefault("start_height_m", TRANSITION_START_HEIGHT_M)
        if profile == "step":
            pipe = PipeProfile.step(inner_diameter_m, change_to_m, TRANSITION_STEP_M, height_m=4.0)
        elif profile == "taper":
            pipe = PipeProfile.taper(inner_diameter_m, change_to_m, TRANSITION_STEP_M,
                                     TRANSITION_STEP_M + TAPER_LENGTH_M, height_m=4.0)
        else:
            raise ValueError(f"profile must be 'step' or 'taper', got {profile!r}")
    return SnakePoleSim(SimConfig(pole=pipe, **config), seed=seed)


def phase_rate(run: Rollout, t_from: float, t_to: float = np.inf) -> float:
    """Least-squares slope of the estimated temporal position (rad/s) between two times."""
    return _slope(run.t, run.alpha_est[:, 0], t_from, t_to)
