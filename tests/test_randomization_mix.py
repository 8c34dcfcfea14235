"""The nominal share of the randomization curriculum (agents.wrappers.RandomizationCurriculum's ``nominal_share``,
its batched form VectorRandomizationCurriculum) and the vector env's per-row fraction
(envs.vector.PlanarRobotVectorEnv.set_randomize_fraction(fraction, rows))."""
import gymnasium as gym
import numpy as np
import pytest
import yaml

import envs  # noqa: F401
from agents.wrappers import RandomizationCurriculum, apply_wrappers
from agents.wrappers.vector import VectorRandomizationCurriculum, apply_vector_wrappers
from envs.randomization import RandomizationError, draw, narrow

ARM = "TwoLinkArmTracking-v0"
with open("agents/hyperparams/randomized/ppo.yml") as _f:
    SPEC = yaml.safe_load(_f)[ARM]["env_kwargs"]["randomize"]   # the shipped arm ranges
NAME = "agents.wrappers.RandomizationCurriculum"
# the draws narrow(spec, 0, centre=the task's values) does not pin (a random phase stays random; the push's onset,
# length and torques keep their ranges, its probability is 0): every other key is the task's own value
FREE = {"disturbance.phase", "torque_pulse.time_s", "torque_pulse.duration_s", "torque_pulse.torque0",
        "torque_pulse.torque1"}
TASK = gym.make(ARM, engine="analytic", randomize=SPEC).unwrapped.task_centre
NOMINAL = {k: v for k, v in draw(np.random.default_rng(0), narrow(SPEC, 0.0, ARM, centre=TASK)).items()
           if k not in FREE}


def _single(share=None, episode_s=1.0, **kw):
    cur = dict(kw, nominal_share=share) if share is not None else kw
    env = gym.make(ARM, engine="analytic", randomize=SPEC, episode_s=episode_s)
    return apply_wrappers(env, [{NAME: cur}])


def _vector(n, share, episode_s=1.0, mode="disabled", **kw):
    v = gym.make_vec(ARM, num_envs=n, vectorization_mode="vector_entry_point", autoreset_mode=mode,
                     randomize=SPEC, episode_s=episode_s)
    return apply_vector_wrappers(v, [{NAME: dict(kw, nominal_share=share)}])


def _is_nominal(d):
    return all(d[k] == v for k, v in NOMINAL.items())


def test_nominal_values_are_the_centres():
    """What a nominal-share episode draws on the shipped ranges: the task itself (the arm's defaults, envs/arm.py:
    the payload swung 45 deg at 0.5 Hz; nominal plant, no friction, noise, delay, lag or push), not the ranges'
    low ends (a payload at rest) that fraction 0 alone gives."""
    assert TASK["disturbance.amplitude"] == 45.0 and TASK["disturbance.frequency_hz"] == 0.5
    low = draw(np.random.default_rng(0), narrow(SPEC, 0.0, ARM))
    assert (low["disturbance.amplitude"], low["disturbance.frequency_hz"]) == (0.0, 0.1)
    assert NOMINAL == {"mass1": 1.0, "length1": 1.0, "mass2": 1.0, "length2": 1.0, "plant_friction0": 0.0,
                       "plant_friction1": 0.0, "disturbance.amplitude": 45.0, "disturbance.frequency_hz": 0.5,
                       "obs_noise.angle": 0.0, "obs_noise.rate": 0.0, "action_delay_s": 0.0, "torque_lag_s": 0.0,
                       "torque_pulse.on": 0.0}


