# SAC hyperparameters in rl-baselines3-zoo's conventions, keyed by env id.
# Each env-id section holds its env_kwargs, where rl_zoo3 reads them too: the same file trains
# the same task with python -m train and python -m rl_zoo3.train (docs/sweeps.md, "rl-baselines3-zoo").
# Small nets and batched updates (train_freq/gradient_steps): SAC with default
# [256, 256] nets runs at ~40-50 gradient steps/s on one core here.
DoublePendulumBalance-v0:
  env_wrapper:
    - agents.wrappers.PendulumAliveBonus: {alive_bonus: 4.0, w1: 2.0, wv: 4.0, w_rate: 0.2}
    - agents.wrappers.ActionScale: {scale: 0.5}
  n_envs: 1
  n_timesteps: !!float 6e4
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  learning_rate: !!float 1e-3
  buffer_size: 300000
  batch_size: 256
  gamma: 0.99
  tau: 0.02
  train_freq: 8
  gradient_steps: 4
  learning_starts: 2000
  policy_kwargs: "dict(net_arch=[64, 64])"
  # env keyword arguments: read by python -m train and by rl_zoo3 (ExperimentManager's env_kwargs)
  env_kwargs:
    control_hz: 50.0
    episode_s: 10.0
    terminate_fall_deg: 45.0
    stop_penalty: 2.0
    torque_cost: 0.1

TwoLinkArmTracking-v0:
  n_envs: 1
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  env_wrapper:
    - agents.wrappers.ArmTrackingError
    - agents.wrappers.ArmTrackingReward: {sigma_fine_deg: 1.0, sigma_coarse_deg: 30.0}
  learning_rate: !!float 1e-3
  buffer_size: 300000
  batch_size: 256
  gamma: 0.98
  tau: 0.02
  train_freq: 8
  gradient_steps: 4
  learning_starts: 2000
  policy_kwargs: "dict(net_arch=[64, 64])"
  # env keyword arguments: read by python -m train and by rl_zoo3 (ExperimentManager's env_kwargs)
  env_kwargs:
    control_hz: 100.0
