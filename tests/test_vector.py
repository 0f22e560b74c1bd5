"""The thread-stepped vector environment (snake_gym.vector) and its SB3 adapter (snake_gym.sb3): the same
episodes as Gymnasium's SyncVectorEnv and SB3's vector envs, world for world and bit for bit."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import snake_gym
from snake_gym.envs.context import ContextDistribution, FamilyDistribution
from snake_gym.envs.snake_pole_env import SnakePoleEnv
from snake_gym.vector import BATCHED_END_FROM, SnakePoleVectorEnv, available_cores, batch_infos

CLIMB = "SnakeGym/PoleClimb-v2"
#: Short episodes, so that a few dozen steps pass through autoresets.
SHORT = {"episode_duration": 1.2}


def _assert_infos_equal(ours: dict, ref: dict, where: str) -> None:
    assert set(ours) == set(ref), f"{where}: keys differ: {sorted(set(ours) ^ set(ref))}"
    for key, value in ref.items():
        mine = ours[key]
        if isinstance(value, dict):
            _assert_infos_equal(mine, value, f"{where}[{key}]")
            continue
        assert isinstance(mine, np.ndarray) and mine.dtype == value.dtype and mine.shape == value.shape, \
            f"{where}[{key}]: {type(mine)} {getattr(mine, 'dtype', '')} vs {value.dtype}"
        if value.dtype == object:
            for a, b in zip(mine, value):
                if isinstance(b, np.ndarray):
                    assert np.array_equal(a, b), f"{where}[{key}]"
                elif isinstance(b, dict):
                    assert a.keys() == b.keys(), f"{where}[{key}]"
                else:
                    assert a == b, f"{where}[{key}]: {a!r} vs {b!r}"
        else:
            assert np.array_equal(mine, value, equal_nan=True), f"{where}[{key}]: {mine} vs {value}"


def _play_both(ours, ref, n_steps: int, seed: int, action_seed: int = 0) -> int:
    """Step both vector envs with the same random actions; assert every output equal; return the episodes that
    ended."""
    obs, info = ours.reset(seed=seed)
    obs_ref, info_ref = ref.reset(seed=seed)
    assert np.array_equal(obs, obs_ref)
    _assert_infos_equal(info, info_ref, "reset")
    rng = np.random.default_rng(action_seed)
    ended = 0
    for t in range(n_steps):
        actions = rng.uniform(-1, 1, ref.action_space.shape).astype(np.float32)
        out, out_ref = ours.step(actions), ref.step(actions)
        for name, a, b in zip(("obs", "reward", "terminated", "truncated"), out[:4], out_ref[:4]):
            assert a.dtype == b.dtype and np.array_equal(a, b), f"step {t}: {name} differs"
        _assert_infos_equal(out[4], out_ref[4], f"step {t}")
        ended += int(np.count_nonzero(out[2] | out[3]))
    return ended


@pytest.mark.parametrize("n, threads, batched_end", [(1, None, False), (2, None, False), (5, 3, False), (5, 1, True),
                                                     (16, None, None)])
def test_same_episodes_as_gymnasiums_sync_vector_env(n, threads, batched_end):
    """None: the default (the steps of 16 worlds end together: BATCHED_END_FROM)."""
    ours = gym.make_vec(CLIMB, num_envs=n, vectorization_mode="vector_entry_point", num_threads=threads, **SHORT)
    assert ours.batched_end == (n >= BATCHED_END_FROM)
    if batched_end is not None:
        ours.batched_end = batched_end
    ref = gym.make_vec(CLIMB, num_envs=n, vectorization_mode="sync", **SHORT)
    assert isinstance(ours, SnakePoleVectorEnv)
    assert ours.num_threads == (threads if threads else min(available_cores(), n))
    ended = _play_both(ours, ref, 60, seed=11)
    assert ended >= n  # every world went through an autoreset
    ours.close()


def test_same_episodes_with_domain_randomization():
    kwargs = dict(SHORT, domain_randomization=True)
    ours = gym.make_vec(CLIMB, num_envs=2, vectorization_mode="vector_entry_point", **kwargs)
    ref = gym.make_vec(CLIMB, num_envs=2, vectorization_mode="sync", **kwargs)
    assert _play_both(ours, ref, 55, seed=3) >= 2
    frictions = {round(e.sim.config.robot.friction, 9) for e in ours.unwrapped_envs}
    assert len(frictions) == 2  # the worlds drew different worlds


def test_same_episodes_when_the_worlds_filters_step_stacked_beside_faulty_and_other_rate_ones():
    """Six worlds end their steps together (snake_gym.control_loop.end_steps): the filters of the worlds whose
    update is the plain one and whose control periods agree step as one stack, the others (a lost sample, a
    stuck encoder left out, another drawn feedback rate) on their own; every world plays what it plays alone."""
    from snake_gym.estimation import stacked

    faults = {"drop_rate": 0.2, "stuck_joints": [3], "stuck_from_s": 0.4}
    calls = []
    original = stacked.step_filters

    def counting(filters, *args, **kwargs):
        calls.append(len(filters))
        return original(filters, *args, **kwargs)

    for kwargs in (dict(SHORT, sensor_faults=faults), dict(SHORT, domain_randomization=True)):
        ours = gym.make_vec(CLIMB, num_envs=6, vectorization_mode="vector_entry_point", **kwargs)
        ref = gym.make_vec(CLIMB, num_envs=6, vectorization_mode="sync", **kwargs)
        assert not ours.batched_end  # the default below BATCHED_END_FROM worlds
        ours.batched_end = True
        stacked.step_filters = counting
        try:
            assert _play_both(ours, ref, 45, seed=2) >= 6
        finally:
            stacked.step_filters = original
        ours.close()
    assert max(calls) >= stacked.STACK_FROM  # some steps stacked filters
    assert min(calls) < 6  # and some worlds' filters stepped apart


class _ShortFamily(ContextDistribution):
    """The family's training draws, cut to a second where no hold needs longer: several contexts a world."""

    name = "short family"

    def sample(self, rng):
        context = FamilyDistribution("train").sample(rng)
        return context if context.hold is not None else context.with_duration(1.0)


