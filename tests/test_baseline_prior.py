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


def policy(spec, zero: bool, seed: int = 3, kw=None) -> Policy:
    """A PPO agent on the wrapped env (``kw``, default KW), untrained (its network's weights from ``seed``), or with a
    last layer of zeros (its action 0), without normalization."""
    from stable_baselines3 import PPO
    kw = KW if kw is None else kw
    env = apply_wrappers(gym.make(PENDULUM_ID, **kw), spec)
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
                  env_kwargs={"control_hz": kw["control_hz"]}, train_env_kwargs=kw, wrapper=spec)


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
    with pytest.raises(PriorError, match="takes one wrapper that carries a baseline"):
        baseline_prior([PRIOR, PRIOR])
    assert baseline_prior([{"agents.wrappers.RandomizationCurriculum": {}}, PRIOR]) == \
        {"controller": "dip-hybrid-adaptive", "scale": 0.5, "controller_kwargs": {}, "gate": None, "blend": False,
         "floor": 0.0, "feedforward": None}
    with pytest.raises(PriorError, match="controller_kwargs .*'bse'"):
        BaselinePrior(env, controller_kwargs={"bse": "sfc"})
    with pytest.raises(PriorError, match="base must be 'hybrid' or 'sfc'"):
        BaselinePrior(env, controller_kwargs={"base": "fuzzy"})
    with pytest.raises(PriorError, match="controller_kwargs must be a mapping"):
        BaselinePrior(env, controller_kwargs=["base", "sfc"])
    with pytest.raises(PriorError, match="blend=True needs a gate"):
        BaselinePrior(env, blend=True)
    with pytest.raises(PriorError, match="gate must be None or a number > 0"):
        BaselinePrior(env, gate=0.0)
    with pytest.raises(PriorError, match="floor must be in"):
        BaselinePrior(env, gate=3.0, blend=True, floor=1.0)
    with pytest.raises(PriorError, match="floor > 0 needs blend=True"):
        BaselinePrior(env, gate=3.0, floor=0.25)
    with pytest.raises(PriorError, match="gate is the pendulum's"):
        BaselinePrior.check_kwargs(controller="arm-mvc", gate=3.0)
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


GATED = {"scale": 1.0, "gate": 3.0, "blend": True}   # ppo-res-hist-1f.yml's PendulumStateFeedback
L1 = {"l1": 0.8, "lc1": 0.8, "I1": 0.64}             # link 1 x 0.8 (envs.randomization.plant_factors)


def run_pair(one, two, kw, seed, steps=500, amp=0.3):
    """Step two wrapped envs with the same random network actions; the largest observation difference and the
    number of steps."""
    o1, _ = one.reset(seed=seed)
    o2, _ = two.reset(seed=seed)
    rng = np.random.default_rng(seed)
    diff, n = float(np.abs(o1 - o2).max()), 0
    for n in range(1, steps + 1):
        a = rng.uniform(-amp, amp, 1).astype(np.float32)
        o1, _, te1, tr1, _ = one.step(a)
        o2, _, te2, tr2, _ = two.step(a)
        diff = max(diff, float(np.abs(o1 - o2).max()))
        if te1 or te2 or tr1 or tr2:
            break
    return diff, n


@pytest.mark.parametrize("plant", [None, L1], ids=["nominal", "link1x0.8"])
def test_gated_dip_sfc_is_pendulum_state_feedback(plant):
    """BaselinePrior with dip-sfc, a gate and the blend is PendulumStateFeedback with the same kwargs, bit for bit,
    on the nominal plant and on a length error (both are the nominal gain whatever the plant)."""
    from agents.wrappers import PendulumStateFeedback
    kw = dict(KW, control_hz=50.0, episode_s=10.0, **({} if plant is None else {"plant_error": plant}))
    diff, n = run_pair(BaselinePrior(gym.make(PENDULUM_ID, **kw), controller="dip-sfc", **GATED),
                       PendulumStateFeedback(gym.make(PENDULUM_ID, **kw), **GATED), kw, seed=5)
    assert n == 500 and diff == 0.0


