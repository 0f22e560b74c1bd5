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


# The paired figures: two policies on the same seeds.

def outcomes(a: int, b: int, c: int, d: int) -> tuple[np.ndarray, np.ndarray]:
    """Paired outcomes of the 2x2 table: ``a`` seeds both succeed, ``b`` x only, ``c`` y only, ``d`` neither."""
    x = np.array([1] * a + [1] * b + [0] * c + [0] * d)
    y = np.array([1] * a + [0] * b + [1] * c + [0] * d)
    return x, y


def test_mcnemar_counts_the_discordant_seeds_and_tests_them_exactly():
    result = stats.mcnemar_exact([1, 1, 1, 1, 0, 0], [0, 0, 1, 1, 1, 0])
    assert (result.b, result.c) == (2, 1) and result.pvalue == 1.0  # 2 P(B <= 1 | 3) = 2 * 4 / 8, capped
    x, y = outcomes(10, 6, 1, 3)
    assert stats.mcnemar_exact(x, y) == (6, 1, pytest.approx(2 * (1 + 7) / 2 ** 7))  # 0.125
    assert stats.mcnemar_exact(np.ones(5, bool), np.zeros(5, bool)).pvalue == pytest.approx(2 / 2 ** 5)
    assert stats.mcnemar_exact([1, 0, 1], [1, 0, 1]) == (0, 0, 1.0)  # no discordant seed


def test_mcnemar_is_scipys_exact_binomial_test_of_the_discordant_seeds():
    scipy_stats = pytest.importorskip("scipy.stats")
    rng = np.random.default_rng(3)
    for _ in range(150):
        n = int(rng.integers(1, 80))
        x, y = rng.uniform(size=n) < rng.uniform(), rng.uniform(size=n) < rng.uniform()
        result = stats.mcnemar_exact(x, y)
        assert result.b == np.sum(x & ~y) and result.c == np.sum(~x & y)
        expected = 1.0 if result.b + result.c == 0 else scipy_stats.binomtest(
            result.b, result.b + result.c, 0.5).pvalue
        assert result.pvalue == pytest.approx(expected, rel=1e-9, abs=1e-15)


@pytest.mark.parametrize("x, y, match", [
    ([1, 0, 2], [1, 0, 1], "binary"),
    ([1, 0, 0.5], [1, 0, 1], "binary"),
    ([1, 0, np.nan], [1, 0, 1], "binary"),
    (["a", "b"], [1, 0], "binary"),
    ([1, 0, 1], [1, 0], "same seeds"),
    ([[1, 0]], [[1, 0]], "1-D"),
    ([], [], "at least one"),
])
def test_the_binary_paired_figures_refuse_bad_outcomes(x, y, match):
    for figure in (stats.mcnemar_exact, stats.paired_difference_interval):
        with pytest.raises(ValueError, match=match):
            figure(x, y)


def newcombe_by_hand(a, b, c, d, confidence=0.95, corrected=True):
    """Newcombe's method 10 written out from the paper's formula, margins from scipy's Wilson intervals."""
    scipy_stats = pytest.importorskip("scipy.stats")
    n = a + b + c + d
    p1, p2 = (a + b) / n, (a + c) / n
    l1, u1 = scipy_stats.binomtest(a + b, n).proportion_ci(confidence, method="wilson")
    l2, u2 = scipy_stats.binomtest(a + c, n).proportion_ci(confidence, method="wilson")
    e, f, g, h = a + b, c + d, a + c, b + d
    top = a * d - b * c
    if corrected:
        top = top - n / 2 if top > n / 2 else (0 if top >= 0 else top)
    phi = 0.0 if e * f * g * h == 0 else top / np.sqrt(float(e * f * g * h))
    low = (p1 - p2) - np.sqrt((p1 - l1) ** 2 - 2 * phi * (p1 - l1) * (u2 - p2) + (u2 - p2) ** 2)
    high = (p1 - p2) + np.sqrt((p2 - l2) ** 2 - 2 * phi * (p2 - l2) * (u1 - p1) + (u1 - p1) ** 2)
    return p1 - p2, low, high


