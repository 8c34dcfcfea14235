"""envs.scoring (via eval.stats.metrics's re-export) on synthetic traces with known answers, and the intervals."""
import json
import math
from pathlib import Path

import numpy as np
import pytest

from eval.stats import metrics as M

ROOT = Path(__file__).resolve().parent.parent


def _arm_trace(T=4.0, dt=0.005, err=None, tau=(3.0, 4.0), qd=(1.0, 2.0), act=(1.0, 0.5), f=0.5):
    n = int(round(T / dt))
    t = np.arange(n + 1) * dt
    e = np.zeros((n + 1, 2)) if err is None else err(t)
    return {"time": t, "qpos": np.zeros((n + 1, 2)), "qvel": np.tile(qd, (n + 1, 1)),
            "action": np.tile(act, (n, 1)), "torque": np.tile(tau, (n, 1)), "error": e,
            "dt": dt, "episode_s": T, "dist_freq_hz": f, "diverged": False}


def _pend_trace(d1_deg, tv_deg, T=20.0, dt=0.005, diverged=False, tau=0.5, qd2=2.0):
    n = int(round(T / dt))
    t = np.arange(n + 1) * dt
    d1 = np.broadcast_to(d1_deg(t) if callable(d1_deg) else d1_deg, t.shape)
    tv = np.broadcast_to(tv_deg(t) if callable(tv_deg) else tv_deg, t.shape)
    q = np.zeros((n + 1, 3))
    q[:, 0] = np.radians(90.0 + d1)
    qd = np.zeros((n + 1, 3))
    qd[:, 1] = qd2
    return {"time": t, "qpos": q, "qvel": qd, "theta_v": np.radians(tv), "action": np.full((n, 1), tau / 2.0),
            "torque": np.full((n, 1), tau), "dt": dt, "episode_s": T, "dist_freq_hz": 0.5, "diverged": diverged}


def test_sinusoid_amplitude_exact():
    t = np.arange(0, 8.0, 0.005)
    x = 0.3 * np.sin(2 * np.pi * 0.5 * t + 0.7) + 0.1 * np.sin(2 * np.pi * 0.25 * t) + 2.0
    assert M.sinusoid_amplitude(t, x, 0.5) == pytest.approx(0.3, rel=1e-6)
    assert M.sinusoid_amplitude(t, x, 0.25) == pytest.approx(0.1, rel=1e-6)
    assert M.sinusoid_amplitude(t, np.full_like(t, -1.5), 0.0) == pytest.approx(1.5)
    with pytest.raises(ValueError, match="freq_hz"):
        M.sinusoid_amplitude(t, x, -1.0)


def test_arm_metrics_known_values():
    m = M.arm_metrics(_arm_trace(err=lambda t: np.radians(np.stack([np.full_like(t, 1.0), np.full_like(t, -1.0)], 1))))
    assert m["rms_error_deg"] == pytest.approx(1.0)
    assert m["max_error_deg"] == pytest.approx(1.0)
    assert m["rms_error_at_dist_freq_deg"] == pytest.approx(0.0, abs=1e-9)   # a constant has no 0.5 Hz part
    assert m["torque_rms"] == pytest.approx(math.sqrt((9 + 16) / 2))
    assert m["energy_j"] == pytest.approx((3 * 1 + 4 * 2) * 4.0)              # ∫|τ·q̇| dt over 4 s
    assert m["smoothness"] == pytest.approx(0.0)
    assert m["saturation_frac"] == pytest.approx(0.5)                          # joint 1 at |a| = 1


def test_errors_wrap_round():
    # joint 1 spun round 2.5 turns: 900° behind is 180° off; joint 2 at -350° is 10° off
    m = M.arm_metrics(_arm_trace(err=lambda t: np.radians(np.stack([np.full_like(t, 900.0), np.full_like(t, -350.0)], 1))))
    assert m["max_error_deg"] == pytest.approx(180.0) and m["rms_error_j2_deg"] == pytest.approx(10.0)
    assert M.pendulum_metrics(_pend_trace(0.0, 365.0))["rms_theta_v_deg"] == pytest.approx(5.0)


