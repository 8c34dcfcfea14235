name: sac-tuned-arm-s2
algo: sac
env_id: TwoLinkArmTracking-v0
seed: 2
hyperparams:
  n_envs: 1
  n_timesteps: 150000.0
  policy: MlpPolicy
  normalize: '{''norm_obs'': True, ''norm_reward'': False}'
  env_wrapper: &id001
  - agents.wrappers.ArmTrackingError
  - agents.wrappers.ArmFineError
  - agents.wrappers.ArmTrackingReward:
      sigma_fine_deg: 0.07126045321233962
      sigma_coarse_deg: 27.397235746463334
      terminate_deg: null
      torque_cost: 2.6919058249260695e-05
  learning_rate: 0.0007076907181813102
  buffer_size: 300000
  batch_size: 128
  gamma: 0.98
  tau: 0.01
  train_freq: 4
  gradient_steps: 2
  learning_starts: 5000
  policy_kwargs: dict(net_arch=[256, 256], log_std_init=-0.602524307349829)
env_kwargs:
  control_hz: 200.0
n_timesteps: 150000
n_envs: 1
normalize:
  norm_obs: true
  norm_reward: false
env_wrapper: *id001
policy: MlpPolicy
policy_env_kwargs: &id002
  control_hz: 200.0
eval_env_kwargs: *id002
train_env_seeds:
- 32
eval_env_seed: 500002
