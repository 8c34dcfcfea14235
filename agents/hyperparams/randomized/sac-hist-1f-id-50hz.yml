# Randomized pure SAC on the pendulum with the identified plant in its input, its identification's gates set for 50 Hz:
# the recipe of agents/hyperparams/randomized/sac-hist-1f-id-enc.yml (group sac-hist-1f-id-enc: every training episode
# moves one quantity, the appended scales on a fixed scale) with one change, the identification's kwargs
# {filter_s: 0.02, evidence: 0.02, min_samples: 5, switch_ratio: 0.3} (forget_s 0.2 as before) in place of the
# defaults set at 200 Hz.  Why: at 50 Hz the suite's smallest noise moves the default identification off the
# nominal candidate on 15-50 % of an IdentifiedPlant agent's steps (python -m eval.tools.identified_inputs).  The
# kwargs were chosen on the tuning seeds 3000-3009 and confirmed on 3100-3119 (never the evaluation seeds) with
# `python -m eval.tools.adaptive_fit --control-hz 50 --controllers dip-hybrid-adaptive --criteria masses lengths
# "measurement noise" --kwargs ...` (and `--factors 0.8 1.1`): under noise 0.001-0.01 rad it stays on the nominal
# candidate on 1.000 of the fitted steps (default 0.91-1.00) and it reaches an on-grid link 1 or 2 error in 0.11-0.21 s
# (default 0.29-0.44 s); docs/pure-agents.md.  Chosen after sac-hist-1f-id-enc's scores were read; untuned beyond that
# grid.  SBX SAC: `make setup-sbx` first.
# Agents trained from this file form the group "sac-hist-1f-id-50hz".
# `python -m train --algo sbx-sac --env DoublePendulumBalance-v0 --conf-file agents/hyperparams/randomized/sac-hist-1f-id-50hz.yml --seed S`
DoublePendulumBalance-v0:
  env_wrapper:
  - agents.wrappers.RandomizationCurriculum: {start_fraction: 1.0, ramp_steps: 1, nominal_share: 0.0}
  - agents.wrappers.IdentifiedPlant:
      controller: dip-hybrid-adaptive
      controller_kwargs: {base: sfc, forget_s: 0.2, filter_s: 0.02, evidence: 0.02, min_samples: 5, switch_ratio: 0.3}
      encoding_std: 0.1
  - agents.wrappers.ObsActionHistory: {obs_steps: 3, action_steps: 3}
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
  n_timesteps: !!float 1.5e5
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
    randomize: &dip_ranges
      plant: {mass1: [0.7, 1.1], length1: [0.7, 1.1], inertia1: [0.7, 1.1], mass2: [0.7, 1.1], length2: [0.7, 1.1],
              inertia2: [0.7, 1.1], mass3: [0.7, 1.1], length3: [0.7, 1.1], inertia3: [0.7, 1.1]}
      plant_friction: [0.0, 0.012]
      disturbance: {amplitude: [0.0, 30.0], frequency_hz: [0.1, 1.0], phase: random}
      obs_noise: {angle: [0.0, 0.004], rate: [0.0, 0.04]}
      action_delay_s: [0.0, 0.025]
      torque_lag_s: [0.0, 0.025]
      torque_pulse: {probability: 0.5, time_s: [3.0, 9.0], duration_s: [0.05, 0.15], torque: [[-0.12, 0.12], [0.0, 0.0]]}
      one_factor: true
