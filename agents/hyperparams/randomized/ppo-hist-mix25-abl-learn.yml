# Ablation of ppo-hist-mix25-tuned.yml (the arm search's best trial), part two: ppo-hist-mix25.yml with only the
# trial's learning settings ([128, 128], GAE lambda 0.95, lin_5e-4, log_std_init -1.12, entropy 9.6e-7, fine reward
# width 0.148 deg), its distribution and memory as in ppo-hist-mix25.yml (nominal share 0.25, six actions).  Not
# shipped: its runs are judged from their folders (docs/pure-agents.md, "What the search changed").
# `python -m train --algo ppo --env TwoLinkArmTracking-v0 --conf-file agents/hyperparams/randomized/ppo-hist-mix25-abl-learn.yml --seed S`
TwoLinkArmTracking-v0:
  n_envs: 8
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  normalize: '{''norm_obs'': True, ''norm_reward'': True}'
  env_wrapper:
  - agents.wrappers.RandomizationCurriculum: {start_fraction: 1.0, ramp_steps: 1, nominal_share: 0.25}
  - agents.wrappers.ArmTrackingError
  - agents.wrappers.ArmFineError
  - agents.wrappers.ObsActionHistory: {obs_steps: 2, action_steps: 6}
  - agents.wrappers.ArmTrackingReward:
      sigma_fine_deg: 0.1477926528803505
      sigma_coarse_deg: 38.06341209673543
      terminate_deg: 20.0
      torque_cost: 0.0003677434662105214
  n_steps: 256
  batch_size: 256
  gamma: 0.98
  gae_lambda: 0.95
  n_epochs: 5
  learning_rate: lin_5.0e-4
  ent_coef: 9.605693041019514e-07
  clip_range: 0.2
  policy_kwargs: dict(net_arch=[128, 128], log_std_init=-1.1188968028888384)
  env_kwargs:
    control_hz: 200.0
    randomize: &arm_ranges
      plant: {mass1: [0.7, 1.1], length1: [0.7, 1.1], mass2: [0.7, 1.1], length2: [0.7, 1.1]}
      plant_friction: [0.0, 12.0]
      disturbance: {amplitude: [0.0, 56.25], frequency_hz: [0.1, 1.0], phase: random}
      obs_noise: {angle: [0.0, 0.004], rate: [0.0, 0.04]}
      action_delay_s: [0.0, 0.025]
      torque_lag_s: [0.0, 0.025]
      torque_pulse: {probability: 0.5, time_s: [1.0, 7.0], duration_s: [0.05, 0.15], torque: [[-30.0, 30.0], [-15.0, 15.0]]}