def test_identified_gain_prior():
    """dip-hybrid-adaptive with base "sfc" as a gated prior (ppo-res-hist-1f-id.yml): on the nominal plant it never
    leaves the nominal candidate and is PendulumStateFeedback bit for bit; on link 1 x 0.8 it identifies link 1's
    length from the motion while the network acts (the prior faded out far from upright), and near upright its
    action is then the gain designed on that candidate, not the nominal one."""
    from agents.wrappers import PendulumStateFeedback
    kw = dict(KW, control_hz=50.0, episode_s=10.0)
    ident = {"controller": "dip-hybrid-adaptive", "controller_kwargs": {"base": "sfc"}, **GATED}
    nominal = BaselinePrior(gym.make(PENDULUM_ID, **kw), **ident)
    diff, n = run_pair(nominal, PendulumStateFeedback(gym.make(PENDULUM_ID, **kw), **GATED), kw, seed=5)
    assert n == 500 and diff == 0.0
    assert nominal.controller.chosen_scales() == [{"mass1": 1.0, "length1": 1.0, "mass2": 1.0, "length2": 1.0}]
    assert int(nominal.controller.model_switches[0]) == 0
    kw1 = dict(kw, plant_error=L1)
    err = BaselinePrior(gym.make(PENDULUM_ID, **kw1), **ident)
    run_pair(err, PendulumStateFeedback(gym.make(PENDULUM_ID, **kw1), **GATED), kw1, seed=5)
    assert err.controller.chosen_scales()[0]["length1"] == pytest.approx(0.8)
    # the same near-upright observation: the identified candidate's gain against the nominal one
    x = np.array([np.pi / 2 + 0.01, -0.01, 0.004, 0.04, -0.06, 0.1], np.float32)
    b_id, _ = err.controller.predict(x[None], episode_start=np.array([False]))
    assert err.controller.chosen_scales()[0]["length1"] == pytest.approx(0.8)   # kept through the jump to x
    b_nom = PendulumStateFeedback.prior(x[None].astype(np.float64))[0]   # gate 1 near upright with gate None
    zero = np.zeros((1, 1), np.float32)
    got = BaselinePrior.combine(b_id, zero, 1.0, x[None], gate=3.0, blend=True)
    want = PendulumStateFeedback.transform_action(zero, x[None], **GATED)
    g = PendulumStateFeedback.gate_of_states(PendulumStateFeedback.states(x[None]), 3.0)[0]
    assert g > 0.9                                               # near upright: the gain acts nearly whole
    assert abs(float(want[0, 0]) - g * float(b_nom[0])) < 1e-6  # the nominal gain, gated
    assert abs(float(got[0, 0]) - float(want[0, 0])) > 0.02     # the identified gain differs from it
    with pytest.raises(ValueError, match="needs the observation"):
        BaselinePrior.combine(b_id, zero, 1.0, None, gate=3.0)


def test_floor_keeps_the_networks_share_near_upright():
    """``floor``: the network's share is floor + (1 − floor)(1 − g), so where the gate is nearly 1 a floor of 0.25
    leaves it about a quarter of its range (the blend alone: 1 − g), and the baseline's part is unchanged."""
    from agents.wrappers import PendulumStateFeedback
    x = np.array([[np.pi / 2 + 0.005, -0.005, 0.002, 0.02, -0.03, 0.05]])
    g = PendulumStateFeedback.gate_of_states(PendulumStateFeedback.states(x), 3.0)[0]
    b, one, zero = np.array([[0.1]]), np.ones((1, 1)), np.zeros((1, 1))
    for floor in (0.0, 0.25):
        base = BaselinePrior.combine(b, zero, 0.5, x, gate=3.0, blend=True, floor=floor)
        step = BaselinePrior.combine(b, one, 0.5, x, gate=3.0, blend=True, floor=floor) - base
        assert abs(float(base[0, 0]) - 0.1 * g) < 1e-7
        assert abs(float(step[0, 0]) - 0.5 * (floor + (1 - floor) * (1 - g))) < 1e-6
    assert g > 0.95 and 0.5 * 0.25 < float(step[0, 0]) < 0.5 * 0.3


