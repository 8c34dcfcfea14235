# PPO, pure, pendulum.  Hand-run round: agents/EXPERIMENTS.md (pure agents, round 2).
algo: ppo
env: DoublePendulumBalance-v0
base_conf: agents/hyperparams/ppo.yml
tuning_seeds: [20, 21]
objective: {metric: random.success_rate, then: random.on_stop_fraction_mean, direction: maximize, seeds: [800000, 800010]}
budget: {timesteps: 2000000, max_wall_s: 1800, n_trials: 60, sampler: TPE, n_startup_trials: 10, pruner: median, n_warmup_evals: 5}
net_arch_sizes: {small: [64, 64], medium: [256, 256], wide: [400, 300]}
enqueue:  # rl-baselines3-zoo's InvertedDoublePendulumBulletEnv-v0 (ppo.yml), adapted
  - {n_envs: 8, n_steps: 512, batch_size: 128, gamma: 0.99, gae_lambda: 0.9, n_epochs: 20, learning_rate: 3.0e-4,
     clip_range: 0.4, use_sde: true, sde_sample_freq: 4, policy_kwargs.log_std_init: -2.0, policy_kwargs.net_arch: medium}
search_space:
  n_steps: {type: categorical, choices: [256, 512, 1024, 2048]}
  batch_size: {type: categorical, choices: [64, 128, 256, 512]}
  gamma: {type: categorical, choices: [0.98, 0.99, 0.995, 0.999]}
  gae_lambda: {type: categorical, choices: [0.9, 0.95, 0.98]}
  learning_rate: {type: loguniform, low: 1.0e-5, high: 1.0e-3}
  n_epochs: {type: categorical, choices: [5, 10, 20]}
  clip_range: {type: categorical, choices: [0.1, 0.2, 0.3, 0.4]}
  ent_coef: {type: loguniform, low: 1.0e-8, high: 1.0e-2}
  max_grad_norm: {type: categorical, choices: [0.5, 1.0, 5.0]}
  use_sde: {type: categorical, choices: [false, true]}
  policy_kwargs.log_std_init: {type: uniform, low: -3.0, high: -0.5}   # zoo: -4..1; >-0.5 chatters here
  policy_kwargs.net_arch: {type: categorical, choices: [small, medium, wide]}
  policy_kwargs.activation_fn: {type: categorical, choices: [tanh, relu]}
  # observation / action / reward design
  env_kwargs.control_hz: {type: categorical, choices: [50.0, 100.0, 200.0]}
  env_kwargs.stop_penalty: {type: uniform, low: 1.0, high: 5.0}
  wrapper.PendulumAliveBonus.alive_bonus: {type: uniform, low: 2.0, high: 8.0}   # keep > stop_penalty + 1
  wrapper.PendulumAliveBonus.w_wall: {type: uniform, low: 0.0, high: 3.0}
  wrapper.PendulumAliveBonus.wall_deg: {type: uniform, low: 3.0, high: 8.0}
  wrapper.PendulumAliveBonus.w_dtau: {type: uniform, low: 0.0, high: 4.0}
  wrapper.PendulumAliveBonus.w_lqr: {type: uniform, low: 0.0, high: 1.0}
  wrapper.PendulumAliveBonus.terminate_on_touch: {type: categorical, choices: [false, true]}
  wrapper.PendulumAliveBonus.touch_grace_s: {type: uniform, low: 1.0, high: 5.0}
  wrapper.ActionScale.scale: {type: categorical, choices: [0.25, 0.5, 1.0]}
