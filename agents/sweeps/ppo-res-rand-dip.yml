# Optuna search for randomized residual PPO on the pendulum (python -m train.sweep
# agents/sweeps/ppo-res-rand-dip.yml --num-cpus 2 --out runs/sweeps/ppo-res-rand-dip; docs/sweeps.md,
# "Searches over several tuning seeds").  Space in the spirit of rl-baselines3-zoo's sample_ppo_params around the
# pendulum section of agents/hyperparams/randomized/ppo-res.yml (group ppo-res-rand: the network's action added
# to the paper's state feedback), plus the control rate, the prior's hand-over gate and the shaping weights of
# agents.wrappers.PendulumAliveBonus.  Training and evaluation episodes (eval_randomize) are drawn from the
# recipe's randomize block (the pendulum's shipped ranges, the inside ranges of docs/statistics.md): the
# objective is the randomized task's score, balanced fraction - RMS(theta1 - 90 deg)/100, averaged over the
# tuning seeds 20 and 21 (training envs 320-327 and 336-343, evaluation envs 500020 and 500021: apart from
# eval/seeds.json and agents.score's seeds).
# Budget on 2 cores (two seeds side by side, one trial at a time): 24 trials of at most 500k env steps a seed,
# ASHA at 100k and 300k.  At ~1,100 env steps/s a core (ppo-res on the pendulum under load) a seed-trial of
# 500k steps takes ~7.5 min of training plus ~0.7 min of evaluation; 24 unpruned trials ~3.3 h, with ASHA
# (~190k steps a trial on average) about 1.3 h.
name: ppo-res-rand-dip-optuna
algo: ppo
env_id: DoublePendulumBalance-v0
conf_file: agents/hyperparams/randomized/ppo-res.yml
seeds: [20, 21]
timesteps: 500000
num_samples: 24
max_concurrent: 2
metric: score             # mean over the tuning seeds of balanced fraction - RMS/100 on randomized episodes
mode: max
scheduler: {type: asha, grace_period: 100000, reduction_factor: 3}
eval_freq: 50000
eval_episodes: 10         # 10 randomized episodes of 10 s a seed and evaluation (balanced fraction in tenths)
eval_randomize: true
optuna_seed: 0
search:
  learning_rate: {loguniform: [5.0e-5, 1.0e-3]}
  n_steps: {choice: [256, 512, 1024]}
  batch_size: {choice: [128, 256, 512]}
  n_epochs: {choice: [5, 10, 20]}
  gamma: {choice: [0.98, 0.99, 0.995]}
  gae_lambda: {choice: [0.9, 0.95, 0.98]}
  ent_coef: {loguniform: [1.0e-8, 1.0e-3]}
  policy_kwargs.log_std_init: {uniform: [-2.5, -0.5]}
  policy_kwargs.net_arch: {choice: {small: [64, 64], medium: [128, 128], large: [256, 256]}}
  env_kwargs.control_hz: {choice: [50.0, 100.0]}
  env_wrapper.PendulumStateFeedback.gate: {uniform: [1.0, 5.0]}
  env_wrapper.PendulumAliveBonus.alive_bonus: {uniform: [1.0, 5.0]}
  env_wrapper.PendulumAliveBonus.w1: {uniform: [0.1, 2.0]}
  env_wrapper.PendulumAliveBonus.w_wall: {uniform: [0.0, 2.0]}
  env_wrapper.PendulumAliveBonus.w_dtau: {uniform: [0.0, 2.0]}
