# TD3, pure, arm.  Base: the hand-run round's pure/td3.yml.
algo: td3
env: TwoLinkArmTracking-v0
base_conf: agents/hyperparams/pure/td3.yml
tuning_seeds: [20, 21]
objective: {metric: rms_deg, direction: minimize, seeds: [800000, 800010]}
budget: {timesteps: 300000, max_wall_s: 1800, n_trials: 40, sampler: TPE, n_startup_trials: 8, pruner: median, n_warmup_evals: 5}
net_arch_sizes: {small: [64, 64], medium: [128, 128], wide: [400, 300]}
enqueue:  # rl-baselines3-zoo's ReacherBulletEnv-v0 (td3.yml), smaller nets
  - {learning_rate: 1.0e-3, buffer_size: 200000, batch_size: 256, gamma: 0.98, tau: 0.005, train_freq: 8, gradient_steps: 8,
     learning_starts: 10000, noise_type: normal, noise_std: 0.1, policy_kwargs.net_arch: medium}
search_space:
  gamma: {type: categorical, choices: [0.95, 0.98, 0.99]}
  learning_rate: {type: loguniform, low: 1.0e-4, high: 3.0e-3}
  batch_size: {type: categorical, choices: [128, 256, 512]}
  learning_starts: {type: categorical, choices: [1000, 5000, 10000]}
  train_freq: {type: categorical, choices: [1, 4, 8, 16]}
  gradient_steps_ratio: {type: categorical, choices: [0.25, 0.5, 1.0]}
  tau: {type: categorical, choices: [0.005, 0.01, 0.02]}
  noise_std: {type: uniform, low: 0.02, high: 0.3}
  policy_kwargs.net_arch: {type: categorical, choices: [small, medium, wide]}
  env_kwargs.control_hz: {type: categorical, choices: [100.0, 200.0]}
  wrapper.ArmTrackingReward.sigma_fine_deg: {type: loguniform, low: 0.05, high: 2.0}
  wrapper.ArmTrackingReward.sigma_coarse_deg: {type: loguniform, low: 5.0, high: 60.0}
