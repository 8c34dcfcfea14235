# Tuned pure SAC (no model prior).  Arm: the best trial of the Optuna search agents/sweeps/sac-arm.yml
# (trial 9c4180eb, tuning seed 20; trial table agents/sweeps/results/sac-arm/results.md), trained a little
# longer (150k env steps instead of the trial's 120k) on the shipped training seeds 0-2.
# `python -m train --algo sac --env ENV --conf-file agents/hyperparams/tuned/sac.yml --seed S`
TwoLinkArmTracking-v0:
  n_envs: 1
  n_timesteps: !!float 1.5e5
  policy: MlpPolicy
  normalize: '{''norm_obs'': True, ''norm_reward'': False}'
  env_wrapper:
  - agents.wrappers.ArmTrackingError
  - agents.wrappers.ArmFineError
  - agents.wrappers.ArmTrackingReward:
      sigma_fine_deg: 0.07126045321233962
      sigma_coarse_deg: 27.397235746463334
      terminate_deg: null
      torque_cost: 2.6919058249260695e-05
  learning_rate: 0.0007076907181813102
  buffer_size: 300000
  batch_size: 128
  gamma: 0.98
  tau: 0.01
  train_freq: 4
  gradient_steps: 2
  learning_starts: 5000
  policy_kwargs: dict(net_arch=[256, 256], log_std_init=-0.602524307349829)
  env_kwargs:
    control_hz: 200.0
