"""Per-episode randomization (envs.randomization) and the generalization protocol's inside / held-out split."""
import functools
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml
from gymnasium.utils import seeding

import envs  # noqa: F401  (registers the ids)
from envs.models import arm_chain
from envs.params import ArmParams, PendulumParams
from envs.randomization import ONE_FACTOR_KEYS, RandomizationError, check_spec, covers, draw, plant_factors, plant_scales
from eval.run.suites import NOMINAL_CRITERIA, get_suite, merge_kwargs
from train.config import SAFE_LOADER, load_yaml

ARM, PEND = "TwoLinkArmTracking-v0", "DoublePendulumBalance-v0"
RECIPES = Path(__file__).resolve().parent.parent / "agents" / "hyperparams" / "randomized"


@functools.lru_cache(maxsize=1)
def _recipes():
    """{env id: [(file name, env kwargs)]} of the shipped randomized recipes (read once per process: shared,
    not mutated)."""
    out = {}
    for path in sorted(RECIPES.glob("*.yml")):
        for env_id, section in load_yaml(path).items():
            out.setdefault(env_id, []).append((path.name, section["env_kwargs"]))
    return out


def _shipped(env_id):
    """The env kwargs of a task's first recipe that draws all at once (every recipe shares its ranges)."""
    return next(kw for _, kw in _recipes()[env_id] if not kw["randomize"].get("one_factor"))


FULL = {ARM: _shipped(ARM)["randomize"], PEND: _shipped(PEND)["randomize"]}


def test_the_fast_yaml_parser_reads_the_recipes_as_the_python_one(tmp_path):
    """train.config parses yml with libyaml's parser (SAFE_LOADER) under PyYAML's safe constructor: every
    shipped randomized recipe gives the document the pure-Python SafeLoader gives, types included (``!!float
    1.5e5``, nested lists, ``random``), and a file that does not parse still names itself in the error."""
    assert SAFE_LOADER is yaml.CSafeLoader   # PyYAML's wheels carry libyaml; without it the test would compare one parser
    for path in sorted(RECIPES.glob("*.yml")):
        text = path.read_text()
        fast, slow = yaml.load(text, Loader=SAFE_LOADER), yaml.load(text, Loader=yaml.SafeLoader)
        assert fast == slow and repr(fast) == repr(slow), path.name
    bad = tmp_path / "broken.yml"
    bad.write_text("TwoLinkArmTracking-v0:\n  n_envs: [1, 2\n")
    with pytest.raises(yaml.YAMLError, match="broken.yml"):
        load_yaml(bad)


def _rollout(env_id, seed, n_episodes=3, steps=40, **kw):
    env = gym.make(env_id, **kw)
    rng = np.random.default_rng(seed)
    draws, trace = [], []
    obs, info = env.reset(seed=seed)
    for _ in range(n_episodes):
        draws.append(info["randomization"])
        for _ in range(steps):
            obs, r, term, trunc, info = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
            trace.append(np.r_[obs, r])
            assert info["randomization"] == draws[-1]  # every step's info carries the episode's draws
        obs, info = env.reset()
    env.close()
    return draws, np.concatenate(trace)


# ------------------------------------------------------------------------------------------ reproducibility
@pytest.mark.parametrize("env_id", [ARM, PEND])
def test_same_seed_same_draws_and_trace_bit_identical(env_id):
    d1, t1 = _rollout(env_id, 3, randomize=FULL[env_id])
    d2, t2 = _rollout(env_id, 3, randomize=FULL[env_id])
    assert d1 == d2 and np.array_equal(t1, t2)
    d3, _ = _rollout(env_id, 4, randomize=FULL[env_id])
    assert d3 != d1
    assert d1[0] != d1[1]  # a new draw at every reset


