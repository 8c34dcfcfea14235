"""agents.wrappers.ObsActionHistory: the observation with the previous observations and the last actions.

The single wrapper's layout and reset rule, its kwargs refused by name, its batched form (row by row the single
wrapper's observations for the same actions, episode ends and partial resets included), and the deployment: a
:class:`agents.policy.Policy` carries the history per row through ``predict``'s ``state`` so that the one
episode loop (:mod:`envs.episode`) runs it unchanged and gives the actions of the model fed by the training
stack.  Nothing here is timed.
"""
from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

import envs  # noqa: F401  (registers the ids)
from agents.policy import Policy
from agents.wrappers import (HistoryError, ObsActionHistory, action_transforms, apply_wrappers, obs_transforms,
                             raw_obs_dim, split_history)
from agents.wrappers.vector import VectorObsActionHistory, apply_vector_wrappers, unbatchable
from envs.episode import make_env, make_vector_env, rollout, rollout_batch, rollout_vector

ROOT = Path(__file__).resolve().parent.parent
ARM = "TwoLinkArmTracking-v0"
RECIPE = ROOT / "agents" / "hyperparams" / "randomized" / "ppo-hist-mix.yml"
H = "agents.wrappers.ObsActionHistory"
FINE = ["agents.wrappers.ArmTrackingError", "agents.wrappers.ArmFineError"]
# short arm episodes (0.2 s = 40 control steps at 200 Hz) with a 10-ms delay, on the analytic engine
KW = {"engine": "analytic", "control_hz": 200.0, "episode_s": 0.2, "action_delay_s": 0.01}


def _recipe():
    return yaml.safe_load(RECIPE.read_text())[ARM]


def test_recipe_is_ppo_mix_with_the_history_after_arm_fine_error():
    """ppo-hist-mix.yml is ppo-mix.yml but for ObsActionHistory right after ArmFineError; it batches."""
    rec = _recipe()
    mix = yaml.safe_load((RECIPE.parent / "ppo-mix.yml").read_text())[ARM]
    assert {k for k in set(rec) | set(mix) if rec.get(k) != mix.get(k)} == {"env_wrapper"}
    i = rec["env_wrapper"].index("agents.wrappers.ArmFineError")
    assert rec["env_wrapper"][i + 1] == {H: {"obs_steps": 2, "action_steps": 6}}
    assert rec["env_wrapper"][:i + 1] + rec["env_wrapper"][i + 2:] == mix["env_wrapper"]
    assert unbatchable(rec["env_wrapper"]) is None
    env = apply_wrappers(gym.make(ARM, engine="analytic", control_hz=200.0), rec["env_wrapper"])
    assert env.observation_space.shape == (20 * 3 + 2 * 6,)   # (1 + obs_steps)·20 + action_steps·2
    env.close()


@pytest.mark.parametrize("kw,match", [
    ({"obs_step": 2}, r"unknown kwarg\(s\) \['obs_step'\]"),
    ({"obs_steps": -1}, "obs_steps must be >= 0"),
    ({"action_steps": 2.5}, "action_steps must be a whole number"),
    ({"action_steps": "3"}, "action_steps must be a whole number"),
    ({"obs_steps": True}, "obs_steps must be a whole number"),
    ({"obs_steps": 0, "action_steps": 0}, "adds nothing"),
    # the long memory's
    ({"long_steps": -1}, "long_steps must be >= 0"),
    ({"long_steps": 2, "long_stride": 0}, "long_stride must be >= 1"),
    ({"long_stride": 5}, "long_stride 5 without long_steps does nothing"),
    ({"obs_steps": 3, "long_steps": 2, "long_stride": 3}, r"would repeat a dense one; take long_stride > 3"),
    ({"long_steps": 1.5, "long_stride": 5}, "long_steps must be a whole number"),
])
def test_bad_kwargs_refused_by_name(kw, match):
    env = gym.make(ARM, engine="analytic")
    with pytest.raises(HistoryError, match=match):
        ObsActionHistory(env, **kw)
    with pytest.raises(HistoryError, match=match):
        split_history([{H: kw}])
    env.close()


