"""baselines.adaptive (dip-hybrid-adaptive, not the paper's): the passive row it fits is the analytic model's
joint-1 equation; it identifies a plant inside its candidates from the motion; on the nominal plant it is
dip-hybrid-predicted bit for bit; the batch and scalar forms agree; bad arguments are refused by name."""
from __future__ import annotations

import numpy as np
import pytest

import baselines
from baselines.adaptive import (DEFAULT_SCALES, AdaptiveError, candidate_params, inertia_features, mass_row_weights,
                                make_adaptive, passive_row_features, passive_row_weights, scale_grid)
from envs.episode import make_env, make_vector_env, rollout_vector
from envs.models import pendulum_chain
from envs.params import PendulumParams
from envs.scoring import pendulum_metrics

PEN = "DoublePendulumBalance-v0"
TUNING_SEEDS = list(range(3000, 3010))   # the controller's tuning seeds (module docstring), not eval/seeds.json's


def test_passive_row_is_the_analytic_models_joint_1_equation():
    """W @ F is joint 1's inverse dynamics (friction included) and V @ G its row of the mass matrix, for any
    candidate and state."""
    rng = np.random.default_rng(0)
    nominal = PendulumParams()
    cands = [candidate_params(nominal, s) for s in ({"length1": 1.0}, {"length1": 0.7, "length2": 1.1},
                                                    {"mass1": 0.8, "length2": 0.75, "inertia3": 1.3})]
    W, V = passive_row_weights(cands), mass_row_weights(cands)
    q = rng.uniform(-1, 1, (3, 8)) + np.array([[np.pi / 2], [0], [0]])
    qd, qdd = rng.normal(size=(3, 8)), 5 * rng.normal(size=(3, 8))
    r, m1 = W @ passive_row_features(q, qd, qdd, nominal.g), V @ inertia_features(q)    # (M, 8), (3, M, 8)
    for i, p in enumerate(cands):
        chain = pendulum_chain(p)
        for k in range(8):
            assert r[i, k] == pytest.approx(chain.inverse_dynamics(q[:, k], qd[:, k], qdd[:, k])[0], abs=1e-12)
            assert m1[:, i, k] == pytest.approx(chain.mass_matrix(q[:, k])[0], rel=1e-12)


def _model_scales(ctrl, trace):
    return ctrl.candidates[int(np.atleast_1d(trace["model"][-1])[0])]


LINK1 = {"plant_error": {"l1": 0.8, "lc1": 0.8, "I1": 0.64}}          # link 1 x 0.8: a candidate
LINK2 = {"plant_error": {"l2": 1.25, "lc2": 1.25, "I2": 1.5625}}      # link 2 x 1.25: outside them (x 0.7-1.1)


@pytest.fixture(scope="module")
def episodes():
    """The two tests below in one batch per controller (their 20 s episodes as the suite runs them): the
    baselines are ``rows_independent``, so a row's episode is the same bit for bit in any batch
    (tests/test_baselines_batched.py), and a batch costs little more per row than one row (measured, 20 s
    at 200 Hz: dip-hybrid-adaptive 6.4 CPU s on 1 row, 9.0 on 12; dip-hybrid-predicted 5.8 and 6.5), so
    the two tests share 2 rollouts instead of running 4 (in one process: 30-37 CPU s for the 4, 23 for the 2).

    dip-hybrid-adaptive: the nominal plant and link 1 x 0.8 on the first tuning seed, then link 2 x 1.25 on
    the 10 tuning seeds; dip-hybrid-predicted: the nominal plant on the first seed, then link 2 x 1.25 on
    the 10.  Returns ({controller: traces}, the adaptive controller)."""
    rows = {"dip-hybrid-adaptive": [({}, TUNING_SEEDS[0]), (LINK1, TUNING_SEEDS[0])],
            "dip-hybrid-predicted": [({}, TUNING_SEEDS[0])]}
    out, ada = {}, None
    for name, first in rows.items():
        kws, seeds = zip(*(first + [(LINK2, s) for s in TUNING_SEEDS]))
        vec = make_vector_env(PEN, kws)
        try:
            ctrl = baselines.make(name, vec.unwrapped.proto)      # built on the nominal model (any row's)
            ada = ctrl if name == "dip-hybrid-adaptive" else ada
            out[name] = rollout_vector(vec, ctrl, list(seeds),
                                       attrs=("model", "model_switches") if ctrl is ada else ())
        finally:
            vec.close()
    return out, ada


