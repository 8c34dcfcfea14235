# Optuna search for pure PPO on the arm (python -m train.sweep agents/sweeps/ppo-arm.yml; docs/sweeps.md).
# Results committed next to this file: agents/sweeps/results/ppo-arm/ (results.md, results.csv, best.yml).
# Space in the spirit of rl-baselines3-zoo's sample_ppo_params around agents/hyperparams/pure/ppo.yml
# (started from the zoo's ReacherBulletEnv-v0 entry; ArmFineError observation), plus observation/action/
# reward design: the control rate, the initial action noise, agents.wrappers.ArmTrackingReward's terms and
# whether a training episode ends when the error leaves a band (terminate_deg: off, 5 or 20 deg).
# Budget sized for 2 cores: 12 trials of at most 400k env steps, ASHA at 100k and 300k.
# Tuning seed 20 (training envs 320-327, periodic evaluation env 500020): apart from every
# evaluation suite's and agents.score's seeds; the shipped agents are retrained on seeds 0-2.
name: ppo-arm-optuna
algo: ppo
env_id: TwoLinkArmTracking-v0
conf_file: agents/hyperparams/pure/ppo.yml
seeds: [20]
timesteps: 400000
num_samples: 12
max_concurrent: 2
metric: score             # −RMS tracking error over both joints (deg) of the periodic seeded evaluation
mode: max
scheduler: {type: asha, grace_period: 100000, reduction_factor: 3}
eval_freq: 50000
eval_episodes: 3
optuna_seed: 0
search:
  learning_rate: {loguniform: [1.0e-4, 2.0e-3]}
  n_steps: {choice: [256, 512, 1024]}
  batch_size: {choice: [128, 256, 512]}
  gamma: {choice: [0.95, 0.98, 0.99]}
  gae_lambda: {choice: [0.9, 0.95, 0.98]}
  n_epochs: {choice: [5, 10, 20]}
  clip_range: {choice: [0.1, 0.2, 0.3]}
  ent_coef: {loguniform: [1.0e-8, 1.0e-3]}
  policy_kwargs.net_arch: {choice: {small: [64, 64], medium: [128, 128], large: [256, 256]}}
  policy_kwargs.log_std_init: {uniform: [-3.0, -1.0]}
  env_kwargs.control_hz: {choice: [100.0, 200.0]}
  env_wrapper.ArmTrackingReward.sigma_fine_deg: {loguniform: [0.05, 1.0]}
  env_wrapper.ArmTrackingReward.sigma_coarse_deg: {uniform: [5.0, 40.0]}
  env_wrapper.ArmTrackingReward.torque_cost: {loguniform: [1.0e-5, 1.0e-2]}
  env_wrapper.ArmTrackingReward.terminate_deg: {choice: [null, 5.0, 20.0]}   # training episode ends outside the band
