# Issue 38's screening (snake_gym.sweep.campaign): PPO on the family, residual on the best single fixed rho as
# the shipped generalist was, with the remedies the hidden check pointed at.  Against ppo.yml's PoleFamily-v1:
# gamma 0.998 (a bonus 600 steps away weighed 0.30, not 0.05), log_std_init -0.5 (sigma 0.61 on the residual's
# action: about 0.09 rad on rho_A through the scale 0.5 and max_rho_A 0.3, the size of the widening's need,
# where -1.5 gave 0.03) and ent_coef 0.001, 1M steps.  The variants add frame_stack or the curriculum
# (--hp overrides); the exploration and the horizon are then tuned on the validation split.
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
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.998
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.001
  policy_kwargs: "dict(log_std_init=-0.5, net_arch=[64, 64])"