def test_identifies_a_length_inside_its_candidates_and_stays_nominal_on_the_nominal_plant(episodes):
    """The nominal plant and link 1 x 0.8, a candidate, in the batch form (which is the scalar form row for
    row: test_batch_and_scalar_forms_agree, tests/test_baselines_batched.py)."""
    got, ada = episodes
    nominal, tr = got["dip-hybrid-adaptive"][:2]
    tr_ref = got["dip-hybrid-predicted"][0]
    # the nominal model predicts the nominal plant best at every sample: it never moves, and then it is
    # dip-hybrid-predicted exactly
    assert _model_scales(ada, nominal) == {k: 1.0 for k in ada.candidates[0]}
    assert len(nominal["torque"]) == 4000 and np.array_equal(nominal["torque"], tr_ref["torque"])   # 20 s
    assert _model_scales(ada, tr) == {"mass1": 1.0, "length1": 0.8, "mass2": 1.0, "length2": 1.0}
    models = [int(np.atleast_1d(m)[0]) for m in tr["model"]]
    # no choice before min_samples (10) samples; then the right candidate at once, and kept
    assert set(models[:10]) == {ada.start_model} and set(models[10:]) == {models[-1]}
    assert int(np.atleast_1d(tr["model_switches"][-1])[0]) == 1


def test_balances_a_plant_the_nominal_design_loses(episodes):
    """Link 2 x 1.25, outside the candidates (x 0.7-1.1) and held out for the randomized agents, 20 s
    episodes (the suite's: the judged window is the last 10 s): the nominal design balances none of the 10
    tuning seeds; the adaptive one, on its nearest candidate, 8 (measured 8 of 10, the bound: seeds 3004
    and 3008 fail, their last excursion at 10.6 and 11.6 s, just inside the window; 18 of 20 on seeds
    3000-3019, where the nominal design holds none)."""
    got, _ = episodes
    n = {name: sum(bool(pendulum_metrics(t)["success"]) for t in traces[-len(TUNING_SEEDS):])
         for name, traces in got.items()}
    assert all(len(t["torque"]) == 4000 for traces in got.values() for t in traces)       # 20 s at 200 Hz
    assert n["dip-hybrid-predicted"] <= 1 and n["dip-hybrid-adaptive"] >= 8, n


def test_batch_and_scalar_forms_agree():
    env = make_env(PEN, {"plant_error": {"m2": 0.75, "I2": 0.75}, "engine": "analytic"})   # the controller's test
    try:
        a, b = make_adaptive(env), make_adaptive(env)
        obs, _ = env.reset(seed=TUNING_SEEDS[1])
        for k in range(200):
            u1, _ = a.predict(obs, episode_start=k == 0)
            u2, _ = b.predict(np.stack([obs, obs]), episode_start=np.full(2, k == 0))
            assert np.array_equal(u1, u2[0]) and np.array_equal(u2[0], u2[1])
            assert a.model == int(b.model[0]) and a.mode == str(b.mode[0])
            obs, *_ = env.step(u1)
    finally:
        env.close()


