# sac hyperparameters from sweep sac-dip-optuna (sweep file sha256 e3e21f76661f), best trial 8faa224b: score = -0.03833
# train with: python -m train --algo sac --env DoublePendulumBalance-v0 --conf-file best.yml
DoublePendulumBalance-v0:
  env_wrapper:
  - agents.wrappers.PendulumAliveBonus:
      alive_bonus: 3.6124333018615937
      w1: 0.581254044825586
      wv: 0.5
      w_rate: 0.1
      w_wall: 0.9326215457126126
      wall_deg: 6.0
      terminate_on_touch: true
      touch_grace_s: 3.0
      touch_from_step: 0
  - agents.wrappers.ActionScale:
      scale: 0.37098213841374716
  n_envs: 1
  n_timesteps: 120000.0
  policy: MlpPolicy
  normalize: '{''norm_obs'': True, ''norm_reward'': False}'
  learning_rate: 0.001189224054440342
  buffer_size: 300000
  batch_size: 256
  gamma: 0.98
  tau: 0.005
  train_freq: 8
  gradient_steps: 4
  learning_starts: 5000
  policy_kwargs: dict(net_arch=[128, 128], log_std_init=-0.03487848582232145)
  env_kwargs:
    control_hz: 100.0
    episode_s: 10.0
    terminate_fall_deg: 45.0
