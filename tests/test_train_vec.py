"""Training on the batched env: train.vec_env.BatchedVecEnv and the wrappers' batched forms (agents.wrappers.vector).

The reference is what ``python -m train --vec single`` runs: SB3's ``DummyVecEnv`` over ``Monitor``-wrapped single
envs (``make_vec_env``) on the same engine (analytic), with the single-env wrappers.  The batched stack must give
the same observations, rewards, dones, terminal observations, time-limit flags and episode statistics for the
same seeds and actions; measured: bit for bit on every shipped recipe below (the bounds allow float32 round-off,
1e-5 on values of order 1-100, since the batched formulas are array code: numpy's SIMD exp/cos may round a
last bit differently from the scalar ones).

The recipes' stacks are compared one per *shape* (:func:`stack_shape`): recipes whose stacks differ only in
numbers (reward weights, ranges, ramp lengths, history lengths) run the same batched and single code, so the
first of each shape in file order stands for the others (27 of the 36 distinct stacks at this writing);
:func:`test_sampled_stacks_cover_every_shipped_stack` reads the recipe files again and asserts that every
shape is compared.
"""
from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv

import envs  # noqa: F401
from agents.wrappers import apply_wrappers
from agents.wrappers.vector import unbatchable
from train.config import load_yaml
from train.vec_env import BatchedVecEnv, VecEnvError, make_batched_vec_env

ROOT = Path(__file__).resolve().parent.parent
PEN, ARM = "DoublePendulumBalance-v0", "TwoLinkArmTracking-v0"
TOL = 1e-5  # float32 observations and rewards of order 1-100: a few ulps


def recipe_sections():
    """(recipe path, env id, env_wrapper spec, env kwargs) of every task section of every shipped recipe file
    (train.config.load_yaml: parsed once per content)."""
    for path in sorted((ROOT / "agents" / "hyperparams").rglob("*.yml")):
        doc = load_yaml(path)
        for env_id in (PEN, ARM):
            if env_id in doc:
                kw = dict(doc[env_id].get("env_kwargs") or (doc.get("env_kwargs") or {}).get(env_id) or {})
                yield path, env_id, doc[env_id].get("env_wrapper"), kw


def shipped_stacks():
    """(recipe file, env id, env_wrapper spec, env kwargs) of every shipped recipe, one per distinct stack."""
    out, seen = [], set()
    for path, env_id, spec, kw in recipe_sections():
        key = (env_id, json.dumps(spec, sort_keys=True), json.dumps(kw, sort_keys=True))
        if key not in seen:
            seen.add(key)
            out.append((str(path.relative_to(ROOT)), env_id, spec, kw))
    return out