@pytest.mark.parametrize("env_id", [ARM, PEND])
def test_draws_within_ranges_and_pulse_probability(env_id):
    spec = check_spec(FULL[env_id], env_id)
    rng = np.random.default_rng(0)
    n = 400
    rows = [draw(rng, spec) for _ in range(n)]
    assert list(rows[0]) == list(rows[1])  # fixed keys, fixed order
    for key in rows[0]:
        x = np.array([r[key] for r in rows])
        if key.startswith("plant_friction"):
            lo, hi = spec["plant_friction"]
        elif key in spec.get("plant", {}):
            lo, hi = spec["plant"][key]
        elif key == "disturbance.phase":
            lo, hi = 0.0, 2 * np.pi
        elif key.startswith(("disturbance.", "obs_noise.")):
            head, sub = key.split(".")
            lo, hi = spec[head][sub]
        elif key.startswith("torque_pulse.torque"):
            lo, hi = spec["torque_pulse"]["torque"][int(key[-1])]
        elif key == "torque_pulse.on":
            lo, hi = 0.0, 1.0
            assert set(np.unique(x)) <= {0.0, 1.0}
            # binomial(400, 0.5): 4 standard deviations are +-0.1
            assert abs(x.mean() - spec["torque_pulse"]["probability"]) < 0.1
        elif key.startswith("torque_pulse."):
            lo, hi = spec["torque_pulse"][key.split(".")[1]]
        else:
            lo, hi = spec[key]
        assert lo <= x.min() and x.max() <= hi, key
        if hi > lo and key != "torque_pulse.on":
            # uniform draws fill their range: 400 draws leave the ends empty by < 3 % with prob. > 1 - 1e-5
            assert x.min() < lo + 0.03 * (hi - lo) and x.max() > hi - 0.03 * (hi - lo), key


def test_randomize_none_leaves_the_generator_and_info_untouched():
    # without randomize the reset's first draw is still the start state: nothing is drawn before it
    env = gym.make(ARM)
    obs, info = env.reset(seed=11)
    rng, _ = seeding.np_random(11)
    q0 = rng.uniform(-np.radians(1.0), np.radians(1.0), size=2)
    assert np.array_equal(info["qpos"], q0)
    assert "randomization" not in info and env.unwrapped.randomization is None
    env.close()
    a = _rollout_plain(PEND, 5)
    b = _rollout_plain(PEND, 5, randomize=None)
    assert np.array_equal(a, b)


def _rollout_plain(env_id, seed, **kw):
    env = gym.make(env_id, **kw)
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = [obs]
    for _ in range(60):
        obs, r, *_ = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
        out.append(np.r_[obs, r])
    env.close()
    return np.concatenate(out)


# ---------------------------------------------------------------------------------------------- the plant
@pytest.mark.parametrize("engine", ["pybullet", "mujoco"])
def test_randomized_plant_equals_the_plant_error_env_bit_for_bit(engine):
    """A drawn plant is the env with the equivalent plant_error (a rebuilt world is a new world)."""
    spec = {"plant": FULL[PEND]["plant"], "plant_friction": FULL[PEND]["plant_friction"]}
    env = gym.make(PEND, randomize=spec, engine=engine)
    q0 = {"qpos": [np.radians(93.0), np.radians(-5.0)]}
    env.reset(seed=2)
    obs, info = env.reset(options=q0)  # a second episode: the world was rebuilt in place once already
    d = info["randomization"]
    u = env.unwrapped
    factors = plant_factors(PendulumParams(), d, PEND)
    assert u.nominal_params == PendulumParams()  # the controllers' model never changes
    assert u.plant_params != u.nominal_params
    ref = gym.make(PEND, plant_error=factors, plant_friction=[d["plant_friction0"], d["plant_friction1"]],
                   engine=engine)
    obs_r, _ = ref.reset(seed=0, options=q0)
    assert np.array_equal(obs, obs_r)
    rng = np.random.default_rng(0)
    for _ in range(100):
        a = rng.uniform(-1, 1, 1).astype(np.float32)
        assert np.array_equal(env.step(a)[0], ref.step(a)[0])
    env.close()
    ref.close()


