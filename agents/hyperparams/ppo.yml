# PPO hyperparameters in rl-baselines3-zoo's conventions, keyed by env id.
# Each env-id section holds its env_kwargs, where rl_zoo3 reads them too: the same file trains
# the same task with python -m train and python -m rl_zoo3.train (docs/sweeps.md, "rl-baselines3-zoo").
DoublePendulumBalance-v0:
  env_wrapper:
    - agents.wrappers.PendulumAliveBonus: {alive_bonus: 2.0, w1: 0.5, wv: 0.5}
  n_envs: 8
  n_timesteps: !!float 3e5
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 512
  batch_size: 256
  gamma: 0.99
  gae_lambda: 0.95
  n_epochs: 10
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.0)"
  # env keyword arguments: read by python -m train and by rl_zoo3 (ExperimentManager's env_kwargs)
  env_kwargs:
    control_hz: 50.0
    episode_s: 10.0
    terminate_fall_deg: 45.0

TwoLinkArmTracking-v0:
  n_envs: 8
  n_timesteps: !!float 1.5e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  env_wrapper:
    - agents.wrappers.ArmTrackingError
    - agents.wrappers.ArmTrackingReward: {sigma_fine_deg: 1.0, sigma_coarse_deg: 30.0}
  n_steps: 512
  batch_size: 256
  gamma: 0.98
  gae_lambda: 0.95
  n_epochs: 10
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.5)"
  # env keyword arguments: read by python -m train and by rl_zoo3 (ExperimentManager's env_kwargs)
  env_kwargs:
    control_hz: 100.0