def _blank(x):
    """``x`` with every number (not a bool) replaced by ``"#"``: its structure, names and other values kept."""
    if isinstance(x, dict):
        return {k: _blank(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_blank(v) for v in x]
    return "#" if isinstance(x, (int, float)) and not isinstance(x, bool) else x


def stack_shape(env_id, spec, kw) -> tuple:
    """What decides the code a stack runs: the env; its wrappers in order with their option names and
    non-numeric values (a prior's controller, ``blend``, ``terminate_deg: null``, ``phase: random``); the env
    kwargs' names and non-numeric values, with the randomization's factors and their keys; and the control rate
    (the step of every kernel and of a prior's model).  Other numbers (weights, ranges, ramp and history
    lengths) are blanked: they change values, not the code path."""
    kw = dict(kw)
    rate = kw.pop("control_hz", None)
    return (env_id, json.dumps(_blank(spec), sort_keys=True), json.dumps(_blank(kw), sort_keys=True), rate)


def sample_by_shape(stacks):
    """The first stack of each :func:`stack_shape`, in the order given."""
    out, seen = [], set()
    for s in stacks:
        key = stack_shape(*s[1:])
        if key not in seen:
            seen.add(key)
            out.append(s)
    return out


STACKS = shipped_stacks()
BATCHABLE = [s for s in STACKS if unbatchable(s[2]) is None]
SAMPLED = sample_by_shape(BATCHABLE)


def dummy(env_id, kw, spec, n, seed):
    def factory(**k):
        return apply_wrappers(gym.make(env_id, engine="analytic", **k), spec)
    return make_vec_env(factory, n_envs=n, seed=seed, env_kwargs=kw, vec_env_cls=DummyVecEnv)


def compare(env_id, kw, spec, n=3, steps=250, seed=48, scale=1.0):
    """Step both VecEnvs with the same random actions; return (episodes ended, truncations)."""
    d = dummy(env_id, kw, spec, n, seed)
    b = make_batched_vec_env(env_id, kw, spec, n, seed)
    o1, o2 = d.reset(), b.reset()
    assert o1.shape == o2.shape and o1.dtype == o2.dtype and np.abs(o1 - o2).max() <= TOL
    rng = np.random.default_rng(seed)
    ended = truncs = 0
    for t in range(steps):
        a = (scale * rng.uniform(-1, 1, (n,) + d.action_space.shape)).astype(np.float32)
        d.step_async(a)
        b.step_async(a)
        (o1, r1, d1, i1), (o2, r2, d2, i2) = d.step_wait(), b.step_wait()
        assert r1.dtype == r2.dtype == np.float32 and d2.dtype == bool
        assert np.array_equal(d1, d2), f"step {t}: dones {d1} vs {d2}"
        assert np.abs(o1 - o2).max() <= TOL, f"step {t}: obs differ by {np.abs(o1 - o2).max()}"
        assert np.abs(r1 - r2).max() <= TOL * max(1.0, np.abs(r1).max()), f"step {t}: rewards {r1} vs {r2}"
        for i in np.flatnonzero(d1):
            ended += 1
            truncs += i1[i]["TimeLimit.truncated"]
            assert np.abs(i1[i]["terminal_observation"] - i2[i]["terminal_observation"]).max() <= TOL
            assert i1[i]["TimeLimit.truncated"] == i2[i]["TimeLimit.truncated"]
            e1, e2 = i1[i]["episode"], i2[i]["episode"]
            assert e1["l"] == e2["l"] and abs(e1["r"] - e2["r"]) <= TOL * max(1.0, abs(e1["r"]))
    d.close()
    b.close()
    return ended, truncs


def test_every_tuned_pure_and_randomized_stack_batches():
    """The brief's set: every wrapper of the tuned, pure and randomized recipes has a batched form."""
    for path, env_id, spec, _ in STACKS:
        if "/residual/" not in path:
            assert unbatchable(spec) is None, (path, env_id)
    assert any(unbatchable(s[2]) for s in STACKS)  # ppo-mix's ArmPayloadMix: the fallback exists for a reason


def test_sampled_stacks_cover_every_shipped_stack():
    """Every batchable stack of every shipped recipe (the files read again here) has its shape among the
    compared stacks, once each; the shape keeps what selects code (a class, an option's name, a controller's
    name, the rate) and drops what does not (a number)."""
    sampled = {stack_shape(*s[1:]) for s in SAMPLED}
    assert len(sampled) == len(SAMPLED)
    n = 0
    for path, env_id, spec, kw in recipe_sections():
        if unbatchable(spec) is None:
            n += 1
            assert stack_shape(env_id, spec, kw) in sampled, (path, env_id)
    assert n >= len(BATCHABLE) > len(SAMPLED)
    # what the shape tells apart and what it does not
    sfc = [{"agents.wrappers.PendulumStateFeedback": {"scale": 1.0, "gate": 3.0, "blend": True}}]
    kw = {"control_hz": 50.0}
    assert stack_shape(PEN, sfc, kw) == stack_shape(
        PEN, [{"agents.wrappers.PendulumStateFeedback": {"scale": 0.5, "gate": 4.3, "blend": True}}], kw)
    for other in ([{"agents.wrappers.PendulumStateFeedback": {"scale": 1.0, "gate": 3.0, "blend": False}}],
                  [{"agents.wrappers.PendulumStateFeedback": {"scale": 1.0, "blend": True}}],
                  [{"agents.wrappers.BaselinePrior": {"controller": "dip-sfc", "scale": 1.0}}]):
        assert stack_shape(PEN, other, kw) != stack_shape(PEN, sfc, kw)
    assert stack_shape(PEN, sfc, {"control_hz": 200.0}) != stack_shape(PEN, sfc, kw)
    assert stack_shape(PEN, sfc, dict(kw, stop_penalty=3.0)) != stack_shape(PEN, sfc, kw)
    names = {(e, p) for p, e, _, _ in SAMPLED}   # the adaptive prior at both its rates
    assert {(PEN, "agents/hyperparams/randomized/ppo-res-adaptive-1f-50hz.yml"),
            (PEN, "agents/hyperparams/randomized/ppo-res-adaptive-1f.yml")} <= names


@pytest.mark.parametrize("path,env_id,spec,kw", SAMPLED, ids=[f"{p}:{e[:3]}" for p, e, _, _ in SAMPLED])
def test_batched_stack_equals_dummy_vec_env(path, env_id, spec, kw):
    """Same seeds, same actions: the batched stack is DummyVecEnv over the single wrappers, episode ends
    included: 3 envs for three episodes of 0.15 s and 5 steps more (8 steps an episode at 50 Hz, 30 at 200 Hz),
    so that each env ends at least 3 episodes and each reset draws its randomization again."""
    kw = dict(kw, episode_s=0.15)  # short episodes: time-limit ends within the test
    probe = gym.make(env_id, engine="analytic", **kw)
    steps = 3 * probe.unwrapped.max_steps + 5
    probe.close()
    ended, truncs = compare(env_id, kw, spec, steps=steps)
    assert ended >= 9 and truncs >= 1, (ended, truncs)


def test_training_only_terminations_and_stats():
    """ArmTrackingReward's terminate_deg ends episodes the env goes on with; a tight band ends many early
    (150 steps of 4 envs: about 100 ends on the arm, 20 on the pendulum)."""
    spec = ["agents.wrappers.ArmTrackingError",
            {"agents.wrappers.ArmTrackingReward": {"terminate_deg": 2.0, "sigma_fine_deg": 0.5}}]
    ended, truncs = compare(ARM, {"control_hz": 200.0}, spec, n=4, steps=150)
    assert ended >= 8 and truncs == 0  # 0.75 s into an 8 s episode: every end is the band's
    spec = [{"agents.wrappers.PendulumAliveBonus": {"terminate_on_touch": True, "touch_grace_s": 0.0,
                                                    "fall_penalty": 5.0, "w_dtau": 1.0, "w_action": 0.1,
                                                    "w_lqr": 0.2, "w_wall": 1.0, "w_rate": 0.1}},
            {"agents.wrappers.ActionScale": {"scale": 0.8}}]
    ended, _ = compare(PEN, {"terminate_fall_deg": 30.0}, spec, n=4, steps=150)
    assert ended >= 4


def test_autoreset_contract():
    """SB3's contract: a done env's returned obs is its new episode's first, the last one in terminal_observation;
    episode statistics are the episode's summed reward and length; TimeLimit.truncated on the time limit."""
    spec = ["agents.wrappers.ArmTrackingError", "agents.wrappers.ArmTrackingReward"]
    b = make_batched_vec_env(ARM, {"control_hz": 100.0, "episode_s": 0.3}, spec, 2, 5)
    ref = gym.make(ARM, engine="analytic", control_hz=100.0, episode_s=0.3)
    obs = b.reset()
    first, _ = ref.reset(seed=6)  # env 1 of seed 5
    assert np.array_equal(obs[1, :12], first)
    ret, n = 0.0, 0
    for _ in range(30):
        b.step_async(np.zeros((2, 2), np.float32))
        obs, rew, done, infos = b.step_wait()
        ret, n = ret + float(rew[1]), n + 1
        if done[1]:
            break
    assert done.all() and n == 30  # 0.3 s at 100 Hz
    info = infos[1]
    assert info["TimeLimit.truncated"] is True and info["episode"]["l"] == 30
    assert abs(info["episode"]["r"] - ret) < 1e-4 * n  # summed in float64, the float32 rewards summed here
    for _ in range(30):
        o_last, *_ = ref.step(np.zeros(2, np.float32))
    assert np.array_equal(info["terminal_observation"][:12], o_last)
    second, _ = ref.reset()  # the next episode from the same generator
    assert np.array_equal(obs[1, :12], second) and not np.array_equal(second, first)
    b.close()


def test_short_ppo_learn_is_the_single_env_run():
    """A few hundred PPO steps on the batched env train the same network as on DummyVecEnv (same seeds)."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize
    torch.set_num_threads(1)
    spec = ["agents.wrappers.ArmTrackingError", "agents.wrappers.ArmFineError",
            {"agents.wrappers.ArmTrackingReward": {"terminate_deg": 5.0}}]
    kw = {"control_hz": 200.0}
    params = []
    for venv in (dummy(ARM, kw, spec, 4, 16), make_batched_vec_env(ARM, kw, spec, 4, 16)):
        venv = VecNormalize(venv, gamma=0.98)
        m = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=2, seed=1, device="cpu")
        m.learn(512)
        assert m.num_timesteps == 512 and len(m.ep_info_buffer) > 0
        params.append(torch.cat([p.detach().flatten() for p in m.policy.parameters()]))
        venv.close()
    assert torch.equal(params[0], params[1])


def test_fallback_and_refusals(capsys):
    from train.run import TrainError, choose_vec
    mix = [{"agents.wrappers.ArmPayloadMix": {"p_off": 0.5}}, "agents.wrappers.ArmTrackingError"]
    vec, kw, note = choose_vec(ARM, {}, mix, "batched")
    assert vec == "single" and kw["engine"] == "analytic" and "ArmPayloadMix" in note
    vec, kw, note = choose_vec(ARM, {"engine": "analytic"}, ["agents.wrappers.ArmTrackingError"], None)
    assert (vec, note) == ("batched", None)
    assert choose_vec(ARM, {}, None, None) == ("single", {}, None)   # no engine named: today's single envs
    assert choose_vec(ARM, {"engine": "mujoco"}, None, None)[0] == "single"
    with pytest.raises(TrainError, match="engine='pybullet'"):
        choose_vec(ARM, {"engine": "pybullet"}, None, "batched")
    with pytest.raises(TrainError, match="'vectorised'"):
        choose_vec(ARM, {}, None, "vectorised")
    vec, _, note = choose_vec(PEN, {"engine": "analytic", "integrator": "Euler"}, None, "batched")
    assert vec == "single" and "integrator" in note
    rand = {"engine": "analytic", "randomize": {"torque_lag_s": [0.0, 0.02]}}   # per-episode draws: batched too
    assert choose_vec(ARM, rand, None, "batched") == ("batched", rand, None)
    from stable_baselines3.common.monitor import Monitor
    from agents.wrappers import ArmPayloadMix, ArmTrackingError
    b = make_batched_vec_env(ARM, {}, ["agents.wrappers.ArmTrackingError"], 2, 0)
    with pytest.raises(VecEnvError, match="every env"):
        b.set_attr("sigma", 1.0, indices=[0])
    steps = gym.make(ARM).unwrapped.max_steps
    assert b.get_attr("max_steps") == [steps, steps]
    assert b.env_is_wrapped(Monitor) == b.env_is_wrapped(ArmTrackingError) == [True, True]
    assert b.env_is_wrapped(ArmPayloadMix) == [False, False]
    with pytest.raises(VecEnvError, match="render"):
        b.get_images()
    b.close()
    v = gym.make_vec(ARM, num_envs=2, vectorization_mode="vector_entry_point")
    with pytest.raises(VecEnvError, match="disabled"):
        BatchedVecEnv(v)
    v.close()


def test_disabled_autoreset_and_partial_reset():
    """envs.vector's 'disabled' mode: no env is reset by step; reset_mask resets only its envs, with no draws
    for the others; an env that ended is held (not stepped) until it is reset."""
    v = gym.make_vec(ARM, num_envs=3, vectorization_mode="vector_entry_point", autoreset_mode="disabled",
                     episode_s=0.05, obs_noise=(0.01, 0.1))
    obs0, _ = v.reset(seed=7)
    for _ in range(10):
        obs, _, term, trunc, _ = v.step(np.zeros((3, 2)))
    assert trunc.all()
    q_end = v.unwrapped.batch.q.copy()
    obs, r, term, trunc, _ = v.step(np.ones((3, 2)))        # ended envs are held: not stepped, reward 0
    assert np.array_equal(v.unwrapped.batch.q, q_end) and not r.any() and not (term | trunc).any()
    mask = np.array([True, False, True])
    new, info = v.reset(options={"reset_mask": mask})
    assert np.array_equal(new[1], obs[1]) and info["_qpos"].tolist() == mask.tolist()
    ref = gym.make(ARM, engine="analytic", episode_s=0.05, obs_noise=(0.01, 0.1))
    ref.reset(seed=9)
    for _ in range(10):
        ref.step(np.zeros(2))
    assert np.array_equal(new[2], ref.reset()[0])
    for bad in (np.array([1, 0, 1]), np.zeros(3, bool), np.ones(2, bool)):
        with pytest.raises(ValueError, match="reset_mask"):
            v.reset(options={"reset_mask": bad})
    v.close()


def test_sweep_trials_take_the_batched_env(tmp_path):
    """A sweep's fixed overrides choose the batched env for every trial (validated like any override)."""
    from train.sweeps.load import load_sweep
    from train.sweeps.overrides import apply_overrides
    from train.sweeps.spec import SweepError
    doc = {"algo": "ppo", "env_id": ARM, "seeds": [0], "timesteps": 2000,
           "fixed": {"vec_env": "batched", "env_kwargs.engine": "analytic"}, "grid": {"gamma": [0.98, 0.99]}}
    path = tmp_path / "s.yml"
    path.write_text(yaml.safe_dump(doc))
    load_sweep(path)
    hp, kw = apply_overrides("ppo", ARM, None, doc["fixed"])
    assert hp["vec_env"] == "batched" and kw["engine"] == "analytic"
    path.write_text(yaml.safe_dump(dict(doc, fixed={"vec_env": "batched", "env_kwargs.engine": "pybullet"})))
    with pytest.raises(SweepError, match="engine 'analytic' only"):
        load_sweep(path)


def test_randomization_curriculum_batched_equals_single():
    """RandomizationCurriculum (its batched form on the vector env) over the arm's randomized recipe, ramped over
    the test's steps: the batched stack equals DummyVecEnv over the single stacks, bit for bit in the draws."""
    from envs.randomization import check_spec
    doc = yaml.safe_load((ROOT / "agents/hyperparams/randomized/ppo.yml").read_text())[ARM]
    spec = [{"agents.wrappers.RandomizationCurriculum": {"start_fraction": 0.0, "ramp_steps": 200}}] + doc["env_wrapper"]
    kw = dict(doc["env_kwargs"], episode_s=0.15)
    ended, truncs = compare(ARM, kw, spec, n=3, steps=250)
    assert ended >= 3 and truncs >= 1, (ended, truncs)
    b = make_batched_vec_env(ARM, kw, spec, 2, 0)
    b.reset()
    assert b.venv.unwrapped.randomize_fraction == 0.0 and b.venv.unwrapped.randomize_spec == check_spec(
        doc["env_kwargs"]["randomize"], ARM)
    b.close()


def test_nominal_share_batched_equals_single():
    """The nominal-share recipe (randomized/ppo-mix.yml: share 0.5, the whole ranges) on the batched training
    VecEnv equals DummyVecEnv over the single stacks, episodes of 0.15 s so that many resets decide; both kinds
    of episode occur in the batch (30 rows' first decisions at share 0.5: all alike with probability 2e-9)."""
    doc = yaml.safe_load((ROOT / "agents/hyperparams/randomized/ppo-mix.yml").read_text())[ARM]
    assert doc["env_wrapper"][0] == {"agents.wrappers.RandomizationCurriculum": {
        "start_fraction": 1.0, "ramp_steps": 1, "nominal_share": 0.5}}
    kw = dict(doc["env_kwargs"], episode_s=0.15)
    ended, truncs = compare(ARM, kw, doc["env_wrapper"], n=3, steps=250)
    assert ended >= 3 and truncs >= 1, (ended, truncs)
    b = make_batched_vec_env(ARM, kw, doc["env_wrapper"], 30, 0)
    b.reset()
    cur = b.venv
    while not hasattr(cur, "last_nominal"):
        cur = cur.env
    assert 0 < cur.last_nominal.sum() < 30
    f = b.venv.unwrapped.randomize_fractions
    assert set(f.tolist()) == {0.0, 1.0} and np.array_equal(f == 0.0, cur.last_nominal)
    b.close()
