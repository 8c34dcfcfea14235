"""randomize= in the vector envs (envs/vector.py) against the single env, bit for bit, and the randomization
curriculum (envs.randomization.narrow, set_randomize_fraction, agents.wrappers.RandomizationCurriculum)."""
import gymnasium as gym
import numpy as np
import pytest
import yaml

import envs
from envs.randomization import RandomizationError, check_spec, draw, narrow

# every part of the schema, with ranges that act inside short episodes (delay up to 4 control steps, a push
# early on in half the episodes, a lag of up to 10 physics steps)
SPECS = {
    "DoublePendulumBalance-v0": {
        "plant": {"mass1": [0.8, 1.2], "inertia2": [0.7, 1.1], "length3": [0.9, 1.1]},
        "plant_friction": [0.0, 0.02], "disturbance": {"amplitude": [5.0, 40.0], "frequency_hz": [0.2, 2.0],
                                                       "phase": "random"},
        "obs_noise": {"angle": [0.0, 0.01], "rate": [0.0, 0.05]}, "action_delay_s": [0.0, 0.02],
        "torque_lag_s": [0.0, 0.01],
        "torque_pulse": {"probability": 0.5, "time_s": [0.02, 0.1], "duration_s": [0.02, 0.05],
                         "torque": [[-0.3, 0.3], [0.0, 0.1]]}},
    "TwoLinkArmTracking-v0": {
        "plant": {"mass1": [0.7, 1.1], "length2": [0.8, 1.2]}, "plant_friction": [0.0, 12.0],
        "disturbance": {"amplitude": [0.0, 56.25], "frequency_hz": [0.1, 3.0], "phase": "random"},
        "obs_noise": {"angle": [0.0, 0.004], "rate": [0.0, 0.04]}, "action_delay_s": [0.0, 0.02],
        "torque_lag_s": [0.0, 0.01],
        "torque_pulse": {"probability": 0.5, "time_s": [0.02, 0.1], "duration_s": [0.02, 0.05],
                         "torque": [[-30.0, 30.0], [-15.0, 15.0]]}},
}


def _recipe_spec(env_id):
    name = {"DoublePendulumBalance-v0": "sac", "TwoLinkArmTracking-v0": "ppo"}[env_id]
    with open(f"agents/hyperparams/randomized/{name}.yml") as f:
        return yaml.safe_load(f)[env_id]["env_kwargs"]["randomize"]


def _same(a, b):
    return np.array_equal(np.asarray(a), np.asarray(b))


def _same_info(vinfo, i, sinfo):
    for key, x in sinfo.items():
        if key == "randomization":
            r = vinfo["randomization"]
            assert vinfo["_randomization"][i] and set(x) == {k for k in r if not k.startswith("_")}
            assert all(r[k][i] == v and r["_" + k][i] for k, v in x.items()), key
        else:
            assert _same(vinfo[key][i], x), key


def _run(env_id, kw, N, steps, mode="next_step", fraction=None):
    """Step a randomized vector env and N single analytic envs side by side (autoresets included);
    assert bit-identity of observations, rewards, flags and infos (the draws included); return the
    episodes begun after the first and the draws seen (one dict per episode)."""
    v = gym.make_vec(env_id, num_envs=N, vectorization_mode="vector_entry_point", autoreset_mode=mode, **kw)
    singles = [gym.make(env_id, engine="analytic", **kw).unwrapped for _ in range(N)]
    if fraction is not None:
        v.unwrapped.set_randomize_fraction(fraction)
        for s in singles:
            s.set_randomize_fraction(fraction)
    seeds = [31 + 5 * i for i in range(N)]
    obs, info = v.reset(seed=seeds)
    episodes = []
    for i, s in enumerate(singles):
        o, inf = s.reset(seed=seeds[i])
        assert _same(obs[i], o)
        _same_info(info, i, inf)
        episodes.append(inf["randomization"])
    rng = np.random.default_rng(4)
    done, resets = [False] * N, 0
    for k in range(steps):
        act = rng.uniform(-1.2, 1.2, (N,) + v.single_action_space.shape).astype(np.float32)
        o, r, te, tr, inf = v.step(act)
        for i, s in enumerate(singles):
            if done[i] and mode == "next_step":
                oi, ii = s.reset()
                ri, tei, tri = 0.0, False, False
                resets += 1
                episodes.append(ii["randomization"])
            else:
                oi, ri, tei, tri, ii = s.step(act[i])
                if (tei or tri) and mode == "same_step":
                    assert inf["_final_obs"][i] and _same(inf["final_obs"][i], oi)
                    _same_info(inf["final_info"], i, ii)
                    oi, ii = s.reset()
                    resets += 1
                    episodes.append(ii["randomization"])
            assert _same(o[i], oi) and r[i] == ri and te[i] == tei and tr[i] == tri, (k, i)
            _same_info(inf, i, ii)
            done[i] = tei or tri
    v.close()
    return resets, episodes