def test_the_paired_difference_interval_of_newcombes_first_example():
    # Newcombe (1998), Table II, example (a): 36 seeds both succeed, 12 x alone, 2 y alone, none neither.
    # The formula gives 0.0569 to 0.3404 (ad - bc < 0, so the phi correction does not apply); the continuity-
    # corrected method 11 gives 0.0407 to 0.3522.  These are the formula's values; the table's are as recalled,
    # not checked against a copy of the paper.
    x, y = outcomes(36, 12, 2, 0)
    for corrected in (True, False):
        difference, low, high = stats.paired_difference_interval(x, y, phi_correction=corrected)
        assert difference == pytest.approx(0.2)
        assert (low, high) == pytest.approx((0.0569, 0.3404), abs=5e-5)


def test_the_paired_difference_interval_is_newcombes_formula_on_random_tables():
    rng = np.random.default_rng(4)
    for _ in range(200):
        a, b, c, d = (int(k) for k in rng.multinomial(int(rng.integers(1, 60)), rng.dirichlet(np.ones(4))))
        x, y = rng.permutation(np.column_stack(outcomes(a, b, c, d)), axis=0).T  # the seeds' order is immaterial
        confidence = float(rng.choice([0.8, 0.9, 0.95, 0.99]))
        for corrected in (True, False):
            got = stats.paired_difference_interval(x, y, confidence, phi_correction=corrected)
            assert got == pytest.approx(newcombe_by_hand(a, b, c, d, confidence, corrected), abs=1e-9)


def test_the_paired_difference_interval_keeps_its_properties():
    rng = np.random.default_rng(5)
    for _ in range(200):
        x, y = outcomes(*(int(k) for k in rng.multinomial(int(rng.integers(1, 40)), rng.dirichlet(np.ones(4)))))
        difference, low, high = stats.paired_difference_interval(x, y)
        assert -1 <= low <= difference <= high <= 1
        assert difference == pytest.approx(x.mean() - y.mean())
        swapped = stats.paired_difference_interval(y, x)
        assert swapped == pytest.approx((-difference, -high, -low), abs=1e-12)
        narrow, wide = (stats.paired_difference_interval(x, y, q) for q in (0.8, 0.99))
        assert narrow[1] >= low >= wide[1] and narrow[2] <= high <= wide[2]


def test_the_paired_difference_interval_does_not_collapse_where_both_always_succeed_or_fail():
    for n in (1, 5, 50):
        low_n = stats.wilson(n, n, 1.959963984540054)[0]
        assert stats.paired_difference_interval(np.ones(n), np.ones(n)) == pytest.approx((0, low_n - 1, 1 - low_n))
        assert stats.paired_difference_interval(np.zeros(n), np.zeros(n)) == pytest.approx(
            (0, low_n - 1, 1 - low_n))  # Wilson's upper limit of 0 in n is 1 less its lower of n in n
    assert stats.paired_difference_interval(np.ones(5), np.ones(5)) == pytest.approx((0, -0.4345, 0.4345), abs=1e-4)
    # Concordant seeds only, some successes and some failures: phi = 1 without the correction, which leaves an
    # interval as wide as one Wilson interval's asymmetry, the point 0 at p = 1/2; the correction keeps width.
    x, y = outcomes(5, 0, 0, 5)
    assert stats.paired_difference_interval(x, y, phi_correction=False) == pytest.approx((0, 0, 0), abs=1e-12)
    difference, low, high = stats.paired_difference_interval(x, y)
    assert low < -0.1 and high > 0.1 and low == pytest.approx(-high)


def independent_by_hand(kx, nx, ky, ny, confidence=0.95):
    """Newcombe's method 10 for independent proportions from the paper's formula, with scipy's Wilson limits."""
    scipy_stats = pytest.importorskip("scipy.stats")
    p1, p2 = kx / nx, ky / ny
    l1, u1 = scipy_stats.binomtest(kx, nx).proportion_ci(confidence, method="wilson")
    l2, u2 = scipy_stats.binomtest(ky, ny).proportion_ci(confidence, method="wilson")
    return p1 - p2, p1 - p2 - np.sqrt((p1 - l1) ** 2 + (u2 - p2) ** 2), p1 - p2 + np.sqrt((u1 - p1) ** 2 + (p2 - l2) ** 2)


def binary(k, n):
    return np.r_[np.ones(k), np.zeros(n - k)]