def test_same_episodes_with_the_familys_drawn_contexts():
    contexts = _ShortFamily()
    # A cache of 2 built worlds a world (the reference keeps 32): worlds are dropped and rebuilt, and the
    # episodes do not change.
    ours = gym.make_vec(snake_gym.FAMILY_ID, num_envs=5, vectorization_mode="vector_entry_point", contexts=contexts,
                        world_cache_size=2)
    ref = gym.make_vec(snake_gym.FAMILY_ID, num_envs=5, vectorization_mode="sync", contexts=contexts)
    assert _play_both(ours, ref, 45, seed=5) >= 5
    drawn = {e.context.describe() for e in ours.unwrapped_envs}
    assert len(drawn) > 1
    assert all(len(e.worlds) <= 2 for e in ours.unwrapped_envs)
    assert max(len(e.unwrapped.worlds) for e in ref.envs) > 2


def test_many_worlds_share_out_the_cache_of_built_worlds():
    from snake_gym.envs.snake_pole_env import WORLD_CACHE_SIZE

    assert SnakePoleVectorEnv(CLIMB, 1).unwrapped_envs[0].world_cache_size == WORLD_CACHE_SIZE
    assert SnakePoleVectorEnv(CLIMB, 4).unwrapped_envs[0].world_cache_size == WORLD_CACHE_SIZE // 4
    assert SnakePoleVectorEnv(CLIMB, 40).unwrapped_envs[0].world_cache_size == 2
    with pytest.raises(ValueError, match="world_cache_size"):
        SnakePoleVectorEnv(CLIMB, 2, world_cache_size=0)


def test_world_i_plays_the_single_environment_seeded_seed_plus_i():
    vec = SnakePoleVectorEnv(CLIMB, 2, **SHORT)
    single = gym.make(CLIMB, **SHORT).unwrapped
    obs, _ = vec.reset(seed=40)
    rng = np.random.default_rng(1)
    actions = rng.uniform(-1, 1, (30, 2, 2))
    for i in range(2):
        o, _ = single.reset(seed=40 + i)
        assert np.array_equal(o, obs[i])
    vec.reset(seed=40)
    worlds = [vec.step(a) for a in actions]
    for i in range(2):
        single.reset(seed=40 + i)
        for t, a in enumerate(actions[:, i]):
            o, r, term, trunc, _ = single.step(a)
            assert np.array_equal(o, worlds[t][0][i]) and r == worlds[t][1][i]
            if term or trunc:
                break


