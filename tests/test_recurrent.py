"""Recurrent agents (``ppo-lstm``: sb3-contrib's RecurrentPPO with an LSTM policy) through the testbed.

Training on the batched vector env with a resume, export and load through :class:`agents.Policy`; the LSTM
state handed through the one episode loop (:mod:`envs.episode`): fresh at every episode and per batch row, so
that a batched evaluation gives the episodes of a one-at-a-time evaluation.  Nothing here is timed.
"""
from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

import agents
import agents.wrappers
import envs  # noqa: F401  (registers the ids)
from agents.algos import RECURRENT, algo_class
from agents.policy import Policy
from envs.episode import make_env, make_vector_env, rollout, rollout_batch, rollout_vector

ROOT = Path(__file__).resolve().parent.parent
PEN = "DoublePendulumBalance-v0"
RECIPE = ROOT / "agents" / "hyperparams" / "randomized" / "ppo-res-lstm.yml"
# a short run of the recipe: 2 envs x 64 steps a rollout, one epoch; the periodic evaluation one 2-s episode
FAST = ["--eval-freq", "256", "--save-freq", "256", "--eval-episodes", "1", "--no-progress-bar",
        "--env-kwargs", "episode_s:2.0", "--hyperparams", "n_envs:2", "n_steps:64", "batch_size:64", "n_epochs:1"]
EPISODE_KW = {"episode_s": 1.0, "start": "random"}   # 50 control steps at the recipe's 50 Hz
SEEDS = [1000, 1001, 1002]


def _recipe():
    return yaml.safe_load(RECIPE.read_text())[PEN]


@pytest.fixture(scope="module")
def lstm_policy():
    """An untrained ppo-lstm Policy with the recipe's network and wrappers (seeded: the same weights each
    run); its actions are the prior's plus the untrained residual's, which is all the state plumbing needs."""
    from train.config import parse_policy_kwargs
    rec = _recipe()
    env = agents.wrappers.apply_wrappers(gym.make(PEN, control_hz=50.0), rec["env_wrapper"], evaluation=True)
    model = algo_class("ppo-lstm")(rec["policy"], env, seed=0, device="cpu", n_steps=16, batch_size=16,
                                   policy_kwargs=parse_policy_kwargs(rec["policy_kwargs"]))
    env.close()
    return Policy(model, None, name="lstm-test", algo="ppo-lstm", seed=0, env_id=PEN,
                  env_kwargs={"control_hz": 50.0}, wrapper=rec["env_wrapper"])


def test_recipe_is_ppo_res_with_an_lstm_policy():
    """ppo-res-lstm.yml is ppo-res.yml's pendulum section but for the policy, its kwargs, the batch size and the epochs;
    its policy kwargs are constructor arguments of sb3-contrib's recurrent policy."""
    import inspect
    from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy
    from train.config import parse_policy_kwargs
    rec = _recipe()
    res = yaml.safe_load((RECIPE.parent / "ppo-res.yml").read_text())[PEN]
    changed = {k for k in set(rec) | set(res) if rec.get(k) != res.get(k)}
    assert changed == {"policy", "policy_kwargs", "batch_size", "n_epochs"}
    assert (rec["policy"], rec["n_envs"], rec["n_steps"], rec["batch_size"]) == ("MlpLstmPolicy", 8, 512, 512)
    kw = parse_policy_kwargs(rec["policy_kwargs"])
    assert set(kw) <= set(inspect.signature(RecurrentActorCriticPolicy.__init__).parameters)
    assert kw["lstm_hidden_size"] == 64 and kw["enable_critic_lstm"] and not kw["shared_lstm"]
    assert "ppo-lstm" in RECURRENT


def test_ppo_lstm_trains_batched_resumes_exports_and_loads(tmp_path):
    """python -m train --algo ppo-lstm on the batched env: 256 steps with a checkpoint and an evaluation (the
    recurrent policy in the periodic evaluation) at 256, resumed to 512 from its checkpoint without one (a
    1,000-step episode of the LSTM and its prior, most of the test's cost, and nothing asserted reads it);
    the run loads through agents.load_run (and after python -m train.export through agents.load) as a
    recurrent Policy whose state has the recipe's LSTM shape."""
    from train.__main__ import main
    from train.export import main as export_main
    out = tmp_path / "run"
    base = ["--algo", "ppo-lstm", "--env", PEN, "--seed", "3", "--out", str(out), "--conf-file", str(RECIPE),
            "--vec", "batched", *FAST]
    assert main([*base, "--timesteps", "256"]) == 0
    cfg = yaml.safe_load((out / "config.yml").read_text())
    assert (cfg["algo"], cfg["vec_env"], cfg["policy"]) == ("ppo-lstm", "batched", "MlpLstmPolicy")
    assert (out / "checkpoints" / "rl_model_256_steps.zip").is_file() and (out / "evaluations.npz").is_file()
    assert main([*base, "--timesteps", "512", "--resume", "--eval-freq", "1000000"]) == 0
    info = json.loads((out / "run.json").read_text())
    assert info["num_timesteps"] == 512 and [s["env_steps"] for s in info["sessions"]] == [256, 256]
    pol = agents.load_run(out)
    assert pol.recurrent and type(pol.model) is algo_class("ppo-lstm") and pol.model.num_timesteps == 512
    obs = np.zeros((3, pol.obs_dim), dtype=np.float32)
    act, state = pol.predict(obs, episode_start=np.ones(3, bool))
    assert act.shape == (3, 1) and np.all(np.abs(act) <= 1.0)
    assert [s.shape for s in state] == [(1, 3, 64), (1, 3, 64)]
    manifest = tmp_path / "user" / "manifest.json"
    assert export_main([str(out), "--name", "lstm-dip-s3", "--manifest", str(manifest), "--no-score"]) == 0
    loaded = agents.load("lstm-dip-s3", manifest=manifest)
    assert loaded.recurrent and np.array_equal(loaded.predict(obs, episode_start=True)[0], act)


