# ppo hyperparameters from sweep ppo-dip-optuna (sweep file sha256 863b0ccea309), best trial 484073b0: score = -0.06126
# train with: python -m train --algo ppo --env DoublePendulumBalance-v0 --conf-file best.yml
DoublePendulumBalance-v0:
  env_wrapper:
  - agents.wrappers.PendulumAliveBonus:
      alive_bonus: 1.541896256889801
      w1: 0.6667364193164584
      wv: 0.5
      terminate_on_touch: true
      touch_from_step: 0
      touch_grace_s: 3.0
      w_dtau: 1.1486504976991576
      w_rate: 0.28498245535063244
      w_wall: 1.1817455224963465
  - agents.wrappers.ActionScale:
      scale: 0.5715765257093246
  n_envs: 8
  n_timesteps: 300000.0
  policy: MlpPolicy
  normalize: '{''norm_obs'': True, ''norm_reward'': True}'
  n_steps: 256
  batch_size: 128
  gamma: 0.995
  gae_lambda: 0.95
  n_epochs: 5
  learning_rate: 0.00041880187610372456
  ent_coef: 1.316058646360065e-06
  clip_range: 0.2
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-1.17965292501463)
  env_kwargs:
    control_hz: 100.0
    episode_s: 10.0
    terminate_fall_deg: 45.0