@pytest.mark.parametrize("batched_end", [False, True])
def test_same_step_autoreset_matches_gymnasium(batched_end):
    ours = SnakePoleVectorEnv(CLIMB, 3, autoreset_mode="SameStep", **SHORT)
    ours.batched_end = batched_end
    ref = SyncVectorEnv([lambda: gym.make(CLIMB, **SHORT) for _ in range(3)], autoreset_mode=AutoresetMode.SAME_STEP)
    assert ours.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    assert _play_both(ours, ref, 50, seed=2) >= 3


def _step_until_an_episode_ends(vec, action) -> np.ndarray:
    """Step ``vec`` with ``action`` until some world's episode ends; the mask of the worlds whose did."""
    for _ in range(200):
        _, _, term, trunc, _ = vec.step(action)
        if (term | trunc).any():
            return term | trunc
    raise AssertionError("no episode ended in 200 steps")


def test_next_step_autoreset_ignores_the_ended_worlds_action_and_pays_nothing():
    vec = SnakePoleVectorEnv(CLIMB, 2, **SHORT)
    vec.reset(seed=0)
    action = np.zeros((2, 2), dtype=np.float32)
    ended = _step_until_an_episode_ends(vec, action)
    _, reward, term, trunc, info = vec.step(np.where(ended[:, None], np.nan, action))  # NaN: ignored
    assert np.all(reward[ended] == 0) and not term[ended].any() and not trunc[ended].any()
    assert np.all(info["time"][ended] == 0.0)  # the reset's info


def test_disabled_autoreset_needs_a_masked_reset():
    vec = SnakePoleVectorEnv(CLIMB, 2, autoreset_mode=AutoresetMode.DISABLED, **SHORT)
    vec.reset(seed=0)
    action = np.zeros((2, 2), dtype=np.float32)
    mask = _step_until_an_episode_ends(vec, action)
    with pytest.raises(gym.error.ResetNeeded, match="reset_mask"):
        vec.step(action)
    times_before = [e.sim.time_s for e in vec.unwrapped_envs]
    _, info = vec.reset(options={"reset_mask": mask})
    assert info["_time"].tolist() == mask.tolist()
    for i, env in enumerate(vec.unwrapped_envs):
        assert env.sim.time_s == (0.0 if mask[i] else times_before[i])
    vec.step(action)
    with pytest.raises(ValueError, match="shape"):
        vec.reset(options={"reset_mask": np.array([True])})


def test_a_bad_action_leaves_every_world_as_it_was():
    vec = SnakePoleVectorEnv(CLIMB, 3, **SHORT)
    vec.reset(seed=0)
    vec.step(np.zeros((3, 2)))
    times = [e.sim.time_s for e in vec.unwrapped_envs]
    actions = np.zeros((3, 2))
    actions[2, 1] = np.nan
    with pytest.raises(ValueError, match="finite"):
        vec.step(actions)
    assert [e.sim.time_s for e in vec.unwrapped_envs] == times
    with pytest.raises(ValueError, match="shape"):
        vec.step(np.zeros((2, 2)))
    vec.step(np.zeros((3, 2)))  # and it goes on
    assert [e.sim.time_s for e in vec.unwrapped_envs] == [t + 0.05 for t in times]


class _Boom(gym.Wrapper):
    """Raises on its world's 3rd step."""

    def __init__(self, env):
        super().__init__(env)
        self.n = 0

    def step(self, action):
        self.n += 1
        if self.n == 3 and self.env.unwrapped.np_random_seed % 2:
            raise RuntimeError("boom")
        return self.env.step(action)


def test_other_wrappers_step_whole_and_a_worlds_error_reaches_the_caller():
    vec = SnakePoleVectorEnv(CLIMB, 4, wrappers=[_Boom], **SHORT)
    assert vec._split is None  # not an action wrapper: whole steps on the threads
    vec.reset(seed=0)
    vec.step(np.zeros((4, 2)))
    vec.step(np.zeros((4, 2)))
    with pytest.raises(RuntimeError, match="boom"):
        vec.step(np.zeros((4, 2)))
    with pytest.raises(gym.error.ResetNeeded, match="boom"):  # the worlds are not at one point of a step
        vec.step(np.zeros((4, 2)))
    vec.reset(seed=0)  # and a reset brings them back
    vec.step(np.zeros((4, 2)))
    ref = SyncVectorEnv([lambda: gym.wrappers.TransformReward(gym.make(CLIMB, **SHORT), lambda r: 2 * r)
                         for _ in range(2)])
    ours = SnakePoleVectorEnv(CLIMB, 2, wrappers=[lambda e: gym.wrappers.TransformReward(e, lambda r: 2 * r)],
                              **SHORT)
    assert ours._split is None
    assert _play_both(ours, ref, 30, seed=9) >= 2


