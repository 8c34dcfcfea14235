# Optuna search for pure SAC on the pendulum (python -m train.sweep agents/sweeps/sac-dip.yml; docs/sweeps.md).
# Results committed next to this file: agents/sweeps/results/sac-dip/.
# Space in the spirit of rl-baselines3-zoo's sample_sac_params around agents/hyperparams/pure/sac.yml (the
# training episode design of pure/td3.yml), plus control rate, action scale and the shaping weights.
# Budget sized for 2 cores: 6 trials of at most 120k env steps (SAC ~200-400 steps/s with batched updates),
# ASHA at 40k.  Tuning seed 20; the shipped agents are retrained on seeds 0-2.
name: sac-dip-optuna
algo: sac
env_id: DoublePendulumBalance-v0
conf_file: agents/hyperparams/pure/sac.yml
seeds: [20]
timesteps: 120000
num_samples: 6
max_concurrent: 2
metric: score
mode: max
scheduler: {type: asha, grace_period: 40000, reduction_factor: 3}
eval_freq: 20000
eval_episodes: 3
optuna_seed: 0
search:
  learning_rate: {loguniform: [2.0e-4, 2.0e-3]}
  batch_size: {choice: [128, 256, 512]}
  gamma: {choice: [0.98, 0.99, 0.995]}
  tau: {choice: [0.005, 0.01, 0.02]}
  train_freq: {choice: [4, 8, 16]}
  gradient_steps: {choice: [2, 4, 8]}
  learning_starts: {choice: [2000, 5000]}
  policy_kwargs.net_arch: {choice: {small: [64, 64], medium: [128, 128], large: [256, 256]}}
  policy_kwargs.log_std_init: {uniform: [-3.0, 0.0]}
  env_kwargs.control_hz: {choice: [50.0, 100.0]}
  env_wrapper.ActionScale.scale: {uniform: [0.25, 1.0]}
  env_wrapper.PendulumAliveBonus.alive_bonus: {uniform: [1.0, 5.0]}
  env_wrapper.PendulumAliveBonus.w1: {uniform: [0.1, 2.0]}
  env_wrapper.PendulumAliveBonus.w_wall: {uniform: [0.0, 2.0]}
  env_wrapper.PendulumAliveBonus.touch_from_step: {choice: [0, 5000, 20000]}
