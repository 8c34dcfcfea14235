name: ppo-res-arm-mix-s0
algo: ppo
env_id: TwoLinkArmTracking-v0
seed: 0
hyperparams:
  n_envs: 8
  n_timesteps: 600000.0
  policy: MlpPolicy
  normalize: '{''norm_obs'': True, ''norm_reward'': True}'
  env_wrapper: &id001
  - agents.wrappers.ArmPayloadMix:
      p_off: 0.5
  - agents.wrappers.ArmTrackingError
  - agents.wrappers.ArmComputedTorque:
      omega: 50.0
      zeta: 1.0
      scale: 0.1
  - agents.wrappers.ArmTrackingReward:
      sigma_fine_deg: 0.1
      sigma_coarse_deg: 2.0
  n_steps: 512
  batch_size: 256
  gamma: 0.98
  gae_lambda: 0.95
  n_epochs: 10
  learning_rate: 0.0003
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-1.0)
env_kwargs:
  control_hz: 100.0
n_timesteps: 600000
n_envs: 8
normalize:
  norm_obs: true
  norm_reward: true
env_wrapper: *id001
policy: MlpPolicy
policy_env_kwargs:
  control_hz: 100.0
eval_env_kwargs:
  control_hz: 100.0
train_env_seeds:
- 0
- 1
- 2
- 3
- 4
- 5
- 6
- 7
eval_env_seed: 500000
