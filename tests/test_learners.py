"""The learners' plumbing: every algorithm by rl-zoo3's name (sb3-contrib's RecurrentPPO and TQC among them),
every rl-zoo3 key honoured or refused by name, and policies with memory (a recurrent model, stacked frames)
evaluated with that memory."""

import gymnasium as gym
import numpy as np
import pytest

import snake_gym  # noqa: F401
from snake_gym import training as train
from snake_gym.algorithms import ALGOS, algo_name, algorithm_class, class_name, is_recurrent
from snake_gym.evaluation import run_episode
from snake_gym.learned import LearnedPolicy
from snake_gym.zoo import REFUSED_KEYS, ZooKeyError, load_hyperparams, run_settings

TASK = "SnakeGym/PoleClimb-v2"
BASE = train.load_hyperparams(train.default_hyperparams("ppo"), TASK)
COMMON = {k: BASE[k] for k in ("normalize", "env_kwargs", "env_wrapper")}
TINY = {
    "ppo_lstm": dict(COMMON, policy="MlpLstmPolicy", n_steps=64, batch_size=64, n_epochs=1,
                     policy_kwargs="dict(lstm_hidden_size=16, net_arch=dict(pi=[16], vf=[16]))"),
    "tqc": dict(COMMON, learning_starts=32, batch_size=32, buffer_size=1000, train_freq=[8, "step"],
                policy_kwargs="dict(net_arch=[16, 16], n_critics=2, n_quantiles=5)"),
    "ppo": dict(COMMON, n_steps=64, batch_size=64, n_epochs=1, frame_stack=3,
                policy_kwargs="dict(net_arch=[16, 16], activation_fn=nn.ReLU)"),
}


def tiny_run(tmp_path, algo: str, steps: int = 128, n_envs: int = 1, checkpoint_freq: int = 10**6, **extra):
    run = tmp_path / algo
    meta = train.train(TASK, algo, {**TINY[algo], **extra}, run, total_steps=steps, n_envs=n_envs, eval_freq=10**6,
                       checkpoint_freq=checkpoint_freq, progress=False, vec_env="thread" if n_envs > 1 else "auto")
    return run, meta


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """A tiny run of each of the three (RecurrentPPO, TQC, PPO on stacked frames), trained once."""
    tmp = tmp_path_factory.mktemp("learners")
    # RecurrentPPO on the thread vector env's 2 worlds (its LSTM state per world), as the campaign trains it
    return {algo: tiny_run(tmp, algo, n_envs=2 if algo == "ppo_lstm" else 1) for algo in TINY}


def test_every_algorithm_is_named_once_and_loads_by_either_name():
    for name in ALGOS:
        cls = algorithm_class(name)
        assert cls.__name__ == class_name(name) and algo_name(cls.__name__) == name
        assert hasattr(cls, "learn") and hasattr(cls, "load")
    assert algorithm_class("RecurrentPPO").__module__.startswith("sb3_contrib")
    assert is_recurrent("ppo_lstm") and is_recurrent("RecurrentPPO") and not is_recurrent("tqc")
    with pytest.raises(ValueError, match="unknown algorithm 'PPO2'"):
        algo_name("PPO2")
    import subprocess
    import sys

    usage = subprocess.run([sys.executable, "scripts/train.py", "--help"], capture_output=True, text=True,
                           cwd=train.ROOT).stdout
    assert "{" + ",".join(ALGOS) + "}" in usage  # the command line offers every one


def test_every_refused_key_and_every_unknown_key_is_named_before_anything_is_built(tmp_path):
    ppo = algorithm_class("ppo")
    for key in REFUSED_KEYS:
        with pytest.raises(ZooKeyError, match=f"'{key}' is refused"):
            run_settings({**BASE, key: {}}, ppo)
    with pytest.raises(ZooKeyError, match=r"\['frame_stak', 'gama'\] are neither"):
        run_settings({**BASE, "frame_stak": 4, "gama": 0.9}, ppo)
    with pytest.raises(ZooKeyError, match="learning_starts"):  # an argument of TQC's, not of PPO's
        run_settings({**BASE, "learning_starts": 10}, ppo)
    with pytest.raises(ValueError, match="frame_stack must be a positive integer"):
        run_settings({**BASE, "frame_stack": 2.5}, ppo)
    with pytest.raises(ZooKeyError, match="'seed' is set by the run's --seed"):
        run_settings({**BASE, "seed": 3}, ppo)
    with pytest.raises(ZooKeyError, match="PPO takes none"):  # action noise is an off-policy learner's
        run_settings({**BASE, "noise_type": "normal", "noise_std": 0.1}, ppo)
    with pytest.raises(ZooKeyError, match="go together"):
        run_settings({**COMMON, "noise_type": "normal"}, algorithm_class("tqc"))
    with pytest.raises(train.TrainingError, match="neither"):  # train() refuses it before a model is made
        train.train(TASK, "ppo", {**BASE, "nsteps": 64}, tmp_path / "bad", total_steps=64, progress=False)
    assert not (tmp_path / "bad" / "model.zip").exists()


