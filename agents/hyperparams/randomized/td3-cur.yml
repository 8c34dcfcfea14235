# Randomized pure TD3 on the pendulum with a curriculum of the ranges: agents/hyperparams/randomized/td3.yml
# (td3-dip's recipe, the pendulum's shipped ranges) with agents.wrappers.RandomizationCurriculum first: the
# training episodes start at the nominal values and the ranges widen linearly to the shipped ones over the first
# 150k of 300k steps (envs.randomization.narrow: the ranges are only entered gradually, never left, so the
# inside / held-out split is unchanged).  Why: randomized SAC from the whole ranges at once never balanced
# (docs/pure-agents.md, "Randomized training": nearly every training episode is one a nominal policy fails).
# Agents trained from this file form the group "td3-rand-cur".
# `python -m train --algo td3 --env DoublePendulumBalance-v0 --conf-file agents/hyperparams/randomized/td3-cur.yml --seed S`
DoublePendulumBalance-v0:
  env_wrapper:
    - agents.wrappers.RandomizationCurriculum: {start_fraction: 0.0, ramp_steps: 150000}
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
