# Optuna search for randomized pure PPO on the arm (python -m train.sweep agents/sweeps/ppo-rand-arm.yml
# --num-cpus 2 --out runs/sweeps/ppo-rand-arm; docs/sweeps.md, "Searches over several tuning seeds").
# Space in the spirit of rl-baselines3-zoo's sample_ppo_params around agents/hyperparams/randomized/ppo-long.yml
# (group ppo-rand-long: ppo-rand's recipe annealed over 3M steps), plus the control rate and the fine width of
# agents.wrappers.ArmTrackingReward.  Every training episode is drawn from the recipe's randomize block (the
# arm's shipped ranges, unchanged), and so is every evaluation episode (eval_randomize): the objective is the
# randomized task's score, -RMS tracking error over both joints, averaged over the tuning seeds 20 and 21.
# Those ranges are the inside ranges (docs/statistics.md): no held-out condition is tuned on.
# Seeds: training envs 320-327 and 336-343, periodic evaluation envs 500020 and 500021: apart from
# eval/seeds.json (1000-1099) and agents.score (900000-900019); the shipped agents are trained on seeds 0-2.
# Budget on 2 cores (each trial trains its two seeds side by side, one core each, so trials run one at a
# time): 24 trials of at most 1M env steps a seed, ASHA at 200k and 600k.  At ~2,000 env steps/s a core
# (ppo-long on the arm under load) a seed-trial of 1M steps takes ~8.5 min of training plus ~0.5 min of
# evaluation; 24 unpruned trials would take ~3.6 h, with ASHA (about a third continue past 200k, a ninth past
# 600k: ~380k steps a trial on average) about 1.5 h.
name: ppo-rand-arm-optuna
algo: ppo
env_id: TwoLinkArmTracking-v0
conf_file: agents/hyperparams/randomized/ppo-long.yml
seeds: [20, 21]
timesteps: 1000000
num_samples: 24
max_concurrent: 2
metric: score             # mean over the tuning seeds of -RMS tracking error (deg) on randomized episodes
mode: max
scheduler: {type: asha, grace_period: 200000, reduction_factor: 3}
eval_freq: 100000
eval_episodes: 5          # 5 randomized episodes of 8 s (1,600 steps) a seed and evaluation
eval_randomize: true
optuna_seed: 0
search:
  learning_rate:
    choice: {lin_1e-4: lin_1.0e-4, lin_2e-4: lin_2.0e-4, lin_5e-4: lin_5.0e-4, lin_1e-3: lin_1.0e-3,
             lin_2e-3: lin_2.0e-3, const_2e-4: 2.0e-4, const_5e-4: 5.0e-4}
  n_steps: {choice: [128, 256, 512, 1024]}
  batch_size: {choice: [64, 128, 256, 512]}
  n_epochs: {choice: [5, 10, 20]}
  gamma: {choice: [0.95, 0.98, 0.99]}
  gae_lambda: {choice: [0.9, 0.95, 0.98]}
  ent_coef: {loguniform: [1.0e-8, 1.0e-2]}
  policy_kwargs.log_std_init: {uniform: [-2.5, -0.5]}
  policy_kwargs.net_arch: {choice: {small: [64, 64], medium: [128, 128], large: [256, 256]}}
  env_kwargs.control_hz: {choice: [100.0, 200.0]}
  env_wrapper.ArmTrackingReward.sigma_fine_deg: {loguniform: [0.03, 1.0]}
