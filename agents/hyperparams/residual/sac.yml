# Residual SAC: the network's action is added to a model-based prior that is part
# of the agent (agents.wrappers.ArmComputedTorque: a computed-torque PD on the
# nominal arm, no payload).  Conventions as in ../sac.yml (rl-baselines3-zoo);
# `python -m train --algo sac --conf-file agents/hyperparams/residual/sac.yml ...`.
# Agents trained from this file form the group "sac-res" (agents.groups).
# Small nets and batched updates: SAC runs ~200 env steps/s on one core here.
TwoLinkArmTracking-v0:
  n_envs: 1
  n_timesteps: !!float 1.2e5
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  env_wrapper:
    - agents.wrappers.ArmTrackingError
    - agents.wrappers.ArmComputedTorque: {omega: 50.0, zeta: 1.0, scale: 0.1}
    - agents.wrappers.ArmTrackingReward: {sigma_fine_deg: 0.1, sigma_coarse_deg: 2.0}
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

DoublePendulumBalance-v0:
  n_envs: 1
  n_timesteps: !!float 1.2e5
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  env_wrapper:
    - agents.wrappers.PendulumStartCurriculum: {start_deg: [2.0, 5.0], full_deg: [10.0, 30.0], ramp_steps: 60000}
    - agents.wrappers.PendulumStateFeedback: {scale: 1.0, gate: 3.0, blend: true}
    - agents.wrappers.PendulumAliveBonus: {alive_bonus: 5.0, w1: 0.5, wv: 0.5, w_rate: 0.1, w_wall: 1.5, wall_deg: 5.0, w_dtau: 2.0}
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
