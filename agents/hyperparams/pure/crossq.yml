# Pure (no model prior) CrossQ (sb3-contrib; Bhatt et al. 2024: batch-renormalised critics, no target
# networks, one gradient step per env step), 14 Dec 2026: pure/sac.yml's training episode design, observations
# and rewards with CrossQ's own update scheme (train_freq 1, gradient_steps 1, policy_delay 3) and its
# wider critics narrowed for one CPU core (qf [512, 512] instead of [1024, 1024]).
# `python -m train --algo crossq --conf-file agents/hyperparams/pure/crossq.yml ...`.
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
  train_freq: 1
  gradient_steps: 1
  policy_delay: 3
  learning_starts: 5000
  policy_kwargs: "dict(net_arch=dict(pi=[256, 256], qf=[512, 512]))"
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
  train_freq: 1
  gradient_steps: 1
  policy_delay: 3
  learning_starts: 5000
  policy_kwargs: "dict(net_arch=dict(pi=[256, 256], qf=[512, 512]))"
  env_kwargs:
    control_hz: 100.0
