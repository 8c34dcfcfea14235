# Randomized pure TD3.  Pendulum: agents/hyperparams/pure/td3.yml's pendulum section (td3-dip) unchanged, its
# training episodes drawn from the pendulum's shipped ranges (the same block as randomized/sac.yml, asserted by
# tests/test_randomization.py; the protocol in docs/statistics.md, "Generalization: inside and held-out
# conditions").  The in-training evaluation stays on the nominal task.
# `python -m train --algo td3 --env DoublePendulumBalance-v0 --conf-file agents/hyperparams/randomized/td3.yml --seed S`
# Arm (group "td3-rand-mix"): agents/hyperparams/tuned/td3.yml's arm section (the td3 group's recipe) unchanged, its
# training episodes drawn from the arm's shipped ranges with half of them on the nominal task
# (agents.wrappers.RandomizationCurriculum nominal_share 0.5, as ppo-mix.yml), at the nominal recipe's budget of
# 150k steps, so that nominal and randomized TD3 compare at equal cost.  Fixed before training.
# `python -m train --algo td3 --env TwoLinkArmTracking-v0 --conf-file agents/hyperparams/randomized/td3.yml --seed S`
TwoLinkArmTracking-v0:
  n_envs: 1
  n_timesteps: !!float 1.5e5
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
  noise_type: 'normal'
  noise_std: 0.1
  train_freq: 4
  gradient_steps: 2
  learning_starts: 5000
  policy_kwargs: dict(net_arch=[256, 256])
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