def test_share_zero_is_todays_wrapper_bit_for_bit():
    """nominal_share 0 (given) and the wrapper without the argument: the same draws and observations over a
    ramp of episodes, and the share's generator untouched (no number drawn)."""
    a, b = _single(None, 0.05, start_fraction=0.2, ramp_steps=25), _single(0.0, 0.05, start_fraction=0.2,
                                                                          ramp_steps=25)
    rng = np.random.default_rng(3)
    for ep in range(4):
        (oa, ia), (ob, ib) = (a.reset(seed=5), b.reset(seed=5)) if ep == 0 else (a.reset(), b.reset())
        assert np.array_equal(oa, ob) and ia["randomization"] == ib["randomization"]
        assert not a.last_nominal and not b.last_nominal
        for _ in range(10):
            act = rng.uniform(-1, 1, 2).astype(np.float32)
            assert np.array_equal(a.step(act)[0], b.step(act)[0])
    assert b._rng.bit_generator.state == np.random.default_rng(5).bit_generator.state
    # batched: one fraction for the whole batch, no generator touched
    v = _vector(3, 0.0, 0.05, start_fraction=0.2, ramp_steps=25)
    v.reset(seed=5)
    assert v.unwrapped.randomize_fractions.tolist() == [0.2] * 3 and not v.last_nominal.any()
    assert all(g.bit_generator.state == np.random.default_rng(0).bit_generator.state for g in v._rngs)


def _many_resets(share, n=400, seed=11):
    env = _single(share, start_fraction=1.0, ramp_steps=1)
    flags, draws = [], []
    for k in range(n):
        _, info = env.reset(seed=seed) if k == 0 else env.reset()
        flags.append(env.last_nominal)
        draws.append(info["randomization"])
    return flags, draws


def test_share_half_draws_about_half_the_episodes_nominal():
    """400 resets at share 0.5: the nominal count is Binomial(400, 0.5), sd 10, so 200 ± 40 (4 sd; a
    correct wrapper fails it with probability 6e-5, and this seed is fixed anyway); the nominal episodes
    draw exactly the nominal values, the others never (a plant scale of exactly 1.0 has probability 0).
    The env's own draws keep their place in its stream: the random phase, drawn whatever the fraction, is
    the share-0 run's episode for episode."""
    flags, draws = _many_resets(0.5)
    k = sum(flags)
    assert 160 <= k <= 240, k
    assert all(_is_nominal(d) == f for d, f in zip(draws, flags))
    assert all(d["mass1"] != 1.0 and d["torque_lag_s"] > 0.0 for d, f in zip(draws, flags) if not f)
    _, base = _many_resets(0.0)
    assert not any(_is_nominal(d) for d in base)
    # the wrapper draws nothing from the env's generator: the env alone, set to each episode's fraction, draws
    # the same episodes (the env's own stream depends on the fraction only through the env's draws, e.g. no
    # observation noise draws at fraction 0)
    env = gym.make(ARM, engine="analytic", randomize=SPEC, episode_s=1.0)
    for k, (f, d) in enumerate(zip(flags, draws)):
        env.unwrapped.set_randomize_fraction(0.0, centre="task") if f else env.unwrapped.set_randomize_fraction(1.0)
        assert (env.reset(seed=11) if k == 0 else env.reset())[1]["randomization"] == d
    # share 1: every episode nominal; a quarter: 100 ± 35 (sd √(400·0.25·0.75) = 8.7, 4 sd)
    assert all(_many_resets(1.0, n=20)[0])
    assert 65 <= sum(_many_resets(0.25)[0]) <= 135


def test_same_seed_same_sequence():
    f1, d1 = _many_resets(0.5, n=60, seed=2)
    f2, d2 = _many_resets(0.5, n=60, seed=2)
    f3, _ = _many_resets(0.5, n=60, seed=3)
    assert f1 == f2 and d1 == d2 and f1 != f3
    # a seeded reset reseeds the decisions: the same first decisions again
    env = _single(0.5, start_fraction=1.0, ramp_steps=1)

    def ten():
        out = []
        for k in range(10):
            env.reset(seed=2) if k == 0 else env.reset()
            out.append(env.last_nominal)
        return out
    assert ten() == ten() == f1[:10]


