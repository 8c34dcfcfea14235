# Pure (no model prior) PPO, of 13 Dec 2026 (agents/EXPERIMENTS.md, "Payload mix, pure observation design, TD3").
# Conventions as in ../ppo.yml; `python -m train --algo ppo --conf-file agents/hyperparams/pure/ppo.yml ...`.
# New against ../ppo.yml: observation wrappers that magnify small deviations (PendulumFineObs,
# ArmFineError: VecNormalize's spread over training makes them tiny otherwise), a smaller
# initial action noise, wider nets, longer training.
DoublePendulumBalance-v0:
  env_wrapper:
    - agents.wrappers.PendulumFineObs
    - agents.wrappers.PendulumAliveBonus: {alive_bonus: 5.0, w1: 0.5, wv: 0.5, w_rate: 0.1, w_wall: 1.5, wall_deg: 5.0, w_dtau: 2.0}
    - agents.wrappers.ActionScale: {scale: 0.5}
  n_envs: 8
  n_timesteps: !!float 1.5e6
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
  policy_kwargs: "dict(net_arch=[128, 128], log_std_init=-2.0)"

TwoLinkArmTracking-v0:
  n_envs: 8
  n_timesteps: !!float 2e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  env_wrapper:
    - agents.wrappers.ArmTrackingError
    - agents.wrappers.ArmFineError
    - agents.wrappers.ArmTrackingReward: {sigma_fine_deg: 0.3, sigma_coarse_deg: 30.0}
  n_steps: 512
  batch_size: 256
  gamma: 0.98
  gae_lambda: 0.95
  n_epochs: 10
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[128, 128], log_std_init=-1.5)"

env_kwargs:
  DoublePendulumBalance-v0:
    control_hz: 50.0
    episode_s: 10.0
    terminate_fall_deg: 45.0
  TwoLinkArmTracking-v0:
    control_hz: 100.0
