"""The stacked gait filters (snake_gym.estimation.stacked): every world ends where its own filter's step leaves
it, to the last bit, whatever else is in the stack."""

import copy

import numpy as np
import pytest

from snake_gym.estimation import GaitEKF
from snake_gym.estimation.stacked import step_filters
from snake_gym.gait import HelixGait

GAIT = HelixGait(16)


def _filters(rng, n: int, gait=GAIT) -> list:
    """``n`` filters at drawn states, some with a few steps behind them, some at amplitudes the gate switches
    off (below 0.05 rad) or that a step can carry through zero (the twin map)."""
    filters = []
    for _ in range(n):
        f = GaitEKF(gait)
        alpha = np.array([rng.uniform(-5, 5), rng.uniform(0.01, 1.5), rng.uniform(-1.4, 1.4)])
        m = rng.normal(size=(6, 6)) * 0.1
        f.reset(alpha, rng.normal(size=3) * 0.3, P0=m @ m.T + 1e-3 * np.eye(6))
        for _ in range(int(rng.integers(0, 4))):
            f.step(gait.angles(alpha) + rng.normal(size=gait.n_joints) * 0.01, 0.05)
        filters.append(f)
    return filters


def _same(a: GaitEKF, b: GaitEKF) -> bool:
    return (np.array_equal(a._x, b._x) and np.array_equal(a._P, b._P)
            and np.array_equal(a._nis, b._nis, equal_nan=True)
            and np.array_equal(a.innovation, b.innovation, equal_nan=True) and a._twin_mapped == b._twin_mapped)


def test_each_world_is_its_own_filters_step_to_the_last_bit():
    rng = np.random.default_rng(0)
    seen = {"gated": 0, "twin": 0, "masked": 0, "refused": 0, "stacked": 0}
    for _ in range(200):
        n = int(rng.integers(1, 17))
        filters = _filters(rng, n)
        thetas = np.stack([GAIT.angles(f._x[:3] + rng.normal(size=3) * 0.1) + rng.normal(size=16) * 0.01
                           for f in filters])
        uses = [None] * n
        if rng.random() < 0.5:
            for k in range(n):
                if rng.random() < 0.3:
                    uses[k] = rng.random(16) < 0.8
                    uses[k][0] = True
                    if rng.random() < 0.3:
                        thetas[k][~uses[k]] = np.nan  # a left-out joint may read no number
                elif rng.random() < 0.05:
                    thetas[k][3] = np.inf  # refused: a used joint reads no number
        one_by_one = copy.deepcopy(filters)
        expected = []
        for f, theta, use in zip(one_by_one, thetas, uses):
            try:
                expected.append(f.step(theta, 0.05, use=use))
            except ValueError as err:
                expected.append(err)
        got = step_filters(filters, thetas, 0.05, None if all(u is None for u in uses) else uses)
        for f, mine, g, e, use in zip(filters, one_by_one, got, expected, uses):
            assert _same(f, mine)
            assert type(g) is type(e)
            if isinstance(e, ValueError):
                seen["refused"] += 1
                continue
            assert np.array_equal(g.alpha, e.alpha) and np.array_equal(g.cov, e.cov)
            seen["twin"] += e.twin_mapped
            seen["masked"] += use is not None
            seen["gated"] += abs(e.alpha[1]) < 0.1 and not e.twin_mapped
            seen["stacked"] += n > 1
    # every kind of world was in the stacks
    assert all(v > 0 for v in seen.values()), seen


def test_a_filter_of_another_model_steps_on_its_own_and_a_failure_stays_apart():
    rng = np.random.default_rng(1)
    filters = _filters(rng, 3) + _filters(rng, 1, HelixGait(12))
    filters[1]._commit(filters[1]._x.copy(), filters[1]._P.copy(), 0.0)
    thetas = [GAIT.angles(f._x[:3]) for f in filters[:3]] + [HelixGait(12).angles(filters[3]._x[:3])]
    thetas[1] = thetas[1].copy()
    thetas[1][0] = np.nan
    before = copy.deepcopy(filters)
    got = step_filters(filters, thetas, 0.05)
    assert isinstance(got[1], ValueError) and _same(filters[1], before[1])  # refused: unchanged
    for k in (0, 2, 3):
        expected = before[k].step(thetas[k], 0.05)
        assert _same(filters[k], before[k]) and np.array_equal(got[k].cov, expected.cov)


def test_the_arguments_are_checked():
    filters = _filters(np.random.default_rng(2), 2)
    with pytest.raises(ValueError, match="one row per filter"):
        step_filters(filters, np.zeros((3, 16)), 0.05)
    with pytest.raises(ValueError, match="dt"):
        step_filters(filters, np.zeros((2, 16)), 0.0)
    with pytest.raises(ValueError, match="one entry per filter"):
        step_filters(filters, np.zeros((2, 16)), 0.05, uses=[None])
    assert step_filters([], np.zeros((0, 16)), 0.05) == []