def test_spec_refusals():
    """Two histories, obs_transforms over a history, a recurrent training recipe with one: each refused."""
    from train.config import resolve
    with pytest.raises(HistoryError, match="one ObsActionHistory, this one has 2"):
        split_history([H, H])
    with pytest.raises(HistoryError, match="split_history"):
        obs_transforms(FINE + [H])
    with pytest.raises(ValueError, match="ppo-lstm with agents.wrappers.ObsActionHistory is not supported"):
        resolve("ppo-lstm", {"n_timesteps": 10, "env_wrapper": [H]}, 2)
    assert split_history(FINE) == ([{n: {}} for n in FINE], None, [])
    assert raw_obs_dim([H], 12 * 3 + 2 * 6, act_dim=2) == 12
    assert raw_obs_dim(FINE + [H], 72, act_dim=2) == 12
    long = {H: {"obs_steps": 1, "action_steps": 2, "long_steps": 3, "long_stride": 4}}
    assert raw_obs_dim([long], 12 * (1 + 1 + 3) + 2 * 2, act_dim=2) == 12
    with pytest.raises(HistoryError, match=r"no ObsActionHistory\(obs_steps=1, action_steps=2, long_steps=3, "):
        raw_obs_dim([long], 12 * 3 + 2 * 2, act_dim=2)
    # the recorded kwargs: a long memory's two only when it has one (a plain history recorded as before)
    assert split_history([long])[1] == long[H]
    assert split_history([{H: {"obs_steps": 2, "long_stride": 1}}])[1] == {"obs_steps": 2, "action_steps": 6}


def test_layout_and_reset():
    """x_t = [o_t, o_{t-1}, o_{t-2}, a_{t-1} … a_{t-3}] over the inner stack's observations o (same seed, same
    actions), the first observation repeated and zero actions before the episode; actions clipped to [-1, 1]."""
    spec = FINE + [{H: {"obs_steps": 2, "action_steps": 3}}]
    inner = apply_wrappers(gym.make(ARM, **KW), FINE)
    outer = apply_wrappers(gym.make(ARM, **KW), spec)
    o, _ = inner.reset(seed=3)
    x, _ = outer.reset(seed=3)
    assert x.shape == (3 * 20 + 3 * 2,) and x.dtype == np.float32
    assert np.array_equal(x, np.concatenate([o, o, o, np.zeros(6, np.float32)]))
    rng = np.random.default_rng(0)
    obs, acts = [o], []
    for t in range(30):
        a = rng.uniform(-1.5, 1.5, 2).astype(np.float32)   # some beyond the bounds: recorded clipped
        o, *_ = inner.step(a)
        x, *_ = outer.step(a)
        obs.insert(0, o)
        acts.insert(0, np.clip(a, -1, 1))
        pad_o = obs + [obs[-1]] * 3
        pad_a = acts + [np.zeros(2, np.float32)] * 3
        assert np.array_equal(x, np.concatenate(pad_o[:3] + pad_a[:3])), t
    inner.close()
    outer.close()


def test_long_memory_layout():
    """With ``long_steps`` L = 3 every ``long_stride`` s = 4 steps beside a dense history of k = 1 and m = 2:
    x_t = [o_t, o_{t-1}, o_{t-4}, o_{t-8}, o_{t-12}, a_{t-1}, a_{t-2}], the first observation standing in
    for every step before the episode; the buffer holds L·s = 12 observations; the pinned entries of the inner
    observation are mapped into all five copies."""
    k, m, L, s = 1, 2, 3, 4
    spec = FINE + [{H: {"obs_steps": k, "action_steps": m, "long_steps": L, "long_stride": s}}]
    inner = apply_wrappers(gym.make(ARM, **KW), FINE)
    outer = apply_wrappers(gym.make(ARM, **KW), spec)
    hist = outer
    while not isinstance(hist, ObsActionHistory):
        hist = hist.env
    assert hist.layout.depth == 12 and hist.layout.obs_index.tolist() == [0, 3, 7, 11]
    from agents.wrappers.history import check_history_kwargs
    assert check_history_kwargs(obs_steps=k, action_steps=m).obs_index is None   # no long memory: no index copied
    assert hist.map_fixed_dims([0, 19]) == tuple(sorted(j * 20 + d for j in range(5) for d in (0, 19)))
    o, _ = inner.reset(seed=4)
    x, _ = outer.reset(seed=4)
    assert x.shape == ((1 + k + L) * 20 + m * 2,) and x.dtype == np.float32
    assert np.array_equal(x, np.concatenate([o] * 5 + [np.zeros(4, np.float32)]))
    rng = np.random.default_rng(2)
    obs, acts = [o], []
    for t in range(39):   # the 40-step episode (0.2 s at 200 Hz): every long entry past the start by the end
        a = rng.uniform(-1.5, 1.5, 2).astype(np.float32)
        o, *_ = inner.step(a)
        x, *_ = outer.step(a)
        obs.insert(0, o)
        acts.insert(0, np.clip(a, -1, 1))
        pad_o = obs + [obs[-1]] * 12          # pad_o[i] = o_{t-i}
        pad_a = acts + [np.zeros(2, np.float32)] * m
        want = [pad_o[0], pad_o[1]] + [pad_o[j * s] for j in range(1, L + 1)] + pad_a[:m]
        assert np.array_equal(x, np.concatenate(want)), t
    assert len(obs) > 12 + 1   # the oldest entry shown, o_{t-12}, was a real observation at the end
    inner.close()
    outer.close()