def test_action_wrappers_keep_the_split_step():
    from snake_gym.wrappers import ResidualAction

    ours = SnakePoleVectorEnv(CLIMB, 2, wrappers=[ResidualAction], **SHORT)
    ref = SyncVectorEnv([lambda: ResidualAction(gym.make(CLIMB, **SHORT)) for _ in range(2)])
    assert ours._split is not None
    assert _play_both(ours, ref, 30, seed=4) >= 2
    # on a law of the observation (the scheduled rho) too: each world's base from its own last observation,
    # with the worlds apart and ending together
    from baselines.scheduled import N_PARAMETERS, ScheduledRho

    law = ScheduledRho(np.linspace(-0.3, 0.4, N_PARAMETERS))
    for together in (False, True):
        ours = SnakePoleVectorEnv(CLIMB, 3, wrappers=[lambda e: ResidualAction(e, law)], **SHORT, **law.env_kwargs)
        ours.batched_end = together
        ref = SyncVectorEnv([lambda: ResidualAction(gym.make(CLIMB, **SHORT, **law.env_kwargs), law)
                             for _ in range(3)])
        assert ours._split is not None
        assert _play_both(ours, ref, 30, seed=5) >= 2


def test_arguments_are_checked():
    with pytest.raises(ValueError, match="num_envs"):
        SnakePoleVectorEnv(CLIMB, 0)
    with pytest.raises(ValueError, match="num_threads"):
        SnakePoleVectorEnv(CLIMB, 2, num_threads=0)
    with pytest.raises(ValueError, match="autoreset_mode"):
        SnakePoleVectorEnv(CLIMB, 2, autoreset_mode="sometimes")
    with pytest.raises(ValueError, match="render_world"):
        SnakePoleVectorEnv(CLIMB, 2, render_world=2)
    with pytest.raises(ValueError, match="pole_diameter"):
        gym.make_vec(CLIMB, num_envs=2, vectorization_mode="vector_entry_point", pole_diameter=-1.0)
    vec = SnakePoleVectorEnv(CLIMB, 2)
    with pytest.raises(ValueError, match="seed"):
        vec.reset(seed=[1, 2, 3])
    vec.close()
    vec.close()  # twice is fine
    with pytest.raises(RuntimeError, match="closed"):
        vec.reset(seed=0)


def test_render_shows_one_world():
    vec = SnakePoleVectorEnv(CLIMB, 2, render_mode="rgb_array", render_world=1, width=64, height=48)
    vec.reset(seed=0)
    frame = vec.render()
    assert frame.shape == (48, 64, 3) and frame.dtype == np.uint8 and frame.std() > 0
    assert vec.envs[0].render_mode is None and vec.envs[1].render_mode == "rgb_array"
    vec.close()
    # A drawn world is rebuilt at every reset, which closes the renderer bound to the old model: the rendering
    # world resets in the calling thread, where its GL context was made current.
    vec = SnakePoleVectorEnv(CLIMB, 2, render_mode="rgb_array", width=32, height=24, domain_randomization=True,
                             episode_duration=0.2)
    vec.reset(seed=0)
    for _ in range(12):  # autoresets every 4 steps
        vec.step(np.zeros((2, 2)))
        assert vec.render().shape == (24, 32, 3)
    vec.close()


def test_batch_infos_builds_what_gymnasium_builds():
    infos = [{"a": 1.5, "b": True, "c": np.arange(3.0), "d": (1, 2), "e": {"f": 2}, "g": None},
             {"a": 2.5, "b": False, "c": np.arange(3.0) + 1, "d": (), "e": {"f": 3}, "g": "x"}]
    ours = batch_infos(infos)
    ref = {}
    vec = SyncVectorEnv([lambda: gym.make(CLIMB)])
    vec.num_envs = 2
    for i, info in enumerate(infos):
        ref = vec._add_info(ref, info, i)
    _assert_infos_equal(ours, ref, "infos")


