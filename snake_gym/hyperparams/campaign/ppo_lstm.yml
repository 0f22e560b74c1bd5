# Issue 38's screening: sb3-contrib's RecurrentPPO (rl-zoo3's ppo_lstm) on the family, the PPO entry's settings
# (campaign/ppo.yml) with an LSTM of 64 units before the policy's and the value's layers (rl-zoo3's
# ppo_lstm.yml gives its continuous-control entries lstm_hidden_size 64 and a critic LSTM of its own).
SnakeGym/PoleFamily-v1:
  n_timesteps: !!float 1e6
  policy: MlpLstmPolicy
  n_envs: 8
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  env_kwargs:
    phase_reference: command
  env_wrapper:
    - snake_gym.wrappers.ResidualAction:
        baseline: fixed rho (family)
        scale: 0.5
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.998
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.001
  policy_kwargs: "dict(log_std_init=-0.5, lstm_hidden_size=64, enable_critic_lstm=True, net_arch=dict(pi=[64], vf=[64]))"
