"""The vector envs (envs/vector.py) against the single env on the analytic engine, bit for bit."""
import math

import gymnasium as gym
import numpy as np
import pytest

import envs
from envs.base import DIVERGED_RATE
from envs.engines import EngineError

KNOBS = {"obs_noise": (0.01, 0.05), "action_delay_s": 0.01, "torque_lag_s": 0.01,
         "torque_pulse": {"time_s": 0.1, "duration_s": 0.05, "torque": 0.3},
         "disturbance": {"phase": "random"}, "plant_error": {"g": 1.05}, "episode_s": 0.25}


def _vec(env_id, n, **kw):
    return gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kw)


def _same(a, b):
    return np.array_equal(np.asarray(a), np.asarray(b))


@pytest.mark.parametrize("env_id", envs.ENV_IDS)
@pytest.mark.parametrize("mode", ["next_step", "same_step"])
def test_vector_env_equals_single_envs_bit_for_bit(env_id, mode):
    """Every knob on, episodes of 50 steps, random actions beyond ±1 (clipped): env i of the vector env
    gives the single analytic env's observations, rewards, flags and info, resets included."""
    assert _check_equal(env_id, mode, KNOBS, 3, 130) == 6  # every env ran 2 episodes and began a third


# the other kwargs: the task's own, the rates, friction, limits, the torque-mode disturbance, falls
OTHER = {"DoublePendulumBalance-v0": {"terminate_fall_deg": 5.0, "stop_penalty": 2.0, "torque_cost": 0.1,
                                      "control_hz": 100.0, "start_range_deg": (5.0, 20.0), "episode_s": 0.3,
                                      "disturbance": {"mode": "torque", "phase": "random"}, "params": {"m2": 0.2}},
         "TwoLinkArmTracking-v0": {"reference": "trapezoid", "physics_hz": 2000.0, "reward_sigma_deg": 3.0,
                                   "start_noise_deg": 2.0, "friction": 1.0, "plant_friction": (0.5, 0.2),
                                   "torque_limit": 100.0, "episode_s": 0.3}}


@pytest.mark.parametrize("env_id", envs.ENV_IDS)
def test_vector_env_equals_single_envs_with_the_other_kwargs(env_id):
    assert _check_equal(env_id, "next_step", OTHER[env_id], 2, 70) >= 2


def _check_equal(env_id, mode, kw, N, steps):
    """Step the vector env and N single analytic envs side by side; assert bit-identity; return the resets."""
    v = _vec(env_id, N, autoreset_mode=mode, **kw)
    singles = [gym.make(env_id, engine="analytic", **kw).unwrapped for _ in range(N)]
    obs, info = v.reset(seed=10)
    for i, s in enumerate(singles):
        o, inf = s.reset(seed=10 + i)
        assert _same(obs[i], o) and all(_same(info[k][i], x) for k, x in inf.items())
    rng = np.random.default_rng(0)
    done, resets = [False] * N, 0
    for k in range(steps):
        act = rng.uniform(-1.3, 1.3, (N,) + v.single_action_space.shape).astype(np.float32)
        o, r, te, tr, inf = v.step(act)
        assert o.dtype == np.float32 and o.shape == (N,) + v.single_observation_space.shape
        for i, s in enumerate(singles):
            if done[i] and mode == "next_step":
                oi, ii = s.reset()
                ri, tei, tri = 0.0, False, False
                resets += 1
            else:
                oi, ri, tei, tri, ii = s.step(act[i])
                if (tei or tri) and mode == "same_step":
                    assert inf["_final_obs"][i] and _same(inf["final_obs"][i], oi)
                    assert all(_same(inf["final_info"][key][i], x) for key, x in ii.items())
                    oi, ii = s.reset()
                    resets += 1
            assert _same(o[i], oi), (k, i)
            assert r[i] == ri and te[i] == tei and tr[i] == tri, (k, i)
            assert set(ii) <= set(inf) and all(_same(inf[key][i], x) for key, x in ii.items()), (k, i)
            assert all(inf["_" + key][i] for key in ii)
            done[i] = tei or tri
    v.close()
    return resets


