# Randomized recurrent PPO on the arm with a nominal share: agents/hyperparams/randomized/ppo-mix.yml (ppo-rand-mix:
# the shipped ranges, half of the training episodes on the task itself, the same reward and observation wrappers)
# trained by sb3-contrib's RecurrentPPO (`--algo ppo-lstm`) with an LSTM policy (MlpLstmPolicy: a 64-unit LSTM
# before the actor's and before the critic's [64, 64] layers).  Why: across the memoryless recipes the two
# halves of the robustness target trade against each other (ppo-rand holds action delay and torque lag but
# loses nominal accuracy; ppo-rand-mix keeps the accuracy and loses delay and lag).  One observation cannot tell
# a 25 ms delay from none; the LSTM state can, from how the tracking error answers the last torques.
# Minibatches are whole sequences: batch_size 256 of n_steps 128 x n_envs 16 = 2048 steps a rollout, as ppo-mix's
# 256 x 8; the wider batch of envs amortizes the LSTM's per-step forward pass: 395 env steps per CPU second
# against 290 at 8 x 256 (`--timesteps 20480`, run.json's env_steps_per_cpu_s; 1M steps about 42 CPU min).
# Everything else as ppo-mix.yml (its hyperparameters come from the nominal arm search; untuned for the LSTM).
# The ranges, and so the inside / held-out split, are unchanged.  Agents trained from this file form the group
# "ppo-lstm-rand-mix".
# `python -m train --algo ppo-lstm --env TwoLinkArmTracking-v0 --conf-file agents/hyperparams/randomized/ppo-lstm-mix.yml --seed S`
TwoLinkArmTracking-v0:
  n_envs: 16
  n_timesteps: !!float 1e6
  policy: MlpLstmPolicy
  normalize: '{''norm_obs'': True, ''norm_reward'': True}'
  env_wrapper:
  - agents.wrappers.RandomizationCurriculum: {start_fraction: 1.0, ramp_steps: 1, nominal_share: 0.5}
  - agents.wrappers.ArmTrackingError
  - agents.wrappers.ArmFineError
  - agents.wrappers.ArmTrackingReward:
      sigma_fine_deg: 0.0768204649253981
      sigma_coarse_deg: 38.06341209673543
      terminate_deg: 20.0
      torque_cost: 0.0003677434662105214
  n_steps: 128
  batch_size: 256
  gamma: 0.98
  gae_lambda: 0.9
  n_epochs: 5
  learning_rate: 0.0005176340429875835
  ent_coef: 0.00022390342721683693
  clip_range: 0.2
  policy_kwargs: dict(net_arch=[64, 64], log_std_init=-1.438941647427089, lstm_hidden_size=64, n_lstm_layers=1, shared_lstm=False, enable_critic_lstm=True)
  env_kwargs:
    control_hz: 200.0
    randomize: &arm_ranges
      plant: {mass1: [0.7, 1.1], length1: [0.7, 1.1], mass2: [0.7, 1.1], length2: [0.7, 1.1]}
      plant_friction: [0.0, 12.0]
      disturbance: {amplitude: [0.0, 56.25], frequency_hz: [0.1, 1.0], phase: random}
      obs_noise: {angle: [0.0, 0.004], rate: [0.0, 0.04]}
      action_delay_s: [0.0, 0.025]
      torque_lag_s: [0.0, 0.025]
      torque_pulse: {probability: 0.5, time_s: [1.0, 7.0], duration_s: [0.05, 0.15], torque: [[-30.0, 30.0], [-15.0, 15.0]]}