def test_longer_arm_falls_as_the_model_says():
    """Zero torque from the horizontal, at rest: θ follows θ̈0, the drawn plant's forward dynamics.

    Links × 1.2 (a degenerate range: the draw is exactly 1.2) fall slower than the nominal arm,
    by the factor the model gives (about 1/1.2 for uniform rods).
    """
    out = {}
    for name, kw in (("nominal", {}), ("long", {"randomize": {"plant": {"length1": [1.2, 1.2],
                                                                        "length2": [1.2, 1.2]}}})):
        env = gym.make(ARM, disturbance=None, **kw)
        env.reset(seed=0, options={"qpos": [0.0, 0.0]})
        for _ in range(4):  # 20 ms
            obs, *_ = env.step(np.zeros(2, np.float32))
        p = env.unwrapped.plant_params
        acc = arm_chain(p).forward_dynamics(np.zeros(2), np.zeros(2), np.zeros(2))
        # PyBullet's semi-implicit Euler at dt = 1 ms: θ_n = θ̈0·dt²·n(n+1)/2 after n = 20 steps, plus
        # O(t³) terms from the changing configuration (measured 3e-5 relative at 20 ms)
        np.testing.assert_allclose(obs[:2], acc * 1e-3**2 * 20 * 21 / 2, rtol=3e-4)
        out[name] = (obs[:2], p)
        env.close()
    assert out["long"][1].l1 == pytest.approx(1.2 * ArmParams().l1) and out["long"][1].m1 == ArmParams().m1
    ratio = out["long"][0][0] / out["nominal"][0][0]
    assert 0.75 < ratio < 0.9  # a longer link falls slower (1/1.2 = 0.83 for one rod)


@pytest.mark.parametrize("env_id", [ARM, PEND])
def test_plant_scales_are_the_robustness_suites_plant_conditions(env_id):
    """Each plant scale at the suite's factor gives that condition's plant_error exactly."""
    nominal = PendulumParams() if env_id == PEND else ArmParams()
    sc = next(s for s in get_suite("robustness")["scenarios"] if s["env_id"] == env_id)
    seen = 0
    for cond in sc["conditions"]:
        pe = cond["kwargs"].get("plant_error")
        if not pe:
            continue
        scale, tag = cond["name"].split("-x")
        got = plant_factors(nominal, {scale: float(tag)}, env_id)
        assert set(got) == set(pe), cond["name"]
        for k in pe:
            assert got[k] == pytest.approx(pe[k], rel=1e-11), (cond["name"], k)
        seen += 1
    assert seen == len(plant_scales(env_id)) * 2


def test_per_episode_actuator_and_disturbance_values_are_applied():
    spec = {"disturbance": {"amplitude": [10.0, 20.0], "frequency_hz": [0.2, 0.8], "phase": "random"},
            "obs_noise": {"angle": [0.01, 0.02]}, "action_delay_s": [0.012, 0.018], "torque_lag_s": [0.01, 0.02],
            "torque_pulse": {"probability": 1.0, "time_s": [1.0, 2.0], "duration_s": [0.1, 0.2],
                             "torque": [[5.0, 6.0], [1.0, 2.0]]}}
    env = gym.make(ARM, randomize=spec)
    _, info = env.reset(seed=1)
    u, d = env.unwrapped, info["randomization"]
    assert u.disturbance.amplitude == d["disturbance.amplitude"] and u.dist_phase == d["disturbance.phase"]
    assert u.obs_noise == (d["obs_noise.angle"], 0.0)
    assert u.delay_steps == 3  # 12-18 ms at 200 Hz
    assert u.torque_lag_s == d["torque_lag_s"]
    assert u.pulse[0] == d["torque_pulse.time_s"] and u.pulse[2][1] == d["torque_pulse.torque1"]
    env.close()


