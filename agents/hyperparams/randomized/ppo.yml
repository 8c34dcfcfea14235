# Randomized pure PPO, arm: agents/hyperparams/tuned/ppo.yml (ppo-tuned-arm) unchanged, its training episodes
# drawn from the arm's shipped ranges (the `randomize` block; the same in every file of this folder, asserted by
# tests/test_randomization.py).  The ranges were fixed before any randomized training and split the robustness
# suite's conditions into inside and held out (docs/statistics.md, "Generalization: inside and held-out
# conditions"): amplitude up to 1.25x the default 45 deg, 0.1-1 Hz, plant scales x0.7-1.1 (x0.75 inside, x1.25
# held out), friction to 12 N.m.s/rad, noise to (0.004 rad, 0.04 rad/s), delay and lag to 25 ms, pushes to
# (30, 15) N.m.  The in-training evaluation stays on the nominal task (python -m train passes only control_hz;
# --eval-randomize evaluates on these ranges instead, as the search agents/sweeps/ppo-rand-arm.yml does).
# `python -m train --algo ppo --env TwoLinkArmTracking-v0 --conf-file agents/hyperparams/randomized/ppo.yml --seed S`
TwoLinkArmTracking-v0:
  n_envs: 8
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  normalize: '{''norm_obs'': True, ''norm_reward'': True}'
  env_wrapper:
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
