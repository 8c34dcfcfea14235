# Second Optuna search for pure PPO on the pendulum (python -m train.sweep agents/sweeps/ppo-dip-2.yml).
# Results: agents/sweeps/results/ppo-dip-2/.  The first search (ppo-dip.yml, the touch rule fixed on, 300k
# steps) found no trial that balances, all worse than the plain ppo-dip agents (RMS 6.1-9.8 deg against 3.3).
# This one makes the touch rule a choice, trains twice as long and searches the rest of the space around
# agents/hyperparams/ppo.yml again.  Budget: 10 trials of at most 600k env steps, ASHA at 100k and 300k.
# Tuning seed 21 (training envs 336-343, periodic evaluation env 500021).
name: ppo-dip-optuna-2
algo: ppo
env_id: DoublePendulumBalance-v0
seeds: [21]
timesteps: 600000
num_samples: 10
max_concurrent: 2
metric: score
mode: max
scheduler: {type: asha, grace_period: 100000, reduction_factor: 3}
eval_freq: 50000
eval_episodes: 3
optuna_seed: 1
fixed:
  env_wrapper.PendulumAliveBonus.touch_grace_s: 3.0
search:
  env_wrapper.PendulumAliveBonus.terminate_on_touch: {choice: [true, false]}
  learning_rate: {loguniform: [5.0e-5, 2.0e-3]}
  n_steps: {choice: [256, 512, 1024]}
  batch_size: {choice: [128, 256, 512]}
  gamma: {choice: [0.98, 0.99, 0.995]}
  gae_lambda: {choice: [0.9, 0.95, 0.98]}
  n_epochs: {choice: [5, 10, 20]}
  clip_range: {choice: [0.1, 0.2, 0.3]}
  policy_kwargs.net_arch: {choice: {small: [64, 64], medium: [128, 128], large: [256, 256]}}
  policy_kwargs.log_std_init: {uniform: [-2.5, -0.5]}
  env_kwargs.control_hz: {choice: [50.0, 100.0]}
  env_wrapper.ActionScale.scale: {uniform: [0.25, 1.0]}
  env_wrapper.PendulumAliveBonus.alive_bonus: {uniform: [1.0, 5.0]}
  env_wrapper.PendulumAliveBonus.w1: {uniform: [0.1, 2.0]}
  env_wrapper.PendulumAliveBonus.w_wall: {uniform: [0.0, 2.0]}
  env_wrapper.PendulumAliveBonus.w_dtau: {uniform: [0.0, 2.0]}
