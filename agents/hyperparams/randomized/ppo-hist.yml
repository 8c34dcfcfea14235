# Randomized pure PPO on the arm with an observation/action history and no nominal share:
# agents/hyperparams/randomized/ppo.yml (ppo-rand) unchanged but for agents.wrappers.ObsActionHistory after
# ArmFineError, as in ppo-hist-mix.yml (ppo-hist-rand-mix), whose nominal share 0.5 it drops.  Why: on the
# robustness suite ppo-rand (every episode randomized) holds the torque lag of 40 ms on all three seeds and
# misses the nominal accuracy (0.13-0.19 deg against 0.092 deg), while every recipe with a nominal share
# (ppo-rand-mix, ppo-rand-mix25, ppo-hist-rand-mix) keeps the accuracy and loses that lag on most seeds: the
# nominal episodes teach a gain the policy cannot tell it should not use under lag.  The history lets the
# policy see the delay and the lag (ppo-hist-mix.yml's header), so this recipe asks whether, with every
# episode randomized, it recovers the nominal accuracy from the history instead of from nominal episodes.
# Chosen before training, from the inside conditions' and the nominal task's results; untuned.  The ranges
# and so the inside / held-out split are the arm's shipped ones, unchanged.
# Agents trained from this file form the group "ppo-hist-rand".
# `python -m train --algo ppo --env TwoLinkArmTracking-v0 --conf-file agents/hyperparams/randomized/ppo-hist.yml --seed S`
TwoLinkArmTracking-v0:
  n_envs: 8
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  normalize: '{''norm_obs'': True, ''norm_reward'': True}'
  env_wrapper:
  - agents.wrappers.ArmTrackingError
  - agents.wrappers.ArmFineError
  - agents.wrappers.ObsActionHistory: {obs_steps: 2, action_steps: 6}
  - agents.wrappers.ArmTrackingReward:
      sigma_fine_deg: 0.0768204649253981
      sigma_coarse_deg: 38.06341209673543
      terminate_deg: 20.0
      torque_cost: 0.0003677434662105214
  n_steps: 256
  batch_size: 256
  gamma: 0.98
  gae_lambda: 0.9
  n_epochs: 5
  learning_rate: 0.0005176340429875835
  ent_coef: 0.00022390342721683693
  clip_range: 0.2
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-1.438941647427089)
  env_kwargs:
    control_hz: 200.0
    randomize: &arm_ranges
      plant: {mass1: [0.7, 1.1], length1: [0.7, 1.1], mass2: [0.7, 1.1], length2: [0.7, 1.1]}
      plant_friction: [0.0, 12.0]
      disturbance: {amplitude: [0.0, 56.25], frequency_hz: [0.1, 1.0], phase: random}
      obs_noise: {angle: [0.0, 0.004], rate: [0.0, 0.04]}
      action_delay_s: [0.0, 0.025]
      torque_lag_s: [0.0, 0.025]
      torque_pulse: {probability: 0.5, time_s: [1.0, 7.0], duration_s: [0.05, 0.15], torque: [[-30.0, 30.0], [-15.0, 15.0]]}
