# Optuna search for TD3 on TwoLinkArmTracking-v0 (python -m train.sweep agents/sweeps/td3-arm.yml; docs/sweeps.md).
# Space in the spirit of rl-baselines3-zoo's sample_td3_params around agents/hyperparams/td3.yml, plus the
# control rate and the reward-shaping terms.
name: td3-arm-optuna
algo: td3
env_id: TwoLinkArmTracking-v0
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
  gamma: {choice: [0.95, 0.98, 0.99]}
  tau: {choice: [0.005, 0.01, 0.02]}
  train_freq: {choice: [1, 4, 8, 16]}
  gradient_steps: {choice: [1, 4, 8]}
  noise_std: {uniform: [0.05, 0.5]}
  policy_kwargs.net_arch: {choice: {small: [64, 64], medium: [256, 256]}}
  env_kwargs.control_hz: {choice: [100.0, 200.0, 500.0]}
  env_wrapper.ArmTrackingReward.sigma_fine_deg: {loguniform: [0.1, 2.0]}
  env_wrapper.ArmTrackingReward.sigma_coarse_deg: {uniform: [5.0, 40.0]}
