# Randomized residual PPO on the pendulum with an identified gain and a feedforward that follows the disturbance's
# frequency: the recipe of agents/hyperparams/randomized/ppo-res-hist-1f-id.yml (group ppo-res-hist-1f-id) with one
# change, BaselinePrior's `feedforward: {adaptive: {}}` (baselines.disturbance_ff.AdaptiveFeedforward, its
# defaults: a 2 s window, no feedforward below 3° of θ3, 0.05-4.5 Hz): θ3's frequency is estimated online from the
# observed θ3, θ̇3, and (c0 θ3 + c1 θ̇3) N·m with c the nominal gain's perfect-rejection design at that frequency is
# added to the baseline's torque before the gate.  NOT the papers' (they have no model of the disturbance).  Why: the
# fixed 1 Hz design (ppo-res-hist-1f-id-ff) holds 1 Hz and loses the slow large disturbances, as the linear model
# predicts (|Θ1/θ3| 0.23 at 0.1 Hz, against 0.007 without it); at the estimated frequency the model's orbit is the
# perfect rejection at every frequency (docs/pure-agents.md, "Why the residuals and the classical controllers lose
# the 1 Hz disturbance").  Chosen after the suite's disturbance scores were read (so its robustness-suite score on
# the disturbance criteria is not a clean estimate; the second held-out set is); the estimator's defaults were set
# on the estimator's own accuracy, not on any score.  The ranges are the pendulum's shipped ones, unchanged.
# Agents trained from this file form the group "ppo-res-hist-1f-id-aff".
# `python -m train --algo ppo --env DoublePendulumBalance-v0 --conf-file agents/hyperparams/randomized/ppo-res-hist-1f-id-aff.yml --seed S`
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
