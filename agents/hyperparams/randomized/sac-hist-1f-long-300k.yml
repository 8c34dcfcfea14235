# Randomized pure SAC on the pendulum with a memory of a second, at twice the budget:
# agents/hyperparams/randomized/sac-hist-1f-long.yml (group sac-hist-1f-long: sac-hist-1f-all's recipe with ten
# observations more, every fifth control step, 1 s back) with one change, 300k steps (150k).  Why: its seed 0 at
# 150k steps was still learning (its curve balances none of 5 random starts up to 105k steps, sac-hist-1f-all's
# seed 0 all 5 from 45k; its last in-training evaluation 4 of 5 at 150k: the wider input learns slower), so at
# 150k it cannot tell what the memory buys.  Chosen after that seed's curve and robustness scores were read; untuned otherwise.  The ranges,
# so the inside / held-out split, are unchanged.  SBX SAC: `make setup-sbx` first.
# Agents trained from this file form the group "sac-hist-1f-long-300k".
# `python -m train --algo sbx-sac --env DoublePendulumBalance-v0 --conf-file agents/hyperparams/randomized/sac-hist-1f-long-300k.yml --seed S`
DoublePendulumBalance-v0:
  env_wrapper:
  - agents.wrappers.RandomizationCurriculum: {start_fraction: 1.0, ramp_steps: 1, nominal_share: 0.0}
  - agents.wrappers.ObsActionHistory: {obs_steps: 3, action_steps: 3, long_steps: 10, long_stride: 5}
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
  n_timesteps: !!float 3e5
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
      one_factor: true
