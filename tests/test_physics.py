"""The back-end seam (snake_gym.physics): N worlds stepped through the MuJoCo CPU back end on threads are the
worlds stepped one by one, bit for bit; the periods' ends are reported once each, and errors wait for every
period."""

import numpy as np
import pytest

from snake_gym.physics import PeriodEnd, Physics, ThreadedMujoco
from snake_gym.pole import PoleProfile
from snake_gym.sim import HoldConfig, SimConfig, SnakePoleSim
from snake_gym.workers import Workers

CONFIGS = [SimConfig(pole=PoleProfile.constant(0.10)),
           SimConfig(pole=PoleProfile.constant(0.08), feedback_latency_s=0.01),
           SimConfig(pole=PoleProfile.constant(0.10), hold=HoldConfig()),
           SimConfig(pole=PoleProfile.constant(0.09))]


def _worlds():
    sims = [SnakePoleSim(config, seed=k) for k, config in enumerate(CONFIGS)]
    for k, sim in enumerate(sims):
        sim.reset(seed=10 + k, hold_start_s=0.1 if sim.hold is not None else None,
                  hold_duration_s=0.5 if sim.hold is not None else None)
    return sims


def test_worlds_stepped_through_the_threads_are_the_worlds_stepped_one_by_one():
    alone, together = _worlds(), _worlds()
    pool = Workers(1)
    try:
        physics = ThreadedMujoco(together.__getitem__, len(together), pool)
        assert isinstance(physics, Physics) and physics.num_worlds == len(CONFIGS)
        rng = np.random.default_rng(0)
        for period in range(25):
            alphas = [sim.placement.alpha + [0.05 * period, rng.uniform(-0.05, 0.05), 0.0] for sim in alone]
            worlds = [0, 1, 2, 3] if period % 5 else [1, 3]  # some periods with worlds sitting out
            ended = []
            for i in worlds:
                physics.begin(i, alphas[i])
            physics.step(on_end=ended.append)
            assert sorted(ended) == worlds  # each world's end reported once, in this thread
            for i in worlds:
                end = physics.end_period(i)
                assert isinstance(end, PeriodEnd) and not end.unstable
                theta = alone[i].step(alphas[i])
                assert np.array_equal(end.theta, theta)
                assert end.truth.com_height_m == alone[i].truth().com_height_m
                assert np.array_equal(together[i].data.qpos, alone[i].data.qpos)
                assert np.array_equal(together[i].data.qvel, alone[i].data.qvel)
        assert together[2].hand_closed == alone[2].hand_closed
    finally:
        pool.close()


def test_an_error_in_a_period_is_raised_once_every_period_has_ended():
    sims = _worlds()
    pool = Workers(1)
    ran = []

    def period(i):
        def run():
            if i == 1:
                raise RuntimeError("world 1 broke")
            sims[i].physics()
            ran.append(i)
        return run

    try:
        physics = ThreadedMujoco(sims.__getitem__, len(sims), pool, physics=period)
        for i in range(4):
            physics.begin(i, sims[i].placement.alpha)
        with pytest.raises(RuntimeError, match="world 1 broke"):
            physics.step()
        assert sorted(ran) == [0, 2, 3] and pool._jobs.empty() and pool._done.empty()
        for i in (0, 2, 3):  # the others ended their periods: they can be read and stepped on
            assert not physics.end_period(i).unstable
    finally:
        pool.close()
