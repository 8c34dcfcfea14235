"""Agents loaded to act (:func:`agents.inference.load_model`, the default of :func:`agents.load`) against the whole
stable-baselines3 load (``full=True``, SB3's ``cls.load``): the same weights, the same actions bit for bit over a
batch and over an episode, the same global random state, no torch optimizer and no ``torch._dynamo`` import.

One committed agent each of PPO, SAC and TD3, and a ppo-lstm model trained here for a few steps (its weights
moved off their initial values, its (h, c) state carried).  Nothing here is timed.
"""
from __future__ import annotations

import random
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch
import yaml

import agents
import agents.wrappers
import envs  # noqa: F401  (registers the ids)
from agents.algos import algo_class
from agents.inference import InferenceOnlyError, load_model
from agents.policy import build_policy
from agents.score import EVAL_SEEDS
from envs.episode import make_env, rollout

ROOT = Path(__file__).resolve().parent.parent
PEN = "DoublePendulumBalance-v0"
#: one committed agent per algorithm (SAC with a learned entropy coefficient: a saved torch variable besides
#: the policy; the arm PPO with two observation wrappers)
COMMITTED = {"ppo": "ppo-tuned-arm-s0", "sac": "sac-arm-s0", "td3": "td3-dip-s0"}
EPISODE_S = 2.0   # s: 400 control steps of the arm PPO (200 Hz), 200 of the SAC (100 Hz), 100 of the TD3 (50 Hz)


def _global_rng_after(load):
    """Seed the global generators, run ``load()``, return (its result, torch's, numpy's and random's states)."""
    torch.manual_seed(7)
    np.random.seed(7)
    random.seed(7)
    out = load()
    return out, (torch.get_rng_state(), np.random.get_state()[1].copy(), random.getstate())


def _assert_same_model(fast, full):
    """The same class, counters, spaces, and every tensor of the policy's state dict equal (names, dtypes, values)."""
    assert type(fast) is type(full) and fast.num_timesteps == full.num_timesteps and fast.seed == full.seed
    assert fast.observation_space == full.observation_space and fast.action_space == full.action_space
    sa, sb = fast.policy.state_dict(), full.policy.state_dict()
    assert list(sa) == list(sb) and len(sa) >= 6
    for k in sa:
        assert sa[k].dtype == sb[k].dtype and torch.equal(sa[k], sb[k]), k


def _assert_no_optimizer(model, tmp_path):
    """Every optimizer of the inference-only model is the inert stand-in: training's and saving's first use of it
    raises InferenceOnlyError, and save writes nothing."""
    parts = [model.policy] + [getattr(model.policy, p, None) for p in ("actor", "critic")]   # SAC, TD3: two
    opts = [p.optimizer for p in parts if p is not None and "optimizer" in vars(p)]
    opts += [model.ent_coef_optimizer] if getattr(model, "ent_coef_optimizer", None) is not None else []
    assert opts and not any(isinstance(o, torch.optim.Optimizer) for o in opts)
    for o in opts:
        with pytest.raises(InferenceOnlyError, match="loaded for inference only.*full=True"):
            o.param_groups
    with pytest.raises(InferenceOnlyError):
        model.save(tmp_path / "again.zip")
    assert not (tmp_path / "again.zip").exists()


@pytest.mark.parametrize("algo", sorted(COMMITTED))
def test_committed_agent_loads_to_act_as_the_full_load(algo, tmp_path):
    """The committed agent through agents.load (built to act) and agents.load(full=True): equal weights and
    entropy coefficient, equal global random state after the load, bit-identical actions for 257 observations
    (3·N(0, 1) in every raw coordinate) and over one 2-s episode on the analytic engine (action and qpos equal
    at every step; the actions vary, so the comparison is not of constants)."""
    name = COMMITTED[algo]
    fast, rng_fast = _global_rng_after(lambda: agents.load(name))
    full, rng_full = _global_rng_after(lambda: agents.load(name, full=True))
    assert fast.algo == algo and type(fast.model) is algo_class(algo)
    _assert_same_model(fast.model, full.model)
    assert torch.equal(rng_fast[0], rng_full[0]) and np.array_equal(rng_fast[1], rng_full[1])
    assert rng_fast[2] == rng_full[2]
    if algo == "sac":   # learned: a saved variable and a third optimizer
        assert torch.equal(fast.model.log_ent_coef, full.model.log_ent_coef)
        assert isinstance(full.model.ent_coef_optimizer, torch.optim.Adam)
        assert not isinstance(fast.model.ent_coef_optimizer, torch.optim.Optimizer)
    _assert_no_optimizer(fast.model, tmp_path)
    whole = full.model.policy.optimizer if algo == "ppo" else full.model.policy.actor.optimizer
    assert isinstance(whole, torch.optim.Optimizer)

    x = (3.0 * np.random.default_rng(1).standard_normal((257, fast.obs_dim))).astype(np.float32)
    a, _ = fast.predict(x)
    b, _ = full.predict(x)
    assert a.shape == (257, fast.act_dim) and np.array_equal(a, b)
    assert a.std(axis=0).min() > 1e-3     # distinct observations, distinct actions
    net = fast.normalize(x)
    assert np.array_equal(fast.model.predict(net, deterministic=True)[0],
                          full.model.predict(net, deterministic=True)[0])

    kw = dict(fast.env_kwargs, engine="analytic", episode_s=EPISODE_S)
    traces = []
    for pol in (fast, full):
        env = make_env(pol.env_id, kw)
        traces.append(rollout(env, pol, EVAL_SEEDS[0])[0])
        env.close()
    ta, tb = traces
    assert len(ta["action"]) >= 20 and np.abs(np.diff(ta["action"], axis=0)).max() > 1e-4
    assert np.array_equal(ta["action"], tb["action"]) and np.array_equal(ta["qpos"], tb["qpos"])