@pytest.mark.parametrize("kx, nx, ky, ny, low, high", [
    # Newcombe (1998), "Interval estimation for the difference between independent proportions", Table II,
    # method 10, examples (a)-(d); the formula's values (as recalled, not checked against a copy of the paper)
    (56, 70, 48, 80, 0.0524, 0.3339),
    (9, 10, 3, 10, 0.1705, 0.8090),
    (6, 7, 2, 7, 0.0582, 0.8062),
    (5, 56, 0, 29, -0.0381, 0.1926),
])
def test_the_independent_difference_interval_of_newcombes_examples(kx, nx, ky, ny, low, high):
    difference, lo, hi = stats.independent_difference_interval(binary(kx, nx), binary(ky, ny))
    assert difference == pytest.approx(kx / nx - ky / ny) and (lo, hi) == pytest.approx((low, high), abs=5e-5)


def test_the_independent_difference_interval_is_the_formula_and_bounds_ties_by_their_count():
    rng = np.random.default_rng(8)
    for _ in range(200):
        nx, ny = (int(v) for v in rng.integers(1, 80, size=2))
        kx, ky = int(rng.integers(0, nx + 1)), int(rng.integers(0, ny + 1))
        confidence = float(rng.choice([0.8, 0.95, 0.99]))
        got = stats.independent_difference_interval(rng.permutation(binary(kx, nx)), binary(ky, ny), confidence)
        assert got == pytest.approx(independent_by_hand(kx, nx, ky, ny, confidence), abs=1e-9)
        assert -1 <= got[1] <= got[0] <= got[2] <= 1
    for n, low in ((10, -0.2775), (50, -0.0713), (250, -0.0151)):  # all succeed, n episodes each
        assert stats.independent_difference_interval(np.ones(n), np.ones(n))[1] == pytest.approx(low, abs=1e-4)
    # from rates: a mean over runs on the same draws counts those draws, fractions of a success included
    assert stats.rate_difference_interval(0.8, 70, 0.6, 80) == pytest.approx(
        stats.independent_difference_interval(binary(56, 70), binary(48, 80)))
    assert stats.rate_difference_interval(0.55, 20, 0.5, 20) == pytest.approx(independent_by_hand(11, 20, 10, 20))
    between = stats.rate_difference_interval(0.525, 20, 0.5, 20)  # 10.5 successes of 20
    assert between[0] == pytest.approx(0.025) and between[1] < between[0] < between[2]
    with pytest.raises(ValueError, match="rate in"):
        stats.rate_difference_interval(1.2, 10, 0.5, 10)
    with pytest.raises(ValueError, match="rate in"):
        stats.rate_difference_interval(0.5, 0, 0.5, 10)
    with pytest.raises(ValueError, match="binary"):
        stats.independent_difference_interval([0.5, 1], [1])
    with pytest.raises(ValueError, match="at least one"):
        stats.independent_difference_interval([], [1])


def test_the_paired_bootstrap_resamples_seeds_for_both_policies_at_once():
    rng = np.random.default_rng(6)
    difficulty = rng.uniform(0, 100, size=40)  # seeds differ far more than the policies do
    x, y = difficulty + 1.0 + rng.normal(0, 0.1, 40), difficulty
    difference, low, high = stats.paired_bootstrap(x, y, rng=rng, n_resamples=500)
    assert difference == pytest.approx(np.mean(x - y)) and 0.9 < low < difference < high < 1.1
    # The same scores with the pairing broken: the seeds' spread swamps the difference.
    _, low, high = stats.paired_bootstrap(x, rng.permutation(y), rng=rng, n_resamples=500)
    assert high - low > 10
    assert stats.paired_bootstrap([3.0, 1.0, 2.0], [2.5, 0.5, 1.5], rng=rng, n_resamples=50) == (0.5, 0.5, 0.5)
    successes = stats.paired_bootstrap(*outcomes(30, 12, 2, 6), rng=rng, n_resamples=500)
    assert successes[0] == pytest.approx(0.2) and successes[1] < 0.2 < successes[2]