# ---------------------------------------------------------------------------------------------- bad input
@pytest.mark.parametrize("spec,words", [
    ({"plants": {}}, ["plants", "valid"]),
    ({"plant": {"inertia1": [0.9, 1.1]}}, ["inertia1", "valid"]),          # the arm's rods have no inertia scale
    ({"plant": {"mass1": [1.2, 0.8]}}, ["plant.mass1", "low <= high"]),
    ({"plant": {"mass1": [0.0, 1.1]}}, ["plant.mass1", "> 0"]),
    ({"obs_noise": {"angle": [-0.1, 0.1]}}, ["obs_noise.angle", ">= 0"]),
    ({"obs_noise": [0.0, 0.1]}, ["obs_noise", "dict"]),
    ({"action_delay_s": 0.02}, ["action_delay_s", "range"]),
    ({"disturbance": {"phase": 1.0}}, ["disturbance.phase", "random"]),
    ({"torque_pulse": {"probability": 1.5, "time_s": [1, 2], "duration_s": [0.1, 0.2], "torque": [[0, 1], [0, 1]]}},
     ["torque_pulse.probability"]),
    ({"torque_pulse": {"probability": 0.5, "time_s": [1, 2], "duration_s": [0.1, 0.2], "torque": [[0, 1]]}},
     ["torque_pulse.torque", "2 ranges"]),
    ({"torque_pulse": {"probability": 0.5}}, ["torque_pulse", "missing"]),
])
def test_bad_specs_refused_by_name(spec, words):
    with pytest.raises(RandomizationError) as e:
        gym.make(ARM, randomize=spec)
    for w in words:
        assert w in str(e.value)


def test_disturbance_randomized_without_disturbance_refused():
    with pytest.raises(RandomizationError, match="disturbance=None"):
        gym.make(PEND, disturbance=None, randomize={"disturbance": {"amplitude": [0.0, 10.0]}})


# ------------------------------------------------------------------------------- the generalization protocol
def test_randomized_recipes_of_a_task_share_its_ranges():
    """One training distribution per task (the protocol's inside / held-out split depends on it)."""
    for env_id, rows in _recipes().items():
        # drawn all at once or one factor at a time: the same ranges
        specs = {yaml.safe_dump({k: v for k, v in kw["randomize"].items() if k not in ONE_FACTOR_KEYS}) for _, kw in rows}
        assert len(specs) == 1, (env_id, [name for name, _ in rows])


# The split chosen before training (docs/statistics.md, "Generalization: inside and held-out conditions"):
# inside = the lower half of every sweep (amplitude <= 1.25x, 0.1-1 Hz, plant x0.75, the two smaller
# friction, noise, delay, lag and pulse levels), held out = beyond every range.
HELD_OUT = {
    ARM: {"amp-1.5x", "amp-2x", "freq-2Hz", "freq-4Hz", "mass1-x1.25", "length1-x1.25", "mass2-x1.25",
          "length2-x1.25", "friction-20", "noise-0.01-0.1", "delay-40ms", "lag-40ms", "pulse-50-25Nm",
          "pulse-100-50Nm"},
    PEND: {f"amp-{a}x-freq-{f}Hz" for a in ("0.5", "1") for f in ("2", "4")}
    | {f"amp-{a}x-freq-{f}Hz" for a in ("1.5", "2") for f in ("0.1", "0.25", "0.5", "1", "2", "4")}
    | {f"{k}{i}-x1.25" for k in ("mass", "length", "inertia") for i in (1, 2, 3)}
    | {"friction-0.02", "noise-0.01-0.1", "delay-40ms", "lag-40ms", "pulse-0.2Nm"},
}


@pytest.mark.parametrize("env_id", [ARM, PEND])
def test_shipped_ranges_split_the_robustness_conditions(env_id):
    train = _shipped(env_id)
    sc = next(s for s in get_suite("robustness")["scenarios"] if s["env_id"] == env_id)
    inside, held, per_criterion = set(), set(), {}
    for cond in sc["conditions"]:
        kw = merge_kwargs(sc["base"], cond["kwargs"])
        ok = covers(train["randomize"], kw, env_id, train_kwargs=train)
        (inside if ok else held).add(cond["name"])
        for c in cond["criteria"]:
            per_criterion.setdefault(c, [0, 0])[0 if ok else 1] += 1
    assert held == HELD_OUT[env_id]
    assert "nominal" in inside
    assert 0.4 <= len(inside) / (len(inside) + len(held)) <= 0.6  # roughly half inside (arm 19/33, pendulum 28/58)
    for c, (n_in, n_out) in per_criterion.items():
        assert n_out >= 1 and n_in >= 2, c  # every criterion: held-out conditions, and more than the nominal inside
    # without the ranges only the nominal point is inside
    bare = {k: v for k, v in train.items() if k != "randomize"}
    none_inside = {c["name"] for c in sc["conditions"]
                   if covers(None, merge_kwargs(sc["base"], c["kwargs"]), env_id, train_kwargs=bare)}
    assert none_inside == set()  # the suite's random phase is outside a fixed-phase training


