name: td3-dip-s2
algo: td3
env_id: DoublePendulumBalance-v0
seed: 2
hyperparams:
  env_wrapper: &id001
  - agents.wrappers.PendulumAliveBonus:
      alive_bonus: 3.0
      w1: 0.5
      wv: 0.5
      w_rate: 0.1
      w_wall: 1.0
      wall_deg: 6.0
      terminate_on_touch: true
      touch_grace_s: 3.0
      touch_from_step: 20000
  - agents.wrappers.ActionScale:
      scale: 0.5
  n_envs: 1
  n_timesteps: 300000.0
  policy: MlpPolicy
  normalize: '{''norm_obs'': True, ''norm_reward'': False}'
  learning_rate: 0.001
  buffer_size: 300000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  train_freq: 8
  gradient_steps: 4
  learning_starts: 5000
  noise_type: normal
  noise_std: 0.1
  policy_kwargs: dict(net_arch=[128, 128])
env_kwargs:
  control_hz: 50.0
  episode_s: 10.0
  terminate_fall_deg: 45.0
n_timesteps: 300000
n_envs: 1
normalize:
  norm_obs: true
  norm_reward: false
env_wrapper: *id001
policy: MlpPolicy
policy_env_kwargs: &id002
  control_hz: 50.0
eval_env_kwargs: *id002
train_env_seeds:
- 32
eval_env_seed: 500002
