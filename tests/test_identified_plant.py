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
from agents.normalization import NormalizationError, PinnedMeanStd, fixed_obs_dims
from agents.policy import Policy, PriorState, baseline_prior, carried_controller, read_obs_stats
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
    assert cls is IdentifiedPlant and kw == {"controller": "dip-hybrid-adaptive", "controller_kwargs": {"base": "sfc"},
                                             "encoding_std": None}
    assert IdentifiedPlant.n_features(kw) == 4
    env = gym.make(PENDULUM_ID, **KW)
    with pytest.raises(PriorError, match="does not identify the plant"):
        IdentifiedPlant(env, controller="dip-sfc")
    with pytest.raises(PriorError, match="baseline name"):
        IdentifiedPlant(env, controller="dip-adaptive")
    with pytest.raises(PriorError, match="controller_kwargs"):
        IdentifiedPlant(env, controller_kwargs={"bse": "sfc"})
    for bad in (0.0, -0.1, float("nan"), "0.1", True):
        with pytest.raises(PriorError, match="encoding_std must be None or a finite number > 0"):
            IdentifiedPlant(env, encoding_std=bad)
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


ENCODED = [{"agents.wrappers.IdentifiedPlant": {"controller_kwargs": {"base": "sfc"}, "encoding_std": 0.1}},
           {"agents.wrappers.ObsActionHistory": {"obs_steps": 3, "action_steps": 3}},
           {"agents.wrappers.ActionScale": {"scale": 0.6}}]


def test_encoding_std_is_kept_out_of_the_normalization(tmp_path):
    """encoding_std: the appended values are (s − 1) / 0.1, their entries (in each of the four observations of the
    history) pinned at mean 0 and variance 1 in the training statistics whatever the data, in the single and the
    batched training VecEnv; the saved statistics give the Policy the training's network input, bit for bit."""
    from stable_baselines3 import PPO
    from train.run import build_vec_env
    want = tuple(d + 10 * j for j in range(4) for d in range(6, 10))
    norm = {"norm_obs": True, "norm_reward": False}
    for vec in ("single", "batched"):
        venv = build_vec_env(PENDULUM_ID, dict(KW, plant_error=L1), ENCODED, 2, 5, norm, 0.99, vec=vec)
        assert isinstance(venv.obs_rms, PinnedMeanStd) and tuple(venv.obs_rms.dims) == want, vec
        venv.reset()
        for _ in range(60):
            venv.step(np.full((2, 1), 0.1, np.float32))
        raw = venv.get_original_obs()
        assert np.all(venv.obs_rms.mean[list(want)] == 0.0) and np.all(venv.obs_rms.var[list(want)] == 1.0)
        assert venv.obs_rms.var[0] != 1.0                       # the other entries are normalized as before
        np.testing.assert_allclose(raw[:, 6:10], [[0.0, -2.0, 0.0, 0.0]] * 2, atol=1e-5)   # link 1 x 0.8
        np.testing.assert_allclose(venv.normalize_obs(raw)[:, list(want)], raw[:, list(want)], rtol=1e-7)
    venv.save(str(tmp_path / "vecnormalize.pkl"))
    stats = read_obs_stats(tmp_path / "vecnormalize.pkl")
    assert np.all(stats["var"][list(want)] == 1.0)
    env = apply_wrappers(gym.make(PENDULUM_ID, **dict(KW, plant_error=L1)), ENCODED)
    model = PPO("MlpPolicy", env, seed=4, device="cpu", policy_kwargs={"net_arch": [16]})
    pol = Policy(model, stats, name="id-enc-test", algo="ppo", seed=4, env_id=PENDULUM_ID,
                 env_kwargs={"control_hz": 50.0}, train_env_kwargs=KW, wrapper=ENCODED)
    raw_env = make_env(PENDULUM_ID, dict(KW, plant_error=L1))
    obs, _ = env.reset(seed=22)
    o, _ = raw_env.reset(seed=22)
    state = None
    for t in range(100):
        seen = np.clip((obs - stats["mean"]) / np.sqrt(stats["var"] + stats["epsilon"]), -stats["clip_obs"],
                       stats["clip_obs"]).astype(np.float32)
        obs, _, te, tr, info = env.step(np.clip(pol._feedforward(seen[None], True)[0], -1, 1))
        a, state = pol.predict(o, state, episode_start=(t == 0))
        o, _, te2, tr2, info2 = raw_env.step(a)
        assert np.array_equal(info["qpos"], info2["qpos"]), t
        if te or tr:
            break
    assert t >= 40


def test_fixed_dims_refused_where_a_wrapper_moves_them():
    from gymnasium import spaces

    class Prepend(gym.ObservationWrapper):   # moves every entry by one, and does not say so
        def __init__(self, env):
            super().__init__(env)
            n = env.observation_space.shape[0] + 1
            self.observation_space = spaces.Box(-np.inf, np.inf, (n,), np.float32)

        def observation(self, obs):
            return np.concatenate([[0.0], obs]).astype(np.float32)

    env = IdentifiedPlant(gym.make(PENDULUM_ID, **KW), controller_kwargs={"base": "sfc"}, encoding_std=0.1)
    assert fixed_obs_dims(env) == (6, 7, 8, 9)
    assert fixed_obs_dims(IdentifiedPlant(gym.make(PENDULUM_ID, **KW), controller_kwargs={"base": "sfc"})) == ()
    assert fixed_obs_dims(Prepend(gym.make(PENDULUM_ID, **KW))) == ()   # nothing pinned: nothing to move
    with pytest.raises(NormalizationError, match=r"Prepend changes the observation from \(10,\) to \(11,\)"):
        fixed_obs_dims(Prepend(env))
    with pytest.raises(NormalizationError, match="do not index"):
        PinnedMeanStd((5,), [5])