def test_arm_rejection_metric():
    A = 2.0  # deg, at the disturbance frequency, joint 1 only
    m = M.arm_metrics(_arm_trace(err=lambda t: np.radians(np.stack([A * np.sin(2 * np.pi * 0.5 * t + 0.3),
                                                                      0.5 * np.sin(2 * np.pi * 0.25 * t)], 1))))
    assert m["rms_error_at_dist_freq_deg"] == pytest.approx(math.sqrt(A**2 / 2 / 2), rel=1e-4)
    assert m["rms_error_j1_deg"] == pytest.approx(A / math.sqrt(2), rel=1e-3)
    m2 = M.arm_metrics(_arm_trace(err=lambda t: np.radians(np.stack([A * np.sin(2 * np.pi * 0.5 * t)] * 2, 1)), f=2.0))
    assert m2["rms_error_at_dist_freq_deg"] < 1e-6  # nothing at 2 Hz


def test_pendulum_balanced_and_failures():
    ok = M.pendulum_metrics(_pend_trace(lambda t: 3.0 * np.sin(t), 5.0))
    assert ok["success"] == 1.0
    assert ok["rms_theta1_deg"] == pytest.approx(3.0 / math.sqrt(2), rel=0.05)
    assert ok["rms_theta_v_deg"] == pytest.approx(5.0)
    assert ok["frac_upright"] == 1.0 and ok["time_to_upright_s"] == 0.0 and ok["stop_contacts"] == 0.0
    assert ok["settle_time_s"] == 0.0
    assert ok["torque_rms"] == pytest.approx(0.5) and ok["energy_j"] == pytest.approx(0.5 * 2.0 * 20.0)
    # one sample within 0.5° of the stop inside the last 10 s fails; outside the window it does not
    for t_touch, expect in ((15.0, 0.0), (5.0, 1.0)):
        d1 = lambda t, tt=t_touch: np.where(np.abs(t - tt) < 1e-9, 9.6, 0.0)  # noqa: E731
        assert M.pendulum_metrics(_pend_trace(d1, 0.0))["success"] == expect
    # the upper body past the paper's 12° region is still balanced (SPEC: the region is its own metric) ...
    late = M.pendulum_metrics(_pend_trace(0.0, lambda t: np.where(t > 19.0, 12.5, 0.0)))
    assert late["success"] == 1.0 and late["region12_frac"] == pytest.approx(0.9, abs=0.001)  # 1 s of 10 outside
    # ... a fall of the upper body (|θv| >= 45°) is not
    assert M.pendulum_metrics(_pend_trace(0.0, lambda t: np.where(t > 19.0, 45.0, 0.0)))["success"] == 0.0
    assert M.pendulum_metrics(_pend_trace(0.0, 0.0, diverged=True))["success"] == 0.0
    short = _pend_trace(0.0, 0.0, T=20.0)
    short = {k: (v[:2001] if isinstance(v, np.ndarray) and len(v) == 4001 else
                 v[:2000] if isinstance(v, np.ndarray) else v) for k, v in short.items()}
    assert M.pendulum_metrics(short)["success"] == 0.0  # ended at 10 s of a 20 s episode


def test_pendulum_leaning_on_stop_is_not_upright():
    # the reward trap of SPEC section 5: link 1 on the stop, link 2 upright
    m = M.pendulum_metrics(_pend_trace(10.0, 0.0))
    assert m["success"] == 0.0 and m["frac_upright"] == 0.0 and m["time_to_upright_s"] == 20.0
    assert m["settle_time_s"] == 20.0


