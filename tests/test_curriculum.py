"""The curriculum: Prioritized Level Replay's sampler against the paper's rank prioritisation, staleness and
replay share, its buffer, its state, and its callback in an SB3 training (the worlds play the levels drawn, the
scores are the episodes' advantages, a seeded training is reproduced)."""

import json

import numpy as np
import pytest

import snake_gym
from snake_gym.curriculum import LevelReplay, LevelReplayCallback, episode_score, rank_weights, staleness_weights
from snake_gym.envs.family import FAMILY_SPLITS, FamilyDistribution

#: Short episodes (1.5-3 s of constant poles and pipes), so that a tiny training sees many of them end.
SHORT = FamilyDistribution("train", kinds=("constant", "pipe constant")).scaled(0.15)


def test_the_rank_prioritisation_and_the_staleness_are_the_papers():
    # h_i = 1 / rank: scores 3, 1, 2 rank 1, 3, 2
    np.testing.assert_allclose(rank_weights([3.0, 1.0, 2.0], 1.0), np.array([1, 1 / 3, 1 / 2]) / (11 / 6))
    w = np.array([1, 1 / 9, 1 / 4])  # temperature 0.5: h^2
    np.testing.assert_allclose(rank_weights([3.0, 1.0, 2.0], 0.5), w / w.sum())
    assert rank_weights([5.0, 4.0, 3.0, 2.0], 0.1)[0] > 0.99  # a low temperature all but picks the top
    np.testing.assert_allclose(staleness_weights([0, 2, 5], 6), np.array([6, 4, 1]) / 11)
    np.testing.assert_allclose(staleness_weights([4, 4], 4), [0.5, 0.5])
    s = LevelReplay("train", seed=0, temperature=1.0, staleness_coef=0.25)
    for seed, score in ((11, 3.0), (12, 1.0), (13, 2.0)):
        s.update(seed, score)
    s.drawn = 6
    for level, last in zip(s.levels, (0, 2, 5)):
        level.last_drawn = last
    np.testing.assert_allclose(s.replay_distribution(), 0.75 * np.array([1, 1 / 3, 1 / 2]) / (11 / 6)
                               + 0.25 * np.array([6, 4, 1]) / 11)


def test_episode_scores():
    assert episode_score([1.0, -3.0, 2.0]) == pytest.approx(1.0)  # mean of max(A, 0)
    assert episode_score([1.0, -3.0, 2.0], "l1_value_loss") == pytest.approx(2.0)
    with pytest.raises(ValueError, match="no steps"):
        episode_score([])
    with pytest.raises(ValueError, match="score must be one of"):
        episode_score([1.0], "regret")


def test_new_levels_until_one_is_scored_then_the_replay_share_and_the_replay_distribution():
    s = LevelReplay("train", seed=1, replay_prob=0.7, staleness_coef=0.0, temperature=1.0)
    assert not any(s.draw()[2] for _ in range(20))  # nothing scored yet: every draw is new
    for seed, score in ((101, 3.0), (102, 1.0), (103, 2.0)):
        s.update(seed, score)
    draws = [s.draw() for _ in range(4000)]
    replayed = [d[0] for d in draws if d[2]]
    assert abs(len(replayed) / 4000 - 0.7) < 0.03  # 4 standard errors
    freq = np.array([replayed.count(k) for k in (101, 102, 103)]) / len(replayed)
    np.testing.assert_allclose(freq, np.array([1, 1 / 3, 1 / 2]) / (11 / 6), atol=0.03)
    # a replayed level is the same context every time: the draw of its seed
    seed, context, _ = next(d for d in draws if d[2])
    assert context == FAMILY_SPLITS["train"].sample(np.random.default_rng(seed))
    fresh = {d[0] for d in draws if not d[2]}
    assert len(fresh) == 4000 - len(replayed)  # new draws are new levels
    assert s.drawn == 4020 and sum(s.kind_counts.values()) == 4020


def test_the_buffer_keeps_the_highest_scores_and_updates_in_place():
    s = LevelReplay("train", seed=0, buffer_size=2)
    s.update(1, 1.0)
    s.update(2, 5.0)
    s.update(3, 0.5)  # full, and lower than every score: left out
    assert [lv.seed for lv in s.levels] == [1, 2]
    s.update(4, 2.0)  # higher than the lowest (1.0): in its place
    assert [(lv.seed, lv.score) for lv in s.levels] == [(4, 2.0), (2, 5.0)]
    s.update(2, 0.1)  # a replayed level's new score replaces its old one
    assert s.levels[1].score == 0.1
    s.update(9, float("nan"))
    assert len(s.levels) == 2 and 9 not in [lv.seed for lv in s.levels]
    with pytest.raises(ValueError, match="replay_prob"):
        LevelReplay("train", replay_prob=1.5)
    with pytest.raises(ValueError, match="score must be one of"):
        LevelReplay("train", score="regret")


