# SAC, pure, pendulum.  ~200 env steps/s on one core with [64, 64]: 30 min is ~350k steps.
algo: sac
env: DoublePendulumBalance-v0
base_conf: agents/hyperparams/sac.yml
tuning_seeds: [20, 21]
objective: {metric: random.success_rate, then: random.on_stop_fraction_mean, direction: maximize, seeds: [800000, 800010]}
budget: {timesteps: 300000, max_wall_s: 1800, n_trials: 40, sampler: TPE, n_startup_trials: 8, pruner: median, n_warmup_evals: 5}
net_arch_sizes: {small: [64, 64], medium: [256, 256], wide: [400, 300]}
enqueue:  # rl-baselines3-zoo's InvertedDoublePendulumBulletEnv-v0 (sac.yml), small nets for speed
  - {learning_rate: 7.3e-4, buffer_size: 300000, batch_size: 256, gamma: 0.98, tau: 0.02, train_freq: 8, gradient_steps: 8,
     learning_starts: 10000, use_sde: true, policy_kwargs.log_std_init: -3.0, policy_kwargs.net_arch: small}
search_space:
  gamma: {type: categorical, choices: [0.98, 0.99, 0.995]}
  learning_rate: {type: loguniform, low: 1.0e-4, high: 3.0e-3}
  batch_size: {type: categorical, choices: [128, 256, 512]}
  buffer_size: {type: categorical, choices: [100000, 300000]}
  learning_starts: {type: categorical, choices: [1000, 5000, 10000]}
  train_freq: {type: categorical, choices: [1, 4, 8, 16]}
  gradient_steps_ratio: {type: categorical, choices: [0.25, 0.5, 1.0]}   # gradient_steps = ratio * train_freq
  tau: {type: categorical, choices: [0.005, 0.01, 0.02, 0.05]}
  target_entropy: {type: categorical, choices: [auto, -2.0, -4.0]}       # lower: less exploration noise near upright
  use_sde: {type: categorical, choices: [false, true]}
  policy_kwargs.log_std_init: {type: uniform, low: -4.0, high: -1.0}
  policy_kwargs.net_arch: {type: categorical, choices: [small, medium]}
  env_kwargs.control_hz: {type: categorical, choices: [50.0, 100.0]}
  env_kwargs.stop_penalty: {type: uniform, low: 1.0, high: 5.0}
  wrapper.PendulumAliveBonus.alive_bonus: {type: uniform, low: 2.0, high: 8.0}
  wrapper.PendulumAliveBonus.w_wall: {type: uniform, low: 0.0, high: 3.0}
  wrapper.PendulumAliveBonus.w_dtau: {type: uniform, low: 0.0, high: 4.0}
  wrapper.PendulumAliveBonus.terminate_on_touch: {type: categorical, choices: [false, true]}
  wrapper.ActionScale.scale: {type: categorical, choices: [0.25, 0.5, 1.0]}
