name: tqc-rand-mix-arm-s2
algo: sbx-tqc
env_id: TwoLinkArmTracking-v0
seed: 2
hyperparams:
  n_envs: 1
  n_timesteps: 300000.0
  policy: MlpPolicy
  normalize: '{''norm_obs'': True, ''norm_reward'': False}'
  env_wrapper: &id001
  - agents.wrappers.RandomizationCurriculum:
      start_fraction: 1.0
      ramp_steps: 1
      nominal_share: 0.5
  - agents.wrappers.ArmTrackingError
  - agents.wrappers.ArmFineError
  - agents.wrappers.ArmTrackingReward:
      sigma_fine_deg: 0.07126045321233962
      sigma_coarse_deg: 27.397235746463334
      terminate_deg: 20.0
      torque_cost: 2.6919058249260695e-05
  learning_rate: 0.0007076907181813102
  buffer_size: 300000
  batch_size: 128
  gamma: 0.98
  tau: 0.01
  train_freq: 4
  gradient_steps: 2
  learning_starts: 5000
  policy_kwargs: dict(net_arch=[256, 256], log_std_init=-0.602524307349829, n_critics=2,
    n_quantiles=25)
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
n_timesteps: 300000
n_envs: 1
vec_env: batched
vec_env_note: null
engine: analytic
normalize:
  norm_obs: true
  norm_reward: false
env_wrapper: *id001
policy: MlpPolicy
policy_env_kwargs:
  control_hz: 200.0
eval_env_kwargs:
  control_hz: 200.0
  engine: analytic
train_env_seeds:
- 32
eval_env_seed: 500002
eval_randomize: false
n_timesteps_run: 300000
n_timesteps_note: null