def test_a_sampler_carries_on_from_its_state():
    a = LevelReplay("train", seed=3)
    for k in range(30):
        seed, _, _ = a.draw()
        a.update(seed, float(k % 7))
    b = LevelReplay("train", seed=99)
    b.load_state(json.loads(json.dumps(a.state())))
    assert [a.draw()[0] for _ in range(50)] == [b.draw()[0] for _ in range(50)]


def test_an_autoreset_takes_the_queued_options_once_and_a_reset_of_the_callers_does_not():
    from gymnasium.vector import AutoresetMode

    from snake_gym.envs.context import NAMED_CONTEXTS
    from snake_gym.vector import SnakePoleVectorEnv

    pipe = NAMED_CONTEXTS["PipeClimb"].sample(np.random.default_rng(0)).with_duration(1.0)
    venv = SnakePoleVectorEnv(snake_gym.FAMILY_ID, 2, contexts=SHORT, autoreset_mode=AutoresetMode.SAME_STEP)
    try:
        venv.reset(seed=0)
        venv.queue_reset_options(1, {"context": pipe})
        venv.reset(seed=1)  # the caller's reset: its own options, the queue kept
        assert venv.envs[1].unwrapped.context != pipe
        contexts = []
        for _ in range(120):  # its own first episode (30-60 steps), the queued one (20), its own again
            venv.step(np.zeros((2, 2)))
            contexts.append(venv.envs[1].unwrapped.context)
        assert contexts.count(pipe) == 20  # one 1 s episode (20 steps) from the queue, then the worlds' own
        assert venv.envs[0].unwrapped.context != pipe
        with pytest.raises(IndexError):
            venv.queue_reset_options(2, {})
        with pytest.raises(TypeError):
            venv.queue_reset_options(0, "context")
    finally:
        venv.close()


class Spy(LevelReplayCallback):
    """Also keeps what it can see apart from the callback's bookkeeping: each rollout's advantages and each
    step's ends, and at each end, the level the world then plays (and whether its context is that level's)."""

    def _init_callback(self):
        super()._init_callback()
        self.rollouts, self.starts, self.step = [], [], 0

    def _on_rollout_start(self):
        super()._on_rollout_start()
        self.dones = []

    def _on_step(self):
        dones = np.array(self.locals["dones"], dtype=bool)
        self.dones.append(dones)
        keep_going = super()._on_step()
        for i in np.flatnonzero(dones):
            seed = self.episodes[self.current[i]]["seed"]
            world = self.venv.venv.envs[i].unwrapped.context  # what the world plays from the next step
            self.starts.append((self.step, int(i), seed, world == self.sampler.context(seed)))
        self.step += 1
        return keep_going

    def _on_rollout_end(self):
        self.rollouts.append((np.array(self.model.rollout_buffer.advantages), np.array(self.dones)))
        super()._on_rollout_end()


def tiny_curriculum(seed: int):
    from stable_baselines3 import PPO

    from snake_gym.sb3 import ThreadVecEnv

    venv = ThreadVecEnv(snake_gym.FAMILY_ID, 2, env_kwargs={"contexts": SHORT}, seed=10 * seed)
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, seed=seed)
    spy = Spy(buffer_size=6, score="l1_value_loss")
    model.learn(512, callback=spy)
    worlds = [env.unwrapped.context for env in venv.venv.envs]
    venv.close()
    return spy, worlds


@pytest.fixture(scope="module")
def trained():
    return tiny_curriculum(0)


def test_in_training_the_worlds_play_the_levels_drawn_and_each_level_has_its_last_episodes_score(trained):
    spy, worlds = trained
    s = spy.sampler
    assert s.drawn > 10 and s.replayed > 0 and 0 < len(s.levels) <= 6
    assert spy.starts and all(same for *_, same in spy.starts)  # each episode begun plays the level drawn for it
    for i, episode in enumerate(spy.current):
        assert worlds[i] == s.context(spy.episodes[episode]["seed"])
    # Each episode's score from the advantages and the ends alone, in the order the callback scores them (at
    # the end of the rollout it ended in, by the order the episodes began); a level's score is its last one.
    advantages = np.concatenate([a for a, _ in spy.rollouts])
    dones = np.concatenate([d for _, d in spy.rollouts])
    n_steps = len(spy.rollouts[0][1])
    scored = []
    for step, world, seed, _ in spy.starts:
        ends = np.flatnonzero(dones[step + 1:, world])
        if ends.size:  # finished within the training
            end = step + 1 + int(ends[0])
            scored.append((end // n_steps, step, world, seed,
                           episode_score(advantages[step + 1:end + 1, world], "l1_value_loss")))
    last = {}
    for *_, seed, score in sorted(scored):
        last[seed] = score
    assert s.levels and all(level.score == pytest.approx(last[level.seed], abs=1e-9) for level in s.levels)
    assert {lv.kind for lv in s.levels} <= {"constant", "pipe constant"}
    assert sum(spy.played.values()) == len(spy.starts)
    assert sum(s.shares().values()) == pytest.approx(1.0)