@pytest.mark.parametrize("env_id", envs.ENV_IDS)
def test_results_do_not_depend_on_n_or_the_seed_split(env_id):
    """Six episodes as one batch of 6 (seed=100: env i gets 100 + i) or two batches of 3 (seed lists)."""
    kw = dict(KNOBS, episode_s=0.1)
    one = _vec(env_id, 6, **kw)
    two = [_vec(env_id, 3, **kw), _vec(env_id, 3, **kw)]
    o1, _ = one.reset(seed=100)
    o2 = np.concatenate([two[0].reset(seed=[100, 101, 102])[0], two[1].reset(seed=[103, 104, 105])[0]])
    assert _same(o1, o2)
    rng = np.random.default_rng(1)
    for _ in range(45):
        act = rng.uniform(-1, 1, (6,) + one.single_action_space.shape)
        a1 = one.step(act)
        b = [two[0].step(act[:3]), two[1].step(act[3:])]
        for j in range(4):
            assert _same(a1[j], np.concatenate([b[0][j], b[1][j]]))
        for key in ("qpos", "torque", "time", "diverged"):
            assert _same(a1[4][key], np.concatenate([b[0][4][key], b[1][4][key]]))
    assert len({tuple(x) for x in a1[0]}) == 6  # six different episodes


def test_next_step_autoreset():
    v = _vec("TwoLinkArmTracking-v0", 2, episode_s=0.05)  # 10 steps
    v.reset(seed=0)
    act = np.zeros((2, 2))
    for k in range(10):
        o, r, te, tr, info = v.step(act)
    assert tr.all() and not te.any() and np.allclose(info["time"], 0.05)
    o, r, te, tr, info = v.step(act)  # the reset step: first observation, reward 0, no flags
    assert (r == 0).all() and not (te | tr).any() and (info["time"] == 0).all()
    fresh = gym.make("TwoLinkArmTracking-v0", engine="analytic", episode_s=0.05)
    fresh.reset(seed=0)
    for _ in range(10):
        fresh.step(act[0])
    assert _same(o[0], fresh.reset()[0])  # the generator continues, as a single env's does


def test_same_step_autoreset():
    v = _vec("DoublePendulumBalance-v0", 3, episode_s=0.05, autoreset_mode="same_step")
    v.reset(seed=0)
    for k in range(10):
        o, r, te, tr, info = v.step(np.zeros((3, 1)))
        if k < 9:
            assert "final_obs" not in info
    assert tr.all() and info["_final_obs"].all() and (info["time"] == 0).all()
    assert np.allclose(info["final_info"]["time"], 0.05) and info["final_info"]["_time"].all()
    assert not _same(np.stack(info["final_obs"]), o)  # the final observation, not the new first one


@pytest.mark.parametrize("how", ["fast", "nan"])
def test_a_diverging_env_ends_alone(how):
    v = _vec("DoublePendulumBalance-v0", 3)
    v.reset(seed=0)
    b = v.unwrapped.batch
    if how == "fast":
        b.qd[1, 1] = 2 * DIVERGED_RATE
    else:
        b.q[1, 2] = math.nan
    o, r, te, tr, info = v.step(np.zeros((3, 1)))
    assert te.tolist() == [False, True, False] and info["diverged"].tolist() == [False, True, False]
    assert np.all(np.isfinite(o)) and np.all(np.abs(o) <= v.single_observation_space.high)
    o, r, te, tr, info = v.step(np.zeros((3, 1)))  # env 1 restarts, the others go on
    assert not te.any() and not info["diverged"].any() and info["time"].tolist() == [0.01, 0.0, 0.01]