@pytest.mark.parametrize("env_id", [ARM, PEND])
def test_the_fresh_suite_is_held_out_and_new(env_id):
    """robustness-fresh (docs/statistics.md, "A second held-out set"): one condition per criterion of the
    robustness suite (inertias aside), each held out of the shipped ranges and at a level the robustness suite
    does not run; the nominal condition, inside, counts for no criterion."""
    train = _shipped(env_id)
    fresh = next(s for s in get_suite("robustness-fresh")["scenarios"] if s["env_id"] == env_id)
    robust = next(s for s in get_suite("robustness")["scenarios"] if s["env_id"] == env_id)
    assert fresh["base"] == robust["base"] and fresh["episodes"] == robust["episodes"]
    inside = {c["name"] for c in fresh["conditions"]
              if covers(train["randomize"], merge_kwargs(fresh["base"], c["kwargs"]), env_id, train_kwargs=train)}
    assert inside == {"nominal"}
    crit = [k for c in fresh["conditions"] for k in c["criteria"]]
    assert sorted(crit) == sorted(set(crit)) == sorted(set(NOMINAL_CRITERIA))   # one condition each
    old = [merge_kwargs(robust["base"], c["kwargs"]) for c in robust["conditions"]]
    assert not any(merge_kwargs(fresh["base"], c["kwargs"]) in old for c in fresh["conditions"] if c["criteria"])


def test_covers_edges():
    r = {"action_delay_s": [0.0, 0.025], "disturbance": {"amplitude": [0.0, 30.0], "phase": "random"}}
    assert covers(r, {"action_delay_s": 0.025}, PEND)
    assert not covers(r, {"action_delay_s": 0.0251}, PEND)
    assert covers(r, {"disturbance": None}, PEND)               # a held link: amplitude 0
    assert not covers(r, {"disturbance": {"frequency_hz": 1.0}}, PEND)  # frequency not randomized: 0.5 Hz only
    assert not covers(r, {"torque_lag_s": 0.01}, PEND)
    assert not covers(r, {"params": {"m1": 0.5}}, PEND)          # a changed nominal model is never inside
    assert not covers(r, {"plant_error": {"lc1": 1.1}}, PEND)    # lc apart from l: no scale reaches it
    assert not covers(r, {"disturbance": {"mass": 3.0}}, ARM)    # another payload
    assert covers(r, {"disturbance": {"amplitude": 20.0}}, ARM)


def test_train_and_sweep_read_the_randomized_recipes(tmp_path):
    """python -m train and train.sweep pass the randomize block through as an env kwarg; the periodic
    evaluation stays on the nominal task."""
    from train.run import TrainArgs, make_config
    from train.sweeps.load import load_sweep
    from train.sweeps.overrides import apply_overrides
    conf = str(RECIPES / "sac.yml")
    cfg, _ = make_config(TrainArgs(algo="sac", env=PEND, seed=0, conf_file=conf, out=str(tmp_path / "run")))
    assert cfg["env_kwargs"]["randomize"] == FULL[PEND]
    assert "randomize" not in cfg["eval_env_kwargs"] and "randomize" not in cfg["policy_env_kwargs"]
    assert not (tmp_path / "run").exists()  # make_config writes nothing
    _, ekw = apply_overrides("sac", PEND, conf, {"learning_rate": 1e-3, "env_kwargs.control_hz": 50.0})
    assert ekw["randomize"] == FULL[PEND]
    sweep = tmp_path / "s.yml"
    sweep.write_text(yaml.safe_dump({"name": "rand", "algo": "sac", "env_id": PEND, "conf_file": conf, "seeds": [20],
                                     "timesteps": 4000, "num_samples": 1, "metric": "score", "mode": "max",
                                     "search": {"learning_rate": {"loguniform": [2e-4, 2e-3]}}}))
    sw = load_sweep(sweep)
    assert sw.conf_file == str(Path(conf).resolve())


