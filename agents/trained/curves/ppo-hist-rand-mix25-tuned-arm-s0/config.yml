name: ppo-hist-rand-mix25-tuned-arm-s0
algo: ppo
env_id: TwoLinkArmTracking-v0
seed: 0
hyperparams:
  n_envs: 8
  n_timesteps: 1000000.0
  policy: MlpPolicy
  normalize: '{''norm_obs'': True, ''norm_reward'': True}'
  env_wrapper: &id001
  - agents.wrappers.RandomizationCurriculum:
      start_fraction: 1.0
      ramp_steps: 1
      nominal_share: 0.3346051739240333
  - agents.wrappers.ArmTrackingError
  - agents.wrappers.ArmFineError
  - agents.wrappers.ObsActionHistory:
      obs_steps: 2
      action_steps: 8
  - agents.wrappers.ArmTrackingReward:
      sigma_fine_deg: 0.1477926528803505
      sigma_coarse_deg: 38.06341209673543
      terminate_deg: 20.0
      torque_cost: 0.0003677434662105214
  n_steps: 256
  batch_size: 256
  gamma: 0.98
  gae_lambda: 0.95
  n_epochs: 5
  learning_rate: lin_5.0e-4
  ent_coef: 9.605693041019514e-07
  clip_range: 0.2
  policy_kwargs: dict(net_arch=[128, 128], log_std_init=-1.1188968028888384)
env_kwargs:
  control_hz: 200.0
  randomize:
    plant:
      mass1:
      - 0.7
      - 1.1
      length1:
      - 0.7
      - 1.1
      mass2:
      - 0.7
      - 1.1
      length2:
      - 0.7
      - 1.1
    plant_friction:
    - 0.0
    - 12.0
    disturbance:
      amplitude:
      - 0.0
      - 56.25
      frequency_hz:
      - 0.1
      - 1.0
      phase: random
    obs_noise:
      angle:
      - 0.0
      - 0.004
      rate:
      - 0.0
      - 0.04
    action_delay_s:
    - 0.0
    - 0.025
    torque_lag_s:
    - 0.0
    - 0.025
    torque_pulse:
      probability: 0.5
      time_s:
      - 1.0
      - 7.0
      duration_s:
      - 0.05
      - 0.15
      torque:
      - - -30.0
        - 30.0
      - - -15.0
        - 15.0
  engine: analytic
n_timesteps: 1000000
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
- 0
- 1
- 2
- 3
- 4
- 5
- 6
- 7
eval_env_seed: 500000
eval_randomize: false
n_timesteps_run: 1001472
n_timesteps_note: "n_timesteps 1000000 is run as 1001472 env steps: ppo stops at the\
  \ first whole collection at or past it (n_steps \xD7 n_envs = 256 \xD7 8 = 2048\
  \ env steps a rollout)"
