# Randomized residual recurrent PPO on the pendulum: the pendulum section of agents/hyperparams/randomized/ppo-res.yml
# (ppo-res-rand: the paper's state feedback as prior, the same reward shaping, start curriculum and shipped ranges,
# the `randomize` block) trained by sb3-contrib's RecurrentPPO (`--algo ppo-lstm`) with an LSTM policy
# (MlpLstmPolicy: a 64-unit LSTM before the actor's and before the critic's [64, 64] layers).  Why: ppo-res-rand
# fails on plant lengths, and a memoryless MLP policy cannot infer the drawn plant from one observation; the LSTM
# state can integrate it over the episode.  Minibatches are whole sequences: batch_size 512 of n_steps 512 x
# n_envs 8 = 4096 steps a rollout.  n_epochs 4 instead of 10: at 10 epochs the recipe trained at 146 env steps per
# CPU second (1M steps = 1.9 CPU h; `--timesteps 20480 --hyperparams n_epochs:10`, run.json's env_steps_per_cpu_s),
# at 4 epochs at 286 (seed 0's 1M steps): sb3-contrib's _process_sequence runs the LSTM one time step at a time
# over every sequence holding an episode start, and each sequence here begins with one.  Agents trained from this
# file form the group "ppo-res-lstm".
# `python -m train --algo ppo-lstm --env DoublePendulumBalance-v0 --conf-file agents/hyperparams/randomized/ppo-res-lstm.yml --seed S`
DoublePendulumBalance-v0:
  n_envs: 8
  n_timesteps: !!float 1e6
  policy: 'MlpLstmPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  env_wrapper:
    - agents.wrappers.PendulumStartCurriculum: {start_deg: [2.0, 5.0], full_deg: [10.0, 30.0], ramp_steps: 50000}
    - agents.wrappers.PendulumStateFeedback: {scale: 1.0, gate: 3.0, blend: true}
    - agents.wrappers.PendulumAliveBonus: {alive_bonus: 5.0, w1: 0.5, wv: 0.5, w_rate: 0.1, w_wall: 1.5, wall_deg: 5.0, w_dtau: 2.0}
  n_steps: 512
  batch_size: 512
  gamma: 0.99
  gae_lambda: 0.95
  n_epochs: 4
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.5, lstm_hidden_size=64, n_lstm_layers=1, shared_lstm=False, enable_critic_lstm=True)"
  # env keyword arguments: read by python -m train and by rl_zoo3 (ExperimentManager's env_kwargs)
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