def test_the_paired_bootstraps_draw_only_from_the_generator_they_are_given():
    rng = np.random.default_rng(7)
    x, y = rng.uniform(size=(3, 2, 8)), rng.uniform(size=(2, 2, 8))
    for figure, args in ((stats.paired_bootstrap, (x[0, 0], y[0, 0])), (stats.stratified_paired_interval, (x, y))):
        np.random.seed(0)
        first = figure(*args, rng=np.random.default_rng(1), n_resamples=200)
        np.random.seed(1)
        assert figure(*args, rng=np.random.default_rng(1), n_resamples=200) == first
        assert figure(*args, rng=np.random.default_rng(2), n_resamples=200) != first


def test_the_stratified_paired_interval_is_the_mean_paired_difference_over_runs():
    rng = np.random.default_rng(8)
    x, y = rng.uniform(size=(1, 1, 12)), rng.uniform(size=(1, 1, 12))
    point = stats.paired_bootstrap(x[0, 0], y[0, 0], rng=rng, n_resamples=10)[0]
    assert stats.stratified_paired_interval(x, y, rng=rng, n_resamples=10)[0] == pytest.approx(point)
    # Runs of each policy its own (3 of x, 2 of y), two contexts: by hand.
    x, y = rng.uniform(size=(3, 2, 4)), rng.uniform(size=(2, 2, 4))
    by_hand = np.mean([x[:, c, :].mean() - y[:, c, :].mean() for c in range(2)])
    difference, low, high = stats.stratified_paired_interval(x, y, rng=rng, n_resamples=300)
    assert difference == pytest.approx(by_hand) and low < difference < high


def test_the_stratified_paired_interval_narrows_with_runs_and_seeds_and_is_a_point_for_a_constant_difference():
    rng = np.random.default_rng(9)
    x, y = rng.uniform(size=(3, 2, 6)), rng.uniform(size=(3, 2, 6))
    estimate, low, high = stats.stratified_paired_interval(x, y, rng=rng, n_resamples=1000)
    # The same data four times over: four times the runs (of both), the seeds, or both (the width halves).
    for reps, most in (([4, 1, 1], 0.95), ([1, 1, 4], 0.95), ([4, 1, 4], 0.6)):
        more = stats.stratified_paired_interval(np.tile(x, reps), np.tile(y, reps), rng=rng, n_resamples=1000)
        assert more[0] == pytest.approx(estimate) and more[2] - more[1] < most * (high - low)
    # Every run of a policy alike, and x - y the same 0.25 on every seed: every resample is that 0.25.
    seeds = rng.integers(0, 4, size=(1, 3, 7)) / 4
    out = stats.stratified_paired_interval(np.repeat(seeds + 0.25, 3, axis=0), np.repeat(seeds, 5, axis=0), rng=rng,
                                           n_resamples=200)
    assert out == pytest.approx((0.25, 0.25, 0.25), abs=1e-12)


@pytest.mark.parametrize("x_shape, y_shape, match", [
    ((2, 3), (2, 3), "runs x contexts x seeds"),
    ((2, 3, 4), (2, 2, 4), "same contexts and seeds"),
    ((2, 3, 4), (2, 3, 5), "same contexts and seeds"),
    ((0, 3, 4), (2, 3, 4), "runs x contexts x seeds"),
])
def test_the_stratified_paired_interval_refuses_mismatched_shapes(x_shape, y_shape, match):
    with pytest.raises(ValueError, match=match):
        stats.stratified_paired_interval(np.zeros(x_shape), np.zeros(y_shape), rng=np.random.default_rng(0))


def test_the_paired_bootstrap_refuses_bad_input():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="same seeds"):
        stats.paired_bootstrap([1.0, 2.0], [1.0], rng=rng)
    with pytest.raises(ValueError, match="finite"):
        stats.paired_bootstrap([1.0, np.inf], [1.0, 2.0], rng=rng)
    with pytest.raises(ValueError, match="n_resamples"):
        stats.paired_bootstrap([1.0], [1.0], rng=rng, n_resamples=0)
    with pytest.raises(ValueError, match="confidence"):
        stats.stratified_paired_interval(np.zeros((1, 1, 1)), np.zeros((1, 1, 1)), rng=rng, confidence=1.0)