def test_pendulum_stop_contacts_and_time_to_upright():
    # on the stop at the start (not an entry), off at 1 s, two touches at 5 s and 8 s
    def d1(t):
        x = np.where(t < 1.0, 10.0, 0.0)
        return np.where((np.abs(t - 5.0) < 0.1) | (np.abs(t - 8.0) < 0.1), -10.0, x)
    m = M.pendulum_metrics(_pend_trace(d1, lambda t: np.where(t < 2.0, 20.0, 0.0)))
    assert m["stop_contacts"] == 2.0
    assert m["time_to_upright_s"] == pytest.approx(2.0)
    assert m["settle_time_s"] == pytest.approx(8.1, abs=0.006)   # balanced for good after the touch at 8 s
    assert m["success"] == 1.0


def test_bootstrap_interval():
    rng = np.random.default_rng(5)
    x = rng.normal(1.0, 2.0, size=400)
    ci = M.bootstrap_ci(x, seed=0)
    half = 1.96 * 2.0 / math.sqrt(400)
    assert ci["ci_low"] < ci["mean"] < ci["ci_high"]
    assert (ci["ci_high"] - ci["ci_low"]) / 2 == pytest.approx(half, rel=0.2)
    assert M.bootstrap_ci(x, seed=0) == ci                       # seeded: the same interval
    assert M.bootstrap_ci([0.5, 0.5, 0.5]) == {"mean": 0.5, "ci_low": 0.5, "ci_high": 0.5}
    with pytest.raises(ValueError, match="NaN"):
        M.bootstrap_ci([1.0, float("nan")])


def test_bootstrap_two_stage_reflects_seed_spread():
    # 3 training seeds with very different means, small spread within each
    rng = np.random.default_rng(1)
    data = np.array([0.0, 5.0, 10.0])[:, None] + rng.normal(0, 0.1, size=(3, 20))
    two = M.bootstrap_ci(data)
    flat = M.bootstrap_ci(data.reshape(-1))
    strat = M.bootstrap_ci(data, stratified=True)
    # the pooled bootstrap (60 "independent" episodes) understates the uncertainty between training runs;
    # measured widths: two-stage 10.0, pooled 2.0, stratified 2.0 (resampling the seeds independently for
    # each episode averages a run's offset away over the 20 episodes)
    w = {k: v["ci_high"] - v["ci_low"] for k, v in (("two", two), ("flat", flat), ("strat", strat))}
    assert w["two"] > 2 * w["flat"]
    assert w["two"] > 2 * w["strat"] and 0.5 * w["flat"] < w["strat"] < 1.5 * w["flat"]
    assert two["ci_low"] < 5.0 < two["ci_high"]


def test_balanced_is_specs_criterion():
    """SPEC section 2: |θ1 − 90°| < 9.5° and |θv| < 45° at every window sample; the 12° region is not success."""
    from envs.scoring import balanced
    ok = np.zeros(10)
    assert balanced(ok + 9.49, ok + 44.9)
    assert not balanced(np.r_[ok, 9.5], np.r_[ok, 0.0])      # one sample within 0.5° of the stop
    assert not balanced(ok, np.r_[ok[:-1], -45.0])             # the upper body fell
    assert balanced(ok, ok + 14.0)                             # past the 12° hand-back angle: still balanced
    assert not balanced([], [])                                # nothing judged is not balanced


def test_larger_disturbance_link_is_not_judged_as_failure():
    """The case that moved the definition: at 1.5x the disturbance amplitude θv swings with RMS ≈ 10° (peak
    14°) while link 1 stays 3° off upright; balanced, but only part of the window inside the 12° region."""
    m = M.pendulum_metrics(_pend_trace(lambda t: 3.0 * np.sin(np.pi * t), lambda t: 14.0 * np.sin(np.pi * t)))
    assert m["success"] == 1.0 and m["rms_theta_v_deg"] == pytest.approx(14 / math.sqrt(2), rel=0.01)
    assert 0.4 < m["region12_frac"] < 0.7 and m["max_theta_v_deg"] == pytest.approx(14.0, abs=0.01)


