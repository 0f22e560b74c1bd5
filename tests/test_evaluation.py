"""snake_gym.evaluation: the one episode loop and its record."""

import math

import gymnasium as gym
import pytest

from baselines import FixedOffsets, PositionCompliance
from snake_gym.evaluation import mean_record, run_episode


def test_an_episode_record_adds_up():
    policy = PositionCompliance()
    env = gym.make("SnakeGym/PoleClimb-v0", **policy.env_kwargs, episode_duration=2.0)
    rec = run_episode(env, policy, seed=3)
    assert rec.steps == 40 and rec.duration_s == pytest.approx(2.0) and not rec.fell
    assert rec.episode_return == pytest.approx(sum(rec.reward_terms.values()))
    assert rec.climbed_m > 0 and rec.climb_speed_m_s == pytest.approx(rec.climbed_m / 2.0)
    assert rec.motor_energy_n2m2s > 0 and rec.motor_energy_per_metre == pytest.approx(
        rec.motor_energy_n2m2s / rec.climbed_m)
    assert 0 < rec.peak_motor_torque_nm <= 7.0 + 7.0  # servo peak plus back-EMF at most
    assert rec.peak_hold_force_n == 0 and math.isnan(rec.time_to_success_s)  # 2 s: not yet 15 cm up
    assert run_episode(env, policy, seed=3) == rec  # the same seed, the same episode


def test_a_fall_and_a_hold_are_recorded():
    fall = FixedOffsets(0.0, 0.0)
    env = gym.make("SnakeGym/PoleClimb-v0", **fall.env_kwargs)
    rec = run_episode(env, fall, seed=0)
    assert rec.fell and not rec.success and rec.climbed_m < 0 and math.isnan(rec.motor_energy_per_metre)
    gentle = PositionCompliance()
    held = run_episode(gym.make("SnakeGym/PoleHeld-v0", **gentle.env_kwargs), gentle, seed=0)
    assert held.success and held.peak_hold_force_n > 0 and held.peak_grip_twist_rad > 0.1
    assert held.time_to_success_s > 7.0  # decided after the release (the hold starts at 3-5 s for 3 s)
    summary = mean_record([rec, held])
    assert summary["episodes"] == 2 and summary["fell"] == 1 and summary["success"] == 1
    assert summary["climbed_m"] == pytest.approx((rec.climbed_m + held.climbed_m) / 2)
