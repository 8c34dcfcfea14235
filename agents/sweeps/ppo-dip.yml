# Optuna search for pure PPO on the pendulum (python -m train.sweep agents/sweeps/ppo-dip.yml; docs/sweeps.md).
# Results committed next to this file: agents/sweeps/results/ppo-dip/.
# Space in the spirit of rl-baselines3-zoo's sample_ppo_params around agents/hyperparams/ppo.yml (started
# from the zoo's InvertedDoublePendulumBulletEnv-v0 entry), with the training episode design that made
# td3-dip-s0 balance fixed (a touch of the stop after having left it ends the episode, after a 3 s grace),
# plus observation/action/reward design: control rate, action scale, initial action noise, the shaping
# weights of agents.wrappers.PendulumAliveBonus (wall, torque-rate and rate terms) and when the touch
# rule starts.  Budget sized for 2 cores: 12 trials of at most 300k env steps, ASHA at 60k and 180k.
# Tuning seed 20: apart from every evaluation suite's seeds; shipped agents are retrained on seeds 0-2.
name: ppo-dip-optuna
algo: ppo
env_id: DoublePendulumBalance-v0
seeds: [20]
timesteps: 300000
num_samples: 12
max_concurrent: 2
metric: score             # balanced fraction − RMS(θ1 − 90°)/100 of the periodic seeded evaluation
mode: max
scheduler: {type: asha, grace_period: 60000, reduction_factor: 3}
eval_freq: 30000
eval_episodes: 3
optuna_seed: 0
fixed:
  env_wrapper.PendulumAliveBonus.terminate_on_touch: true
  env_wrapper.PendulumAliveBonus.touch_grace_s: 3.0
search:
  learning_rate: {loguniform: [5.0e-5, 2.0e-3]}
  n_steps: {choice: [256, 512, 1024]}
  batch_size: {choice: [128, 256, 512]}
  gamma: {choice: [0.98, 0.99, 0.995]}
  gae_lambda: {choice: [0.9, 0.95, 0.98]}
  n_epochs: {choice: [5, 10, 20]}
  clip_range: {choice: [0.1, 0.2, 0.3]}
  ent_coef: {loguniform: [1.0e-8, 1.0e-3]}
  policy_kwargs.net_arch: {choice: {small: [64, 64], medium: [128, 128], large: [256, 256]}}
  policy_kwargs.log_std_init: {uniform: [-2.5, -0.5]}
  env_kwargs.control_hz: {choice: [50.0, 100.0]}
  env_wrapper.ActionScale.scale: {uniform: [0.25, 1.0]}
  env_wrapper.PendulumAliveBonus.alive_bonus: {uniform: [1.0, 5.0]}
  env_wrapper.PendulumAliveBonus.w1: {uniform: [0.1, 2.0]}
  env_wrapper.PendulumAliveBonus.w_rate: {uniform: [0.0, 0.5]}
  env_wrapper.PendulumAliveBonus.w_wall: {uniform: [0.0, 2.0]}
  env_wrapper.PendulumAliveBonus.w_dtau: {uniform: [0.0, 2.0]}
  env_wrapper.PendulumAliveBonus.touch_from_step: {choice: [0, 5000, 20000]}