@pytest.mark.parametrize("env_id", envs.ENV_IDS)
@pytest.mark.parametrize("mode", ["next_step", "same_step"])
def test_randomized_vector_env_equals_single_envs_bit_for_bit(env_id, mode):
    """Every part of the schema drawn per episode: 3 envs, episodes of 30 steps, 100 steps (each env ran
    3 episodes and began a 4th: 9 resets after the first), row i equals single env i bit for bit."""
    resets, episodes = _run(env_id, {"randomize": SPECS[env_id], "episode_s": 0.15}, 3, 100, mode)
    assert resets == 9
    # the draws differ between episodes; the pushes of 12 episodes at p = 0.5: some on, some off
    # (all on or all off: probability 2 · 0.5**12 = 5e-4 for these fixed seeds, which give 7 on)
    assert len({e["mass1"] for e in episodes}) == len(episodes) == 12
    assert 0 < sum(e["torque_pulse.on"] for e in episodes) < 12
    # the delays drawn span several control steps (0-4 at 200 Hz)
    assert len({int(round(e["action_delay_s"] / 0.005)) for e in episodes}) >= 3


@pytest.mark.parametrize("env_id", envs.ENV_IDS)
def test_recipe_ranges_in_the_vector_env(env_id):
    """The shipped recipes' ranges (arm: randomized/ppo.yml, pendulum: randomized/sac.yml)."""
    resets, _ = _run(env_id, {"randomize": _recipe_spec(env_id), "episode_s": 0.1}, 2, 45)
    assert resets == 4


def test_randomized_batch_with_per_env_kwargs_and_partial_resets():
    """randomize over a heterogeneous batch (env 1 a fixed plant error and noise under the draws), reset one
    env at a time with reset_mask: each env equals its single env, the others' draws are kept."""
    env_id, spec = "TwoLinkArmTracking-v0", SPECS["TwoLinkArmTracking-v0"]
    per = [{}, {"plant_error": {"m2": 1.2}, "obs_noise": (0.01, 0.1)}]
    kw = {"randomize": spec, "episode_s": 0.1}
    v = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point", autoreset_mode="disabled",
                     per_env_kwargs=per, **kw)
    singles = [gym.make(env_id, engine="analytic", **dict(kw, **p)).unwrapped for p in per]
    o, info = v.reset(seed=[3, 4])
    for i, s in enumerate(singles):
        oi, ii = s.reset(seed=3 + i)
        assert _same(o[i], oi)
        _same_info(info, i, ii)
    before = info["randomization"]["mass1"].copy()
    o, info = v.reset(options={"reset_mask": np.array([False, True])})
    oi, ii = singles[1].reset()
    assert _same(o[1], oi) and info["randomization"]["mass1"][1] == ii["randomization"]["mass1"]
    assert not info["_randomization"][0] and not info["randomization"]["_mass1"][0]
    assert info["randomization"]["mass1"][0] == before[0]
    rng = np.random.default_rng(0)
    for _ in range(20):
        act = rng.uniform(-1, 1, (2, 2))
        o, r, *_ , inf = v.step(act)
        for i, s in enumerate(singles):
            oi, ri, *_, ii = s.step(act[i])
            assert _same(o[i], oi) and r[i] == ri
            _same_info(inf, i, ii)


def test_without_randomize_no_draws_in_the_info():
    v = gym.make_vec("TwoLinkArmTracking-v0", num_envs=2, vectorization_mode="vector_entry_point")
    _, info = v.reset(seed=0)
    assert "randomization" not in info and "_randomization" not in info
    with pytest.raises(RandomizationError, match="set_randomize_fraction needs an env made with randomize="):
        v.unwrapped.set_randomize_fraction(0.5)


def test_the_delay_buffer_is_sized_from_the_spec():
    v = gym.make_vec("TwoLinkArmTracking-v0", num_envs=2, vectorization_mode="vector_entry_point",
                     randomize={"action_delay_s": [0.0, 0.025]}, action_delay_s=0.01)
    assert v.unwrapped._delay.shape[1] == 5   # round(0.025 s / 5 ms); the kwarg's 2 steps are fewer


