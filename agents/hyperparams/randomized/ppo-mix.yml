# Randomized pure PPO on the arm with a nominal share: agents/hyperparams/randomized/ppo.yml (ppo-rand) unchanged
# but for agents.wrappers.RandomizationCurriculum first in the stack (the curriculum sits outermost, as in
# ppo-res-stop.yml), with nominal_share 0.5: half of the training episodes, chosen per reset by the
# wrapper's own seeded generator, drawn on the task itself (fraction 0 with the env's task_centre: nominal
# plant, no friction, noise, delay, lag or push, the payload swung at the task's 45 deg and 0.5 Hz, its phase
# random), the rest on the shipped ranges as ppo-rand's
# (start_fraction 1.0, ramp_steps 1: no ramp).  ppo-rand holds up under held-out conditions but its nominal error
# (0.13-0.19 deg RMS) is 3-5x that of nominal-only training (0.04 deg); this recipe is the lever between the two.
# The ranges (the `randomize` block, the arm's shipped ones) and so the inside / held-out split are unchanged:
# the nominal values lie inside them.  The in-training evaluation is unchanged too (EVAL_OFF: no nominal share).
# Agents trained from this file form the group "ppo-rand-mix".
# `python -m train --algo ppo --env TwoLinkArmTracking-v0 --conf-file agents/hyperparams/randomized/ppo-mix.yml --seed S`
TwoLinkArmTracking-v0:
  n_envs: 8
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  normalize: '{''norm_obs'': True, ''norm_reward'': True}'
  env_wrapper:
  - agents.wrappers.RandomizationCurriculum: {start_fraction: 1.0, ramp_steps: 1, nominal_share: 0.5}
  - agents.wrappers.ArmTrackingError
  - agents.wrappers.ArmFineError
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