def test_trained_ppo_lstm_loads_to_act_as_the_full_load(tmp_path):
    """A ppo-lstm model (the pendulum's ppo-res-lstm recipe, its network and wrappers) trained for two rollouts of
    16 steps here, saved and loaded both ways: the fast load's weights are the trained ones (which moved off a fresh
    model's), and 20 steps of 5 rows carrying (h, c), then one 2-s episode, give bit-identical actions and states."""
    from train.config import parse_policy_kwargs
    rec = yaml.safe_load((ROOT / "agents" / "hyperparams" / "randomized" / "ppo-res-lstm.yml").read_text())[PEN]
    env = agents.wrappers.apply_wrappers(gym.make(PEN, control_hz=50.0), rec["env_wrapper"], evaluation=True)
    cls = algo_class("ppo-lstm")
    kw = dict(seed=0, device="cpu", n_steps=16, batch_size=16, n_epochs=1,
              policy_kwargs=parse_policy_kwargs(rec["policy_kwargs"]))
    fresh = cls(rec["policy"], env, **kw).policy.state_dict()
    model = cls(rec["policy"], env, **kw).learn(32)
    env.close()
    path = tmp_path / "lstm.zip"
    model.save(path)
    trained = model.policy.state_dict()
    moved = [k for k in trained if not torch.equal(trained[k], fresh[k])]
    assert len(moved) >= 10, moved      # the optimizer stepped: the weights the load must restore are not the init

    common = dict(name="lstm-test", algo="ppo-lstm", seed=0, env_id=PEN, env_kwargs={"control_hz": 50.0},
                  train_env_kwargs={}, wrapper=rec["env_wrapper"])
    fast = build_policy(path, None, **common)
    full = build_policy(path, None, **common, full=True)
    assert fast.recurrent and full.recurrent
    _assert_same_model(fast.model, full.model)
    assert all(torch.equal(fast.model.policy.state_dict()[k], trained[k]) for k in trained)
    _assert_no_optimizer(fast.model, tmp_path)

    rng = np.random.default_rng(2)
    obs = rng.normal(0.0, 0.3, (20, 5, fast.obs_dim)).astype(np.float32)
    sa = sb = None
    for k in range(20):
        start = np.array([k == 0, k == 0, k == 0, k % 7 == 0, k == 0])
        a, sa = fast.predict(obs[k], state=sa, episode_start=start)
        b, sb = full.predict(obs[k], state=sb, episode_start=start)
        assert np.array_equal(a, b) and all(np.array_equal(x, y) for x, y in zip(sa, sb)), k
    assert min(np.abs(s).max() for s in sa) > 1e-3      # a state that is not zeros was carried

    ekw = {"control_hz": 50.0, "engine": "analytic", "episode_s": EPISODE_S, "start": "random"}
    traces = []
    for pol in (fast, full):
        e = make_env(PEN, ekw)
        traces.append(rollout(e, pol, 1000)[0])
        e.close()
    assert len(traces[0]["action"]) >= 20
    assert np.array_equal(traces[0]["action"], traces[1]["action"]) and np.array_equal(traces[0]["qpos"],
                                                                                         traces[1]["qpos"])


def test_other_algorithms_keep_the_full_load(tmp_path):
    """An algorithm outside the four (here sb3-contrib's TQC) is loaded by its class's own load: its optimizers
    are torch's."""
    env = gym.make("Pendulum-v1")
    model = algo_class("tqc")("MlpPolicy", env, seed=0, device="cpu", learning_starts=10, buffer_size=100,
                              policy_kwargs={"net_arch": [8], "n_critics": 1, "n_quantiles": 5})
    env.close()
    model.save(tmp_path / "tqc.zip")
    loaded = load_model(tmp_path / "tqc.zip", "tqc")
    assert isinstance(loaded.actor.optimizer, torch.optim.Optimizer)


_PROBE = """
import sys
import numpy as np
import agents
for name in sys.argv[1:]:
    pol = agents.load(name)
    pol.predict(np.zeros(pol.obs_dim, np.float32))
print("after the loads:", "torch._dynamo" in sys.modules)
agents.load(sys.argv[1], full=True)
print("after a full load:", "torch._dynamo" in sys.modules)
"""


def test_loading_agents_does_not_import_torch_dynamo():
    """In a fresh process, loading and running the committed PPO, SAC and TD3 agents leaves torch._dynamo
    unimported; the full load then imports it (the check can fail: it sees the import when there is one)."""
    out = subprocess.run([sys.executable, "-c", _PROBE, *COMMITTED.values()], cwd=ROOT, capture_output=True,
                         text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split("\n")[-3:-1] == ["after the loads: False", "after a full load: True"], out.stdout
