# Randomized pure TD3 on the pendulum, one factor at a time: td3-dip's recipe (agents/hyperparams/pure/td3.yml:
# reward, action scale, learning rate, batch, update ratio, exploration noise, 300k steps) with the three changes
# that made randomized SAC balance (sac-hist-1f.yml, the group sac-hist-1f-mix): half of the training episodes on
# the task itself (`nominal_share: 0.5`), the others moving one quantity within the shipped ranges (`one_factor:
# true`: the distribution of the robustness suite's inside conditions; the ranges and so the inside / held-out
# split are unchanged), and the last three observations and actions in the observation (ObsActionHistory, inside
# the reward shaping and the action scale).  300k steps, td3-dip's own budget, not scaled up for the nominal
# share as sac-hist-1f's was (so that three seeds take about an hour of one core).  Chosen before training;
# untuned: no search was run for it.
# Agents trained from this file form the group "td3-hist-1f-mix".
# `python -m train --algo td3 --env DoublePendulumBalance-v0 --conf-file agents/hyperparams/randomized/td3-hist-1f.yml --seed S`
DoublePendulumBalance-v0:
  env_wrapper:
  - agents.wrappers.RandomizationCurriculum: {start_fraction: 1.0, ramp_steps: 1, nominal_share: 0.5}
  - agents.wrappers.ObsActionHistory: {obs_steps: 3, action_steps: 3}
  - agents.wrappers.PendulumAliveBonus: {alive_bonus: 3.0, w1: 0.5, wv: 0.5, w_rate: 0.1, w_wall: 1.0, wall_deg: 6.0, terminate_on_touch: true, touch_grace_s: 3.0, touch_from_step: 20000}
  - agents.wrappers.ActionScale: {scale: 0.5}
  n_envs: 1
  n_timesteps: !!float 3e5
  policy: MlpPolicy
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  learning_rate: !!float 1e-3
  buffer_size: 300000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 8
  gradient_steps: 4
  learning_starts: 5000
  noise_type: normal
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
      one_factor: true