def _single_and_vector(spec, n, seed, kw):
    singles = [apply_wrappers(gym.make(ARM, **kw), spec) for _ in range(n)]
    common = {k: v for k, v in kw.items() if k != "engine"}
    vec = gym.make_vec(ARM, num_envs=n, vectorization_mode="vector_entry_point", autoreset_mode="disabled",
                       **common)
    return singles, apply_vector_wrappers(vec, spec)


LONG = {H: {"obs_steps": 2, "action_steps": 6, "long_steps": 4, "long_stride": 5}}


@pytest.mark.parametrize("long", [False, True], ids=["recipe", "recipe-long-memory"])
def test_vector_history_is_the_single_wrapper_row_by_row(long):
    """The recipe's stack, batched over 3 rows, and 3 single stacks with the same seeds and actions: the same
    observations bit for bit over 150 steps of 40-step episodes, each row reset alone when it ends
    (``reset_mask``), as the batched training VecEnv resets; the same with a long memory in the recipe's history
    (4 observations every 5 steps: a 20-step buffer, refilled at each row's reset).  Measured: equal to the
    bit (the history copies float32 values; the inner stacks are bit-equal as tests/test_train_vec.py
    measures)."""
    rec = _recipe()
    kw = dict(rec["env_kwargs"], **KW)
    wrapper = [LONG if isinstance(w, dict) and H in w else w for w in rec["env_wrapper"]] if long \
        else rec["env_wrapper"]
    n = 3
    singles, vec = _single_and_vector(wrapper, n, 5, kw)
    cur = vec
    while not isinstance(cur, VectorObsActionHistory):
        cur = cur.env
    assert cur.layout.long_steps == (4 if long else 0)
    xv, _ = vec.reset(seed=5)
    xs = np.stack([s.reset(seed=5 + i)[0] for i, s in enumerate(singles)])
    assert np.array_equal(xv, xs)
    rng = np.random.default_rng(1)
    resets = 0
    for t in range(150):
        a = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        xv, _, tv, trv, _ = vec.step(a)
        outs = [s.step(a[i]) for i, s in enumerate(singles)]
        assert np.array_equal(xv, np.stack([o[0] for o in outs])), t
        done = tv | trv
        assert np.array_equal(done, [o[2] or o[3] for o in outs])
        if done.any():
            resets += int(done.sum())
            xv, _ = vec.reset(options={"reset_mask": done})
            for i in np.flatnonzero(done):
                xs[i] = singles[i].reset()[0]
            for i in np.flatnonzero(~done):
                xs[i] = outs[i][0]
            assert np.array_equal(xv, xs), t
            assert np.array_equal(cur._act_prev[done], np.zeros_like(cur._act_prev[done]))
    assert resets >= n * 3   # every row ended (and restarted fresh) at least three times
    vec.close()


def test_vector_history_needs_the_disabled_autoreset():
    vec = gym.make_vec(ARM, num_envs=2, vectorization_mode="vector_entry_point", autoreset_mode="next_step")
    with pytest.raises(ValueError, match="autoreset_mode='disabled'"):
        VectorObsActionHistory(vec, obs_steps=1, action_steps=1)
    vec.close()


SPECS = {
    # the history between the observation transforms and an action wrapper outside it (it sees scaled actions)
    "fine+history+scale": FINE + [{H: {"obs_steps": 2, "action_steps": 3}}, {"agents.wrappers.ActionScale":
                                                                          {"scale": 0.5}}],
    # the history alone on the raw observation (raw_obs_dim from the model's size)
    "history-only": [{H: {"obs_steps": 1, "action_steps": 2}}],
    # a long memory (3 observations every 4 steps) beside the dense history, then an action wrapper
    "fine+long-memory+scale": FINE + [{H: {"obs_steps": 1, "action_steps": 2, "long_steps": 3, "long_stride": 4}},
                                      {"agents.wrappers.ActionScale": {"scale": 0.5}}],
}


