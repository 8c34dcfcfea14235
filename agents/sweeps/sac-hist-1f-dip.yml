# Optuna search for the randomized pure SAC on the pendulum, one factor at a time (python -m train.sweep
# agents/sweeps/sac-hist-1f-dip.yml --num-cpus 2 --out runs/sweeps/sac-hist-1f-dip, after `make setup-sbx`;
# resumable with --resume; docs/sweeps.md, "Searches over several tuning seeds").  Around
# agents/hyperparams/randomized/sac-hist-1f.yml (group sac-hist-1f-mix: SBX SAC, half of the episodes nominal,
# three observations and actions of history, one robustness criterion drawn at a time).
# What it searches: mostly the recipe's training distribution and memory (the nominal share, the history
# lengths), since sac-hist-1f-mix and td3-hist-1f-mix, two algorithms on one recipe, reached the same overall
# score and gap (0.70; docs/pure-agents.md), and ppo-res-hist-1f-dip's search of learning settings found nothing
# above its centre; then SAC's learning rate, discount, batch, the control rate and the shaping's two main weights.
# Objective as ppo-res-hist-1f-dip.yml's: the balanced fraction on the recipe's one-factor randomized draws minus
# RMS(theta1 - 90 deg)/100, averaged over the tuning seeds 20 and 21 (apart from eval/seeds.json and agents.score's
# seeds).  No held-out condition is drawn.
# Budget on 2 cores (the two seeds side by side, one trial at a time): 24 trials of at most 150k env steps a seed,
# ASHA at 50k; 20 episodes an evaluation every 25k.  At ~94 env steps per CPU s (sac-hist-1f-mix) a 150k seed-trial
# is ~27 CPU min and a pruned one ~9; with about a third going past 50k, about 8 h of both cores.
name: sac-hist-1f-dip-optuna
algo: sbx-sac
env_id: DoublePendulumBalance-v0
conf_file: agents/hyperparams/randomized/sac-hist-1f.yml
seeds: [20, 21]
timesteps: 150000
num_samples: 24
max_concurrent: 2
metric: score
mode: max
scheduler: {type: asha, grace_period: 50000, reduction_factor: 3}
eval_freq: 25000
eval_episodes: 20
eval_randomize: true
optuna_seed: 0
search:
  env_wrapper.RandomizationCurriculum.nominal_share: {uniform: [0.2, 0.7]}
  env_wrapper.ObsActionHistory.obs_steps: {choice: [2, 3, 5, 8]}
  env_wrapper.ObsActionHistory.action_steps: {choice: [2, 3, 5, 8]}
  learning_rate: {loguniform: [3.0e-4, 2.0e-3]}
  gamma: {choice: [0.99, 0.995, 0.998]}
  env_kwargs.control_hz: {choice: [50.0, 100.0]}
  batch_size: {choice: [256, 512]}
  env_wrapper.PendulumAliveBonus.alive_bonus: {uniform: [1.0, 3.0]}
  env_wrapper.PendulumAliveBonus.w_wall: {uniform: [0.5, 3.0]}
