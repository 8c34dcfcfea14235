# Optuna search for PPO on the pendulum (python -m train.sweep agents/sweeps/ppo-dip.yml; docs/sweeps.md).
# Search space in the spirit of rl-baselines3-zoo's sample_ppo_params (hyperparams_opt.py) around
# agents/hyperparams/ppo.yml (itself started from the zoo's InvertedDoublePendulumBulletEnv-v0 entry),
# plus the control rate and the reward-shaping weights of agents.wrappers.PendulumAliveBonus and the env.
name: ppo-dip-optuna
algo: ppo
env_id: DoublePendulumBalance-v0
seeds: [0]
timesteps: 300000
num_samples: 40
max_concurrent: 2
metric: score             # balanced fraction − RMS(θ1 − 90°)/100 of the periodic seeded evaluation
mode: max
scheduler: {type: asha, grace_period: 60000, reduction_factor: 3}
eval_freq: 30000
eval_episodes: 5
optuna_seed: 0
search:
  learning_rate: {loguniform: [1.0e-5, 3.0e-3]}
  n_steps: {choice: [128, 256, 512, 1024]}
  batch_size: {choice: [64, 128, 256, 512]}
  gamma: {choice: [0.98, 0.99, 0.995, 0.999]}
  gae_lambda: {choice: [0.9, 0.95, 0.98, 1.0]}
  n_epochs: {choice: [5, 10, 20]}
  clip_range: {choice: [0.1, 0.2, 0.3]}
  ent_coef: {loguniform: [1.0e-8, 1.0e-2]}
  max_grad_norm: {choice: [0.3, 0.5, 1.0, 5.0]}
  vf_coef: {uniform: [0.2, 1.0]}
  policy_kwargs.net_arch: {choice: {small: [64, 64], medium: [256, 256]}}
  policy_kwargs.log_std_init: {uniform: [-2.0, 0.0]}
  policy_kwargs.activation_fn: {choice: [tanh, relu]}
  env_kwargs.control_hz: {choice: [50.0, 100.0, 200.0]}
  env_kwargs.stop_penalty: {uniform: [0.0, 4.0]}
  env_kwargs.torque_cost: {loguniform: [1.0e-3, 0.3]}
  env_wrapper.PendulumAliveBonus.alive_bonus: {uniform: [0.5, 5.0]}
  env_wrapper.PendulumAliveBonus.w1: {uniform: [0.1, 4.0]}
  env_wrapper.PendulumAliveBonus.wv: {uniform: [0.1, 4.0]}
  env_wrapper.PendulumAliveBonus.w_rate: {uniform: [0.0, 0.5]}
  env_wrapper.PendulumAliveBonus.w_wall: {uniform: [0.0, 2.0]}
