# Pure (no model prior) TD3, of 13 Dec 2026 (agents/EXPERIMENTS.md, "Payload mix, pure observation design, TD3").
# Conventions as in ../td3.yml (rl-baselines3-zoo's, its PyBullet entries scaled down for one
# shared core); `python -m train --algo td3 --conf-file agents/hyperparams/pure/td3.yml ...`.
# Pendulum: touching the stop again after having left it ends the episode (after a 3 s grace
# for recovering from random starts, and after the first 20k steps of each env), and every
# surviving step is worth > 0, so a touch costs all the remaining alive bonus.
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
  noise_type: 'normal'
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[128, 128])"

TwoLinkArmTracking-v0:
  n_envs: 1
  n_timesteps: !!float 2.5e5
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  env_wrapper:
    - agents.wrappers.ArmTrackingError
    - agents.wrappers.ArmTrackingReward: {sigma_fine_deg: 1.0, sigma_coarse_deg: 30.0}
  learning_rate: !!float 1e-3
  buffer_size: 300000
  batch_size: 256
  gamma: 0.98
  tau: 0.005
  train_freq: 8
  gradient_steps: 4
  learning_starts: 5000
  noise_type: 'normal'
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[128, 128])"

env_kwargs:
  DoublePendulumBalance-v0:
    control_hz: 50.0
    episode_s: 10.0
    terminate_fall_deg: 45.0
  TwoLinkArmTracking-v0:
    control_hz: 100.0
