# Optuna search for the arm's headline randomized recipe (python -m train.sweep agents/sweeps/ppo-hist-mix25-arm.yml
# --num-cpus 2 --out runs/sweeps/ppo-hist-mix25-arm; resumable with --resume; docs/sweeps.md, "Searches over several
# tuning seeds").  Around agents/hyperparams/randomized/ppo-hist-mix25.yml (group ppo-hist-rand-mix25: pure PPO, a
# quarter of the episodes nominal, two observations and six actions of history, every range drawn at once).
# What it searches: first the recipe's training distribution and memory (the nominal share, the history lengths),
# the levers that moved the arm's randomized groups (docs/pure-agents.md: the nominal share traded the nominal
# accuracy against the lag and the delay, the history held part of the delay), then PPO's learning rate, epochs,
# discount, GAE, entropy, initial spread and width, and the reward's fine width.  The space leaves out
# ppo-rand-arm.yml's expensive corners (20 epochs, 256-wide networks, 64-sample batches: the trials of 30-60 min).
# Objective as ppo-rand-arm.yml's: -RMS tracking error over both joints (deg) on episodes drawn from the recipe's
# randomize block (the arm's shipped ranges, all at once: the inside ranges of docs/statistics.md; no held-out
# condition is drawn, and the nominal share is a training wrapper, so every evaluation episode is randomized),
# averaged over the tuning seeds 20 and 21 (training envs 320-327 and 336-343, evaluation envs 500020 and
# 500021: apart from eval/seeds.json's 1000-1099 and agents.score's 900000-900019).
# Trials train on the batched env (`fixed`, docs/training-vec.md: the same training as single analytic envs, bit
# for bit, at 1.6-2x the env steps per CPU s); their periodic evaluation runs on the same analytic engine.  A
# recipe chosen here is retrained on the shipped engine (PyBullet) on seeds 0-2 before it is judged.
# Budget on 2 cores (the two seeds side by side, one trial at a time): 24 trials of at most 1M env steps a seed,
# ASHA at 200k and 600k; 10 episodes an evaluation every 200k (the rungs' steps and the end).  Measured on this
# file's first trial: 200k steps of training ~130 CPU s a seed on the batched env, one evaluation of 10 randomized
# episodes ~65 CPU s (a single env, 1,600 steps an episode; at every 100k the evaluations cost as much as the
# training); a 1M seed-trial ~16 CPU min, a trial pruned at 200k ~3.3; with ASHA (about a third past 200k, a
# ninth past 600k) 24 trials ~3 h of both cores.
name: ppo-hist-mix25-arm-optuna
algo: ppo
env_id: TwoLinkArmTracking-v0
conf_file: agents/hyperparams/randomized/ppo-hist-mix25.yml
seeds: [20, 21]
timesteps: 1000000
num_samples: 24
max_concurrent: 2
metric: score             # mean over the tuning seeds of -RMS tracking error (deg) on randomized episodes
mode: max
scheduler: {type: asha, grace_period: 200000, reduction_factor: 3}
eval_freq: 200000
eval_episodes: 10         # 10 randomized episodes of 8 s (1,600 steps at 200 Hz) a seed and evaluation
eval_randomize: true
optuna_seed: 0
fixed: {vec_env: batched, env_kwargs.engine: analytic}
search:
  env_wrapper.RandomizationCurriculum.nominal_share: {uniform: [0.1, 0.5]}
  env_wrapper.ObsActionHistory.obs_steps: {choice: [1, 2, 3]}
  env_wrapper.ObsActionHistory.action_steps: {choice: [2, 4, 6, 8, 10]}
  learning_rate:
    choice: {lin_2e-4: lin_2.0e-4, lin_5e-4: lin_5.0e-4, lin_1e-3: lin_1.0e-3, const_5e-4: 5.0e-4}
  n_epochs: {choice: [5, 10]}
  gamma: {choice: [0.98, 0.99]}
  gae_lambda: {choice: [0.9, 0.95]}
  ent_coef: {loguniform: [1.0e-8, 1.0e-3]}
  policy_kwargs.log_std_init: {uniform: [-2.0, -1.0]}
  policy_kwargs.net_arch: {choice: {small: [64, 64], medium: [128, 128]}}
  env_wrapper.ArmTrackingReward.sigma_fine_deg: {loguniform: [0.03, 0.3]}
