"""eval.metrics on synthetic traces with known answers, and the bootstrap intervals."""
import math

import numpy as np
import pytest

from eval import metrics as M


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
    assert M.pendulum_metrics(_pend_trace(0.0, lambda t: np.where(t > 19.0, 12.5, 0.0)))["success"] == 0.0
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