def test_generalization_summary_splits_a_robustness_run(tmp_path):
    """eval.stats.generalization scores each side on its own conditions (a synthetic results.csv)."""
    from eval.stats.generalization import markdown, summarize
    sc = next(s for s in get_suite("robustness")["scenarios"] if s["env_id"] == ARM)
    fields = ["task", "scenario", "controller", "kind", "condition", "episodes", "success_rate_mean",
              "rms_error_deg_mean"]
    with open(tmp_path / "results.csv", "w") as f:
        f.write(",".join(fields) + "\n")
        for c in sc["conditions"]:
            held = c["name"] in HELD_OUT[ARM]
            f.write(f"{ARM},{sc['name']},x,agent,{c['name']},{3 if held else 2},{0.0 if held else 1.0},"
                    f"{0.3 if held else 0.1}\n")
    (row,) = summarize(tmp_path)[ARM]
    assert (row["inside_conditions"], row["held_out_conditions"]) == (19, 14)
    assert row["inside_overall"] == 1.0 and row["held_out_overall"] == 0.0 and row["gap"] == 1.0
    assert row["inside_error_ratio_median"] == 1.0 and row["held_out_error_ratio_median"] == pytest.approx(3.0)
    assert "| x | agent | 1 | 0 | 1 |" in markdown({ARM: [row]})
    # a robustness-fresh run (its results.json names the suite): nominal inside, the nine others held out
    fresh = next(s for s in get_suite("robustness-fresh")["scenarios"] if s["env_id"] == ARM)
    (tmp_path / "results.json").write_text('{"suite": "robustness-fresh"}')
    with open(tmp_path / "results.csv", "w") as f:
        f.write(",".join(fields) + "\n")
        for c in fresh["conditions"]:
            f.write(f"{ARM},{fresh['name']},x,agent,{c['name']},10,{0.5 if c['criteria'] else 1.0},0.2\n")
    (row,) = summarize(tmp_path)[ARM]
    assert (row["inside_conditions"], row["held_out_conditions"]) == (1, 9)
    assert row["held_out_overall"] == 0.5 and row["inside_overall"] is None and "gap" not in row
    (tmp_path / "results.json").write_text('{"suite": "paper"}')
    with pytest.raises(ValueError, match="a 'paper' run; the inside / held-out split is of the"):
        summarize(tmp_path)