def test_candidates_and_bad_arguments():
    assert len(scale_grid()) == 625 and set(scale_grid()[0]) == set(DEFAULT_SCALES)
    assert scale_grid({"length1": (0.7, 1.1)}, 0.05)[-1] == {"length1": 1.1}
    env = make_env(PEN)
    try:
        for kw, match in (({"scales": {"lenght1": (0.7, 1.1)}}, "unknown plant scale 'lenght1'"),
                          ({"scales": {"length1": (1.1, 0.7)}}, r"0 < lo <= hi"),
                          ({"scales": {"length1": 0.9}}, r"must be \(lo, hi\)"),
                          ({"scales": {}}, "at least one plant scale"),
                          ({"step": 0.0}, "step must be"),
                          ({"step": 0.001}, "at most 4096"),
                          ({"switch_ratio": 1.5}, "switch_ratio"),
                          ({"forget_s": -1.0}, "forget_s"),
                          ({"filter_s": -1.0}, "filter_s"),
                          ({"evidence": 0.0}, "evidence"),
                          ({"min_samples": 0}, "min_samples"),
                          ({"base": "lqr"}, "base must be")):
            with pytest.raises(AdaptiveError, match=match):
                make_adaptive(env, **kw)
        with pytest.raises(TypeError, match=r"unknown keyword argument\(s\) \['gain'\]"):
            make_adaptive(env, gain=1.0)
    finally:
        env.close()


def test_fit_tool_refuses_bad_input_by_name(capsys):
    from eval.tools.adaptive_fit import main
    for argv, match in ((["--first-seed", "990"], "evaluation seeds"), (["--episodes", "0"], "--episodes"),
                        (["--kwargs", "[1]"], "JSON object"), (["--control-hz", "0"], "--control-hz"),
                        (["--control-hz", "2000"], "--control-hz"), (["--factors", "0"], "--factors"),
                        (["--controllers", "lqr"], "invalid choice")):
        with pytest.raises(SystemExit) as e:
            main(argv)
        assert e.value.code == 2 and match in capsys.readouterr().err
    assert main(["--kwargs", '{"gain": 1}', "--episodes", "1"]) == 2
    assert "unknown keyword argument(s) ['gain']" in capsys.readouterr().err
    assert main(["--criteria", "heights", "--episodes", "1"]) == 2
    assert "heights" in capsys.readouterr().err


def test_fit_tool_scores_the_identification_against_the_nearest_candidate(tmp_path):
    """eval.tools.adaptive_fit's identification figures.  The true candidate is the nearest grid point: x 0.75
    ties 0.7 and 0.8 (both count), x 1.25 is the grid's edge 1.1, link 3 (off the candidates' axes) the nominal
    one.  At the residuals' 50 Hz on the first tuning seed, with the default gates: the nominal plant stays on
    the nominal candidate at every fitted step, and link 1 x 0.8 (a candidate, ``--factors 0.8``) is reached
    once min_samples (10) samples are fitted, no sooner than 0.2 s, and kept (measured: at 0.40 s, the link on
    the stop from 0.1 to 0.26 s; on it at 446 of the 455 fitted steps, the 9 before it off)."""
    import json
    from eval.tools.adaptive_fit import conditions, main, true_candidates
    cands, one = scale_grid(), {k: 1.0 for k in DEFAULT_SCALES}
    kw = {c["name"]: c["kwargs"] for c in conditions(["masses", "lengths"])}
    assert [cands[i] for i in true_candidates(cands, kw["length1-x0.75"])] == [dict(one, length1=0.7),
                                                                               dict(one, length1=0.8)]
    assert [cands[i] for i in true_candidates(cands, kw["mass2-x1.25"])] == [dict(one, mass2=1.1)]
    assert [cands[i] for i in true_candidates(cands, kw["length3-x1.25"])] == [one]
    path = tmp_path / "fit.json"
    assert main(["--criteria", "lengths", "--factors", "0.8", "--episodes", "1", "--control-hz", "50",
                 "--controllers", "dip-hybrid-adaptive", "--json", str(path)]) == 0
    rows = {r["condition"]: r for r in json.loads(path.read_text())["rows"]}
    assert list(rows) == ["nominal", "length1-x0.8", "length2-x0.8", "length3-x0.8"]
    assert (rows["nominal"]["on_truth"], rows["nominal"]["reach_s"]) == (1.0, 0.0)
    r = rows["length1-x0.8"]
    assert r["true_candidates"] == [dict(one, length1=0.8)] and r["final_candidate"] == dict(one, length1=0.8)
    assert r["reached"] == 1 and 0.2 <= r["reach_s"] <= 0.5 and r["on_truth"] >= 0.95, r


