# Residual PPO on the arm, trained on a mix of payload on and off (agents.wrappers.ArmPayloadMix,
# p_off = 0.5 per episode), otherwise as ppo.yml in this folder.  Agents from this file form
# the group "ppo-res-mix"; `python -m train --algo ppo --conf-file agents/hyperparams/residual/ppo-mix.yml ...`.
TwoLinkArmTracking-v0:
  n_envs: 8
  n_timesteps: !!float 6e5
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  env_wrapper:
    - agents.wrappers.ArmPayloadMix: {p_off: 0.5}
    - agents.wrappers.ArmTrackingError
    - agents.wrappers.ArmComputedTorque: {omega: 50.0, zeta: 1.0, scale: 0.1}
    - agents.wrappers.ArmTrackingReward: {sigma_fine_deg: 0.1, sigma_coarse_deg: 2.0}
  n_steps: 512
  batch_size: 256
  gamma: 0.98
  gae_lambda: 0.95
  n_epochs: 10
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: "dict(net_arch=[64, 64], log_std_init=-1.0)"

env_kwargs:
  TwoLinkArmTracking-v0:
    control_hz: 100.0
