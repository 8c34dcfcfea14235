# Optuna search for the randomized residual PPO on the pendulum, one factor at a time (python -m train.sweep
# agents/sweeps/ppo-res-hist-1f-dip.yml --num-cpus 2 --out runs/sweeps/ppo-res-hist-1f-dip; docs/sweeps.md,
# "Searches over several tuning seeds").  Around agents/hyperparams/randomized/ppo-res-hist-1f.yml (group
# ppo-res-hist-1f-mix: the paper's state feedback as prior, half of the episodes nominal, three observations and
# actions of history, one robustness criterion drawn at a time), with ppo-res-rand-dip.yml's space.
# Why another objective than ppo-res-rand-dip.yml's: there every trial's periodic evaluation drew every range at
# once, and on those draws almost nothing balances (of 40 such draws 3 are balanced by any of nine controllers:
# python -m train.reward_terms, docs/pure-agents.md): its five trials all scored 0.0 balanced at their last report, the objective's
# balanced part was flat and the ranking fell to RMS errors of falling episodes (8.2-9.8 deg; its table,
# agents/sweeps/results/ppo-res-rand-dip/, docs/sweeps.md).  Here the evaluation episodes come from the recipe's
# randomize block, which draws one criterion at a time (eval_randomize: true), the distribution of the
# robustness suite's inside conditions: the objective is the balanced fraction on those draws minus
# RMS(theta1 - 90 deg)/100, averaged over the tuning seeds 20 and 21 (training envs 320-327 and 336-343, evaluation
# envs 500020 and 500021: apart from eval/seeds.json and agents.score's seeds).  No held-out condition is drawn.
# Budget on 2 cores (two seeds side by side, one trial at a time): 24 trials of at most 600k env steps a seed,
# ASHA at 200k; 20 episodes an evaluation every 100k.  At ~2,000 env steps per CPU s (ppo-res-hist-rand-mix,
# batched) a 600k seed-trial is ~5 min of training and ~1 min of evaluation; with ASHA (about a third go on past
# 200k: ~330k steps a trial on average) about 4.5 min a trial with Ray's start, 24 trials about 2 h.
name: ppo-res-hist-1f-dip-optuna
algo: ppo
env_id: DoublePendulumBalance-v0
conf_file: agents/hyperparams/randomized/ppo-res-hist-1f.yml
seeds: [20, 21]
timesteps: 600000
num_samples: 24
max_concurrent: 2
metric: score             # mean over the tuning seeds of balanced fraction - RMS/100 on one-factor randomized episodes
mode: max
scheduler: {type: asha, grace_period: 200000, reduction_factor: 3}
eval_freq: 100000
eval_episodes: 20         # 20 one-factor randomized episodes of 10 s a seed and evaluation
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