def test_a_seeded_training_with_the_curriculum_is_reproduced(trained):
    again, _ = tiny_curriculum(0)
    assert again.sampler.state() == trained[0].sampler.state()


def test_the_callback_refuses_what_it_cannot_score_or_steer(tmp_path):
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.env_util import make_vec_env

    from snake_gym.sb3 import ThreadVecEnv

    dummy = make_vec_env(snake_gym.FAMILY_ID, 1, env_kwargs={"contexts": SHORT})
    with pytest.raises(TypeError, match="ThreadVecEnv"):
        PPO("MlpPolicy", dummy, n_steps=32, batch_size=32).learn(32, callback=LevelReplayCallback())
    venv = ThreadVecEnv(snake_gym.FAMILY_ID, 1, env_kwargs={"contexts": SHORT})
    with pytest.raises(TypeError, match="on-policy"):
        SAC("MlpPolicy", venv, learning_starts=8).learn(16, callback=LevelReplayCallback())
    venv.close()
    dummy.close()


def test_through_the_yaml_the_run_keeps_the_curriculum_and_logs_the_kinds_shares(tmp_path):
    from snake_gym import training as train

    hp = train.load_hyperparams(train.default_hyperparams("ppo"), snake_gym.FAMILY_ID)
    hp.update(n_steps=128, batch_size=128, n_epochs=1, callback=[
        {"snake_gym.curriculum.LevelReplayCallback": {"buffer_size": 4, "save_every_rollouts": 1}}])
    train.train(snake_gym.FAMILY_ID, "ppo", hp, tmp_path / "run", total_steps=512, n_envs=2, vec_env="thread",
                eval_freq=10**6, checkpoint_freq=10**6, progress=False)
    state = json.loads((tmp_path / "run" / "curriculum.json").read_text())
    assert state["sampler"]["drawn"] >= 2 and state["history"][-1]["timesteps"] == 512
    header = (tmp_path / "run" / "logs" / "progress.csv").read_text().splitlines()[0]
    assert "curriculum/replayed share" in header and "curriculum/buffer" in header


def test_a_resumed_training_carries_on_from_the_curriculum_of_its_checkpoint(tmp_path):
    from snake_gym import training as train

    hp = train.load_hyperparams(train.default_hyperparams("ppo"), snake_gym.FAMILY_ID)
    hp.update(n_steps=64, batch_size=64, n_epochs=1, env_kwargs={**hp["env_kwargs"], "contexts": "train"},
              callback=[{"snake_gym.curriculum.LevelReplayCallback": {"buffer_size": 4, "save_every_rollouts": 1}}])
    run = tmp_path / "run"
    common = dict(n_envs=2, vec_env="thread", eval_freq=10**6, checkpoint_freq=512, progress=False)
    train.train(snake_gym.FAMILY_ID, "ppo", hp, run, total_steps=1024, **common)
    at_512 = json.loads((run / "checkpoints" / "rl_model_curriculum_512_steps.json").read_text())
    assert at_512["timesteps"] == 512 and all(h["timesteps"] <= 512 for h in at_512["history"])
    train.train(snake_gym.FAMILY_ID, "ppo", hp, run, total_steps=1024,
                resume=str(run / "checkpoints" / "rl_model_512_steps.zip"), **common)
    after = json.loads((run / "curriculum.json").read_text())
    # the history up to the checkpoint is the checkpoint's, and what follows it was drawn after it
    assert after["history"][:len(at_512["history"])] == at_512["history"]
    assert all(h["timesteps"] > 512 for h in after["history"][len(at_512["history"]):])
    assert after["sampler"]["drawn"] > at_512["sampler"]["drawn"]
    (run / "checkpoints" / "rl_model_curriculum_512_steps.json").unlink()
    files = {p: p.read_bytes() for p in run.rglob("*") if p.is_file()}
    with pytest.raises(train.TrainingError, match="no curriculum state beside"):
        train.train(snake_gym.FAMILY_ID, "ppo", hp, run, total_steps=1024,
                    resume=str(run / "checkpoints" / "rl_model_512_steps.zip"), **common)
    # refused before anything was built: the run's files as they were (its progress.csv not moved aside)
    assert {p: p.read_bytes() for p in run.rglob("*") if p.is_file()} == files


def test_outside_a_run_the_callback_writes_nothing(tmp_path, monkeypatch, trained):
    spy, _ = trained
    assert spy.state_path is None  # nothing written to SB3's default log folder, nothing read from it
