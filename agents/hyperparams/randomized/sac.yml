# Randomized pure SAC, pendulum: agents/hyperparams/tuned/sac.yml's pendulum section (sac-tuned-dip) unchanged,
# its training episodes drawn from the pendulum's shipped ranges (the `randomize` block; the same in every file
# of this folder, asserted by tests/test_randomization.py).  The ranges were fixed before any randomized
# training and split the robustness suite's conditions into inside and held out (docs/statistics.md,
# "Generalization: inside and held-out conditions"): amplitude up to 1.25x the default 24 deg, 0.1-1 Hz, plant
# scales x0.7-1.1 (x0.75 inside, x1.25 held out), friction to 0.012 N.m.s/rad, noise to (0.004 rad,
# 0.04 rad/s), delay and lag to 25 ms, ankle pushes to 0.12 N.m.  The in-training evaluation stays on the
# nominal task (python -m train passes only control_hz).
# `python -m train --algo sac --env DoublePendulumBalance-v0 --conf-file agents/hyperparams/randomized/sac.yml --seed S`
DoublePendulumBalance-v0:
  env_wrapper:
  - agents.wrappers.PendulumAliveBonus:
      alive_bonus: 1.3757620430337667
      w1: 1.1942983415567408
      wv: 0.5
      w_rate: 0.1
      w_wall: 1.8585923951524281
      wall_deg: 6.0
      terminate_on_touch: true
      touch_grace_s: 3.0
      touch_from_step: 5000
  - agents.wrappers.ActionScale:
      scale: 0.6424360401000248
  n_envs: 1
  n_timesteps: 60000
  policy: MlpPolicy
  normalize: '{''norm_obs'': True, ''norm_reward'': False}'
  learning_rate: 0.0009064828357180507
  buffer_size: 300000
  batch_size: 512
  gamma: 0.995
  tau: 0.01
  train_freq: 4
  gradient_steps: 4
  learning_starts: 2000
  policy_kwargs: dict(net_arch=[128, 128], log_std_init=-0.9225836418899407)
  env_kwargs:
    control_hz: 50.0
    episode_s: 10.0
    terminate_fall_deg: 45.0
    randomize: &dip_ranges
      plant: {mass1: [0.7, 1.1], length1: [0.7, 1.1], inertia1: [0.7, 1.1], mass2: [0.7, 1.1], length2: [0.7, 1.1],
              inertia2: [0.7, 1.1], mass3: [0.7, 1.1], length3: [0.7, 1.1], inertia3: [0.7, 1.1]}
      plant_friction: [0.0, 0.012]
      disturbance: {amplitude: [0.0, 30.0], frequency_hz: [0.1, 1.0], phase: random}
      obs_noise: {angle: [0.0, 0.004], rate: [0.0, 0.04]}
      action_delay_s: [0.0, 0.025]
      torque_lag_s: [0.0, 0.025]
      torque_pulse: {probability: 0.5, time_s: [3.0, 9.0], duration_s: [0.05, 0.15], torque: [[-0.12, 0.12], [0.0, 0.0]]}
# Randomized pure SAC, arm, in JAX (SBX's SAC: `--algo sbx-sac`, after `make setup-sbx`; docs/pure-agents.md,
# "Off-policy training throughput"): sac-tuned-arm's recipe (agents/hyperparams/tuned/sac.yml: observations,
# reward, 200 Hz, learning rate, batch, update ratio 0.5, actor) with the two changes its seed split pointed to
# (docs/pure-agents.md, "Why sac-tuned-arm and td3-dip split across seeds"): twice its steps (300k) and a band
# on the error (terminate_deg 20, td3-rand-mix's), plus half of the training episodes on the nominal task
# (`nominal_share: 0.5`, as every *-rand-mix group), the rest drawn from the arm's shipped ranges.  Fixed before
# training; untuned: no search was run for it.
# `python -m train --algo sbx-sac --env TwoLinkArmTracking-v0 --conf-file agents/hyperparams/randomized/sac.yml --seed S`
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
  policy_kwargs: dict(net_arch=[256, 256], log_std_init=-0.602524307349829)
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