# ------------------------------------------------------------------------------------------------- SB3
def test_thread_vec_env_gives_sb3_the_episodes_of_dummy_vec_env():
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv

    from snake_gym.sb3 import ThreadVecEnv
    from snake_gym.training import wrapper_class

    wrap = wrapper_class([{"snake_gym.wrappers.ResidualAction": {"baseline": "IV-B position compliance"}}])
    ref = make_vec_env(CLIMB, n_envs=3, seed=7, env_kwargs=SHORT, wrapper_class=wrap, vec_env_cls=DummyVecEnv)
    ours = ThreadVecEnv(CLIMB, 3, env_kwargs=SHORT, wrapper_class=wrap, seed=7)
    assert np.array_equal(ref.reset(), ours.reset())
    assert ours.reset_infos[0]["time"] == 0.0
    rng = np.random.default_rng(0)
    ended = 0
    for t in range(60):
        actions = rng.uniform(-1, 1, (3, 2)).astype(np.float32)
        (o1, r1, d1, i1), (o2, r2, d2, i2) = ref.step(actions), ours.step(actions)
        assert np.array_equal(o1, o2) and np.array_equal(d1, d2)
        assert r2.dtype == np.float64 and np.array_equal(r1, r2.astype(np.float32))
        for a, b in zip(i1, i2):
            assert set(a) == set(b)
            assert a["TimeLimit.truncated"] == b["TimeLimit.truncated"] and a["time"] == b["time"]
            if "terminal_observation" in a:
                ended += 1
                assert np.array_equal(a["terminal_observation"], b["terminal_observation"])
                assert a["episode"]["l"] == b["episode"]["l"] and a["episode"]["r"] == b["episode"]["r"]
            else:
                assert "episode" not in b
    assert ended >= 3
    assert ours.env_is_wrapped(gym.Wrapper) == [True] * 3
    assert ours.get_attr("max_rho_a") == [0.3] * 3
    ours.close()


def test_thread_and_subproc_training_are_the_same(tmp_path):
    """PPO with VecNormalize, evaluated on the way (which syncs the normalisation into a DummyVecEnv)."""
    torch = pytest.importorskip("torch")
    from stable_baselines3 import PPO

    from snake_gym.training import load_hyperparams, train

    hp = load_hyperparams(Path(snake_gym.__file__).parent / "hyperparams" / "ppo.yml", CLIMB)
    vectors = {}
    for kind in ("thread", "subproc"):
        meta = train(CLIMB, "ppo", hp, tmp_path / kind, total_steps=1024, seed=0, vec_env=kind,
                     eval_freq=1024, eval_episodes=1, checkpoint_freq=10**9, progress=False)
        assert meta["vec_env"] == {"thread": "ThreadVecEnv", "subproc": "SubprocVecEnv"}[kind]
        model = PPO.load(tmp_path / kind / "model.zip")
        vectors[kind] = torch.nn.utils.parameters_to_vector(model.policy.parameters()).detach().numpy()
        assert (tmp_path / kind / "evaluations.npz").is_file()
    assert np.array_equal(vectors["thread"], vectors["subproc"])


def test_every_id_has_the_thread_vector_env_as_its_vector_entry_point():
    import json

    for env_id in snake_gym.ENV_IDS:
        spec = gym.spec(env_id)
        assert json.loads(spec.to_json())["vector_entry_point"].startswith("snake_gym.vector:")
        vec = gym.make_vec(env_id, num_envs=2)  # the default mode, given a vector entry point
        assert isinstance(vec, SnakePoleVectorEnv) and vec.env_id == env_id
        single = gym.make(env_id).unwrapped
        assert vec.unwrapped_envs[1].context == single.context  # the id's registered arguments reach each world
        vec.close()
    import snake_gym.vector as vector_module

    with pytest.raises(AttributeError):
        vector_module.make_NoSuchTask_v0  # noqa: B018


@pytest.mark.parametrize("batched_end", [False, True])
def test_an_error_after_the_physics_waits_for_every_world_and_a_reset_recovers(batched_end):
    vec = SnakePoleVectorEnv(CLIMB, 5, num_threads=2, **SHORT)
    ref = SnakePoleVectorEnv(CLIMB, 5, num_threads=1, **SHORT)
    vec.batched_end = batched_end
    vec.reset(seed=1)
    world = vec.unwrapped_envs[2]
    finish_step = world.finish_step  # the world's Python after its filter (the batched end's last part)

    def failing(result):
        world.finish_step = finish_step
        raise KeyboardInterrupt  # as Ctrl-C arriving in the middle of a step

    world.finish_step = failing
    with pytest.raises(KeyboardInterrupt):
        vec.step(np.zeros((5, 2)))
    assert vec._pool._jobs.empty() and vec._pool._done.empty()  # nothing left for a later step to mistake
    with pytest.raises(gym.error.ResetNeeded):
        vec.step(np.zeros((5, 2)))
    assert _play_both(vec, ref, 30, seed=8) >= 5  # after a reset, the episodes are the ones they should be