def test_the_improvement_ceiling_is_a_perfect_policys_probability_of_improvement():
    rng = np.random.default_rng(10)
    y = np.where(rng.uniform(size=(5, 4)) < 0.5, 1.0, rng.uniform(size=(5, 4)))
    assert stats.improvement_ceiling(y) == stats.probability_of_improvement(np.ones_like(y), y)
    assert stats.improvement_ceiling(np.ones((3, 2))) == 0.5
    # Context 0: one run of two at 1.0 -> 1 - 1/4; context 1: none -> 1.
    assert stats.improvement_ceiling([[1.0, 0.2], [0.9, 0.95]]) == pytest.approx((0.75 + 1.0) / 2)
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        stats.improvement_ceiling([[1.2, 0.5]])


def test_wilson_and_the_success_interval_are_scipys_wilson_interval():
    scipy_stats = pytest.importorskip("scipy.stats")
    for n in [*range(1, 16), 50, 333]:
        for k in sorted({*range(min(n, 15) + 1), n // 2, n - 1, n}):
            for confidence in (0.9, 0.95):
                expected = scipy_stats.binomtest(k, n).proportion_ci(confidence, method="wilson")
                z = scipy_stats.norm.ppf(0.5 + confidence / 2)
                assert stats.wilson(k, n, z) == pytest.approx((expected.low, expected.high), abs=1e-9)
                rate, low, high = stats.success_interval(np.arange(n) < k, confidence)
                assert (rate, low, high) == pytest.approx((k / n, expected.low, expected.high), abs=1e-9)
    assert stats.wilson(3, 7) == pytest.approx(stats.wilson(3, 7, z=scipy_stats.norm.ppf(0.975)), abs=1e-7)
    assert stats.success_interval([1] * 5) == pytest.approx((1.0, 0.5655, 1.0), abs=1e-4)
    for k, n in ((-1, 5), (6, 5), (0, 0)):
        with pytest.raises(ValueError, match="wilson"):
            stats.wilson(k, n)
    with pytest.raises(ValueError, match="binary"):
        stats.success_interval([1, 2])


# ------------------------------------------------- the stacked bootstraps against one resample at a time
# The bootstraps draw every resample's indices as one resample at a time would and reduce a stack of resamples
# at once; these are the one-at-a-time forms they replace, to the last bit.
ALPHA = 100 * (1 - 0.95) / 2  # the percentile of the intervals' lower end, as the library computes it
LIMITS = [ALPHA, 100 - ALPHA]

def _one_at_a_time_interval(m, statistic, rng, n):
    m = np.asarray(m, float)
    stats_ = [statistic(np.take_along_axis(m, rng.integers(m.shape[0], size=m.shape), axis=0)) for _ in range(n)]
    return float(statistic(m)), *(float(v) for v in np.percentile(stats_, LIMITS))


def _one_at_a_time_improvement(a, b, rng, n):
    drawn = []
    for _ in range(n):
        ra = np.take_along_axis(a, rng.integers(a.shape[0], size=a.shape), axis=0)
        drawn.append(stats.probability_of_improvement(ra, np.take_along_axis(b, rng.integers(b.shape[0],
                                                                                            size=b.shape), axis=0)))
    return stats.probability_of_improvement(a, b), *(float(v) for v in np.percentile(drawn, LIMITS))


def _one_at_a_time_stratified(a, b, rng, n):
    (rx, contexts, seeds), ry = a.shape, b.shape[0]
    column = np.arange(contexts)[:, None, None]
    drawn = []
    for _ in range(n):
        runs_x, runs_y = rng.integers(rx, size=(contexts, rx)), rng.integers(ry, size=(contexts, ry))
        s = rng.integers(seeds, size=(contexts, seeds))
        drawn.append(float(a[runs_x[:, :, None], column, s[:, None, :]].mean(axis=(1, 2)).mean())
                     - float(b[runs_y[:, :, None], column, s[:, None, :]].mean(axis=(1, 2)).mean()))
    return (float(a.mean(axis=(0, 2)).mean() - b.mean(axis=(0, 2)).mean()),
            *(float(v) for v in np.percentile(drawn, LIMITS)))


@pytest.mark.parametrize("block_numbers", [1 << 20, 37])  # one block, and many blocks of a few resamples
@pytest.mark.parametrize("runs, contexts", [(1, 3), (3, 1), (5, 7), (4, 40), (10, 30), (3, 4000)])
def test_the_stacked_bootstraps_are_one_resample_at_a_time_to_the_last_bit(monkeypatch, block_numbers, runs,
                                                                           contexts):
    monkeypatch.setattr(stats, "_BLOCK_NUMBERS", block_numbers)
    data = np.random.default_rng(runs * 100 + contexts)
    m = np.round(data.uniform(size=(runs, contexts)), 1)  # rounded: ties, as success rates have
    other = np.round(data.uniform(size=(runs + 2, contexts)), 1)
    n = 301 if m.size < 1000 else 7  # not a multiple of any block; at 3 x 4000, a few resamples whose rows (of the
    # interval's 12000 scores) pass numpy's 8192-number pairwise-summation block
    for statistic in (stats.iqm, stats.mean):
        got = stats.interval(m, statistic, rng=np.random.default_rng(5), n_resamples=n)
        assert got == _one_at_a_time_interval(m, statistic, np.random.default_rng(5), n)
    for y in (m[::-1], other):  # as many runs as x (one draw per block), and more
        got = stats.improvement_interval(m, y, rng=np.random.default_rng(6), n_resamples=n)
        assert got == _one_at_a_time_improvement(m, y, np.random.default_rng(6), n)
    x3 = data.uniform(size=(runs, contexts, 4))
    for y3 in (data.uniform(size=(runs, contexts, 4)), data.uniform(size=(runs + 1, contexts, 4))):
        got = stats.stratified_paired_interval(x3, y3, rng=np.random.default_rng(7), n_resamples=n)
        assert got == _one_at_a_time_stratified(x3, y3, np.random.default_rng(7), n)
    diff_rng = np.random.default_rng(8)
    x1, y1 = data.uniform(size=contexts), data.uniform(size=contexts)
    d = x1 - y1
    expected = [d[diff_rng.integers(d.size, size=d.size)].mean() for _ in range(n)]
    assert stats.paired_bootstrap(x1, y1, rng=np.random.default_rng(8), n_resamples=n) == (
        float(d.mean()), *(float(v) for v in np.percentile(expected, LIMITS)))
    taus = np.linspace(0, 1, 11)
    band_rng = np.random.default_rng(9)
    curves = [stats.performance_profile(np.take_along_axis(m, band_rng.integers(runs, size=m.shape), axis=0), taus)
              for _ in range(n)]
    profile, low, high = stats.profile_band(m, taus, rng=np.random.default_rng(9), n_resamples=n)
    assert np.array_equal(low, np.percentile(curves, LIMITS[0], axis=0))
    assert np.array_equal(high, np.percentile(curves, LIMITS[1], axis=0))
    assert np.array_equal(profile, stats.performance_profile(m, taus))


def test_a_statistic_of_its_own_is_applied_resample_by_resample():
    m = np.random.default_rng(3).uniform(size=(6, 4))
    median = lambda x: float(np.median(x))  # noqa: E731 (not one of the stacked statistics)
    got = stats.interval(m, median, rng=np.random.default_rng(4), n_resamples=200)
    assert got == _one_at_a_time_interval(m, median, np.random.default_rng(4), 200)
    assert got != stats.interval(m, stats.iqm, rng=np.random.default_rng(4), n_resamples=200)

    class Unhashable:  # a callable that defines equality and so has no hash
        def __eq__(self, other):
            return False

        __hash__ = None

        def __call__(self, x):
            return float(np.max(x))

    assert stats.interval(m, Unhashable(), rng=np.random.default_rng(4), n_resamples=50) == _one_at_a_time_interval(
        m, lambda x: float(np.max(x)), np.random.default_rng(4), 50)


def test_every_bootstrap_refuses_no_resamples_and_a_confidence_outside_0_1():
    m = np.random.default_rng(5).uniform(size=(4, 3))
    calls = [lambda **kw: stats.interval(m, rng=np.random.default_rng(0), **kw),
             lambda **kw: stats.improvement_interval(m, m, rng=np.random.default_rng(0), **kw),
             lambda **kw: stats.profile_band(m, [0.5], rng=np.random.default_rng(0), **kw)]
    for call in calls:
        for bad in ({"n_resamples": 0}, {"confidence": 1.0}, {"confidence": 0.0}):
            with pytest.raises(ValueError, match="n_resamples|confidence"):
                call(**bad)
