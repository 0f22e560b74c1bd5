"""snake_gym.evaluation: the one episode loop and its record."""

import math

import numpy as np

import gymnasium as gym
import pytest

from baselines import FixedOffsets, PositionCompliance
from snake_gym.evaluation import mean_record, run_episode


def test_an_episode_record_adds_up():
    policy = PositionCompliance()
    env = gym.make("SnakeGym/PoleClimb-v2", **policy.env_kwargs, episode_duration=2.0)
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
    env = gym.make("SnakeGym/PoleClimb-v2", **fall.env_kwargs)
    rec = run_episode(env, fall, seed=0)
    assert rec.fell and not rec.success and rec.climbed_m < 0 and math.isnan(rec.motor_energy_per_metre)
    gentle = PositionCompliance()
    held = run_episode(gym.make("SnakeGym/PoleHeld-v2", **gentle.env_kwargs), gentle, seed=0)
    assert held.success and held.peak_hold_force_n > 0 and held.peak_grip_twist_rad > 0.1
    assert held.time_to_success_s > 7.0  # decided after the release (the hold starts at 3-5 s for 3 s)
    assert held.climbed_after_release_m > 0.015 and math.isnan(rec.climbed_after_release_m)  # success: 2 cm
    summary = mean_record([rec, held])
    assert summary["episodes"] == 2 and summary["fell"] == 1 and summary["success"] == 1
    assert summary["climbed_m"] == pytest.approx((rec.climbed_m + held.climbed_m) / 2)


# ---------------------------------------------------------------------------------------------- evaluate
from baselines import PAPER_BASELINES, best_fixed_offsets  # noqa: E402
from snake_gym.evaluation import (  # noqa: E402
    EVALUATION_SEED_START,
    TUNING_SEED_START,
    Task,
    confidence_interval,
    evaluate,
    evaluation_seeds,
    iqm,
    make_env,
    summarize,
)

SHORT_TASKS = [Task("climb", "SnakeGym/PoleClimb-v2", {"episode_duration": 1.0}),
               Task("held", "SnakeGym/PoleHeld-v2", {"episode_duration": 1.5, "hold_start": 0.3,
                                                     "hold_duration": 0.5})]


def test_evaluation_seeds_are_disjoint_from_tuning_and_training_seeds():
    import baselines

    seeds = evaluation_seeds(50)
    assert seeds[0] == EVALUATION_SEED_START and len(set(seeds)) == 50
    assert not set(seeds) & set(baselines.tuned_fixed_offsets()["seeds"])
    assert min(seeds) > TUNING_SEED_START and all(s >= 1000 for s in baselines.tuned_fixed_offsets()["seeds"])
    with pytest.raises(ValueError):
        evaluation_seeds(0)


def test_evaluate_gives_the_same_records_in_one_process_and_in_two():
    policies = {"IV-B": PositionCompliance(), "open": FixedOffsets(0.1, 0.05, phase_reference="command")}
    seeds = evaluation_seeds(2)
    one = evaluate(policies, SHORT_TASKS, seeds, n_workers=1, trace_seeds=seeds[:1])
    two = evaluate(policies, SHORT_TASKS, seeds, n_workers=2)
    assert [(r.policy, r.task, r.record.seed) for r in one] == [
        (p, t.name, s) for p in policies for t in SHORT_TASKS for s in seeds]
    assert [r.record for r in one] == [r.record for r in two]
    # the records differ between policies and seeds (so the comparison above means something)
    assert one[0].record != one[1].record and one[0].record != one[4].record
    traced = one[0].record.trace
    assert traced["alpha_est"].shape == (one[0].record.steps + 1, 3) and traced["time"][-1] == pytest.approx(1.0)
    assert one[1].record.trace is None and two[0].record.trace is None


def test_evaluate_on_threads_gives_the_records_of_one_thread():
    policies = {"IV-B": PositionCompliance(), "open": FixedOffsets(0.1, 0.05, phase_reference="command")}
    seeds = evaluation_seeds(3)
    one = evaluate(policies, SHORT_TASKS, seeds, trace_seeds=seeds[:1])
    done = []
    threads = evaluate(policies, SHORT_TASKS, seeds, n_threads=3, trace_seeds=seeds[:1], progress=done.append)
    assert [(r.policy, r.task, r.record) for r in threads] == [(r.policy, r.task, r.record) for r in one]
    for a, b in zip(one, threads):
        assert (a.record.trace is None) == (b.record.trace is None)
        if a.record.trace is not None:
            assert all(np.array_equal(a.record.trace[k], b.record.trace[k]) for k in a.record.trace)
    assert done == list(range(1, len(one) + 1))
    with pytest.raises(ValueError, match="not both"):
        evaluate(policies, SHORT_TASKS, seeds, n_workers=2, n_threads=2)
    with pytest.raises(ValueError, match="n_threads"):
        evaluate(policies, SHORT_TASKS, seeds, n_threads=0)


