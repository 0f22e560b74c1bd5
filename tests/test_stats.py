"""The statistics over runs, against cases worked by hand."""

import numpy as np
import pytest

from snake_gym import stats


def test_iqm_cuts_a_quarter_from_each_end():
    assert stats.iqm([[1, 2, 3, 100]]) == 2.5  # cuts 1 and 100
    assert stats.iqm(np.arange(8).reshape(4, 2)) == pytest.approx(np.mean([2, 3, 4, 5]))
    assert stats.iqm([[0, 10, 20, 30, 1000]]) == pytest.approx(20.0)  # int(1.25) = 1 cut each end
    assert stats.mean([[0, 1], [1, 2]]) == 1.0


def test_probability_of_improvement_by_hand():
    x = [[1.0, 0.0], [3.0, 1.0]]  # 2 runs, 2 contexts
    y = [[2.0, 1.0]]
    # context 0: x runs 1, 3 against 2 -> 0 and 1 -> 0.5; context 1: 0, 1 against 1 -> 0 and a tie -> 0.25
    assert stats.probability_of_improvement(x, y) == pytest.approx((0.5 + 0.25) / 2)
    assert stats.probability_of_improvement(y, x) == pytest.approx(1 - (0.5 + 0.25) / 2)
    with pytest.raises(ValueError, match="same contexts"):
        stats.probability_of_improvement(x, [[1.0]])


def test_one_run_has_a_point_interval_and_more_runs_an_honest_one():
    rng = np.random.default_rng(0)
    assert stats.interval([[0.5, 0.7]], stats.mean, rng=rng, n_resamples=50) == (0.6, 0.6, 0.6)
    runs = np.array([[0.0, 1.0], [1.0, 1.0], [0.5, 0.0], [1.0, 0.5]])
    estimate, low, high = stats.interval(runs, stats.mean, rng=rng, n_resamples=500)
    assert low < estimate < high and estimate == pytest.approx(0.625)
    # Stratified: every resample keeps each context's own runs, so a context of constant scores stays put.
    constant = np.column_stack([np.full(6, 0.3), rng.uniform(size=6)])
    for _ in range(20):
        assert np.all(stats._resample(constant, rng)[:, 0] == 0.3)


def test_the_bootstrap_draws_only_from_the_generator_it_is_given():
    runs = np.random.default_rng(1).uniform(size=(5, 3))
    np.random.seed(0)
    a = stats.interval(runs, rng=np.random.default_rng(7), n_resamples=100)
    np.random.seed(1)  # the global generator changed: nothing changes
    b = stats.interval(runs, rng=np.random.default_rng(7), n_resamples=100)
    assert a == b
    assert stats.interval(runs, rng=np.random.default_rng(8), n_resamples=100) != a


def test_performance_profile_counts_scores_above_each_threshold():
    runs = [[0.0, 0.5], [1.0, 0.25]]
    assert stats.performance_profile(runs, [-0.1, 0.0, 0.3, 1.0]).tolist() == [1.0, 0.75, 0.5, 0.0]
    profile, low, high = stats.profile_band(runs, [0.3], rng=np.random.default_rng(0), n_resamples=200)
    assert low[0] <= profile[0] <= high[0]


def test_normalised_maps_worst_to_zero_and_best_to_one():
    out = stats.normalised([[10.0, -5.0], [30.0, 5.0]], worst=[10.0, -5.0], best=[30.0, 15.0])
    assert out.tolist() == [[0.0, 0.0], [1.0, 0.5]]
    with pytest.raises(ValueError, match="coincide"):
        stats.normalised([[1.0]], worst=[1.0], best=[1.0])


def test_the_nested_interval_covers_runs_and_their_episodes():
    rng = np.random.default_rng(0)
    # One run: the interval of its episodes (a point only when every episode agrees).
    estimate, low, high = stats.nested_interval([[0, 1, 1, 1]], rng=rng, n_resamples=500)
    assert estimate == 0.75 and low < 0.75 < high
    assert stats.nested_interval([[1, 1, 1]], rng=rng, n_resamples=50) == (1.0, 1.0, 1.0)
    # Runs that disagree but are each constant: the spread is the runs' alone; the estimate the runs' mean
    # (not the pooled episodes': a run of 2 episodes counts as much as one of 8).
    estimate, low, high = stats.nested_interval([[0, 0], [1] * 8], rng=rng, n_resamples=500)
    assert estimate == 0.5 and low == 0.0 and high == 1.0
    with pytest.raises(ValueError):
        stats.nested_interval([[]], rng=rng)
    with pytest.raises(ValueError):
        stats.nested_interval([[0.5, np.nan]], rng=rng)
