# Optuna search for pure SAC on the arm (python -m train.sweep agents/sweeps/sac-arm.yml; docs/sweeps.md).
# Results committed next to this file: agents/sweeps/results/sac-arm/.
# Space in the spirit of rl-baselines3-zoo's sample_sac_params around agents/hyperparams/pure/sac.yml
# (ArmFineError observation), plus the control rate and agents.wrappers.ArmTrackingReward's terms.
# Budget sized for 2 cores: 6 trials of at most 120k env steps, ASHA at 40k.  Tuning seed 20.
name: sac-arm-optuna
algo: sac
env_id: TwoLinkArmTracking-v0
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
  gamma: {choice: [0.95, 0.98, 0.99]}
  tau: {choice: [0.005, 0.01, 0.02]}
  train_freq: {choice: [4, 8, 16]}
  gradient_steps: {choice: [2, 4, 8]}
  learning_starts: {choice: [2000, 5000]}
  policy_kwargs.net_arch: {choice: {small: [64, 64], medium: [128, 128], large: [256, 256]}}
  policy_kwargs.log_std_init: {uniform: [-3.0, 0.0]}
  env_kwargs.control_hz: {choice: [100.0, 200.0]}
  env_wrapper.ArmTrackingReward.sigma_fine_deg: {loguniform: [0.05, 1.0]}
  env_wrapper.ArmTrackingReward.sigma_coarse_deg: {uniform: [5.0, 40.0]}
  env_wrapper.ArmTrackingReward.torque_cost: {loguniform: [1.0e-5, 1.0e-2]}
  env_wrapper.ArmTrackingReward.terminate_deg: {choice: [null, 5.0, 20.0]}   # training episode ends outside the band
