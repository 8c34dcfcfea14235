# Optuna search for PPO on the arm (python -m train.sweep agents/sweeps/ppo-arm.yml; docs/sweeps.md).
# Space in the spirit of rl-baselines3-zoo's sample_ppo_params around agents/hyperparams/ppo.yml (started from
# the zoo's ReacherBulletEnv-v0 entry), plus the control rate and agents.wrappers.ArmTrackingReward's terms.
name: ppo-arm-optuna
algo: ppo
env_id: TwoLinkArmTracking-v0
seeds: [0]
timesteps: 1000000
num_samples: 30
max_concurrent: 2
metric: score             # −RMS tracking error over both joints (deg) of the periodic seeded evaluation
mode: max
scheduler: {type: asha, grace_period: 200000, reduction_factor: 3}
eval_freq: 100000
eval_episodes: 5
optuna_seed: 0
search:
  learning_rate: {loguniform: [1.0e-5, 3.0e-3]}
  n_steps: {choice: [256, 512, 1024, 2048]}
  batch_size: {choice: [64, 128, 256, 512]}
  gamma: {choice: [0.95, 0.98, 0.99, 0.995]}
  gae_lambda: {choice: [0.9, 0.95, 0.98]}
  n_epochs: {choice: [5, 10, 20]}
  clip_range: {choice: [0.1, 0.2, 0.3]}
  ent_coef: {loguniform: [1.0e-8, 1.0e-2]}
  max_grad_norm: {choice: [0.3, 0.5, 1.0, 5.0]}
  policy_kwargs.net_arch: {choice: {small: [64, 64], medium: [256, 256]}}
  policy_kwargs.log_std_init: {uniform: [-3.0, -0.5]}
  policy_kwargs.activation_fn: {choice: [tanh, relu]}
  env_kwargs.control_hz: {choice: [100.0, 200.0, 500.0]}
  env_wrapper.ArmTrackingReward.sigma_fine_deg: {loguniform: [0.1, 2.0]}
  env_wrapper.ArmTrackingReward.sigma_coarse_deg: {uniform: [5.0, 40.0]}
  env_wrapper.ArmTrackingReward.torque_cost: {loguniform: [1.0e-5, 1.0e-2]}