def test_batched_equals_single_row_by_row_with_partial_resets():
    """Env i of the batched wrapper (disabled autoreset, the training mode) decides and draws as the single
    wrapper over env i with seed + i: through a ramp, partial resets, and a second seeded reset."""
    n, seed = 4, 7
    v = _vector(n, 0.5, start_fraction=0.3, ramp_steps=30)
    singles = [_single(0.5, start_fraction=0.3, ramp_steps=30) for _ in range(n)]
    rng = np.random.default_rng(1)
    plan = [("seed", None), ("mask", [True, False, True, False]), ("mask", [False, True, True, True]),
            ("all", None), ("mask", [True, True, False, False]), ("seed", None), ("mask", [False, False, False, True]),
            ("mask", [True, False, True, True])]
    seen = np.zeros(2, int)
    for how, m in plan:
        if how == "seed":
            obs, info = v.reset(seed=seed)
            rows, outs = np.ones(n, bool), [s.reset(seed=seed + i) for i, s in enumerate(singles)]
        else:
            rows = np.ones(n, bool) if how == "all" else np.array(m)
            obs, info = v.reset(options={"reset_mask": rows}) if how == "mask" else v.reset()
            outs = [s.reset() if rows[i] else None for i, s in enumerate(singles)]
        for i in np.flatnonzero(rows):
            o, inf = outs[i]
            assert np.array_equal(obs[i], o)
            r = info["randomization"]
            assert {k: r[k][i] for k in inf["randomization"]} == inf["randomization"]
            assert v.last_nominal[i] == singles[i].last_nominal == _is_nominal(inf["randomization"])
            seen[int(v.last_nominal[i])] += 1
        for _ in range(6):
            act = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
            o = v.step(act)[0]
            for i, s in enumerate(singles):
                assert np.array_equal(o[i], s.step(act[i])[0])
    assert seen.min() >= 3, seen   # both kinds of episode were compared (measured: 15 and 8 of 23)
    # each env's fraction is what its last reset drew with: 0 for the nominal rows
    assert np.array_equal(v.unwrapped.randomize_fractions == 0.0, v.last_nominal)


@pytest.mark.parametrize("mode", ["next_step", "same_step"])
def test_batched_under_autoreset_decides_as_the_single_wrapper(mode):
    """Under an autoreset mode the decision of an env's next episode is drawn ahead; env i's episodes are
    still the single wrapper's over env i (episodes of 10 steps, autoresets every 10 or 11 steps).  The whole
    ranges from the start (the shipped recipes' start_fraction 1): under autoreset the batch's step count, which
    a ramp follows, is not each env's (next_step counts the resetting step, same_step resets before the count)."""
    n, seed = 3, 20
    v = _vector(n, 0.5, 0.05, mode=mode, start_fraction=1.0, ramp_steps=1)
    singles = [_single(0.5, 0.05, start_fraction=1.0, ramp_steps=1) for _ in range(n)]
    obs, info = v.reset(seed=seed)
    eps = [[s.reset(seed=seed + i)[1]["randomization"]] for i, s in enumerate(singles)]
    flags = [[s.last_nominal] for s in singles]
    assert v.last_nominal.tolist() == [f[0] for f in flags]
    done = np.zeros(n, bool)
    act = np.zeros((n, 2), np.float32)
    for t in range(60):
        o, r, te, tr, inf = v.step(act)
        for i, s in enumerate(singles):
            if mode == "next_step" and done[i]:
                oi, ii = s.reset()
                eps[i].append(ii["randomization"])
                flags[i].append(s.last_nominal)
                assert v.last_nominal[i] == s.last_nominal
                assert {k: inf["randomization"][k][i] for k in ii["randomization"]} == ii["randomization"]
                continue
            oi, ri, tei, tri, ii = s.step(act[i])
            if mode == "same_step" and (tei or tri):
                oi, ii = s.reset()
                flags[i].append(s.last_nominal)
                assert v.last_nominal[i] == s.last_nominal
                assert {k: inf["randomization"][k][i] for k in ii["randomization"]} == ii["randomization"]
            assert np.array_equal(o[i], oi)
        done = np.asarray(te) | np.asarray(tr)
    assert all(len(f) >= 5 for f in flags) and any(True in f for f in flags) and any(False in f for f in flags)


@pytest.mark.parametrize("bad", [-0.1, 1.5, "a", True, None, float("nan")])
def test_bad_nominal_share_is_named(bad):
    env = gym.make(ARM, engine="analytic", randomize=SPEC)
    with pytest.raises(RandomizationError, match="nominal_share"):
        RandomizationCurriculum(env, nominal_share=bad)
    v = gym.make_vec(ARM, num_envs=2, vectorization_mode="vector_entry_point", autoreset_mode="disabled",
                     randomize=SPEC)
    with pytest.raises(RandomizationError, match="nominal_share"):
        VectorRandomizationCurriculum(v, nominal_share=bad)


