# Pure (no model prior) SAC of 14 Dec 2026: the searches' base file (agents/sweeps/sac-*.yml) and the
# shipped pure SAC agents.  Conventions as in ../sac.yml (rl-baselines3-zoo's, batched updates:
# train_freq 8 / gradient_steps 4, so SAC runs ~400 env steps/s on one core here).
# Pendulum: the training episode design of pure/td3.yml (a touch of the stop after having left it
# ends the episode after a 3 s grace, every surviving step worth > 0), which made td3-dip-s0 balance.
# Arm: the fine error observation (ArmFineError) and a fine Laplace kernel of the error.
DoublePendulumBalance-v0:
  env_wrapper:
    - agents.wrappers.PendulumAliveBonus: {alive_bonus: 3.0, w1: 0.5, wv: 0.5, w_rate: 0.1, w_wall: 1.0, wall_deg: 6.0, terminate_on_touch: true, touch_grace_s: 3.0, touch_from_step: 20000}
    - agents.wrappers.ActionScale: {scale: 0.5}
  n_envs: 1
  n_timesteps: !!float 3e5
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  learning_rate: !!float 1e-3
  buffer_size: 300000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 8
  gradient_steps: 4
  learning_starts: 5000
  policy_kwargs: "dict(net_arch=[128, 128])"
  env_kwargs:
    control_hz: 50.0
    episode_s: 10.0
    terminate_fall_deg: 45.0

TwoLinkArmTracking-v0:
  n_envs: 1
  n_timesteps: !!float 2e5
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  env_wrapper:
    - agents.wrappers.ArmTrackingError
    - agents.wrappers.ArmFineError
    - agents.wrappers.ArmTrackingReward: {sigma_fine_deg: 0.3, sigma_coarse_deg: 30.0}
  learning_rate: !!float 1e-3
  buffer_size: 300000
  batch_size: 256
  gamma: 0.98
  tau: 0.005
  train_freq: 8
  gradient_steps: 4
  learning_starts: 5000
  policy_kwargs: "dict(net_arch=[128, 128])"
  env_kwargs:
    control_hz: 100.0