def test_feedforward_adds_the_disturbance_model():
    """``feedforward`` [c0, c1]: (c0 θ3 + c1 θ̇3) / τmax is added to the baseline's action before the gate's
    saturation; [0, 0] is no feedforward bit for bit; the Policy acts as the training wrappers with it (bit for
    bit, on a batch of the vector env too); bad values are refused by name."""
    from agents.wrappers import PendulumStateFeedback
    x = np.array([[np.pi / 2 + 0.005, -0.005, 0.3, 0.02, -0.03, 1.5]])
    b, zero = np.array([[0.1]]), np.zeros((1, 1))
    g = PendulumStateFeedback.gate_of_states(PendulumStateFeedback.states(x), 3.0)[0]
    none = BaselinePrior.combine(b, zero, 0.5, x, gate=3.0, blend=True)
    assert np.array_equal(BaselinePrior.combine(b, zero, 0.5, x, gate=3.0, blend=True, feedforward=[0.0, 0.0]), none)
    ff = BaselinePrior.combine(b, zero, 0.5, x, gate=3.0, blend=True, feedforward=[0.3437, 0.0839])
    assert abs(float(ff[0, 0]) - g * (0.1 + (0.3437 * 0.3 + 0.0839 * 1.5) / 2.0)) < 1e-6
    spec = [{"agents.wrappers.BaselinePrior": {"controller": "dip-sfc", "scale": 0.5, "gate": 3.0, "blend": True,
                                               "feedforward": [0.3437, 0.0839]}}]
    kw = dict(KW, control_hz=50.0)
    pol = policy(spec, zero=False)
    env = apply_wrappers(gym.make(PENDULUM_ID, **kw), spec)
    raw = make_env(PENDULUM_ID, kw)
    _policy_follows_wrapper(env, raw, pol, 60, seed=23)
    seeds = [41, 42]
    batch = rollout_vector(make_vector_env(PENDULUM_ID, [kw, kw]), pol, seeds)
    for seed, got in zip(seeds, batch):
        want, _ = rollout(make_env(PENDULUM_ID, kw), pol, seed)
        assert np.array_equal(got["torque"], want["torque"])
    for bad in ([0.3], [0.3, float("nan")], "0.3", [True, 0.1]):
        with pytest.raises(PriorError, match="feedforward must be None or"):
            BaselinePrior.check_kwargs(controller="dip-sfc", feedforward=bad)
    with pytest.raises(PriorError, match="feedforward is of the pendulum"):
        BaselinePrior.check_kwargs(controller="arm-ecc", feedforward=[0.1, 0.1])


def _policy_follows_wrapper(env, raw, pol, steps, seed, options=None):
    """Step the training wrappers ``env`` with the network's own action and the Policy ``pol`` on the bare env ``raw``
    side by side; assert the same joint positions at every step; return the last step index and the Policy's state."""
    obs, _ = env.reset(seed=seed, options=options)
    o, _ = raw.reset(seed=seed, options=options)
    state = None
    for t in range(steps):
        obs, _, te, tr, info = env.step(np.clip(pol._feedforward(obs[None].astype(np.float32), True)[0], -1, 1))
        a, state = pol.predict(o, state, episode_start=(t == 0))
        o, _, _, _, info2 = raw.step(a)
        assert np.array_equal(info["qpos"], info2["qpos"]), t
        if te or tr:
            break
    return t, state


