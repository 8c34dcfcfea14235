# Tuned pure SAC (no model prior).  Arm: the best trial of the Optuna search agents/sweeps/sac-arm.yml
# (trial 9c4180eb, tuning seed 20; trial table agents/sweeps/results/sac-arm/results.md), trained a little
# longer (150k env steps instead of the trial's 120k) on the shipped training seeds 0-2.
# Pendulum: trial 093e70bc of agents/sweeps/sac-dip.yml (agents/sweeps/results/sac-dip/results.md), the one
# trial balanced in its periodic evaluation (3 of 3 episodes, RMS 1.52 deg after 40k env steps) when the
# search was stopped at its time budget (the trial was still running, so the table lists it as
# unfinished and best.yml holds the best finished trial instead); trained for 60k env steps on seeds 0-2.
# `python -m train --algo sac --env ENV --conf-file agents/hyperparams/tuned/sac.yml --seed S`
TwoLinkArmTracking-v0:
  n_envs: 1
  n_timesteps: !!float 1.5e5
  policy: MlpPolicy
  normalize: '{''norm_obs'': True, ''norm_reward'': False}'
  env_wrapper:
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
  learning_rate: 0.0009064828357180507
  buffer_size: 300000
  batch_size: 512
  gamma: 0.995
  tau: 0.01
  train_freq: 4
  gradient_steps: 4
  learning_starts: 2000
  policy_kwargs: dict(net_arch=[128, 128], log_std_init=-0.9225836418899407)
  env_kwargs:
    control_hz: 50.0
    episode_s: 10.0
    terminate_fall_deg: 45.0