def test_bad_input_is_refused_by_name():
    P = "DoublePendulumBalance-v0"
    for n in (0, -1, 2.5, True, "4"):
        with pytest.raises(ValueError, match="num_envs"):
            _vec(P, n)
    with pytest.raises(EngineError, match="engine='pybullet'"):
        _vec(P, 2, engine="pybullet")
    with pytest.raises(ValueError, match="render_mode"):
        _vec(P, 2, render_mode="rgb_array")
    with pytest.raises(ValueError, match="integrator"):
        _vec(P, 2, integrator="RK4")
    with pytest.raises(ValueError, match="randomize torque_lag_s: need finite low <= high"):
        _vec(P, 2, randomize={"torque_lag_s": [0.02, 0.0]})   # checked by the single env's code
    with pytest.raises(ValueError, match="randomize\\['disturbance'\\] needs the disturbance on"):
        _vec(P, 2, randomize={"disturbance": {"phase": "random"}}, disturbance=None)
    with pytest.raises(TypeError, match="unknown keyword argument.*'bogus'"):
        _vec(P, 2, bogus=1)
    with pytest.raises(ValueError, match="autoreset_mode"):
        _vec(P, 2, autoreset_mode="sometimes")
    assert _vec(P, 2, autoreset_mode="disabled").metadata["autoreset_mode"].value == "Disabled"  # tests/test_train_vec.py
    v = _vec(P, 2)
    with pytest.raises(RuntimeError, match="reset"):
        v.step(np.zeros((2, 1)))
    with pytest.raises(ValueError, match="seed"):
        v.reset(seed=[1, 2, 3])
    with pytest.raises(TypeError, match="unknown reset option.*'start'"):
        v.reset(seed=0, options={"start": [1.5, 0.0]})
    with pytest.raises(ValueError, match="outside the ankle stop"):
        v.reset(seed=0, options={"qpos": [[1.5, 0.0], [2.0, 0.0]]})
    with pytest.raises(ValueError, match="'qvel'.*shape"):
        v.reset(seed=0, options={"qpos": [1.5, 0.0], "qvel": np.zeros((3, 2))})
    # qpos/qvel for every env or one row each, as the single env takes them
    o, _ = v.reset(seed=0, options={"qpos": [[1.5, 0.1], [1.6, -0.1]]})
    single = gym.make(P, engine="analytic")
    assert _same(o[1], single.reset(seed=1, options={"qpos": [1.6, -0.1]})[0])
    o, _ = v.reset(seed=0, options={"qpos": [1.5, 0.1]})
    assert _same(o[0, :2], o[1, :2])
    v.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(2, 1\)"):
        v.step(np.zeros(3))
    with pytest.raises(ValueError, match=r"env\(s\) \[1\]"):
        v.step(np.array([[0.0], [np.nan]]))
    _, _, _, _, info = v.step(np.array([[2.0], [0.5]]))
    assert info["action_clipped"].tolist() == [True, False]
    with pytest.raises(EngineError, match="does not render"):
        v.render()


def test_per_env_plant_parameters_plug_in_at_reset():
    """The parameter arrays are per env: env 1 given another plant (m3, l2, friction, g, ankle limit and
    torque limit changed) and another disturbance at each reset equals the single env built with them."""
    from envs.disturbance import Disturbance
    from envs.vector import DoublePendulumBalanceVectorEnv
    err = {"m3": 1.3, "l2": 0.9, "g": 1.02, "ankle_limit_deg": 0.8}
    kw = {"episode_s": 0.2, "plant_error": err, "plant_friction": (0.01, 0.02), "torque_limit": 1.5,
          "disturbance": {"amplitude": 30.0, "frequency_hz": 1.5, "phase": "random"}}
    other = gym.make("DoublePendulumBalance-v0", engine="analytic", **kw).unwrapped

    class Mixed(DoublePendulumBalanceVectorEnv):
        def _episode_params(self, i):
            return (other.plant_params, other.disturbance) if i == 1 else (None, None)

    v = Mixed(num_envs=3, episode_s=0.2, torque_limit=1.5, disturbance={"phase": "random"})
    base = gym.make("DoublePendulumBalance-v0", engine="analytic", episode_s=0.2, torque_limit=1.5,
                    disturbance={"phase": "random"}).unwrapped
    o, _ = v.reset(seed=5)
    assert _same(o[1], other.reset(seed=6)[0]) and _same(o[0], base.reset(seed=5)[0])
    assert isinstance(other.disturbance, Disturbance)
    rng = np.random.default_rng(2)
    for _ in range(60):  # 40 steps an episode: a reset included
        act = rng.uniform(-1, 1, (3, 1)).astype(np.float32)
        ov, rv, tv, trv, iv = v.step(act)
        for env, i in ((other, 1), (base, 0)):
            if iv["time"][i] == 0:
                oi, ri = env.reset()[0], 0.0
            else:
                oi, ri = env.step(act[i])[:2]
            assert _same(ov[i], oi) and rv[i] == ri
    assert not _same(v.unwrapped.batch.links[0], v.unwrapped.batch.links[1])


