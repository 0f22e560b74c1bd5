"""RecurrentPPO's policy with whole sequences through the LSTM (snake_gym.recurrent): the same outputs and
gradients as sb3-contrib's step-by-step loop on a real rollout's minibatches (episode starts and all), acting
to the last bit, in one LSTM call per sequence batch, and the one the entries' MlpLstmPolicy trains with."""

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from sb3_contrib import RecurrentPPO
from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy
from stable_baselines3.common.env_util import make_vec_env

from snake_gym.recurrent import SequenceLstmPolicy
from snake_gym.zoo import run_settings

KWARGS = dict(lstm_hidden_size=8, enable_critic_lstm=True, net_arch=dict(pi=[8], vf=[8]))


@pytest.fixture(scope="module")
def trained():
    """A RecurrentPPO of the sequence policy after two updates on 3 worlds of 13-step episodes (so its last
    rollout has episode starts inside the minibatches), and sb3-contrib's own policy with the same weights."""
    th.manual_seed(0)
    env = make_vec_env(lambda: gym.make("Pendulum-v1", max_episode_steps=13), n_envs=3, seed=0)
    model = RecurrentPPO(SequenceLstmPolicy, env, n_steps=32, batch_size=48, n_epochs=1, seed=0,
                         policy_kwargs=KWARGS)
    model.learn(192)
    stock = RecurrentActorCriticPolicy(env.observation_space, env.action_space, lambda _: 1e-3, **KWARGS)
    stock.load_state_dict(model.policy.state_dict())
    stock.set_training_mode(False)
    model.policy.set_training_mode(False)
    return model, stock


def _lstm_calls(policy):
    calls = []
    policy.lstm_actor.register_forward_hook(lambda *_: calls.append(1))
    return calls


def _evaluate(policy, data, starts=None):
    values, log_prob, entropy = policy.evaluate_actions(
        data.observations, data.actions, data.lstm_states, data.episode_starts if starts is None else starts)
    return values, log_prob, entropy


def test_a_rollouts_minibatches_give_sb3_contribs_values_log_probs_and_gradients(trained):
    model, stock = trained
    batches = list(model.rollout_buffer.get(batch_size=48))
    assert len(batches) == 2
    fast_calls, stock_calls = _lstm_calls(model.policy), _lstm_calls(stock)
    for data in batches:
        # the data exercise the reset: episode starts at the first step of some sequences, with stored states
        # from the episode before (that the reset must clear)
        assert data.episode_starts.sum() > 0 and (data.mask == 0).any()  # starts, and padded sequences
        without = _evaluate(stock, data, starts=th.zeros_like(data.episode_starts))
        assert not th.allclose(without[0], _evaluate(stock, data)[0])
        outs = []
        for policy in (model.policy, stock):
            policy.zero_grad()
            values, log_prob, entropy = _evaluate(policy, data)
            (values.sum() + log_prob.sum()).backward()
            outs.append((values.detach(), log_prob.detach(),
                         {n: p.grad.clone() for n, p in policy.named_parameters() if p.grad is not None}))
        (v1, l1, g1), (v2, l2, g2) = outs
        th.testing.assert_close(v1, v2, rtol=1e-5, atol=1e-6)
        th.testing.assert_close(l1, l2, rtol=1e-5, atol=1e-6)
        assert g1.keys() == g2.keys() and any(n.startswith("lstm_actor") for n in g1)
        for name in g1:
            th.testing.assert_close(g1[name], g2[name], rtol=1e-4, atol=1e-6, msg=name)
    # one LSTM call per pass, where sb3-contrib's loop makes one per step of the longest sequence (its three
    # passes a batch: without the starts, with them, with the gradient)
    assert len(fast_calls) == len(batches) and len(stock_calls) >= 3 * 5 * len(batches)


def test_acting_gives_sb3_contribs_actions_to_the_last_bit(trained):
    model, stock = trained
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(3, 3)).astype(np.float32)
    state_fast = state_stock = None
    for step in range(6):
        starts = np.array([step == 0, step == 3, False])  # a new episode in one world mid-way
        a1, state_fast = model.policy.predict(obs, state_fast, episode_start=starts, deterministic=True)
        a2, state_stock = stock.predict(obs, state_stock, episode_start=starts, deterministic=True)
        assert np.array_equal(a1, a2)
        assert all(np.array_equal(x, y) for x, y in zip(state_fast, state_stock))
        obs = obs + a1[:, :1]


