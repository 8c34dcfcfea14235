# Residual PPO: the network's action is added to a model-based prior that is part
# of the agent (agents.wrappers.ArmComputedTorque: a computed-torque PD on the
# nominal arm, no payload; agents.wrappers.PendulumStateFeedback: the paper's
# state feedback, dip-sfc).  Conventions as in ../ppo.yml (rl-baselines3-zoo);
# `python -m train --algo ppo --conf-file agents/hyperparams/residual/ppo.yml ...`.
# Agents trained from this file form the group "ppo-res" (agents.groups).
TwoLinkArmTracking-v0:
  n_envs: 8
  n_timesteps: !!float 6e5
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  env_wrapper:
    - agents.wrappers.ArmTrackingError
    - agents.wrappers.ArmComputedTorque: {omega: 50.0, zeta: 1.0, scale: 0.1}
    - agents.wrappers.ArmTrackingReward: {sigma_fine_deg: 0.1, sigma_coarse_deg: 2.0}
  n_steps: 512
  batch_size: 256
  gamma: 0.98
  gae_lambda: 0.95
  n_epochs: 10
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.0)"
  # env keyword arguments: read by python -m train and by rl_zoo3 (ExperimentManager's env_kwargs)
  env_kwargs:
    control_hz: 100.0

DoublePendulumBalance-v0:
  n_envs: 8
  n_timesteps: !!float 4.8e5  # seed 0 peaked here; 540k-600k lean on the stop from some starts
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  env_wrapper:
    - agents.wrappers.PendulumStartCurriculum: {start_deg: [2.0, 5.0], full_deg: [10.0, 30.0], ramp_steps: 50000}
    - agents.wrappers.PendulumStateFeedback: {scale: 1.0, gate: 3.0, blend: true}
    - agents.wrappers.PendulumAliveBonus: {alive_bonus: 5.0, w1: 0.5, wv: 0.5, w_rate: 0.1, w_wall: 1.5, wall_deg: 5.0, w_dtau: 2.0}
  n_steps: 512
  batch_size: 256
  gamma: 0.99
  gae_lambda: 0.95
  n_epochs: 10
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.5)"
  # env keyword arguments: read by python -m train and by rl_zoo3 (ExperimentManager's env_kwargs)
  env_kwargs:
    control_hz: 50.0
    episode_s: 10.0
    terminate_fall_deg: 45.0