def test_the_episodes_run_on_one_torch_thread_each_and_the_caller_s_setting_comes_back(monkeypatch):
    """A learned policy acts on one observation a step: torch's intra-op threads only wait for each other
    (RecurrentPPO's step ran 10x slower on 2 threads beside a training), so every way of running episodes
    gives torch one thread, and the caller's setting is restored after."""
    import torch

    seen = []

    class Watching(FixedOffsets):
        def predict(self, observation, state=None, episode_start=None, deterministic=False):
            seen.append(torch.get_num_threads())
            return super().predict(observation, state, episode_start, deterministic)

    def lazily(task_id):  # a factory that loads torch only when the cell's policy is made, as a model's does
        import sys

        sys.modules["torch"] = torch
        return Watching(0.1, 0.05, phase_reference="command")

    before = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        for n_threads in (1, 2):
            for policy in (Watching(0.1, 0.05, phase_reference="command"), lazily):
                seen.clear()
                with monkeypatch.context() as m:
                    if policy is lazily:
                        m.delitem(__import__("sys").modules, "torch")  # not loaded when evaluate starts
                    evaluate({"w": policy}, SHORT_TASKS[:1], evaluation_seeds(2), n_threads=n_threads)
                assert seen and set(seen) == {1}, (n_threads, policy)
                assert torch.get_num_threads() == 2
    finally:
        torch.set_num_threads(before)


def test_a_policy_factory_picks_per_task_and_conflicting_arguments_are_refused():
    results = evaluate({"best": best_fixed_offsets}, SHORT_TASKS[:1], [EVALUATION_SEED_START])
    direct = run_episode(make_env(SHORT_TASKS[0], best_fixed_offsets("SnakeGym/PoleClimb-v2")),
                         best_fixed_offsets("SnakeGym/PoleClimb-v2"), EVALUATION_SEED_START)
    assert results[0].record == direct
    clash = Task("climb", "SnakeGym/PoleClimb-v2", {"phase_reference": "command"})
    with pytest.raises(ValueError, match="phase_reference"):
        make_env(clash, PositionCompliance())
    with pytest.raises(ValueError, match="predict"):
        evaluate({"bad": 3}, SHORT_TASKS[:1], [1])
    with pytest.raises(ValueError, match="repeat"):
        evaluate({"IV-B": PositionCompliance()}, SHORT_TASKS[:1], [1, 1])


def test_confidence_intervals_come_from_the_bootstrap_and_cover_the_statistic():
    rng = np.random.default_rng(1)
    x = rng.normal(2.0, 1.0, 40)
    mean, low, high = confidence_interval(x)
    assert low < mean < high and mean == pytest.approx(x.mean())
    # about 2 standard errors each side for a mean of 40 normal draws
    assert (high - low) / 2 == pytest.approx(1.96 * x.std(ddof=1) / np.sqrt(40), rel=0.25)
    assert confidence_interval(x, seed=0) == confidence_interval(x, seed=0)
    assert confidence_interval([3.0, 3.0]) == (3.0, 3.0, 3.0)
    assert all(math.isnan(v) for v in confidence_interval([math.nan]))
    heavy = np.concatenate([np.zeros(30), [1000.0] * 2])
    assert iqm(heavy) == 0.0 and heavy.mean() > 50


def test_summaries_count_finite_values_and_rates():
    policy = PositionCompliance()
    results = evaluate({"IV-B": policy}, SHORT_TASKS[:1], evaluation_seeds(3))
    summary = summarize([r.record for r in results])
    assert summary["episodes"] == 3 and summary["success"]["mean"] == 0.0  # 1 s: not yet 15 cm
    assert summary["time to success"]["n"] == 0 and math.isnan(summary["time to success"]["mean"])
    assert summary["return"]["low"] <= summary["return"]["mean"] <= summary["return"]["high"]
    assert summary["climbed"]["mean"] == pytest.approx(np.mean([r.record.climbed_m for r in results]))
    assert "iqm" in summary["return"]


@pytest.mark.parametrize("name", list(PAPER_BASELINES))
def test_every_paper_baseline_runs_through_run_episode_and_evaluate(name):
    policy = PAPER_BASELINES[name]()
    results = evaluate({name: policy}, SHORT_TASKS, evaluation_seeds(1))
    assert len(results) == 2 and all(r.record.steps > 0 for r in results)


def test_an_error_in_a_worker_reaches_the_caller():
    bad = Task("bad", "SnakeGym/PoleClimb-v2", {"friction": -1.0})
    with pytest.raises(ValueError, match="friction"):
        evaluate({"IV-B": PositionCompliance()}, [bad], evaluation_seeds(3), n_workers=2)


def test_the_motor_energy_and_saturation_are_measured_not_read_off_the_reward():
    """With the energy and torque terms weighted 0 the record still has the motor energy and the saturation
    (they were once the reward's terms over their weights: NaN at weight 0), and they do not depend on the
    weights."""
    policy = PositionCompliance()
    kwargs = {**policy.env_kwargs, "episode_duration": 1.0}
    plain = run_episode(gym.make("SnakeGym/PoleClimb-v2", **kwargs), policy, seed=0)
    unweighted = run_episode(gym.make("SnakeGym/PoleClimb-v2", **kwargs, energy_cost_weight=0.0,
                                      torque_cost_weight=0.0), policy, seed=0)
    assert unweighted.motor_energy_n2m2s > 0 and unweighted.motor_energy_n2m2s == plain.motor_energy_n2m2s
    assert unweighted.saturated_s == plain.saturated_s and math.isfinite(unweighted.saturated_s)
    assert unweighted.reward_terms["reward_energy"] == 0.0 and plain.reward_terms["reward_energy"] < 0.0
    # and they are what the terms weigh: the energy term is -weight * energy
    weight = gym.make("SnakeGym/PoleClimb-v2").unwrapped.reward_weights.energy_cost_weight
    assert plain.reward_terms["reward_energy"] == pytest.approx(-weight * plain.motor_energy_n2m2s, rel=1e-12)
