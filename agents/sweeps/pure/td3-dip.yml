# TD3, pure, pendulum.  Base: the hand-run round's pure/td3.yml.
algo: td3
env: DoublePendulumBalance-v0
base_conf: agents/hyperparams/pure/td3.yml
tuning_seeds: [20, 21]
objective: {metric: random.success_rate, then: random.on_stop_fraction_mean, direction: maximize, seeds: [800000, 800010]}
budget: {timesteps: 300000, max_wall_s: 1800, n_trials: 40, sampler: TPE, n_startup_trials: 8, pruner: median, n_warmup_evals: 5}
net_arch_sizes: {small: [64, 64], medium: [128, 128], wide: [400, 300]}
enqueue:  # rl-baselines3-zoo's PyBullet TD3 entries (td3.yml), smaller nets for speed
  - {learning_rate: 1.0e-3, buffer_size: 200000, batch_size: 256, gamma: 0.98, tau: 0.005, train_freq: 8, gradient_steps: 8,
     learning_starts: 10000, noise_type: normal, noise_std: 0.1, policy_kwargs.net_arch: medium}
search_space:
  gamma: {type: categorical, choices: [0.98, 0.99, 0.995]}
  learning_rate: {type: loguniform, low: 1.0e-4, high: 3.0e-3}
  batch_size: {type: categorical, choices: [128, 256, 512]}
  learning_starts: {type: categorical, choices: [1000, 5000, 10000]}
  train_freq: {type: categorical, choices: [1, 4, 8, 16]}
  gradient_steps_ratio: {type: categorical, choices: [0.25, 0.5, 1.0]}
  tau: {type: categorical, choices: [0.005, 0.01, 0.02]}
  noise_std: {type: uniform, low: 0.02, high: 0.3}
  policy_kwargs.net_arch: {type: categorical, choices: [small, medium, wide]}
  env_kwargs.control_hz: {type: categorical, choices: [50.0, 100.0]}
  wrapper.PendulumAliveBonus.alive_bonus: {type: uniform, low: 2.0, high: 8.0}
  wrapper.PendulumAliveBonus.w_wall: {type: uniform, low: 0.0, high: 3.0}
  wrapper.PendulumAliveBonus.terminate_on_touch: {type: categorical, choices: [false, true]}
  wrapper.PendulumAliveBonus.touch_grace_s: {type: uniform, low: 1.0, high: 5.0}
  wrapper.ActionScale.scale: {type: categorical, choices: [0.25, 0.5, 1.0]}
