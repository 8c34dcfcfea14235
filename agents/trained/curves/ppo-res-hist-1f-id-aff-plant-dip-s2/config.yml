name: ppo-res-hist-1f-id-aff-plant-dip-s2
algo: ppo
env_id: DoublePendulumBalance-v0
seed: 2
hyperparams:
  n_envs: 8
  n_timesteps: 1000000.0
  policy: MlpPolicy
  normalize: '{''norm_obs'': True, ''norm_reward'': True}'
  env_wrapper: &id001
  - agents.wrappers.RandomizationCurriculum:
      start_fraction: 1.0
      ramp_steps: 1
      nominal_share: 0.5
  - agents.wrappers.PendulumStartCurriculum:
      start_deg:
      - 2.0
      - 5.0
      full_deg:
      - 10.0
      - 30.0
      ramp_steps: 50000
  - agents.wrappers.BaselinePrior:
      controller: dip-hybrid-adaptive
      controller_kwargs:
        base: sfc
      scale: 1.0
      gate: 3.0
      blend: true
      feedforward:
        adaptive: {}
  - agents.wrappers.ObsActionHistory:
      obs_steps: 3
      action_steps: 3
  - agents.wrappers.PendulumAliveBonus:
      alive_bonus: 5.0
      w1: 0.5
      wv: 0.5
      w_rate: 0.1
      w_wall: 1.5
      wall_deg: 5.0
      w_dtau: 2.0
  n_steps: 512
  batch_size: 256
  gamma: 0.99
  gae_lambda: 0.95
  n_epochs: 10
  learning_rate: 0.0003
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-1.5)
env_kwargs:
  control_hz: 50.0
  episode_s: 10.0
  terminate_fall_deg: 45.0
  randomize:
    plant:
      mass1:
      - 0.7
      - 1.1
      length1:
      - 0.7
      - 1.1
      inertia1:
      - 0.7
      - 1.1
      mass2:
      - 0.7
      - 1.1
      length2:
      - 0.7
      - 1.1
      inertia2:
      - 0.7
      - 1.1
      mass3:
      - 0.7
      - 1.1
      length3:
      - 0.7
      - 1.1
      inertia3:
      - 0.7
      - 1.1
    plant_friction:
    - 0.0
    - 0.012
    disturbance:
      amplitude:
      - 0.0
      - 30.0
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
      - 3.0
      - 9.0
      duration_s:
      - 0.05
      - 0.15
      torque:
      - - -0.12
        - 0.12
      - - 0.0
        - 0.0
    one_factor: true
    one_factor_weights:
      lengths: 4
      masses: 2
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
  control_hz: 50.0
eval_env_kwargs:
  control_hz: 50.0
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
eval_randomize: false
n_timesteps_run: 1003520
n_timesteps_note: "n_timesteps 1000000 is run as 1003520 env steps: ppo stops at the\
  \ first whole collection at or past it (n_steps \xD7 n_envs = 512 \xD7 8 = 4096\
  \ env steps a rollout)"
