"""agents.wrappers.IdentifiedPlant: a baseline's identified plant appended to the observation, the network giving the
whole action (the pure recipe sac-hist-1f-id.yml).

What must hold:

* the agent at evaluation (agents.policy.Policy, the baseline carried as a PriorState) acts as the training wrappers
  do, bit for bit, and the appended values are the identified candidate's scales − 1 (link 1 × 0.8 read as
  length1 − 1 = −0.2 within 150 steps);
* a batch of episodes on the vector env equals each episode on its single env;
* the wrapper is no prior (the agent is pure) and bad specs are refused by name.

The batched training form (VectorIdentifiedPlant) against the single-env stack is tests/test_train_vec.py's, which
samples sac-hist-1f-id.yml's stack.
"""
from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch

import envs  # noqa: F401
from agents.policy import Policy, PriorState, baseline_prior, carried_controller
from agents.wrappers import IdentifiedPlant, PriorError, apply_wrappers, has_prior
from envs.episode import PENDULUM_ID, make_env, make_vector_env, rollout, rollout_vector

KW = {"control_hz": 50.0, "engine": "analytic", "episode_s": 3.0}
IDENT = {"agents.wrappers.IdentifiedPlant": {"controller_kwargs": {"base": "sfc"}}}
SPEC = [IDENT, {"agents.wrappers.ObsActionHistory": {"obs_steps": 3, "action_steps": 3}},
        {"agents.wrappers.ActionScale": {"scale": 0.6}}]
L1 = {"l1": 0.8, "lc1": 0.8, "I1": 0.64}   # link 1 x 0.8 (envs.randomization.plant_factors)


def policy(spec=SPEC, seed: int = 3) -> Policy:
    """An untrained PPO agent on the wrapped env with a last layer scaled up (its action visibly not zero)."""
    from stable_baselines3 import PPO
    env = apply_wrappers(gym.make(PENDULUM_ID, **KW), spec)
    model = PPO("MlpPolicy", env, seed=seed, device="cpu", policy_kwargs={"net_arch": [16]})
    with torch.no_grad():
        model.policy.action_net.weight.mul_(3.0)
        model.policy.action_net.bias.fill_(0.2)
    return Policy(model, None, name="id-test", algo="ppo", seed=seed, env_id=PENDULUM_ID,
                  env_kwargs={"control_hz": 50.0}, train_env_kwargs=KW, wrapper=spec)


def test_policy_acts_as_the_training_wrappers():
    pol = policy()
    assert (pol.obs_dim, pol._net_obs_dim) == (6, 10)
    kw = dict(KW, plant_error=L1)
    env = apply_wrappers(gym.make(PENDULUM_ID, **kw), SPEC)
    assert env.observation_space.shape == (4 * 10 + 3,)   # three past and the current (obs, scales), three actions
    raw = make_env(PENDULUM_ID, kw)
    obs, _ = env.reset(seed=21)
    o, _ = raw.reset(seed=21)
    assert np.array_equal(obs[6:10], np.zeros(4, np.float32))   # the first observation: the nominal candidate
    state, share = None, []
    for t in range(150):
        a_net = np.clip(pol._feedforward(obs[None].astype(np.float32), True)[0], -1, 1)
        obs, _, te, tr, info = env.step(a_net)
        a, state = pol.predict(o, state, episode_start=(t == 0))
        o, _, te2, tr2, info2 = raw.step(a)
        assert np.array_equal(info["qpos"], info2["qpos"]), t
        assert te == te2 and tr == tr2
        share.append(abs(float(a[0])))
        if te or tr:
            break
    assert t == 149 and np.mean(share) > 0.05
    assert isinstance(state, PriorState) and state.controller.rows == 1
    base = env.get_wrapper_attr("controller")
    assert base.chosen_scales() == state.controller.chosen_scales() == \
        [{"mass1": 1.0, "length1": 0.8, "mass2": 1.0, "length2": 1.0}]
    np.testing.assert_allclose(obs[6:10], [0.0, -0.2, 0.0, 0.0], atol=1e-6)   # mass1, length1, mass2, length2 − 1


def test_vector_batch_equals_single_episodes():
    pol = policy()
    seeds = [31, 32, 33]
    kws = [KW, dict(KW, plant_error=L1), dict(KW, action_delay_s=0.01)]
    batch = rollout_vector(make_vector_env(PENDULUM_ID, kws), pol, seeds)
    for kw, seed, got in zip(kws, seeds, batch):
        want, _ = rollout(make_env(PENDULUM_ID, kw), pol, seed)
        assert np.array_equal(got["torque"], want["torque"]) and np.array_equal(got["qpos"], want["qpos"])


def test_pure_and_refusals():
    assert not has_prior(SPEC)   # no prior: the agent's family is pure
    assert baseline_prior(SPEC) is None
    cls, kw = carried_controller(SPEC)
    assert cls is IdentifiedPlant and kw == {"controller": "dip-hybrid-adaptive", "controller_kwargs": {"base": "sfc"}}
    assert IdentifiedPlant.n_features(kw) == 4
    env = gym.make(PENDULUM_ID, **KW)
    with pytest.raises(PriorError, match="does not identify the plant"):
        IdentifiedPlant(env, controller="dip-sfc")
    with pytest.raises(PriorError, match="baseline name"):
        IdentifiedPlant(env, controller="dip-adaptive")
    with pytest.raises(PriorError, match="controller_kwargs"):
        IdentifiedPlant(env, controller_kwargs={"bse": "sfc"})
    with pytest.raises(PriorError, match="one wrapper that carries a baseline"):
        carried_controller([IDENT, {"agents.wrappers.BaselinePrior": {}}])
    with pytest.raises(PriorError, match="IdentifiedPlant must be the innermost"):
        carried_controller([{"agents.wrappers.ObsActionHistory": {}}, IDENT])
    pol = policy([IDENT])
    with pytest.raises(ValueError, match="only predict"):
        pol.normalize(np.zeros(6, np.float32))
    with pytest.raises(ValueError, match=r"observation must have shape \(6,\)"):
        pol.predict(np.zeros(10, np.float32))
    with pytest.raises(ValueError, match="PriorState"):
        pol.predict(np.zeros(6, np.float32), state=(1, 2))