def test_the_values_of_one_step_as_a_rollout_asks_for_them_are_sb3_contribs_to_the_last_bit(trained):
    model, stock = trained
    obs = th.as_tensor(np.random.default_rng(1).normal(size=(3, 3)), dtype=th.float32)
    states = model.rollout_buffer.get(batch_size=48).__next__().lstm_states
    n = 3
    vf = tuple(s[:, :n].contiguous() for s in states.vf)
    for starts in (th.zeros(n), th.tensor([1.0, 0.0, 1.0])):  # the terminal observations' and the last values'
        assert th.equal(model.policy.predict_values(obs, vf, starts), stock.predict_values(obs, vf, starts))


def test_an_episode_start_inside_a_sequence_goes_step_by_step_as_sb3_contrib_does(trained):
    model, stock = trained
    (data, *_) = model.rollout_buffer.get(batch_size=48)
    n_seq = data.lstm_states.pi[0].shape[1]
    starts = data.episode_starts.clone().reshape(n_seq, -1)
    starts[0, 1] = 1.0  # a second episode start in the first sequence: not a buffer's, a caller's batch
    starts = starts.flatten()
    for a, b in zip(_evaluate(model.policy, data, starts), _evaluate(stock, data, starts)):
        assert th.equal(a, b)


def test_the_entries_mlplstmpolicy_is_the_sequence_policy_for_recurrent_ppo_only():
    assert run_settings({"policy": "MlpLstmPolicy"}, RecurrentPPO).policy is SequenceLstmPolicy
    named = "sb3_contrib.common.recurrent.policies.RecurrentActorCriticPolicy"
    assert run_settings({"policy": named}, RecurrentPPO).policy is RecurrentActorCriticPolicy  # a class named wins
    from stable_baselines3 import PPO

    assert run_settings({"policy": "MlpPolicy"}, PPO).policy == "MlpPolicy"


def test_a_run_checkpointed_with_sb3_contribs_policy_resumes_with_the_sequence_policy(tmp_path):
    """A campaign trial cut short before the entries' MlpLstmPolicy became the sequence policy goes on with it
    (the same parameters), and its final model is saved with it."""
    from snake_gym import training
    from snake_gym.learned import LearnedPolicy

    task = "SnakeGym/PoleClimb-v2"
    base = training.load_hyperparams(training.default_hyperparams("ppo"), task)
    hp = {**{k: base[k] for k in ("normalize", "env_kwargs", "env_wrapper")}, "n_steps": 32, "batch_size": 32,
          "n_epochs": 1, "policy_kwargs": "dict(lstm_hidden_size=8, net_arch=dict(pi=[8], vf=[8]))"}
    named = "sb3_contrib.common.recurrent.policies.RecurrentActorCriticPolicy"
    run = tmp_path / "run"
    training.train(task, "ppo_lstm", {**hp, "policy": named}, run, total_steps=64, n_envs=1, eval_freq=10**6,
                   checkpoint_freq=32, progress=False)
    assert type(LearnedPolicy(run).model.policy) is RecurrentActorCriticPolicy
    meta = training.train(task, "ppo_lstm", {**hp, "policy": "MlpLstmPolicy"}, run, total_steps=96, n_envs=1,
                          eval_freq=10**6, checkpoint_freq=32, progress=False, resume="latest")
    assert meta["resumed_at"] == [64] and meta["steps"] == 96
    assert type(LearnedPolicy(run).model.policy) is SequenceLstmPolicy
    assert [seg["policy"].rsplit(".", 1)[-1] for seg in meta["segments"]] == ["RecurrentActorCriticPolicy",
                                                                               "SequenceLstmPolicy"]
    # any other class than the checkpoint's is refused before anything is built (the run goes on with its own)
    other = "sb3_contrib.common.recurrent.policies.RecurrentActorCriticCnnPolicy"
    with pytest.raises(training.TrainingError, match="trained with the policy .*SequenceLstmPolicy, the entry names "
                                                     ".*RecurrentActorCriticCnnPolicy"):
        training.train(task, "ppo_lstm", {**hp, "policy": other}, run, total_steps=128, n_envs=1, eval_freq=10**6,
                       checkpoint_freq=32, progress=False, resume="latest")
    assert training.resumed_policy(training.latest_checkpoint(run), "MlpLstmPolicy") is None  # a name: its own
