# Issue 38's screening: sb3-contrib's TQC on the family, off-policy with SAC's automatic entropy (the
# exploration's weight is learned, not set; its policy's initial spread is SAC's own, wider than the PPO
# entries' log_std_init -0.5, which TQC would read only with gSDE), residual on the best single fixed rho as
# the PPO entries are; gamma 0.998.  One gradient step per vector step of 8 worlds (train_freq 1,
# gradient_steps 1), to keep its steps' cost near PPO's: 3.65 ms a step over its first 6000 (2000 before
# learning starts) against PPO's 3.26 ms, one run each on 2 cores (the campaign's wall times are the figures).
SnakeGym/PoleFamily-v1:
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  n_envs: 8
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  env_kwargs:
    phase_reference: command
  env_wrapper:
    - snake_gym.wrappers.ResidualAction:
        baseline: fixed rho (family)
        scale: 0.5
  learning_rate: !!float 3e-4
  buffer_size: 300000
  batch_size: 256
  learning_starts: 10000
  train_freq: 1
  gradient_steps: 1
  gamma: 0.998
  tau: 0.005
  policy_kwargs: "dict(net_arch=[64, 64], n_critics=2, n_quantiles=25)"
