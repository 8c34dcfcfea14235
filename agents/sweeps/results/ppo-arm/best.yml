# ppo hyperparameters from sweep ppo-arm-optuna (sweep file sha256 a86e67fe9129), best trial e8c11b15: score = -0.01725
# train with: python -m train --algo ppo --env TwoLinkArmTracking-v0 --conf-file best.yml
TwoLinkArmTracking-v0:
  n_envs: 8
  n_timesteps: 400000.0
  policy: MlpPolicy
  normalize: '{''norm_obs'': True, ''norm_reward'': True}'
  env_wrapper:
  - agents.wrappers.ArmTrackingError
  - agents.wrappers.ArmFineError
  - agents.wrappers.ArmTrackingReward:
      sigma_fine_deg: 0.0768204649253981
      sigma_coarse_deg: 38.06341209673543
      terminate_deg: 20.0
      torque_cost: 0.0003677434662105214
  n_steps: 256
  batch_size: 256
  gamma: 0.98
  gae_lambda: 0.9
  n_epochs: 5
  learning_rate: 0.0005176340429875835
  ent_coef: 0.00022390342721683693
  clip_range: 0.2
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-1.438941647427089)
  env_kwargs:
    control_hz: 200.0