def test_lazy_gain_table_gives_the_full_tables_gains_bit_for_bit():
    from baselines.pendulum import StateFeedback
    p = candidate_params(PendulumParams(), {"length1": 0.8, "mass2": 1.1})
    full, lazy = StateFeedback(p, 2.0), StateFeedback(p, 2.0, lazy_table=True)
    assert not lazy._filled.any()
    th = np.random.default_rng(1).uniform(-0.9, 0.9, 200)
    edge = np.array([0.0, np.pi, -np.pi, 4.0, full.grid[7]])       # the ends, past the end, a grid point
    assert np.array_equal(lazy.gains(th), full.gains(th)) and np.array_equal(lazy.gains(edge), full.gains(edge))
    lazy2 = StateFeedback(p, 2.0, lazy_table=True)
    assert all(np.array_equal(lazy2.gain(t), full.gain(t)) for t in np.concatenate([th[:50], edge]))
    assert 0 < lazy._filled.sum() < len(full.grid) // 2        # only the entries the gains needed


def test_median_is_numpys():
    from baselines.adaptive import AdaptiveController
    rng = np.random.default_rng(0)
    for M in (625, 624, 81, 2, 1):
        J = rng.random((16, M))
        J[:, ::7] = J[:, :1]                                   # ties
        assert np.array_equal(AdaptiveController._median(J), np.median(J, axis=1)), M


@pytest.mark.parametrize("base", ["hybrid", "sfc"])
def test_one_step_over_every_rows_candidate_is_each_candidates_controller_bit_for_bit(base):
    """CandidateRows.step (a model per row, one switching step for the batch) against each row's own member
    controller stepped on that row alone: modes, torques and fuzzy references equal bit for bit, with every
    mode present and some 2 s captures predicted (so every branch of the switch is compared)."""
    from baselines.adaptive import CandidateRows, member
    from baselines.pendulum import _columns
    nominal = PendulumParams()
    params = tuple(candidate_params(nominal, c) for c in scale_grid(step=0.2))     # 81 candidates
    rows = CandidateRows(params, 2.0, base)
    rng = np.random.default_rng(7)
    n = 400
    spread = np.where(rng.random(n) < 0.5, 0.01, 0.2)[:, None]   # half near upright: captures predicted
    obs = np.concatenate([np.full((n, 1), np.pi / 2), np.zeros((n, 2)), np.zeros((n, 3))], axis=1)
    obs += spread * rng.uniform(-1, 1, (n, 6)) * np.array([1, 2, 3, 5, 5, 5])
    model = rng.integers(0, len(params), n)
    old = rng.integers(-1, 2, n).astype(np.int8)
    new, tau, theta2d = rows.step(model, _columns(obs), old)
    for i in range(n):
        ctrl = member(params[model[i]], 2.0, base)
        o = _columns(obs[i:i + 1])
        if base == "hybrid":
            m, t, td = ctrl.step_rows(o, old[i:i + 1])
        else:
            m, t, td = [1], ctrl._torques(o, ctrl._states(o)), [np.nan]
        assert (new[i], tau[i]) == (m[0], t[0]) and np.array_equal(theta2d[i], td[0], equal_nan=True), i
    if base == "hybrid":
        assert set(new.tolist()) == {0, 1} and ((old != 1) & (new == 1)).sum() >= 20   # SFC entered by prediction