# ------------------------------------------------------------------------------------ one factor at a time
@pytest.mark.parametrize("env_id", [ARM, PEND])
def test_one_factor_applies_one_unit_and_the_env_values_elsewhere(env_id):
    """``one_factor``: every episode moves one unit (one link's scale, or one other criterion) off the env's own
    values, the env runs with exactly the values in the info (none left over from an earlier episode), the
    criteria come about equally often, and the drawn value is the all-at-once draw of the same stream."""
    from envs.randomization import CRITERIA, units
    spec = check_spec(dict(FULL[env_id], one_factor=True), env_id)
    groups = units(spec)
    assert set(CRITERIA) == set(NOMINAL_CRITERIA) | {"inertias"}  # the robustness suite's criteria, named alike
    assert list(groups) == [c for c in CRITERIA if c != "inertias" or env_id == PEND]
    env = gym.make(env_id, randomize=spec, engine="analytic")
    u = env.unwrapped
    neutral = dict(u._neutral)
    counts = dict.fromkeys(groups, 0)
    _, info = env.reset(seed=5)
    for _ in range(300):
        d = info["randomization"]
        crit = CRITERIA[int(d["one_factor.criterion"])]
        unit = groups[crit][int(d["one_factor.unit"])]
        counts[crit] += 1
        for k, v in d.items():
            if k.startswith("one_factor.") or k == "disturbance.phase":
                continue
            own = neutral.get(k, 1.0)
            in_unit = k == unit or k.startswith(unit + ".") or (unit == "plant_friction" and k.startswith(unit))
            if not in_unit:
                assert v == own, (crit, k, v, own)
        # what the env runs with is the info's draws
        assert u.delay_steps == int(round(d["action_delay_s"] / u.dt)) and u.torque_lag_s == d["torque_lag_s"]
        assert u.obs_noise == (d["obs_noise.angle"], d["obs_noise.rate"])
        assert (u.disturbance.amplitude, u.disturbance.frequency_hz) == (d["disturbance.amplitude"],
                                                                         d["disturbance.frequency_hz"])
        assert tuple(u.plant_params.friction) == (d["plant_friction0"], d["plant_friction1"])
        assert (u.pulse is not None) == bool(d["torque_pulse.on"])
        _, info = env.reset()
    env.close()
    # binomial(300, 1/k) for k = 9-10 criteria: mean 30-33, sd <= 5.5; 4 sd below the mean is >= 8
    assert min(counts.values()) >= 8, counts
    # the same stream as all at once: the picked unit's value is the all-at-once draw of the same generator
    rng_a, rng_b = np.random.default_rng(9), np.random.default_rng(9)
    all_at_once = draw(rng_a, {k: v for k, v in spec.items() if k not in ONE_FACTOR_KEYS}, neutral=None)
    one = draw(rng_b, spec, neutral=neutral)
    crit = CRITERIA[int(one["one_factor.criterion"])]
    unit = groups[crit][int(one["one_factor.unit"])]
    picked = [k for k in all_at_once if k == unit or k.startswith(unit)]
    assert picked and all(one[k] == all_at_once[k] for k in picked)
    assert one["disturbance.phase"] == all_at_once["disturbance.phase"]


@pytest.mark.parametrize("env_id", [ARM, PEND])
def test_one_factor_ranges_split_the_robustness_conditions_alike_and_refuse_combinations(env_id):
    """The suite's conditions move one quantity each, so the one-factor ranges split them as the all-at-once
    ranges do; a condition that moves two quantities is inside all at once but not one at a time."""
    train = _shipped(env_id)
    one = dict(train["randomize"], one_factor=True)
    sc = next(s for s in get_suite("robustness")["scenarios"] if s["env_id"] == env_id)
    for cond in sc["conditions"]:
        kw = merge_kwargs(sc["base"], cond["kwargs"])
        assert covers(one, kw, env_id, train_kwargs=train) == covers(train["randomize"], kw, env_id,
                                                                     train_kwargs=train), cond["name"]
    both = merge_kwargs(sc["base"], {"plant_error": {"m1": 0.8} if env_id == ARM else {"m1": 0.8, "I1": 0.8},
                                     "action_delay_s": 0.01})
    assert covers(train["randomize"], both, env_id, train_kwargs=train)
    assert not covers(one, both, env_id, train_kwargs=train)


