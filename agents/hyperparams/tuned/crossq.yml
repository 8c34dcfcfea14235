# CrossQ (sb3-contrib; Bhatt et al. 2024: batch-renormalised critics, no target networks) on the tuned pendulum
# SAC recipe's task design, 19 Dec 2026: tuned/sac.yml's DoublePendulumBalance-v0 wrappers (PendulumAliveBonus
# with its tuned weights, ActionScale 0.642), env kwargs (50 Hz, 10 s episodes, 45° fall), gamma 0.995,
# learning_starts 2000, buffer, VecNormalize and actor ([128, 128], log_std_init -0.92) kept; CrossQ's own
# update scheme (train_freq 1, gradient_steps 1, policy_delay 3, batch 256, learning rate 1e-3, Adam
# beta1 0.5 as sb3-contrib's default) and pure/crossq.yml's critics narrowed for one CPU core (qf [512, 512]).
# Untuned: a throughput route of python -m train.bench_offpolicy (docs/pure-agents.md, "Off-policy training
# throughput"), not a shipped agent.
# `python -m train --algo crossq --env DoublePendulumBalance-v0 --conf-file agents/hyperparams/tuned/crossq.yml --seed S`
DoublePendulumBalance-v0:
  env_wrapper:
  - agents.wrappers.PendulumAliveBonus:
      alive_bonus: 1.3757620430337667
      w1: 1.1942983415567408
      wv: 0.5
      w_rate: 0.1
      w_wall: 1.8585923951524281
      wall_deg: 6.0
      terminate_on_touch: true
      touch_grace_s: 3.0
      touch_from_step: 5000
  - agents.wrappers.ActionScale:
      scale: 0.6424360401000248
  n_envs: 1
  n_timesteps: 60000
  policy: MlpPolicy
  normalize: '{''norm_obs'': True, ''norm_reward'': False}'
  learning_rate: !!float 1e-3
  buffer_size: 300000
  batch_size: 256
  gamma: 0.995
  train_freq: 1
  gradient_steps: 1
  policy_delay: 3
  learning_starts: 2000
  policy_kwargs: dict(net_arch=dict(pi=[128, 128], qf=[512, 512]), log_std_init=-0.9225836418899407)
  env_kwargs:
    control_hz: 50.0
    episode_s: 10.0
    terminate_fall_deg: 45.0
