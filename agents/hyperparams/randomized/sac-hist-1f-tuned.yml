# Randomized pure SAC on the pendulum, one factor at a time (SBX's SAC, `--algo sbx-sac` after `make setup-sbx`): the
# best trial (558ebe22) of the search agents/sweeps/sac-hist-1f-dip.yml around sac-hist-1f.yml
# (agents/sweeps/results/sac-hist-1f-dip/: objective 0.927, the balanced fraction on the recipe's one-factor draws
# minus RMS(theta1 - 90 deg)/100, mean of the tuning seeds 20 and 21, the best of the search's first 10 trials of 24),
# its values copied from that folder's best.yml.  Against sac-hist-1f.yml: nominal share 0.47 (0.5), 2 observations
# and 8 actions of history (3 and 3), learning rate 6.2e-4 (9.1e-4), gamma 0.99 (0.995), batch 256 (512), alive bonus
# 2.67 (1.38), wall weight 2.45 (1.86); everything else unchanged (50 Hz, 150k steps).  Trained on seeds 0-2 (never
# the tuning seeds) and judged on the evaluation seeds as every group is.  The ranges, and so the inside / held-out
# split, are the pendulum's shipped ones, unchanged.  Agents trained from this file form the group "sac-hist-1f-tuned".
# `python -m train --algo sbx-sac --env DoublePendulumBalance-v0 --conf-file agents/hyperparams/randomized/sac-hist-1f-tuned.yml --seed S`
DoublePendulumBalance-v0:
  env_wrapper:
  - agents.wrappers.RandomizationCurriculum: {start_fraction: 1.0, ramp_steps: 1, nominal_share: 0.47440675196366233}
  - agents.wrappers.ObsActionHistory: {obs_steps: 2, action_steps: 8}
  - agents.wrappers.PendulumAliveBonus:
      alive_bonus: 2.665239691095876
      w1: 1.1942983415567408
      wv: 0.5
      w_rate: 0.1
      w_wall: 2.445391877374626
      wall_deg: 6.0
      terminate_on_touch: true
      touch_grace_s: 3.0
      touch_from_step: 5000
  - agents.wrappers.ActionScale:
      scale: 0.6424360401000248
  n_envs: 1
  n_timesteps: !!float 1.5e5
  policy: MlpPolicy
  normalize: '{''norm_obs'': True, ''norm_reward'': False}'
  learning_rate: 0.0006209291858946823
  buffer_size: 300000
  batch_size: 256
  gamma: 0.99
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