# ----------------------------------------------------------------------------------------- the curriculum
@pytest.mark.parametrize("env_id", envs.ENV_IDS)
def test_narrow_fraction_one_is_the_spec_bit_for_bit(env_id):
    spec = _recipe_spec(env_id)
    assert narrow(spec, 1.0, env_id) == check_spec(spec, env_id)
    a = [draw(np.random.default_rng(s), check_spec(spec, env_id)) for s in range(5)]
    b = [draw(np.random.default_rng(s), narrow(spec, 1, env_id)) for s in range(5)]
    assert a == b


@pytest.mark.parametrize("env_id", envs.ENV_IDS)
def test_narrow_fraction_zero_draws_the_centres(env_id):
    spec = check_spec(_recipe_spec(env_id), env_id)
    d = draw(np.random.default_rng(0), narrow(spec, 0.0, env_id))
    full = draw(np.random.default_rng(0), spec)
    assert list(d) == list(full)   # the same keys, in the same order: the same stream
    for k, x in d.items():
        if k in spec["plant"]:
            assert x == 1.0, k                     # the nominal plant (1.0 lies in [0.7, 1.1])
        elif k.startswith("plant_friction"):
            assert x == spec["plant_friction"][0], k
        elif k in ("disturbance.amplitude", "disturbance.frequency_hz"):
            assert x == spec["disturbance"][k.split(".")[1]][0], k
        elif k.startswith("obs_noise."):
            assert x == spec["obs_noise"][k.split(".")[1]][0], k
        elif k in ("action_delay_s", "torque_lag_s"):
            assert x == spec[k][0] == 0.0, k
        elif k == "torque_pulse.on":
            assert x == 0.0                        # probability 0.5 · 0
    assert 0 <= d["disturbance.phase"] < 2 * np.pi and d["disturbance.phase"] == full["disturbance.phase"]


def test_narrow_half_shrinks_inside_the_ranges():
    env_id = "TwoLinkArmTracking-v0"
    spec = check_spec(_recipe_spec(env_id), env_id)
    n = narrow(spec, 0.5, env_id)
    assert n["plant"]["mass1"] == pytest.approx((0.85, 1.05))        # 1 + 0.5 · (0.7 − 1), 1 + 0.5 · 0.1
    assert n["plant_friction"] == (0.0, 6.0) and n["disturbance"]["amplitude"] == (0.0, 28.125)
    assert n["disturbance"]["frequency_hz"] == pytest.approx((0.1, 0.55)) and n["disturbance"]["phase"] == "random"
    assert n["torque_pulse"]["probability"] == 0.25 and n["torque_pulse"]["torque"] == spec["torque_pulse"]["torque"]
    # a centre outside the range is clipped into it; another centre by name
    m = narrow({"plant": {"mass1": [1.05, 1.2]}, "plant_friction": [1.0, 3.0]}, 0.0, env_id,
               centre={"plant_friction": 2.0})
    assert m["plant"]["mass1"] == (1.05, 1.05) and m["plant_friction"] == (2.0, 2.0)


def test_narrow_refuses_bad_values_by_name():
    env_id, spec = "TwoLinkArmTracking-v0", {"plant_friction": [0.0, 1.0]}
    for bad in (-0.1, 1.5, float("nan"), "0.5", True, None):
        with pytest.raises(RandomizationError, match="fraction"):
            narrow(spec, bad, env_id)
    with pytest.raises(RandomizationError, match=r"unknown key\(s\) \['inertia1'\]"):
        narrow(spec, 0.5, env_id, centre={"inertia1": 1.0})
    with pytest.raises(RandomizationError, match="narrow centre\\['plant_friction'\\]"):
        narrow(spec, 0.5, env_id, centre={"plant_friction": "low"})
    env = gym.make(env_id, engine="analytic", randomize=spec).unwrapped
    with pytest.raises(RandomizationError, match="set_randomize_fraction: fraction must be in \\[0, 1\\]"):
        env.set_randomize_fraction(2.0)
    with pytest.raises(RandomizationError, match="needs an env made with randomize="):
        gym.make(env_id, engine="analytic").unwrapped.set_randomize_fraction(0.5)


@pytest.mark.parametrize("env_id", envs.ENV_IDS)
def test_set_randomize_fraction_single_and_vector_agree(env_id):
    """A narrowed spec in the vector env equals the single envs narrowed alike; fraction 0 holds every env at
    the centres (plant scales 1.0, no friction, delay, lag, noise or push)."""
    _, episodes = _run(env_id, {"randomize": SPECS[env_id], "episode_s": 0.1}, 2, 45, fraction=0.0)
    for e in episodes:
        assert e["mass1"] == 1.0 and e["action_delay_s"] == 0.0 and e["torque_pulse.on"] == 0.0
        assert e["disturbance.amplitude"] == SPECS[env_id]["disturbance"]["amplitude"][0]
    _run(env_id, {"randomize": SPECS[env_id], "episode_s": 0.1}, 2, 25, fraction=0.4)