def test_max_episode_steps_is_kept_as_gym_make_keeps_it():
    ours = gym.make_vec(CLIMB, num_envs=2, vectorization_mode="vector_entry_point", max_episode_steps=7)
    ref = gym.make_vec(CLIMB, num_envs=2, vectorization_mode="sync", max_episode_steps=7)
    assert _play_both(ours, ref, 16, seed=0) == 4  # two 7-step episodes each


def test_worlds_that_cannot_end_together_refuse_to():
    class Counting(gym.Wrapper):  # not an action wrapper: the worlds step whole
        pass

    class OwnEnd(SnakePoleEnv):
        def end_step(self):
            return super().end_step()

    whole = SnakePoleVectorEnv(CLIMB, 2, wrappers=[Counting], **SHORT)
    with pytest.raises(ValueError, match="cannot end their steps together"):
        whole.batched_end = True
    ok = SnakePoleVectorEnv(CLIMB, 2, **SHORT)
    ok.batched_end = True
    assert ok.batched_end
    ok._split[1] = (OwnEnd.__new__(OwnEnd), ok._split[1][1])  # a world of a class with its own end_step
    assert not ok._can_end_together()
    whole.close()
    ok.close()


def test_an_action_wrapper_that_overrides_step_is_stepped_whole():
    class Counting(gym.ActionWrapper):
        def action(self, action):
            return action

        def step(self, action):
            self.calls = getattr(self, "calls", 0) + 1
            return super().step(action)

    vec = SnakePoleVectorEnv(CLIMB, 2, wrappers=[Counting], **SHORT)
    assert vec._split is None
    vec.reset(seed=0)
    vec.step(np.zeros((2, 2)))
    assert [e.calls for e in vec.envs] == [1, 1]


def test_reset_masks_are_checked_as_gymnasium_checks_them():
    vec = SnakePoleVectorEnv(CLIMB, 2, autoreset_mode="Disabled", **SHORT)
    vec.reset(seed=0)
    with pytest.raises(TypeError, match="numpy array"):
        vec.reset(options={"reset_mask": [True, False]})
    with pytest.raises(TypeError, match="dtype"):
        vec.reset(options={"reset_mask": np.array([1, 0])})
    with pytest.raises(ValueError, match="at least one"):
        vec.reset(options={"reset_mask": np.zeros(2, dtype=bool)})


def test_thread_vec_env_takes_options_per_world():
    from snake_gym.envs.context import NAMED_CONTEXTS
    from snake_gym.sb3 import ThreadVecEnv

    venv = ThreadVecEnv(snake_gym.FAMILY_ID, 2, seed=3)
    held = NAMED_CONTEXTS["PoleHeld"].context
    venv.set_options([{"context": held}, {}])
    venv.reset()
    assert venv.venv.unwrapped_envs[0].context == held and venv.venv.unwrapped_envs[1].context != held
    assert venv.reset_infos[0]["context"] == held
    venv.close()


def test_a_world_stepped_in_its_public_parts_steps_as_step_does():
    """The seam (``StepParts``): ``begin_step``, ``physics``, ``end_step`` in a row are ``step``, bit for bit, and
    a bad action refused by ``begin_step`` changes nothing."""
    from snake_gym.envs.snake_pole_env import StepParts

    whole, parts = (gym.make("SnakeGym/PoleHeld-v2").unwrapped for _ in range(2))
    assert isinstance(parts, StepParts) and not isinstance(object(), StepParts)
    whole.reset(seed=4)
    parts.reset(seed=4)
    rng = np.random.default_rng(0)
    for k in range(60):
        action = rng.uniform(-1.2, 1.2, 2)
        if k == 30:
            with pytest.raises(ValueError, match="finite"):
                parts.begin_step([np.nan, 0.0])
        a = whole.step(action)
        parts.begin_step(action)
        parts.physics()
        b = parts.end_step()
        assert np.array_equal(a[0], b[0]) and a[1:4] == b[1:4]
        assert {k: v for k, v in a[4].items() if np.isscalar(v)} == {k: v for k, v in b[4].items() if np.isscalar(v)}
