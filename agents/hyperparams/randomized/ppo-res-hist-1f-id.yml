# Randomized residual PPO on the pendulum with an identified gain: the recipe of
# agents/hyperparams/randomized/ppo-res-hist-1f.yml (group ppo-res-hist-1f-mix: the paper's state feedback, gated
# near upright and blended with the network, 50 Hz, three observations and actions of history, half of the episodes
# nominal, one factor at a time) with one change: the gain near upright is the paper's pole placement designed on
# the plant dip-hybrid-adaptive identifies (its bank of 625 candidates, masses and lengths of links 1 and 2
# x 0.7-1.1), not on the nominal model.  agents.wrappers.BaselinePrior with controller dip-hybrid-adaptive,
# controller_kwargs {base: sfc} (each candidate's state feedback in the place of its switching controller) and
# ppo-res-hist-1f-mix's gate, blend and scale; on the nominal plant the prior is that recipe's bit for bit
# (tests/test_baseline_prior.py).  Why: a fixed gain cannot hold link 1's and link 2's length errors near upright
# (docs/pure-agents.md, "Why lengths"), and the residual over the whole adaptive switching controller holds them
# but loses the delay, the lag and the push that ppo-res-hist-1f-mix holds ("Over the adaptive baseline": the
# switching design underneath, not the rate).  This keeps ppo-res-hist-1f-mix's structure (the network does the
# capture, the gain holds) and hands it the identified model: "the identified model handed to the network ...
# instead of a switching controller" that section ends on, in its classical form (the gain, not an input).
# Chosen before training; untuned.  The ranges are the pendulum's shipped ones, unchanged.
# Agents trained from this file form the group "ppo-res-hist-1f-id".
# `python -m train --algo ppo --env DoublePendulumBalance-v0 --conf-file agents/hyperparams/randomized/ppo-res-hist-1f-id.yml --seed S`
DoublePendulumBalance-v0:
  n_envs: 8
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  env_wrapper:
    - agents.wrappers.RandomizationCurriculum: {start_fraction: 1.0, ramp_steps: 1, nominal_share: 0.5}
    - agents.wrappers.PendulumStartCurriculum: {start_deg: [2.0, 5.0], full_deg: [10.0, 30.0], ramp_steps: 50000}
    - agents.wrappers.BaselinePrior: {controller: dip-hybrid-adaptive, controller_kwargs: {base: sfc}, scale: 1.0,
                                    gate: 3.0, blend: true}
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
