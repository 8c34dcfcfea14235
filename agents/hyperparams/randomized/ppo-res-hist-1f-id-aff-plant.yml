# Randomized residual PPO on the pendulum with an identified gain, the frequency-adaptive feedforward of the
# disturbance link in its prior, and the plant's errors common in training: the recipe of
# agents/hyperparams/randomized/ppo-res-hist-1f-id-aff.yml (group ppo-res-hist-1f-id-aff) with the one change of
# ppo-res-hist-1f-id-plant.yml, `one_factor_weights: {lengths: 4, masses: 2}` in the randomize block.  Why: each of
# the two changes, made alone on ppo-res-hist-1f-id, raised its inside score (0.86 -> 0.91 and 0.89) and the
# length errors inside the ranges; this asks whether they add up.  Chosen after both groups' scores were read
# (so its robustness-suite score is not a clean estimate; the second held-out set is); nothing tuned.  The ranges
# are the pendulum's shipped ones, unchanged.  NOT the papers' (the feedforward: baselines.disturbance_ff).
# Agents trained from this file form the group "ppo-res-hist-1f-id-aff-plant".
# `python -m train --algo ppo --env DoublePendulumBalance-v0 --conf-file agents/hyperparams/randomized/ppo-res-hist-1f-id-aff-plant.yml --seed S`
DoublePendulumBalance-v0:
  n_envs: 8
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  env_wrapper:
    - agents.wrappers.RandomizationCurriculum: {start_fraction: 1.0, ramp_steps: 1, nominal_share: 0.5}
    - agents.wrappers.PendulumStartCurriculum: {start_deg: [2.0, 5.0], full_deg: [10.0, 30.0], ramp_steps: 50000}
    - agents.wrappers.BaselinePrior: {controller: dip-hybrid-adaptive, controller_kwargs: {base: sfc}, scale: 1.0,
                                    gate: 3.0, blend: true,
                                    feedforward: {adaptive: {}}}
    - agents.wrappers.ObsActionHistory: {obs_steps: 3, action_steps: 3}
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
      one_factor_weights: {lengths: 4, masses: 2}
