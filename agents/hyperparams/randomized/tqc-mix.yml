# Randomized pure TQC on the arm, in JAX (SBX's TQC: `--algo sbx-tqc`, after `make setup-sbx`; committed as
# sb3-contrib TQC by train.convert): agents/hyperparams/randomized/sac.yml's arm section (sac-rand-mix: sac-tuned-arm's
# recipe with 300k steps, the error band terminate_deg 20 and half of the training episodes nominal, the others drawn
# from the arm's shipped ranges) with one change, TQC's distributional critics in place of SAC's (2 critics x 25
# quantiles, the top 2 of each dropped: TQC's defaults in SBX and sb3-contrib).  tqc.yml, the same critics on
# sac-tuned-arm's recipe without the band and the nominal share, did not converge in 300k steps (docs/pure-agents.md).
# The ranges and so the inside / held-out split are unchanged.  Chosen before training; untuned: no search was run.
# Agents trained from this file form the group "tqc-rand-mix".
# `python -m train --algo sbx-tqc --env TwoLinkArmTracking-v0 --conf-file agents/hyperparams/randomized/tqc-mix.yml --seed S`
TwoLinkArmTracking-v0:
  n_envs: 1
  n_timesteps: !!float 3e5
  policy: MlpPolicy
  normalize: '{''norm_obs'': True, ''norm_reward'': False}'
  env_wrapper:
  - agents.wrappers.RandomizationCurriculum: {start_fraction: 1.0, ramp_steps: 1, nominal_share: 0.5}
  - agents.wrappers.ArmTrackingError
  - agents.wrappers.ArmFineError
  - agents.wrappers.ArmTrackingReward:
      sigma_fine_deg: 0.07126045321233962
      sigma_coarse_deg: 27.397235746463334
      terminate_deg: 20.0
      torque_cost: 2.6919058249260695e-05
  learning_rate: 0.0007076907181813102
  buffer_size: 300000
  batch_size: 128
  gamma: 0.98
  tau: 0.01
  train_freq: 4
  gradient_steps: 2
  learning_starts: 5000
  policy_kwargs: dict(net_arch=[256, 256], log_std_init=-0.602524307349829, n_critics=2, n_quantiles=25)
  env_kwargs:
    control_hz: 200.0
    randomize:
      plant: {mass1: [0.7, 1.1], length1: [0.7, 1.1], mass2: [0.7, 1.1], length2: [0.7, 1.1]}
      plant_friction: [0.0, 12.0]
      disturbance: {amplitude: [0.0, 56.25], frequency_hz: [0.1, 1.0], phase: random}
      obs_noise: {angle: [0.0, 0.004], rate: [0.0, 0.04]}
      action_delay_s: [0.0, 0.025]
      torque_lag_s: [0.0, 0.025]
      torque_pulse: {probability: 0.5, time_s: [1.0, 7.0], duration_s: [0.05, 0.15], torque: [[-30.0, 30.0], [-15.0, 15.0]]}
