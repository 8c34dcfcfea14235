name: batched-s2
algo: ppo
env_id: TwoLinkArmTracking-v0
seed: 2
hyperparams:
  n_envs: 8
  n_timesteps: 300000
  policy: MlpPolicy
  normalize: '{''norm_obs'': True, ''norm_reward'': True}'
  env_wrapper: &id001
  - agents.wrappers.ArmTrackingError
  - agents.wrappers.ArmFineError
  - agents.wrappers.ArmTrackingReward:
      sigma_fine_deg: 0.0768204649253981
      sigma_coarse_deg: 38.06341209673543
      terminate_deg: 20.0
      torque_cost: 0.0003677434662105214
  n_steps: 256
  batch_size: 256
  gamma: 0.98
  gae_lambda: 0.9
  n_epochs: 5
  learning_rate: 0.0005176340429875835
  ent_coef: 0.00022390342721683693
  clip_range: 0.2
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-1.438941647427089)
env_kwargs:
  control_hz: 200.0
  engine: analytic
n_timesteps: 300000
n_envs: 8
vec_env: batched
vec_env_note: null
engine: analytic
normalize:
  norm_obs: true
  norm_reward: true
env_wrapper: *id001
policy: MlpPolicy
policy_env_kwargs:
  control_hz: 200.0
eval_env_kwargs:
  control_hz: 200.0
  engine: analytic
train_env_seeds:
- 32
- 33
- 34
- 35
- 36
- 37
- 38
- 39
eval_env_seed: 500002
n_timesteps_run: 301056
n_timesteps_note: "--timesteps 300000 is run as 301056 env steps: ppo stops at the\
  \ first whole collection at or past it (n_steps \xD7 n_envs = 256 \xD7 8 = 2048\
  \ env steps a rollout)"