def test_env_fall_threshold_and_window():
    from envs.scoring import judged_window
    tr = _pend_trace(0.0, 35.0)
    assert M.pendulum_metrics(tr)["success"] == 1.0              # 35° < the default 45°
    tr["fall_deg"] = 30.0                                       # the env's terminate_fall_deg = 30°
    assert M.pendulum_metrics(tr)["success"] == 0.0
    tr = _pend_trace(0.0, 0.0)
    tr["terminated"] = True                                     # ended by the env: not balanced
    assert M.pendulum_metrics(tr)["success"] == 0.0
    w = judged_window(np.arange(4001) * 0.005, 20.0)            # (10 s, 20 s]: exactly 2000 samples at 200 Hz
    assert w.sum() == 2000 and not w[2000] and w[2001]


def test_wilson_interval_known_values():
    # closed form (Wilson 1927), z = 1.959964: 0/30 -> [0, 0.1135], 30/30 -> [0.8865, 1], 15/30 -> [0.332, 0.668]
    assert M.wilson_ci(0, 30)["ci_high"] == pytest.approx(0.11351, abs=1e-4)
    assert M.wilson_ci(30, 30)["ci_low"] == pytest.approx(0.88649, abs=1e-4)
    ci = M.wilson_ci(15, 30)
    assert (ci["ci_low"], ci["ci_high"]) == pytest.approx((0.3315, 0.6685), abs=1e-3)
    with pytest.raises(ValueError, match="successes"):
        M.wilson_ci(31, 30)
    # a single controller's success fraction gets Wilson; an agent group also the training-seed spread
    assert M.metric_interval("success", np.ones(30)) == M.wilson_ci(30, 30)
    grp = np.array([np.ones(10), np.zeros(10), np.ones(10)])
    g, w = M.metric_interval("success", grp), M.wilson_ci(20, 30)
    assert g["ci_low"] < w["ci_low"] - 0.2 and g["ci_high"] >= w["ci_high"]


def test_criterion_intervals():
    conds = [{"criteria": ["a", "b"], "success": np.array([1, 1, 0, 1, 1, 1, 0, 1, 0, 1.0])},
             {"criteria": ["a"], "success": np.zeros(10)},
             {"criteria": ["b"], "success": np.ones(10)}]
    out = M.criterion_intervals(conds)
    a, b = out["criteria"]["a"], out["criteria"]["b"]
    n0 = conds[0]["success"].sum()
    assert a["mean"] == pytest.approx(n0 / 20) and a["episodes"] == 20 and a["conditions"] == 2
    assert (a["ci_low"], a["ci_high"]) == pytest.approx(
        tuple(M.wilson_ci(n0, 20)[k] for k in ("ci_low", "ci_high")))
    assert b["mean"] == pytest.approx((n0 + 10) / 20)
    o = out["overall"]
    assert o["mean"] == pytest.approx((a["mean"] + b["mean"]) / 2)
    # overall = (p0 + 0.5) / 2 with p0 the first condition's fraction (7/10): its bootstrap sd is
    # sqrt(0.7·0.3/10) / 2 = 0.072, a 95 % width of about 3.92 × 0.072 = 0.28 (measured 0.30)
    assert o["ci_low"] < o["mean"] < o["ci_high"]
    assert o["ci_high"] - o["ci_low"] == pytest.approx(3.92 * math.sqrt(0.21 / 10) / 2, rel=0.2)
    assert M.criterion_intervals(conds) == out                     # seeded