@pytest.mark.parametrize("env_id", [ARM, PEND])
def test_one_factor_weights_pick_criteria_in_proportion_and_leave_the_stream_alone(env_id):
    """``one_factor_weights``: unit weights give the unweighted draws bit for bit; other weights change only
    which criterion the same uniform picks (every drawn value, the unit's index rule and the next episode's
    draws stay those of the unweighted stream), criteria come in proportion to their weights, a zero weight
    is never picked, and the inside / held-out split does not read the weights."""
    from envs.randomization import CRITERIA, units
    base = check_spec(dict(FULL[env_id], one_factor=True), env_id)
    crits = list(units(base))
    neutral = _neutral(env_id)
    ones = check_spec(dict(FULL[env_id], one_factor=True, one_factor_weights={c: 1 for c in crits}), env_id)
    weights = {"lengths": 4.0, "masses": 2.0, "friction": 0.0}
    weighted = check_spec(dict(FULL[env_id], one_factor=True, one_factor_weights=weights), env_id)
    assert list(weighted["one_factor_weights"]) == crits   # every criterion, in CRITERIA order, 1.0 by default
    assert weighted["one_factor_weights"]["torque lag"] == 1.0 and weighted["one_factor_weights"]["friction"] == 0.0
    r0, r1, r2, r3 = (np.random.default_rng(5) for _ in range(4))
    counts = dict.fromkeys(crits, 0)
    n = 2000
    ranges = {k: v for k, v in base.items() if k not in ONE_FACTOR_KEYS}
    for _ in range(n):
        a, b, w = draw(r0, base, neutral=neutral), draw(r1, ones, neutral=neutral), draw(r2, weighted, neutral=neutral)
        assert a == b
        # the unweighted pick is int(u · n) of the uniform after the value draws (the form before the weights)
        draw(r3, ranges)
        u, v = r3.uniform(), r3.uniform()
        assert CRITERIA[int(a["one_factor.criterion"])] == crits[int(u * len(crits))]
        assert int(a["one_factor.unit"]) == int(v * len(units(base)[crits[int(u * len(crits))]]))
        assert set(w) == set(a) and w["disturbance.phase"] == a["disturbance.phase"]
        crit = CRITERIA[int(w["one_factor.criterion"])]
        counts[crit] += 1
        # the unit within the criterion comes from the same (second) uniform as the unweighted draw's
        us = units(weighted)[crit]
        unit = us[int(w["one_factor.unit"])]
        moved = [k for k in w if k.startswith(unit)]
        assert moved
    assert counts["friction"] == 0
    total = sum(weighted["one_factor_weights"].values())
    for c in crits:   # binomial(2000, p): 4.5 sd either side of the expected count
        p = weighted["one_factor_weights"][c] / total
        assert abs(counts[c] - n * p) <= 4.5 * np.sqrt(n * p * (1 - p)) + 1e-9, (c, counts[c], n * p)
    # the stream after the weighted draws is the unweighted one's: the same number of uniforms per episode
    assert r0.uniform() == r2.uniform()
    # the ranges, so the split, are the same with and without weights
    sc = next(s for s in get_suite("robustness")["scenarios"] if s["env_id"] == env_id)
    train = _shipped(env_id)
    for cond in sc["conditions"]:
        kw = merge_kwargs(sc["base"], cond["kwargs"])
        assert covers(weighted, kw, env_id, train_kwargs=train) == covers(base, kw, env_id, train_kwargs=train)


def _neutral(env_id):
    """The env's own value of every flat draw key (what an unpicked unit runs with), from the env itself."""
    env = gym.make(env_id, engine="analytic", randomize=dict(FULL[env_id], one_factor=True))
    neutral = dict(env.unwrapped._neutral)
    env.close()
    return neutral


@pytest.mark.parametrize("spec,words", [
    ({"action_delay_s": [0.0, 0.02], "one_factor": "yes"}, "one_factor: expected true or false"),
    ({"disturbance": {"phase": "random"}, "one_factor": True}, "no criterion to pick from"),
    ({"action_delay_s": [0.0, 0.02], "one_factor_weights": {"action delay": 2}}, "only with one_factor: true"),
    ({"action_delay_s": [0.0, 0.02], "one_factor": True, "one_factor_weights": {"lengths": 2}},
     r"\['lengths'\] not criteria this spec randomizes"),
    ({"action_delay_s": [0.0, 0.02], "torque_lag_s": [0.0, 0.02], "one_factor": True,
      "one_factor_weights": {"torque lag": -1}}, r"one_factor_weights\['torque lag'\]: expected a finite number >= 0"),
    ({"action_delay_s": [0.0, 0.02], "one_factor": True, "one_factor_weights": {"action delay": True}},
     "expected a finite number >= 0"),
    ({"action_delay_s": [0.0, 0.02], "one_factor": True, "one_factor_weights": {"action delay": 0}},
     "every weight is 0"),
    ({"action_delay_s": [0.0, 0.02], "one_factor": True, "one_factor_weights": [2]}, "expected a dict"),
])
def test_bad_one_factor_specs_refused_by_name(spec, words):
    with pytest.raises(RandomizationError, match=words):
        check_spec(spec, PEND)