def test_make_vec_modes():
    from envs.vector import TwoLinkArmTrackingVectorEnv
    v = gym.make_vec("TwoLinkArmTracking-v0", num_envs=2)  # no mode: the vector entry point
    assert isinstance(v.unwrapped, TwoLinkArmTrackingVectorEnv) and v.metadata["autoreset_mode"].value == "NextStep"
    s = gym.make_vec("TwoLinkArmTracking-v0", num_envs=2, vectorization_mode="sync", engine="pybullet")
    assert isinstance(s, gym.vector.SyncVectorEnv)
    assert s.reset(seed=0)[0].shape == v.reset(seed=0)[0].shape == (2, 12)
    s.close()


def test_per_env_arm_plant_and_payload():
    """The arm's env 0 given another plant (m2, l1) and another payload (mass, length, amplitude) at reset
    equals the single env built with them."""
    from envs.vector import TwoLinkArmTrackingVectorEnv
    kw = {"episode_s": 0.1, "plant_error": {"m2": 1.2, "l1": 1.05},
          "disturbance": {"mass": 3.0, "length": 0.3, "amplitude": 30.0}}
    other = gym.make("TwoLinkArmTracking-v0", engine="analytic", **kw).unwrapped

    class Mixed(TwoLinkArmTrackingVectorEnv):
        def _episode_params(self, i):
            return (other.plant_params, other.disturbance) if i == 0 else (None, None)

    v = Mixed(num_envs=2, episode_s=0.1)
    assert _same(v.reset(seed=3)[0][0], other.reset(seed=3)[0])
    rng = np.random.default_rng(3)
    for _ in range(30):
        act = rng.uniform(-1, 1, (2, 2)).astype(np.float32)
        o, r, _, _, info = v.step(act)
        oi, ri = (other.reset()[0], 0.0) if info["time"][0] == 0 else other.step(act[0])[:2]
        assert _same(o[0], oi) and r[0] == ri


# one batch across conditions: env i takes its own plant, disturbance, noise, delay, lag, pulse and start
HETERO = {"DoublePendulumBalance-v0": [
    {}, {"plant_error": {"m2": 1.25, "I2": 1.25}}, {"disturbance": None}, {"obs_noise": (0.01, 0.1)},
    {"action_delay_s": 0.02}, {"torque_lag_s": 0.02, "action_delay_s": 0.01}, {"plant_friction": 0.02},
    {"torque_pulse": {"time_s": 0.05, "duration_s": 0.05, "torque": [0.2, 0.0]}, "start": "paper"},
    {"disturbance": {"amplitude": 48.0, "frequency_hz": 4.0, "phase": "random"}},
    {"disturbance": {"mode": "torque"}}],
    "TwoLinkArmTracking-v0": [
    {}, {"plant_error": {"l1": 0.75}}, {"disturbance": {"mass": 3.0, "frequency_hz": 2.0}},
    {"obs_noise": (0.003, 0.03)}, {"action_delay_s": 0.04}, {"torque_lag_s": 0.01},
    {"plant_friction": [20.0, 20.0], "start_noise_deg": 0.0},
    {"torque_pulse": {"time_s": 0.05, "duration_s": 0.1, "torque": [100.0, 50.0]}},
    {"disturbance": {"amplitude": 0.0, "phase": "random"}}, {"reference": "trapezoid"}]}


