# Optuna search for SAC on the pendulum (python -m train.sweep agents/sweeps/sac-dip.yml; docs/sweeps.md).
# Space in the spirit of rl-baselines3-zoo's sample_sac_params around agents/hyperparams/sac.yml, plus the
# control rate, the action scale (agents.wrappers.ActionScale) and the reward-shaping weights.
name: sac-dip-optuna
algo: sac
env_id: DoublePendulumBalance-v0
seeds: [0]
timesteps: 100000
num_samples: 20
max_concurrent: 2
metric: score
mode: max
scheduler: {type: asha, grace_period: 25000, reduction_factor: 3}
eval_freq: 12500
eval_episodes: 5
optuna_seed: 0
search:
  learning_rate: {loguniform: [1.0e-4, 3.0e-3]}
  batch_size: {choice: [64, 128, 256, 512]}
  buffer_size: {choice: [30000, 100000, 300000]}
  learning_starts: {choice: [1000, 2000, 5000]}
  gamma: {choice: [0.98, 0.99, 0.995]}
  tau: {choice: [0.005, 0.01, 0.02, 0.05]}
  train_freq: {choice: [1, 4, 8, 16]}
  gradient_steps: {choice: [1, 2, 4, 8]}
  policy_kwargs.net_arch: {choice: {small: [64, 64], medium: [256, 256]}}
  policy_kwargs.log_std_init: {uniform: [-3.0, 0.0]}
  env_kwargs.control_hz: {choice: [50.0, 100.0, 200.0]}
  env_kwargs.stop_penalty: {uniform: [0.0, 4.0]}
  env_kwargs.torque_cost: {loguniform: [1.0e-3, 0.3]}
  env_wrapper.ActionScale.scale: {uniform: [0.25, 1.0]}
  env_wrapper.PendulumAliveBonus.alive_bonus: {uniform: [0.5, 5.0]}
  env_wrapper.PendulumAliveBonus.w1: {uniform: [0.1, 4.0]}
  env_wrapper.PendulumAliveBonus.wv: {uniform: [0.1, 4.0]}
  env_wrapper.PendulumAliveBonus.w_rate: {uniform: [0.0, 0.5]}
