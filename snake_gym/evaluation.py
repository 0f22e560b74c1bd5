"""Running a policy on a task: one episode loop for every script and test, and what an episode is scored by.

:func:`run_episode` resets an environment with a seed, asks the policy for actions with stable-baselines3's
``predict(observation, deterministic=True)`` (a learned model and a :mod:`baselines` policy alike) until the
episode ends, and returns an :class:`EpisodeRecord`.  Every figure in the record comes from the environment's
``info`` (simulator truth and the reward's terms), in SI units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from snake_gym.envs.reward import REWARD_TERMS


@dataclass(frozen=True)
class EpisodeRecord:
    """One episode (SI units).

    Attributes:
        seed: the reset seed.
        episode_return: sum of the rewards.
        steps: control steps taken.
        duration_s: simulated time at the end.
        success: ``info["is_success"]`` at the end; fell: the episode ended in a fall.
        climbed_m: net rise of the centre of mass; climb_speed_m_s: ``climbed_m / duration_s``.
        time_to_success_s: first time ``is_success`` was set (NaN if never).
        motor_energy_n2m2s: sum over the episode of the squared motor torques times the step (the reward's
            copper-loss proxy, N^2 m^2 s); per_metre: that over ``climbed_m`` (NaN unless it climbed).
        peak_motor_torque_nm: largest motor torque of any joint.
        saturated_s: time-integral of the fraction of servos saturated (s; the torque term's measure).
        peak_hold_force_n, peak_hold_torque_nm: the largest force and torque the hand supplied (0 unheld).
        peak_grip_slip_m, peak_grip_twist_rad: the largest slip along and turn about the module's axis in a
            person's grip.
        reward_terms: each reward term summed over the episode.
    """

    seed: int
    episode_return: float
    steps: int
    duration_s: float
    success: bool
    fell: bool
    climbed_m: float
    climb_speed_m_s: float
    time_to_success_s: float
    motor_energy_n2m2s: float
    motor_energy_per_metre: float
    peak_motor_torque_nm: float
    saturated_s: float
    peak_hold_force_n: float
    peak_hold_torque_nm: float
    peak_grip_slip_m: float
    peak_grip_twist_rad: float
    reward_terms: dict


def run_episode(env, policy, seed: int, options: dict | None = None, max_steps: int = 1_000_000) -> EpisodeRecord:
    """Run ``policy`` on ``env`` (a Gymnasium env of the snake_gym interface) for one episode from ``seed``.

    Raises:
        ValueError: ``max_steps`` reached before the episode ended (a runaway loop, not a result).
    """
    obs, _ = env.reset(seed=seed, options=options)
    weights = env.unwrapped.reward_weights
    ret, steps, first_success = 0.0, 0, math.nan
    terms = dict.fromkeys(REWARD_TERMS, 0.0)
    peak_torque = peak_force = peak_hold_torque = peak_slip = peak_twist = 0.0
    while True:
        action, _ = policy.predict(obs, deterministic=True)
        obs, reward, terminated, truncated, info = env.step(action)
        ret += reward
        steps += 1
        for name in REWARD_TERMS:
            terms[name] += info[name]
        peak_torque = max(peak_torque, info["max_motor_torque"])
        peak_force = max(peak_force, info["holding_force"])
        peak_hold_torque = max(peak_hold_torque, info["holding_torque"])
        peak_slip = max(peak_slip, abs(info["hold_slip"]))
        peak_twist = max(peak_twist, abs(info["hold_twist"]))
        if info["is_success"] and math.isnan(first_success):
            first_success = info["time"]
        if terminated or truncated:
            break
        if steps >= max_steps:
            raise ValueError(f"the episode did not end within max_steps = {max_steps}")
    energy = -terms["reward_energy"] / weights.energy_cost_weight if weights.energy_cost_weight else math.nan
    saturated = -terms["reward_torque"] / weights.torque_cost_weight if weights.torque_cost_weight else math.nan
    climbed, duration = float(info["climb_height"]), float(info["time"])
    return EpisodeRecord(
        seed=int(seed), episode_return=float(ret), steps=steps, duration_s=duration,
        success=bool(info["is_success"]), fell=bool(info["fell"]), climbed_m=climbed,
        climb_speed_m_s=climbed / duration if duration > 0 else math.nan, time_to_success_s=first_success,
        motor_energy_n2m2s=energy, motor_energy_per_metre=energy / climbed if climbed > 0 else math.nan,
        peak_motor_torque_nm=float(peak_torque), saturated_s=saturated, peak_hold_force_n=float(peak_force),
        peak_hold_torque_nm=float(peak_hold_torque), peak_grip_slip_m=float(peak_slip),
        peak_grip_twist_rad=float(peak_twist), reward_terms={k: float(v) for k, v in terms.items()},
    )


def mean_record(records) -> dict:
    """Means of the numeric fields over ``records`` (NaN-aware), and the counts of successes and falls."""
    out = {}
    for name in EpisodeRecord.__dataclass_fields__:
        values = [getattr(r, name) for r in records]
        if name == "reward_terms":
            out[name] = {k: float(np.mean([v[k] for v in values])) for k in values[0]}
        elif name in ("success", "fell"):
            out[name] = int(sum(values))
        elif name != "seed":
            finite = [v for v in values if not math.isnan(v)]
            out[name] = float(np.mean(finite)) if finite else math.nan
    out["episodes"] = len(records)
    return out