def test_adaptive_feedforward_single_vector_and_policy_agree():
    """``feedforward`` {adaptive}: the frequency estimate is per row inside the controller (BaselinePrior.make_controller
    wraps the baseline), so the single wrapper, the vector wrapper's rows (each its own window, a partial reset
    starting only its row) and the Policy act alike, bit for bit; the checked kwargs record the options completed."""
    from agents.wrappers.vector import VectorBaselinePrior
    ff = {"adaptive": {"window_s": 0.5}}
    # no gate: the gated prior lets go of the pendulum on these starts, and its gate then hides the feedforward
    # (the gated form step by step: tests/test_disturbance_ff.py)
    prior = {"controller": "dip-sfc", "scale": 0.5, "feedforward": ff}
    spec = [{"agents.wrappers.BaselinePrior": prior}]
    assert baseline_prior(spec)["feedforward"] == {"adaptive": {"window_s": 0.5, "min_amplitude_deg": 3.0,
                                                                "min_hz": 0.05, "max_hz": 4.5}}
    # 50 Hz (the window 25 steps; the Policy's own env must have the rate: the estimate reads dt), 150 steps, from
    # upright at rest (dip-sfc's saturated first kick at 50 Hz loses link 2 from most random starts)
    kw = dict(KW, control_hz=50.0, episode_s=3.0)
    start = {"qpos": [np.pi / 2, 0.0], "qvel": [0.0, 0.0]}
    pol = policy(spec, zero=True, kw=kw)      # the network 0: the pendulum held by the prior
    env = apply_wrappers(gym.make(PENDULUM_ID, **kw), spec)
    raw = make_env(PENDULUM_ID, kw)
    t, state = _policy_follows_wrapper(env, raw, pol, 150, seed=23, options=start)
    assert t == 149 and state.controller.ff_active.all() and env.get_wrapper_attr("controller").ff_active.all()
    assert state.controller.frequency_hz[0] == pytest.approx(0.5, rel=0.02)
    kws = [kw, dict(kw, disturbance={"frequency_hz": 0.25})]
    batch = rollout_vector(make_vector_env(PENDULUM_ID, kws), pol, [41, 42], options=start)
    fixed = policy([{"agents.wrappers.BaselinePrior": dict(prior, feedforward=None)}], zero=True, kw=kw)
    for k, seed, got in zip(kws, [41, 42], batch):
        want, _ = rollout(make_env(PENDULUM_ID, k), pol, seed, options=start)
        assert np.array_equal(got["torque"], want["torque"])
        none, _ = rollout(make_env(PENDULUM_ID, k), fixed, seed, options=start)    # the feedforward acts: not the prior without it
        assert np.array_equal(none["torque"][:24], want["torque"][:24]) and np.abs(none["torque"] - want["torque"]).max() > 0.01
    # the vector wrapper against single wrappers, the same residual actions, row 1 reset alone at step 40
    vec = VectorBaselinePrior(make_vector_env(PENDULUM_ID, kws), **prior)
    singles = [BaselinePrior(make_env(PENDULUM_ID, k), **prior) for k in kws]
    ov, _ = vec.reset(seed=[5, 6], options=start)
    os_ = [s.reset(seed=sd, options=start)[0] for s, sd in zip(singles, (5, 6))]
    rng = np.random.default_rng(5)
    for t in range(70):
        if t == 40:
            ov, _ = vec.reset(seed=[None, 9], options={"reset_mask": np.array([False, True]), **start})
            os_[1] = singles[1].reset(seed=9, options=start)[0]
        assert np.array_equal(ov, np.stack(os_)), t
        a = rng.uniform(-0.05, 0.05, (2, 1)).astype(np.float32)
        ov, *_ = vec.step(a)
        os_ = [s.step(a[i])[0] for i, s in enumerate(singles)]
        if t == 50:   # row 1 restarted its window at 40 (no feedforward for 25 steps), row 0 kept its own
            assert vec.controller.ff_active.tolist() == [True, False]
    assert vec.controller.ff_active.all()
    np.testing.assert_array_equal(vec.controller.omega_hat, [s.controller.omega_hat[0] for s in singles])
