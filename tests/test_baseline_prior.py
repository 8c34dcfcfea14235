"""agents.wrappers.BaselinePrior: a classical baseline, with its state, inside the agent.

What must hold, each checked bit for bit on dip-hybrid-adaptive (the prior of ppo-res-adaptive-1f.yml, whose
state is a bank of candidate plants and their filtered fit errors):

* an agent whose network gives 0 is the baseline itself: the same torques and trajectory as the baseline run
  alone through the one episode loop, so the wrapper adds nothing of its own;
* the agent at evaluation (agents.policy.Policy, the baseline carried as a PriorState) acts as the training
  wrappers do, for a network that is not zero;
* a batch of episodes on the vector env equals each episode on its single env (the baseline's rows are the
  episodes);
* bad specs, kwargs and states are refused by name.

The batched training form (VectorBaselinePrior) against the single-env stack is
tests/test_train_vec.py's, which takes one recipe per stack shape, ppo-res-adaptive-1f.yml at both its rates included.
"""
from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch
import yaml

import baselines
import envs  # noqa: F401
from agents.policy import Policy, PriorState, baseline_prior
from agents.wrappers import WRAPPERS, BaselinePrior, PriorError, apply_wrappers, has_prior, is_prior
from envs.episode import PENDULUM_ID, make_env, make_vector_env, rollout, rollout_vector

ROOT = Path(__file__).resolve().parent.parent
RECIPE = ROOT / "agents/hyperparams/randomized/ppo-res-adaptive-1f.yml"
KW = {"control_hz": 200.0, "engine": "analytic", "episode_s": 1.5}   # 300 control steps: into the capture
PRIOR = {"agents.wrappers.BaselinePrior": {"controller": "dip-hybrid-adaptive", "scale": 0.5}}


def spec_of_recipe():
    """The recipe's wrappers without its curricula (training-only draws of the start and the plant)."""
    spec = yaml.safe_load(RECIPE.read_text())[PENDULUM_ID]["env_wrapper"]
    return [w for w in spec if "Curriculum" not in next(iter(w))]


def policy(spec, zero: bool, seed: int = 3) -> Policy:
    """A PPO agent on the wrapped env, untrained (its network's weights from ``seed``), or with a last layer of
    zeros (its action 0), without normalization."""
    from stable_baselines3 import PPO
    env = apply_wrappers(gym.make(PENDULUM_ID, **KW), spec)
    model = PPO("MlpPolicy", env, seed=seed, device="cpu", policy_kwargs={"net_arch": [16]})
    if zero:
        with torch.no_grad():
            model.policy.action_net.weight.zero_()
            model.policy.action_net.bias.zero_()
    else:   # a residual of a few tenths: the network's share is visible in the torques
        with torch.no_grad():
            model.policy.action_net.weight.mul_(3.0)
            model.policy.action_net.bias.fill_(0.2)
    return Policy(model, None, name="res-adaptive-test", algo="ppo", seed=seed, env_id=PENDULUM_ID,
                  env_kwargs={"control_hz": 200.0}, train_env_kwargs=KW, wrapper=spec)


def test_zero_network_is_the_baseline_itself():
    pol = policy([PRIOR], zero=True)
    base = baselines.make("dip-hybrid-adaptive", make_env(PENDULUM_ID, KW))
    for seed in (11,):
        got, _ = rollout(make_env(PENDULUM_ID, KW), pol, seed)
        want, _ = rollout(make_env(PENDULUM_ID, KW), base, seed)
        assert np.array_equal(got["torque"], want["torque"]) and np.array_equal(got["qpos"], want["qpos"])
        assert np.abs(want["torque"]).max() > 0.1   # the baseline acted (a capture from a random start)