@pytest.fixture(scope="module", params=sorted(SPECS))
def trained(request):
    """(spec, Policy, VecNormalize) of a PPO trained 128 steps on the spec's stack (seeded), its action head
    widened so that its actions span the range (and its inputs, the history among them, move them)."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize
    spec = SPECS[request.param]
    venv = VecNormalize(DummyVecEnv([lambda: apply_wrappers(gym.make(ARM, **KW), spec)]), gamma=0.98)
    venv.seed(0)
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(128)
    import torch
    with torch.no_grad():   # the fresh action head (orthogonal, gain 0.01) acts within ±0.03: widen it 30x
        model.policy.action_net.weight.mul_(30.0)
    venv.training = False
    rms = venv.obs_rms
    stats = {"mean": rms.mean.copy(), "var": rms.var.copy(), "clip_obs": venv.clip_obs, "epsilon": venv.epsilon}
    pol = Policy(model, stats, name="hist-test", algo="ppo", seed=0, env_id=ARM, env_kwargs={"control_hz": 200.0},
                 wrapper=spec)
    return spec, pol, venv


def _training_stack_actions(spec, model, venv, seed):
    """The actions sent to the env in one episode of ``model`` on the training stack (the wrapper's
    observations, normalized by the frozen statistics; the agent's action through the spec's action
    wrappers), each predicted in a batch of PAD_ROWS rows as the episode loop pads."""
    from envs.episode import PAD_ROWS
    env = apply_wrappers(gym.make(ARM, **KW), spec)
    x, _ = env.reset(seed=seed)
    out, done = [], False
    while not done:
        a, _ = model.predict(np.repeat(venv.normalize_obs(x[None]), PAD_ROWS, 0).astype(np.float32),
                             deterministic=True)
        a = np.clip(a[0], -1, 1)
        sent = a
        for transform in action_transforms(spec):   # no prior here: the observation is not read
            sent = transform(sent, None)
        out.append(sent)
        x, _, term, trunc, _ = env.step(a)
        done = term or trunc
    env.close()
    return np.array(out)


def test_policy_gives_the_training_stack_actions(trained):
    """A Policy on the raw env through the one episode loop (rollout, rollout_batch and rollout_vector) gives
    over whole episodes the actions of the model fed by the training stack, bit for bit (the same float32
    inputs, the same padded batch; measured on the vector env too, whose physics is the single analytic
    env's)."""
    spec, pol, venv = trained
    seeds = [11, 12, 13]
    ref = [_training_stack_actions(spec, pol.model, venv, s) for s in seeds]
    assert ref[0].shape == (40, 2) and np.abs(ref[0]).max() > 0.1   # measured 0.23 and 0.33: not near zero
    tr, _ = rollout(make_env(ARM, KW), pol, seeds[0])
    assert np.array_equal(tr["action"], ref[0])
    batch, _ = rollout_batch([make_env(ARM, KW) for _ in seeds], pol, seeds)
    for t, r in zip(batch, ref):
        assert np.array_equal(t["action"], r)
    vtraces = rollout_vector(make_vector_env(ARM, [KW] * 3), pol, seeds)
    for t, r in zip(vtraces, ref):
        assert np.array_equal(t["action"], r)
    # the history matters: the same observations with a stale history (episode_start false) act otherwise
    obs = np.random.default_rng(0).normal(0, 0.1, (2, pol.obs_dim)).astype(np.float32)
    _, st = pol.predict(obs, episode_start=True)
    a1, st = pol.predict(obs * 0.5, state=st, episode_start=False)
    fresh, _ = pol.predict(obs * 0.5, state=None, episode_start=True)
    mixed, _ = pol.predict(obs * 0.5, state=st, episode_start=np.array([True, False]))
    assert np.array_equal(mixed[0], fresh[0]) and not np.array_equal(mixed[1], fresh[1])


def test_policy_refusals(trained):
    """A wrong history state and normalize() without one refused; a recurrent agent with a history refused."""
    spec, pol, _ = trained
    obs = np.zeros((2, pol.obs_dim), np.float32)
    _, st = pol.predict(obs, episode_start=True)
    with pytest.raises(ValueError, match="history state must be"):
        pol.predict(obs[:1], state=st)
    with pytest.raises(ValueError, match="only predict"):
        pol.normalize(obs)
    from agents.algos import algo_class
    env = apply_wrappers(gym.make(ARM, **KW), spec)
    model = algo_class("ppo-lstm")("MlpLstmPolicy", env, seed=0, device="cpu", n_steps=16, batch_size=16)
    env.close()
    with pytest.raises(ValueError, match="recurrent agent .* with agents.wrappers.ObsActionHistory is not supported"):
        Policy(model, None, name="x", algo="ppo-lstm", seed=0, env_id=ARM, wrapper=spec)


def test_memory_use_reads_an_arm_agents_long_memory(trained):
    """eval.tools.memory_use on the arm (its outcome the episodes' mean RMS error, deg): the long-memory stack's
    agent, whose actions span the range, moves them when its memory is withheld (measured |Δa| 0.054 against |a|
    0.103 on one 40-step episode, RMS error 20.5°: an untrained agent); the stacks without a long memory are refused
    by name."""
    from eval.tools import memory_use as mu
    spec, pol, _ = trained
    if pol.history_layout.long_steps == 0:
        with pytest.raises(mu.MemoryUseError, match="has no long memory"):
            mu.condition_use(pol, KW, 1)
        return
    r = mu.condition_use(pol, KW, 1)
    assert 0.0 < r["outcome"] < 360.0 and r["action"] > 0.05
    assert r["delta"] > 0.02 and r["ratio"] == pytest.approx(r["delta"] / r["action"])
