# Pure TD3 (no model prior), arm: not searched; the SAC arm search's best configuration (agents/sweeps/
# results/sac-arm/best.yml: observation, reward, control rate, replay and update schedule, nets) with TD3's
# Gaussian exploration noise (std 0.1, as in pure/td3.yml) instead of SAC's entropy-tuned policy, and the
# PPO arm search's finding: a training episode ends when the error leaves a 20 deg band (terminate_deg).
# Without the band (the SAC configuration as it is) TD3 seed 0 was still at 2,550 deg RMS after 117k steps
# (run td3-tuned-arm-s0, docs/pure-agents.md), as the first TD3 arm recipe (pure/td3.yml) was at 186 deg
# after 225k.
# The pendulum's TD3 recipe stays agents/hyperparams/pure/td3.yml (td3-dip-s0..s2).
# `python -m train --algo td3 --env TwoLinkArmTracking-v0 --conf-file agents/hyperparams/tuned/td3.yml --seed S`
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
      terminate_deg: 20.0
      torque_cost: 2.6919058249260695e-05
  learning_rate: 0.0007076907181813102
  buffer_size: 300000
  batch_size: 128
  gamma: 0.98
  tau: 0.01
  noise_type: 'normal'
  noise_std: 0.1
  train_freq: 4
  gradient_steps: 2
  learning_starts: 5000
  policy_kwargs: dict(net_arch=[256, 256])
  env_kwargs:
    control_hz: 200.0