def test_policy_acts_as_the_training_wrappers():
    """The recipe's stack (prior, history, shaping) stepped by the network on its wrapped observations, against
    the Policy on the raw env: the same trajectory bit for bit, and the network's share is not zero."""
    spec = spec_of_recipe()
    pol = policy(spec, zero=False)
    env = apply_wrappers(gym.make(PENDULUM_ID, **KW), spec)
    raw = make_env(PENDULUM_ID, KW)
    obs, _ = env.reset(seed=21)
    o, _ = raw.reset(seed=21)
    state, share = None, []
    for t in range(300):
        a_net = np.clip(pol._feedforward(obs[None].astype(np.float32), True)[0], -1, 1)
        base = env.get_wrapper_attr("controller")
        obs, _, te, tr, info = env.step(a_net)
        a, state = pol.predict(o, state, episode_start=(t == 0))
        o, _, te2, tr2, info2 = raw.step(a)
        assert np.array_equal(info["qpos"], info2["qpos"]), t
        share.append(abs(float(a_net[0])))
        assert te == te2 and tr == tr2
        if te or tr:
            break
    assert isinstance(state, PriorState) and state.controller is not base and state.controller.rows >= 1
    assert np.mean(share) > 0.05, np.mean(share)


def test_vector_batch_equals_single_episodes():
    pol = policy(spec_of_recipe(), zero=False)
    seeds = [31, 32, 33]
    kws = [KW, dict(KW, plant_error={"l1": 0.8, "lc1": 0.8, "I1": 0.64}), dict(KW, action_delay_s=0.01)]
    batch = rollout_vector(make_vector_env(PENDULUM_ID, kws), pol, seeds)
    for kw, seed, got in zip(kws, seeds, batch):
        want, _ = rollout(make_env(PENDULUM_ID, kw), pol, seed)
        assert np.array_equal(got["torque"], want["torque"]) and np.array_equal(got["qpos"], want["qpos"])


def test_refusals():
    env = gym.make(PENDULUM_ID, **KW)
    with pytest.raises(PriorError, match="baseline name"):
        BaselinePrior(env, controller="dip-hybrid-adaptve")
    with pytest.raises(PriorError, match="scale must be in"):
        BaselinePrior(env, scale=0.0)
    with pytest.raises(PriorError, match="scale must be in"):
        BaselinePrior(env, scale=True)
    with pytest.raises(PriorError, match="runs on TwoLinkArmTracking-v0"):
        BaselinePrior(env, controller="arm-mvc")
    with pytest.raises(PriorError, match="innermost"):
        baseline_prior([{"agents.wrappers.PendulumStateFeedback": {"scale": 1.0}}, PRIOR])
    with pytest.raises(PriorError, match="takes one BaselinePrior"):
        baseline_prior([PRIOR, PRIOR])
    assert baseline_prior([{"agents.wrappers.RandomizationCurriculum": {}}, PRIOR]) == \
        {"controller": "dip-hybrid-adaptive", "scale": 0.5}
    pol = policy([PRIOR], zero=True)
    obs = np.zeros((2, pol.obs_dim), np.float32)
    with pytest.raises(ValueError, match="PriorState"):
        pol.predict(obs, state=(obs, obs))
    _, state = pol.predict(obs)
    with pytest.raises(ValueError, match="must start every row"):
        pol.predict(np.zeros((3, pol.obs_dim), np.float32), state, episode_start=[True, False, True])
    with pytest.raises(RuntimeError, match="before reset"):
        BaselinePrior(env).step(np.zeros(1, np.float32))


def test_one_definition_of_a_prior():
    """A prior is what its class says (``is_prior``); the leaderboard's family, train.export's default group and
    the manifest test read it through has_prior."""
    priors = sorted(n for n in WRAPPERS if is_prior(n))
    assert priors == ["agents.wrappers.ArmComputedTorque", "agents.wrappers.BaselinePrior",
                      "agents.wrappers.PendulumStateFeedback"]
    assert has_prior([{"agents.wrappers.RandomizationCurriculum": {}}, "agents.wrappers.BaselinePrior"])
    assert not has_prior(["agents.wrappers.ArmTrackingError", {"agents.wrappers.ActionScale": {"scale": 0.5}}])
    assert not has_prior(None)
    with pytest.raises(ValueError, match="unknown env_wrapper 'agents.wrappers.Nope'"):
        has_prior(["agents.wrappers.Nope"])
    from eval.report.leaderboard import family
    import agents
    for name, e in agents.read_manifest(agents.MANIFEST)["agents"].items():
        fam = family({"kind": "agent", "members": [name], "key": name})
        assert fam.startswith("residual") == ("-res" in e.get("group", e["algo"])), (name, fam)