@pytest.mark.parametrize("env_id", envs.ENV_IDS)
def test_heterogeneous_batch_equals_single_envs_bit_for_bit(env_id):
    """Env i of a batch with per_env_kwargs is the single analytic env made with the common kwargs merged
    with its own, bit for bit (observations, rewards, flags, info), over whole episodes (no autoreset)."""
    common = {"episode_s": 0.3, "disturbance": {"phase": "random"}}
    per = HETERO[env_id]
    N = len(per)
    v = _vec(env_id, N, autoreset_mode="disabled", per_env_kwargs=per, **common)
    singles = [gym.make(env_id, engine="analytic", **dict(common, **kw)).unwrapped for kw in per]
    seeds = [7 * i + 3 for i in range(N)]
    obs, info = v.reset(seed=seeds)
    for i, s in enumerate(singles):
        o, inf = s.reset(seed=seeds[i])
        assert _same(obs[i], o) and all(_same(info[k][i], x) for k, x in inf.items())
    rng = np.random.default_rng(2)
    for k in range(v.unwrapped.max_steps):
        act = rng.uniform(-1.0, 1.0, (N,) + v.single_action_space.shape).astype(np.float32)
        o, r, te, tr, inf = v.step(act)
        for i, s in enumerate(singles):
            oi, ri, tei, tri, ii = s.step(act[i])
            assert _same(o[i], oi) and r[i] == ri and te[i] == tei and tr[i] == tri, (k, i)
            assert all(_same(inf[key][i], x) for key, x in ii.items()), (k, i)
    assert tr.all()
    assert len({tuple(x) for x in o}) == N  # every condition gave its own episode


def test_per_env_kwargs_refused_by_name():
    pid, aid = "DoublePendulumBalance-v0", "TwoLinkArmTracking-v0"
    for key, val in (("control_hz", 100.0), ("episode_s", 1.0), ("engine", "pybullet"), ("params", {"m2": 0.2}),
                     ("friction", 0.1), ("torque_limit", 1.0), ("physics_hz", 2000.0)):
        with pytest.raises(TypeError, match=f"'{key}'.*cannot differ within a batch"):
            _vec(pid, 2, per_env_kwargs=[{}, {key: val}])
    with pytest.raises(TypeError, match="a list of 2 dicts"):
        _vec(pid, 2, per_env_kwargs=[{}])
    with pytest.raises(ValueError, match=r"per_env_kwargs\[1\].*obs_noise"):
        _vec(pid, 2, per_env_kwargs=[{}, {"obs_noise": (-1.0, 0.0)}])
    with pytest.raises(TypeError, match=r"per_env_kwargs\[1\].*payload link"):
        _vec(aid, 2, per_env_kwargs=[{}, {"disturbance": None}])


def test_disabled_autoreset_holds_an_ended_env():
    """autoreset_mode='disabled': an env that ended is not stepped again (state, time held; reward 0)."""
    v = _vec("DoublePendulumBalance-v0", 2, autoreset_mode="disabled", per_env_kwargs=[{}, {}], episode_s=0.05)
    v.reset(seed=[1, 2])
    for _ in range(v.unwrapped.max_steps):
        o, r, te, tr, inf = v.step(np.zeros((2, 1)))
    assert tr.all()
    o2, r2, te2, tr2, inf2 = v.step(np.ones((2, 1)))
    assert _same(o2, o) and _same(inf2["qpos"], inf["qpos"]) and _same(inf2["time"], inf["time"])
    assert not (r2.any() or te2.any() or tr2.any())