def test_randomization_curriculum_ramps_and_is_training_only():
    from agents.wrappers import RandomizationCurriculum, action_transforms, apply_wrappers, obs_transforms
    env_id, spec = "TwoLinkArmTracking-v0", SPECS["TwoLinkArmTracking-v0"]
    name = "agents.wrappers.RandomizationCurriculum"
    kw = {"start_fraction": 0.2, "ramp_steps": 20}
    env = apply_wrappers(gym.make(env_id, engine="analytic", randomize=spec, episode_s=0.05), [{name: kw}])
    assert isinstance(env, RandomizationCurriculum)
    seen = []
    _, info = env.reset(seed=1)
    seen.append((env.unwrapped.randomize_fraction, info["randomization"]))
    for _ in range(3):   # episodes of 10 steps: fractions 0.2, 0.6, 1.0, 1.0
        for _ in range(10):
            env.step(np.zeros(2, np.float32))
        _, info = env.reset()
        seen.append((env.unwrapped.randomize_fraction, info["randomization"]))
    assert [f for f, _ in seen] == pytest.approx([0.2, 0.6, 1.0, 1.0]) and seen[2][0] == 1.0
    lo = SPECS[env_id]["plant_friction"][1]
    for f, d in seen:   # each episode's draws inside its narrowed range (friction: [0, f · 12])
        assert 0.0 <= d["plant_friction0"] <= f * lo and abs(d["mass1"] - 1.0) <= f * 0.3 + 1e-12
    # the same seed: the same episodes
    env2 = apply_wrappers(gym.make(env_id, engine="analytic", randomize=spec, episode_s=0.05), [{name: kw}])
    assert env2.reset(seed=1)[1]["randomization"] == seen[0][1]
    # evaluation: the whole ranges from the first reset; an env without randomize passes through
    ev = apply_wrappers(gym.make(env_id, engine="analytic", randomize=spec), [{name: kw}], evaluation=True)
    ev.reset(seed=0)
    assert ev.unwrapped.randomize_fraction == 1.0
    plain = apply_wrappers(gym.make(env_id, engine="analytic"), [{name: kw}])
    assert not plain.active and "randomization" not in plain.reset(seed=0)[1]
    # training-only: a Policy applies nothing of it
    assert obs_transforms([{name: kw}]) == [] and action_transforms([{name: kw}]) == []
    for bad, match in (({"start_fraction": 1.5}, "RandomizationCurriculum start_fraction must be in"),
                       ({"ramp_steps": 0}, "ramp_steps must be an int >= 1"),
                       ({"ramp_steps": 10.5}, "ramp_steps must be an int >= 1"),
                       ({"bogus": 1}, "bogus")):
        with pytest.raises((ValueError, TypeError), match=match):
            RandomizationCurriculum(gym.make(env_id, engine="analytic", randomize=spec), **bad)
    with pytest.raises(ValueError, match="wraps an env of this project"):
        RandomizationCurriculum(gym.make("CartPole-v1"))


@pytest.mark.parametrize("env_id", envs.ENV_IDS)
def test_one_factor_vector_env_equals_single_envs_bit_for_bit(env_id):
    """One factor at a time in the vector env: row i equals single env i bit for bit (draws, choice and
    episode), and each episode moved one unit off the env's own values."""
    spec = dict(SPECS[env_id], one_factor=True)
    resets, episodes = _run(env_id, {"randomize": spec, "episode_s": 0.15}, 3, 100)
    assert resets == 9
    chosen = {(e["one_factor.criterion"], e["one_factor.unit"]) for e in episodes}
    assert len(chosen) >= 5  # 12 episodes over 8-9 criteria and 10-12 units: several different picks
    for e in episodes:
        moved = {k for k in ("mass1", "length2", "inertia2", "length3") if k in e and e[k] != 1.0}
        assert len(moved) <= 1, e


@pytest.mark.parametrize("env_id", envs.ENV_IDS)
def test_one_factor_weights_vector_env_equals_single_envs_bit_for_bit(env_id):
    """``one_factor_weights`` in the vector env: row i equals single env i bit for bit, and a zero-weight
    criterion never comes."""
    from envs.randomization import CRITERIA
    spec = dict(SPECS[env_id], one_factor=True, one_factor_weights={"lengths": 5, "action delay": 0})
    _, episodes = _run(env_id, {"randomize": spec, "episode_s": 0.15}, 3, 100)
    picked = [CRITERIA[int(e["one_factor.criterion"])] for e in episodes]
    assert "action delay" not in picked and picked.count("lengths") >= 2, picked
