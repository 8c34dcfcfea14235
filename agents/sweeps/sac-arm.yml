# Optuna search for SAC on the arm (python -m train.sweep agents/sweeps/sac-arm.yml; docs/sweeps.md).
# Space in the spirit of rl-baselines3-zoo's sample_sac_params around agents/hyperparams/sac.yml, plus the
# control rate and agents.wrappers.ArmTrackingReward's terms.
name: sac-arm-optuna
algo: sac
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
  tau: {choice: [0.005, 0.01, 0.02, 0.05]}
  train_freq: {choice: [1, 4, 8, 16]}
  gradient_steps: {choice: [1, 2, 4, 8]}
  policy_kwargs.net_arch: {choice: {small: [64, 64], medium: [256, 256]}}
  policy_kwargs.log_std_init: {uniform: [-3.0, 0.0]}
  env_kwargs.control_hz: {choice: [100.0, 200.0, 500.0]}
  env_wrapper.ArmTrackingReward.sigma_fine_deg: {loguniform: [0.1, 2.0]}
  env_wrapper.ArmTrackingReward.sigma_coarse_deg: {uniform: [5.0, 40.0]}
  env_wrapper.ArmTrackingReward.torque_cost: {loguniform: [1.0e-5, 1.0e-2]}