def test_probability_of_improvement_is_rliables_bit_for_bit():
    """eval.stats.aggregates.probability_of_improvement_rliable, the point estimate the aggregates report: the very
    float rliable.metrics.probability_of_improvement returns (==, not approx), on 30 random matrices of 1-11
    runs and tasks (coarse values: ties inside and across the samples; some with equal columns) and on one
    agent-baseline pair of each robot of the committed leaderboard; a NaN goes to rliable itself."""
    from rliable import metrics as rm

    from eval.stats import aggregates as A
    rng = np.random.default_rng(1)
    cases = []
    for i in range(30):
        nx, ny, m = rng.integers(1, 12, size=3)
        k = int(rng.integers(2, 6))
        x, y = rng.integers(0, k, size=(nx, m)) / (k - 1), rng.integers(0, k, size=(ny, m)) / (k - 1)
        if i % 3 == 0:
            x, y = rng.random((nx, m)), rng.random((ny, m))
        if i % 10 == 0:
            y = x.copy()
        cases.append((x, y))
    doc = json.loads((ROOT / "docs" / "data" / "leaderboard-robustness.json").read_text())
    for task in (A.PENDULUM_ID, A.ARM_ID):
        sc, _, kind, _ = A.score_matrices(doc, task)
        agent = next(u for u in sc if kind[u] == "agent")
        cases += [(sc[agent], sc[b]) for b in sc if kind[b] == "baseline"][:1]   # as eval.stats.aggregates.compute pairs them
    assert len(cases) == 32
    for x, y in cases:
        want, got = rm.probability_of_improvement(x, y), A.probability_of_improvement_rliable(x, y)
        assert got == want and type(got) is type(want), (x, y, got, want)
    x = np.array([[0.0, np.nan], [1.0, 0.5]])
    assert np.isnan(A.probability_of_improvement_rliable(x, x[:1])) and np.isnan(rm.probability_of_improvement(x, x[:1]))


def test_aggregates_match_rliable():
    """eval.stats.aggregates' vectorized IQM and probability of improvement equal rliable.metrics' on the same
    matrices (ties included); the seeded bootstrap repeats."""
    from rliable import metrics as rm

    from eval.stats import aggregates as A
    rng = np.random.default_rng(0)
    x = rng.integers(0, 4, size=(3, 7)) / 3.0          # coarse values: ties between runs and methods
    y = rng.integers(0, 4, size=(1, 7)) / 3.0
    assert A.iqm(x) == pytest.approx(rm.aggregate_iqm(x))
    assert A.probability_of_improvement(x, y) == pytest.approx(rm.probability_of_improvement(x, y))
    assert A.probability_of_improvement(x, x) == pytest.approx(rm.probability_of_improvement(x, x))
    stack = np.stack([x, x[::-1]])
    assert np.allclose(A.iqm(stack, axis=0), [rm.aggregate_iqm(x), rm.aggregate_iqm(x[::-1])])
    p, ci = A.stratified_bootstrap(x, task_bootstrap=True)
    assert ci[0] <= p <= ci[1] and A.stratified_bootstrap(x, task_bootstrap=True) == (p, ci)


def _direct(kind, *a, **k):
    """The resamplings as they were written before their draws were kept (eval.stats.metrics.kept): a generator
    from the seed, the draws, ``x[rows, cols]`` and numpy's mean and comparisons, every call."""
    from eval.stats import aggregates as A
    if kind == "bootstrap_ci":
        (x,), n_boot, seed, stratified = a, k["n_boot"], k["seed"], k["stratified"]
        S, E = x.shape
        rng = np.random.default_rng(seed)
        if stratified:
            rows, cols = rng.integers(0, S, size=(n_boot, S, E)), np.broadcast_to(np.arange(E), (n_boot, S, E))
        else:
            rows = np.broadcast_to(rng.integers(0, S, size=(n_boot, S))[:, :, None], (n_boot, S, E))
            cols = rng.integers(0, E, size=(n_boot, S, E))
        return x[rows, cols].mean(axis=(1, 2))
    if kind == "overall":
        (mats,), n_boot, seed = a, k["n_boot"], k["seed"]
        S = mats[0].shape[0]
        rng = np.random.default_rng(seed)
        rows_b = rng.integers(0, S, size=(n_boot, S))
        return np.stack([m[rows_b[:, :, None], rng.integers(0, m.shape[1], size=(n_boot, S, m.shape[1]))].mean(axis=(1, 2))
                         for m in mats], axis=1)
    x, reps, seed = a[0], k["reps"], k["seed"]
    rng = np.random.default_rng(seed)
    if kind == "profile":
        xb = A._resample_runs(rng, x, reps).reshape(reps, -1)
        return (xb[:, None, :] > a[1][None, :, None]).mean(axis=2)
    if kind == "improvement":
        return A.probability_of_improvement(A._resample_runs(rng, x, reps), A._resample_runs(rng, a[1], reps))
    xb = A._resample_runs(rng, x, reps)   # "iqm": with the tasks resampled too
    xb = np.take_along_axis(xb, rng.integers(0, x.shape[1], size=(reps, 1, x.shape[1])).repeat(x.shape[0], axis=1), axis=2)
    return A.iqm(xb, axis=0)