def test_the_keys_rl_zoo3_honours_are_honoured():
    tqc = algorithm_class("tqc")
    s = run_settings({**COMMON, "noise_type": "normal", "noise_std": 0.1, "train_freq": [1, "episode"],
                      "learning_rate": "lin_0.001", "policy": "sb3_contrib.tqc.policies.MlpPolicy"}, tqc)
    assert s.algo_kwargs["train_freq"] == (1, "episode")
    assert s.algo_kwargs["learning_rate"](0.5) == pytest.approx(0.0005)
    assert np.allclose(s.algo_kwargs["action_noise"]._sigma, 0.1) and "noise_type" not in s.algo_kwargs
    assert s.policy is algorithm_class("tqc").policy_aliases["MlpPolicy"]
    assert "gamma" not in s.normalize  # VecNormalize's default then, as in rl-zoo3
    ppo = run_settings({**BASE, "gamma": 0.998, "clip_range_vf": "lin_0.2"}, algorithm_class("ppo"))
    assert ppo.normalize["gamma"] == 0.998  # VecNormalize's return discount is the algorithm's, as in rl-zoo3
    assert ppo.algo_kwargs["clip_range_vf"](1.0) == pytest.approx(0.2)


def test_a_yaml_naming_a_torch_class_stays_json_until_the_run_parses_it(tmp_path):
    import json

    import torch

    path = tmp_path / "h.yml"
    path.write_text(f"{TASK}:\n  policy_kwargs: \"dict(activation_fn=nn.ReLU, net_arch=[8])\"\n"
                    "  normalize: \"dict(norm_obs=True)\"\n")
    hp = load_hyperparams(path, TASK)
    assert hp["normalize"] == {"norm_obs": True} and isinstance(hp["policy_kwargs"], str)
    json.dumps(hp)  # a sweep's trial and a run's metadata hold the entry
    assert run_settings(hp, algorithm_class("ppo")).policy_kwargs == {"activation_fn": torch.nn.ReLU,
                                                                       "net_arch": [8]}
    with pytest.raises(ValueError, match="only attributes of torch"):
        run_settings({"policy_kwargs": "dict(a=os.system)"}, algorithm_class("ppo"))


def test_vec_env_wrapper_frame_stack_and_callback_are_built(tmp_path):
    from stable_baselines3.common.vec_env import VecCheckNan, VecFrameStack, VecNormalize

    hp = {**BASE, "frame_stack": 4, "vec_env_wrapper": ["stable_baselines3.common.vec_env.VecCheckNan"]}
    venv = train.make_envs(TASK, hp, 1, seed=0, vec_env="dummy",
                           settings=run_settings(hp, algorithm_class("ppo")))
    try:
        assert isinstance(venv, VecFrameStack) and isinstance(venv.venv, VecNormalize)
        assert isinstance(venv.venv.venv, VecCheckNan)  # inside the normalisation, as rl-zoo3 puts it
        assert venv.observation_space.shape == (4 * 18,)
        first = venv.reset()
        assert np.all(first[0, :54] == 0) and np.any(first[0, 54:] != 0)
    finally:
        venv.close()
    # A callback from the entry: stop after the first episode, long before the 4096 steps asked for.
    _, meta = tiny_run(tmp_path, "ppo", steps=4096, callback=[
        {"stable_baselines3.common.callbacks.StopTrainingOnMaxEpisodes": {"max_episodes": 1}}])
    assert meta["steps"] < 1024


def test_a_policy_whose_action_depends_on_its_memory_is_evaluated_with_that_memory():
    class Counter:
        """Squeezes harder (rho_A) for the first 4 steps of an episode, then less: only its memory says when."""

        starts = []

        def predict(self, observation, state=None, episode_start=None, deterministic=False):
            self.starts.append(bool(episode_start[0]))
            count = 0 if episode_start[0] or state is None else state
            return np.array([1.0 if count < 4 else 0.5, 0.5], np.float32), count + 1

    env = gym.make(TASK)
    seen = []
    run_episode(env, Counter(), 100, on_step=lambda *step: seen.append(step[-1]["rho_a"]))
    top = gym.make(TASK).unwrapped.max_rho_a
    assert seen[:4] == [top] * 4 and seen[4:] == [0.5 * top] * (len(seen) - 4) and len(seen) > 10
    assert Counter.starts[0] and not any(Counter.starts[1:])
    env.close()


