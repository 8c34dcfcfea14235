# Randomized pure PPO on the pendulum, one factor at a time: the pendulum's pure PPO recipe (agents/hyperparams/pure/ppo.yml:
# observation magnifier, reward, action scale, learning settings, 1.5M steps) with the three changes that made
# randomized SAC balance (sac-hist-1f.yml, the group sac-hist-1f-mix): half of the training episodes on the task
# itself (`nominal_share: 0.5`), the others moving one quantity within the shipped ranges (`one_factor: true`: the
# distribution of the robustness suite's inside conditions; the ranges and so the inside / held-out split are
# unchanged), and the last three observations and actions in the observation (ObsActionHistory, after the
# magnifier and inside the reward shaping and the action scale).  A fourth change: the touch rule of the
# off-policy pendulum recipes (`terminate_on_touch`, after a 3 s grace and from each env's 20,000th step, as
# td3-hist-1f.yml), because the pure PPO recipe without it settles on the stop (ppo-dip: 0/20 random starts
# balanced, on-stop fraction 0.05-0.09; docs/pure-agents.md, "Why the stop, measured").  The touch rule is a
# training-time termination only (PendulumAliveBonus.EVAL_OFF).  Chosen before training; untuned: no search was
# run for it.
# Agents trained from this file form the group "ppo-hist-1f-mix".
# `python -m train --algo ppo --env DoublePendulumBalance-v0 --conf-file agents/hyperparams/randomized/ppo-hist-1f.yml --seed S`
DoublePendulumBalance-v0:
  env_wrapper:
  - agents.wrappers.RandomizationCurriculum: {start_fraction: 1.0, ramp_steps: 1, nominal_share: 0.5}
  - agents.wrappers.PendulumFineObs
  - agents.wrappers.ObsActionHistory: {obs_steps: 3, action_steps: 3}
  - agents.wrappers.PendulumAliveBonus: {alive_bonus: 5.0, w1: 0.5, wv: 0.5, w_rate: 0.1, w_wall: 1.5, wall_deg: 5.0, w_dtau: 2.0, terminate_on_touch: true, touch_grace_s: 3.0, touch_from_step: 20000}
  - agents.wrappers.ActionScale: {scale: 0.5}
  n_envs: 8
  n_timesteps: !!float 1.5e6
  policy: MlpPolicy
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 512
  batch_size: 256
  gamma: 0.99
  gae_lambda: 0.95
  n_epochs: 10
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[128, 128], log_std_init=-2.0)"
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