def test_ppo_lstm_trains_on_single_envs(tmp_path):
    """--vec single (a DummyVecEnv of the recipe's single-env wrappers): one rollout of 2 x 64 steps, loaded."""
    from train.__main__ import main
    out = tmp_path / "single"
    assert main(["--algo", "ppo-lstm", "--env", PEN, "--seed", "4", "--out", str(out), "--conf-file", str(RECIPE),
                 "--vec", "single", "--timesteps", "128", *FAST]) == 0
    assert yaml.safe_load((out / "config.yml").read_text())["vec_env"] == "single"
    pol = agents.load_run(out)
    assert pol.recurrent and pol.model.num_timesteps == 128


def test_episode_start_resets_the_state_per_row(lstm_policy):
    """A row whose episode_start is true acts as a fresh policy (state None) whatever state it carries; a row
    carrying the state on acts otherwise (the state matters: the assertion could fail both ways)."""
    pol = lstm_policy
    rng = np.random.default_rng(0)
    obs = rng.normal(0.0, 0.3, (6, 2, pol.obs_dim)).astype(np.float32)
    state = None
    for k in range(5):                                   # 5 steps of two episodes: a non-zero state
        _, state = pol.predict(obs[k], state=state, episode_start=np.array([k == 0, k == 0]))
    assert min(np.abs(s).max() for s in state) > 1e-3
    fresh, fresh_state = pol.predict(obs[5], state=None, episode_start=np.array([True, True]))
    mixed, mixed_state = pol.predict(obs[5], state=state, episode_start=np.array([True, False]))
    assert np.array_equal(mixed[0], fresh[0]) and all(np.array_equal(m[:, 0], f[:, 0])
                                                      for m, f in zip(mixed_state, fresh_state))
    assert np.abs(mixed[1] - fresh[1]).max() > 1e-6      # row 1 went on with its own state
    with pytest.raises(ValueError, match=r"each of shape \(1, 3, 64\)"):
        pol.predict(np.zeros((3, pol.obs_dim), np.float32), state=state)
    with pytest.raises(ValueError, match="episode_start must be a bool or one per observation row"):
        pol.predict(obs[0], state=state, episode_start=np.ones(3, bool))


def test_batched_evaluation_equals_one_episode_at_a_time(lstm_policy):
    """Three episodes of the recurrent agent: one at a time (rollout, the policy reused: the state must start
    fresh each episode), in lockstep (rollout_batch) and on one vector env (rollout_vector, analytic engine)
    give the same traces, bit for bit (measured: max |difference| 0.0 in qpos and action, also for 40 30-step
    episodes in one vector env, 64 padded rows against the single episode's 32).  Why exact: every loop pads its batch to
    PAD_ROWS rows, the LSTM's rows do not mix, and the vector env's physics is the single env's bit for bit
    (tests/test_vector_envs.py); a row's state is zeroed by its episode_start at every episode's first step."""
    pol = lstm_policy
    single_kw = dict(pol.env_kwargs, **EPISODE_KW, engine="analytic")
    env = make_env(PEN, single_kw)
    one = [rollout(env, pol, s)[0] for s in SEEDS]
    env.close()
    envs_ = [make_env(PEN, single_kw) for _ in SEEDS]
    lock = rollout_batch(envs_, pol, SEEDS)[0]
    for e in envs_:
        e.close()
    venv = make_vector_env(PEN, [dict(pol.env_kwargs, **EPISODE_KW)] * len(SEEDS))
    vec = rollout_vector(venv, pol, SEEDS)
    venv.close()
    assert all(len(t["action"]) > 10 for t in one)
    for a, b, c in zip(one, lock, vec):
        assert np.array_equal(a["action"], b["action"]) and np.array_equal(a["qpos"], b["qpos"])
        assert np.array_equal(a["action"], c["action"]) and np.array_equal(a["qpos"], c["qpos"])
    # the episodes differ (distinct seeds) and the state shaped them: a policy without memory acts otherwise
    assert np.abs(one[0]["action"][:10] - one[1]["action"][:10]).max() > 1e-6

    class Memoryless:
        name, kind, batched = "memoryless", "agent", True

        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            return pol.predict(obs, state=None, episode_start=True)[0], None
    env = make_env(PEN, single_kw)
    forgetful = rollout(env, Memoryless(), SEEDS[0])[0]
    env.close()
    n = min(len(forgetful["action"]), len(one[0]["action"]))
    assert np.array_equal(forgetful["action"][0], one[0]["action"][0])      # the first step: both fresh
    assert np.abs(forgetful["action"][:n] - one[0]["action"][:n]).max() > 1e-6