def sb3_actions(folder, seed: int, carry: bool) -> list:
    """The offsets (info's rho_a, rho_phi) stable-baselines3's own way: the model on its vector env (VecNormalize
    from the saved statistics, VecFrameStack if trained with it) with the state and episode starts carried as
    ``evaluate_policy`` carries them, or (``carry=False``) thrown away at every step."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecFrameStack, VecNormalize

    policy = LearnedPolicy(folder)
    hp = policy.metadata["hyperparams"]
    venv = make_vec_env(TASK, 1, env_kwargs=hp["env_kwargs"], wrapper_class=train.wrapper_class(hp["env_wrapper"]))
    venv = VecNormalize.load(str(folder / "vecnormalize.pkl"), venv)
    venv.training, venv.norm_reward = False, False
    if policy.frame_stack:
        venv = VecFrameStack(venv, policy.frame_stack)
    venv.seed(seed)
    obs, state, start, out = venv.reset(), None, np.ones(1, bool), []
    while True:
        action, state = policy.model.predict(obs, state=state if carry else None, episode_start=start,
                                             deterministic=True)
        obs, _, done, infos = venv.step(action)
        start = done
        out.append((infos[0]["rho_a"], infos[0]["rho_phi"]))
        if done[0]:
            venv.close()
            return out


@pytest.mark.parametrize("algo", ["ppo_lstm", "ppo"])
def test_a_saved_policy_with_memory_is_evaluated_as_stable_baselines3_evaluates_it(runs, algo):
    folder, meta = runs[algo]
    policy = LearnedPolicy(folder)
    assert policy.has_memory and policy.observation_size == 18
    assert meta["algo"] == algo and meta["algorithm"] == class_name(algo)
    env = gym.make(TASK, **policy.env_kwargs)
    ours = []
    run_episode(env, policy, 100, on_step=lambda *step: ours.append((step[-1]["rho_a"], step[-1]["rho_phi"])))
    env.close()
    assert ours == sb3_actions(folder, 100, carry=True)
    if algo == "ppo_lstm":  # the memory matters: thrown away, the actions differ
        assert sb3_actions(folder, 100, carry=False) != ours
        assert meta["vec_env"] == "ThreadVecEnv" and meta["n_envs"] == 2
        from snake_gym.recurrent import SequenceLstmPolicy  # trained and saved as the entry's MlpLstmPolicy

        assert type(policy.model.policy) is SequenceLstmPolicy


def test_tqc_trains_saves_and_evaluates(runs):
    folder, meta = runs["tqc"]
    policy = LearnedPolicy(folder)
    assert meta["algorithm"] == "TQC" and not policy.has_memory and meta["steps"] == 128
    record = run_episode(gym.make(TASK, **policy.env_kwargs), policy, 100)
    assert record.steps > 0 and np.isfinite(record.episode_return)


class Scripted:
    """Stands in for a one-world vector env: each step's (climb, done, truncated) from a script, reward 1."""

    def __init__(self, script):
        import gymnasium.spaces as spaces

        self.script, self.t = script, 0
        self.num_envs, self.observation_space = 1, spaces.Box(-1, 1, (1,))
        self.action_space, self.render_mode = spaces.Box(-1, 1, (1,)), None
        self.reset_infos = [{"climb_height": 0.0}]

    def get_attr(self, name, indices=None):
        return [getattr(self, name)]

    def reset(self):
        return np.zeros((1, 1))

    def step_async(self, actions):
        pass

    def step_wait(self):
        climb, done, truncated = self.script[self.t]
        self.t += 1
        info = {"climb_height": climb, "TimeLimit.truncated": truncated}
        return np.zeros((1, 1)), np.ones(1), np.array([done]), [info]


