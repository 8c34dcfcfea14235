# SAC, pure, arm.  ~200 env steps/s on one core: 30 min is ~350k steps.  The shipped SAC agents
# (1e5 steps) drop the arm (33-77 deg): the search covers longer runs and the entropy target.
algo: sac
env: TwoLinkArmTracking-v0
base_conf: agents/hyperparams/sac.yml
tuning_seeds: [20, 21]
objective: {metric: rms_deg, direction: minimize, seeds: [800000, 800010]}
budget: {timesteps: 300000, max_wall_s: 1800, n_trials: 40, sampler: TPE, n_startup_trials: 8, pruner: median, n_warmup_evals: 5}
net_arch_sizes: {small: [64, 64], medium: [256, 256], wide: [400, 300]}
enqueue:  # rl-baselines3-zoo's ReacherBulletEnv-v0 (sac.yml), small nets
  - {learning_rate: 7.3e-4, buffer_size: 300000, batch_size: 256, gamma: 0.98, tau: 0.02, train_freq: 8, gradient_steps: 8,
     learning_starts: 10000, policy_kwargs.net_arch: small}
search_space:
  gamma: {type: categorical, choices: [0.95, 0.98, 0.99]}
  learning_rate: {type: loguniform, low: 1.0e-4, high: 3.0e-3}
  batch_size: {type: categorical, choices: [128, 256, 512]}
  learning_starts: {type: categorical, choices: [1000, 5000, 10000]}
  train_freq: {type: categorical, choices: [1, 4, 8, 16]}
  gradient_steps_ratio: {type: categorical, choices: [0.25, 0.5, 1.0]}
  tau: {type: categorical, choices: [0.005, 0.01, 0.02, 0.05]}
  target_entropy: {type: categorical, choices: [auto, -4.0, -8.0]}
  policy_kwargs.net_arch: {type: categorical, choices: [small, medium]}
  env_kwargs.control_hz: {type: categorical, choices: [100.0, 200.0]}
  wrapper.ArmTrackingReward.sigma_fine_deg: {type: loguniform, low: 0.05, high: 2.0}
  wrapper.ArmTrackingReward.sigma_coarse_deg: {type: loguniform, low: 5.0, high: 60.0}
