# PPO, pure, arm.  ~1000-2000 env steps/s on one shared core: 30 min is 2-3M steps.
algo: ppo
env: TwoLinkArmTracking-v0
base_conf: agents/hyperparams/ppo.yml
tuning_seeds: [20, 21]
objective: {metric: rms_deg, direction: minimize, seeds: [800000, 800010]}
budget: {timesteps: 3000000, max_wall_s: 1800, n_trials: 60, sampler: TPE, n_startup_trials: 10, pruner: median, n_warmup_evals: 5}
net_arch_sizes: {small: [64, 64], medium: [256, 256], wide: [400, 300]}
enqueue:  # rl-baselines3-zoo's ReacherBulletEnv-v0 (ppo.yml: n_envs 8, n_steps 512, gamma 0.99), adapted
  - {n_envs: 8, n_steps: 512, batch_size: 256, gamma: 0.99, gae_lambda: 0.95, n_epochs: 10, learning_rate: 3.0e-4,
     clip_range: 0.2, policy_kwargs.log_std_init: -1.5, policy_kwargs.net_arch: medium}
search_space:
  n_steps: {type: categorical, choices: [256, 512, 1024]}
  batch_size: {type: categorical, choices: [128, 256, 512]}
  gamma: {type: categorical, choices: [0.95, 0.98, 0.99]}
  gae_lambda: {type: categorical, choices: [0.9, 0.95, 0.98]}
  learning_rate: {type: loguniform, low: 3.0e-5, high: 1.0e-3}
  n_epochs: {type: categorical, choices: [5, 10, 20]}
  clip_range: {type: categorical, choices: [0.1, 0.2, 0.3]}
  ent_coef: {type: loguniform, low: 1.0e-8, high: 1.0e-3}
  policy_kwargs.log_std_init: {type: uniform, low: -3.0, high: -1.0}
  policy_kwargs.net_arch: {type: categorical, choices: [small, medium, wide]}
  env_kwargs.control_hz: {type: categorical, choices: [100.0, 200.0]}
  wrapper.ArmTrackingReward.sigma_fine_deg: {type: loguniform, low: 0.05, high: 2.0}
  wrapper.ArmTrackingReward.sigma_coarse_deg: {type: loguniform, low: 5.0, high: 60.0}
  wrapper.ArmTrackingReward.torque_cost: {type: loguniform, low: 1.0e-5, high: 1.0e-2}