def test_potential_based_shaping_adds_the_discounted_difference_and_nothing_at_an_absorbing_end():
    from snake_gym.sb3 import VecPotentialShaping

    # an episode climbing 0.1, 0.3 then terminated at 0.2; the next truncated at 0.5
    script = [(0.1, False, False), (0.3, False, False), (0.2, True, False), (0.5, True, True)]
    venv = VecPotentialShaping(Scripted(script), weight=10.0, gamma=0.9)
    venv.reset()
    rewards = [float(venv.step(np.zeros((1, 1)))[1][0]) for _ in script]
    expected = [1 + 0.9 * 1 - 0, 1 + 0.9 * 3 - 1, 1 + 0.0 - 3, 1 + 0.9 * 5 - 0]  # Phi = 10 * climb; 0 when absorbed
    np.testing.assert_allclose(rewards, expected)
    # at gamma 1 an episode's shaping sums to Phi(end) - Phi(start): 0 when it terminates
    venv = VecPotentialShaping(Scripted(script[:3]), weight=10.0, gamma=1.0)
    venv.reset()
    assert sum(float(venv.step(np.zeros((1, 1)))[1][0]) - 1 for _ in range(3)) == pytest.approx(0.0)
    with pytest.raises(ValueError, match="gamma"):
        VecPotentialShaping(Scripted(script), gamma=0.0)


def test_shaping_on_the_thread_vector_env_reads_each_worlds_climb():
    from snake_gym.envs.family import FamilyDistribution
    from snake_gym.sb3 import ThreadVecEnv, VecPotentialShaping

    short = FamilyDistribution("train", kinds=("constant",)).scaled(0.15)
    raw = ThreadVecEnv(snake_gym.FAMILY_ID, 2, env_kwargs={"contexts": short}, seed=3)
    shaped = VecPotentialShaping(ThreadVecEnv(snake_gym.FAMILY_ID, 2, env_kwargs={"contexts": short}, seed=3),
                                 weight=5.0, gamma=0.99)
    raw.reset(), shaped.reset()
    phi, ends = np.zeros(2), 0
    for _ in range(80):
        a = np.full((2, 2), 0.2, np.float32)
        _, r, d, infos = raw.step(a)
        _, s, d2, _ = shaped.step(a)
        assert np.array_equal(d, d2)
        nxt = np.array([5.0 * i["climb_height"] for i in infos])
        nxt[d & ~np.array([i["TimeLimit.truncated"] for i in infos])] = 0.0
        np.testing.assert_allclose(s - r, 0.99 * nxt - phi, atol=1e-12)
        phi = np.where(d, 0.0, nxt)
        ends += int(d.sum())
    assert ends >= 2  # episodes ended and restarted from Phi = 0
    raw.close(), shaped.close()


def test_frames_restart_per_row_of_a_batch(runs):
    policy = LearnedPolicy(runs["ppo"][0])  # 3 frames of 18
    first = np.arange(36, dtype=np.float32).reshape(2, 18)
    frames = policy._stacked(first, None, np.ones(2, bool))
    assert np.all(frames[:, :36] == 0) and np.array_equal(frames[:, 36:], first)
    second = first + 100
    frames = policy._stacked(second, frames, np.array([True, False]))
    assert np.all(frames[0, :36] == 0) and np.array_equal(frames[0, 36:], second[0])  # row 0 began again
    assert np.all(frames[1, :18] == 0) and np.array_equal(frames[1, 18:36], first[1])  # row 1 goes on
    assert np.array_equal(frames[1, 36:], second[1])


def test_an_off_policy_run_resumes_with_its_replay_buffer_or_not_at_all(tmp_path):
    import pickle

    run, _ = tiny_run(tmp_path, "tqc", steps=128, checkpoint_freq=64)
    meta = train.train(TASK, "tqc", TINY["tqc"], run, total_steps=192, n_envs=1, eval_freq=10**6,
                       checkpoint_freq=64, progress=False, resume=str(run / "checkpoints" / "rl_model_64_steps.zip"))
    assert meta["steps"] == 192
    sizes = {}
    for steps in (64, 128):
        with open(run / "checkpoints" / f"rl_model_replay_buffer_{steps}_steps.pkl", "rb") as f:
            sizes[steps] = pickle.load(f).size()
    # a checkpoint is taken before its step's transition is stored (SB3's order): 63 at 64 steps; the resumed
    # run's buffer at 128 holds those 63 and its own 63, where one resumed without its buffer would hold 63
    assert sizes[64] == 63 and sizes[128] == 2 * sizes[64]
    (run / "checkpoints" / "rl_model_replay_buffer_128_steps.pkl").unlink()
    with pytest.raises(train.TrainingError, match="no replay buffer beside"):
        train.train(TASK, "tqc", TINY["tqc"], run, total_steps=256, n_envs=1, progress=False,
                    resume=str(run / "checkpoints" / "rl_model_128_steps.zip"))