def test_kept_draws_resample_bit_for_bit(monkeypatch):
    """The bootstraps' draws, kept per process and shape (eval.stats.metrics.kept), give the very floats the direct
    resampling gives (==, no tolerance): bootstrap_ci (two-stage and stratified, 0/1 and other data),
    criterion_intervals' overall resamples (a call whose conditions begin as a kept call's reuses its draws,
    one that differs draws on from the generator's kept state), the performance profile's fractions above τ
    (NaN and infinity included), the probability of improvement's and the IQM's bootstraps; with the store so
    small that it drops entries, and with nothing kept at all."""
    from eval.stats import aggregates as A
    rng = np.random.default_rng(5)

    def same(a, b):   # equal floats, NaN where NaN (the infinite score's IQM)
        return np.array_equal(np.asarray(a, dtype=float), np.asarray(b, dtype=float), equal_nan=True)

    def check():
        for S, E in ((1, 7), (3, 10), (2, 33)):
            for x in ((rng.random((S, E)) < 0.6).astype(float), rng.normal(size=(S, E)), rng.integers(0, 3, (S, E)) / 4):
                for strat in (False, True):
                    idx_form = M._boot_draws(0, 300, S, E, strat, M._binary(x))
                    got = M._resample_means(x, idx_form, M._binary(x))
                    assert np.array_equal(got, _direct("bootstrap_ci", x, n_boot=300, seed=0, stratified=strat))
        widths = [10, 10, 4, 10, 25]
        for cut in (5, 3, 5):                      # the three conditions' draws are the five's first three
            for data in ("binary", "other"):
                mats = [(rng.random((3, w)) < 0.5).astype(float) if data == "binary" else rng.random((3, w))
                        for w in widths[:cut]]
                counts = data == "binary"
                got = np.stack([M._resample_means(m, d, counts)
                                for m, d in zip(mats, M._overall_draws(2, 400, 3, [m.shape[1] for m in mats], counts))], axis=1)
                assert np.array_equal(got, _direct("overall", mats, n_boot=400, seed=2))
        for n, m in ((1, 9), (3, 12), (5, 4)):
            x = rng.integers(0, 5, (n, m)) / 4.0
            x[0, 0] = np.nan if n == 3 else x[0, 0]
            x[-1, -1] = np.inf if n == 5 else x[-1, -1]
            y = rng.integers(0, 5, (3, m)) / 4.0
            tau = A.TAU[A.PENDULUM_ID]
            _, lo, hi = A.performance_profile(x, tau, reps=300, seed=1)
            assert same((lo, hi), A._pct(_direct("profile", x, tau, reps=300, seed=1), 0.95))
            _, ci = A.independent_bootstrap(x, y, reps=300, seed=3)
            assert same(ci, A._pct(_direct("improvement", x, y, reps=300, seed=3), 0.95))
            if n != 3:
                _, ci = A.stratified_bootstrap(x, reps=300, seed=4, task_bootstrap=True)
                assert same(ci, A._pct(_direct("iqm", x, reps=300, seed=4), 0.95))

    from collections import OrderedDict

    def fresh(budget):   # an empty store of this many bytes (the session's own is put back afterwards)
        monkeypatch.setattr(M, "_KEPT", OrderedDict())
        monkeypatch.setattr(M, "_kept_bytes", 0)
        monkeypatch.setattr(M, "KEPT_BYTES", budget)

    fresh(M.KEPT_BYTES)
    check()
    assert M._KEPT
    fresh(200_000)          # a few entries at a time: most are dropped again
    check()
    assert 0 < M._kept_bytes <= 200_000
    fresh(0)                # nothing kept
    check()
    assert not M._KEPT