def test_evaluation_turns_the_share_off():
    """apply_wrappers(evaluation=True) (the periodic evaluation env): EVAL_OFF's whole ranges and no share."""
    assert RandomizationCurriculum.EVAL_OFF == {"start_fraction": 1.0, "nominal_share": 0.0}
    spec = [{NAME: {"start_fraction": 1.0, "ramp_steps": 1, "nominal_share": 1.0}}]
    ev = apply_wrappers(gym.make(ARM, engine="analytic", randomize=SPEC), spec, evaluation=True)
    for k in range(5):
        ev.reset(seed=0) if k == 0 else ev.reset()
        assert ev.nominal_share == 0.0 and not ev.last_nominal and ev.unwrapped.randomize_fraction == 1.0
    v = gym.make_vec(ARM, num_envs=2, vectorization_mode="vector_entry_point", autoreset_mode="disabled",
                     randomize=SPEC)
    vev = apply_vector_wrappers(v, spec, evaluation=True)
    vev.reset(seed=0)
    assert vev.nominal_share == 0.0 and not vev.last_nominal.any()
    # training: share 1, every episode nominal
    tr = apply_wrappers(gym.make(ARM, engine="analytic", randomize=SPEC), spec)
    assert _is_nominal(tr.reset(seed=0)[1]["randomization"]) and tr.last_nominal


def test_per_row_fraction_in_the_vector_env():
    """set_randomize_fraction(f, rows): only those envs' next resets narrow; randomize_fractions per env,
    randomize_fraction the largest; one narrowed spec object per distinct fraction."""
    v = gym.make_vec(ARM, num_envs=3, vectorization_mode="vector_entry_point", autoreset_mode="disabled",
                     randomize=SPEC)
    u = v.unwrapped
    u.set_randomize_fraction(0.0, np.array([True, False, True]), centre="task")
    assert u.randomize_fractions.tolist() == [0.0, 1.0, 0.0] and u.randomize_fraction == 1.0
    assert u._row_specs[0] is u._row_specs[2] and u._row_specs[1] is u.randomize_spec
    _, info = v.reset(seed=0)
    nom = [all(info["randomization"][k][i] == x for k, x in NOMINAL.items()) for i in range(3)]
    assert nom == [True, False, True]
    u.set_randomize_fraction(0.0, np.array([False, True, False]))   # no centre: the ranges' low ends
    _, info = v.reset(seed=1)
    assert info["randomization"]["disturbance.amplitude"].tolist()[1] == 0.0
    assert info["randomization"]["disturbance.amplitude"].tolist()[0] == 45.0
    u.set_randomize_fraction(0.5)
    assert u.randomize_fractions.tolist() == [0.5] * 3 and u.randomize_fraction == 0.5
    for f in np.linspace(0, 1, 50):   # a ramp: the cache keeps only the fractions in use
        u.set_randomize_fraction(float(f), np.array([True, False, False]))
    assert len(u._narrowed) <= 4


@pytest.mark.parametrize("rows", [np.array([True, False]), np.array([1, 0, 1]), [1, 0, 1], "all",
                                  np.ones((3, 1), bool), 2])
def test_bad_rows_mask_is_refused(rows):
    v = gym.make_vec(ARM, num_envs=3, vectorization_mode="vector_entry_point", autoreset_mode="disabled",
                     randomize=SPEC)
    with pytest.raises(RandomizationError, match="set_randomize_fraction rows must be None .* bool mask of length 3"):
        v.unwrapped.set_randomize_fraction(0.5, rows)


def test_bad_centre_is_refused():
    env = gym.make(ARM, engine="analytic", randomize=SPEC).unwrapped
    with pytest.raises(RandomizationError, match="centre must be None, 'task' or a mapping"):
        env.set_randomize_fraction(0.0, centre="nominal")
    v = gym.make_vec(ARM, num_envs=2, vectorization_mode="vector_entry_point", autoreset_mode="disabled",
                     randomize=SPEC)
    with pytest.raises(RandomizationError, match="centre must be None, 'task' or a mapping"):
        v.unwrapped.set_randomize_fraction(0.0, centre=3)
    assert gym.make(ARM, engine="analytic").unwrapped.task_centre is None
