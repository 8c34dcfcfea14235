"""baselines.disturbance_ff: the disturbance's linear model in one place, and the frequency-adaptive θ3 feedforward.

* eval.tools.disturbance_margins re-exports the model (its own tests, tests/test_disturbance_margins.py, unchanged);
  the design gain is the nominal dip-sfc's, the agents' prior's;
* the table of c(f) interpolates rejection_feedforward within bounds at off-grid frequencies;
* the frequency estimate on the env (the pendulum held on the perfect-rejection orbit, so that θ3 is what the
  servo makes of the sinusoid), without noise and with the training ranges' noise;
* the adaptive prior is the fixed feedforward with c(ω̂) step by step; refusals by name.
The single wrapper, the vector wrapper and the Policy agreeing bit for bit is tests/test_baseline_prior.py's.
"""
from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import baselines
import envs  # noqa: F401
from agents.wrappers import BaselinePrior, PendulumStateFeedback, PriorError
from baselines import disturbance_ff as dff
from envs.episode import PENDULUM_ID
from envs.models import pendulum_chain
from envs.params import PendulumParams
from eval.tools import disturbance_margins as dm

KW = {"engine": "analytic", "control_hz": 50.0, "episode_s": 20.0}


def test_one_model_and_the_priors_gain():
    for name in ("UPRIGHT", "impedance", "coefficients", "rejection_feedforward"):
        assert getattr(dm, name) is getattr(dff, name) and name in dm.__all__
    assert issubclass(dm.DisturbanceMarginsError, dff.DisturbanceModelError)
    k = dff.nominal_gain()
    np.testing.assert_array_equal(k, dm.sfc_gain())
    np.testing.assert_array_equal(k, PendulumStateFeedback.controller().gain(0.0))
    assert dff.rejection_feedforward(1.0) == pytest.approx((0.3437, 0.0839), abs=1e-4)
    with pytest.raises(dff.DisturbanceModelError, match="frequency must be a finite number > 0"):
        dff.rejection_feedforward(0.0)


def test_the_table_interpolates_rejection_feedforward():
    """Grid step 0.025 Hz over [0.05, 4.5]: on the grid the table is rejection_feedforward exactly; halfway between
    grid points (the worst place of linear interpolation) within 2e-4 N·m/rad of c0 and 5e-5 N·m·s/rad of c1
    (measured 1.6e-4, 3.6e-5, at the high end where c0 bends down), and the interpolated c's loop |Θ1/θ3| below 2e-4
    (1.1e-4; the 1 Hz design's at 0.1 Hz: 0.23).  Outside the range, the end values."""
    t = dff.feedforward_table()
    assert t is dff.feedforward_table() and len(t.frequencies) == 179
    assert t.frequencies[0] == 0.05 and t.frequencies[-1] == 4.5 and np.diff(t.frequencies).max() < 0.0251
    for f in t.frequencies[::20]:
        assert tuple(float(c) for c in t(f)) == dff.rejection_feedforward(float(f))
    mids = (t.frequencies[1:] + t.frequencies[:-1]) / 2
    c0, c1 = t(mids)
    want = np.array([dff.rejection_feedforward(float(f)) for f in mids])
    assert np.abs(c0 - want[:, 0]).max() < 2e-4 and np.abs(c1 - want[:, 1]).max() < 5e-5
    worst = max(abs(dm.closed_loop_phasors(float(f), feedforward=(float(a), float(b)))[0])
                for f, a, b in zip(mids[::4], c0[::4], c1[::4]))
    assert worst < 2e-4
    assert tuple(map(float, t(0.01))) == dff.rejection_feedforward(0.05)
    assert tuple(map(float, t(9.0))) == dff.rejection_feedforward(4.5)


def held_episode(f, noise=(0.0, 0.0), seed=0, steps=250, amplitude=24.0, options=None):
    """The adaptive feedforward (around dip-sfc) fed the env's observations while the pendulum is held on the
    perfect-rejection orbit at ``f`` (dip-sfc plus the fixed c(f), on the true state, from the orbit's state):
    the estimator sees θ3 as the servo makes it, with the observation's noise.  Returns (ω̂/ω − 1 of the steps with
    a feedforward, the estimator, its actions, the base's actions)."""
    env = gym.make(PENDULUM_ID, **KW, disturbance={"frequency_hz": f, "amplitude": amplitude}, obs_noise=noise)
    u = env.unwrapped
    hold, base = baselines.make("dip-sfc", env), baselines.make("dip-sfc", env)
    est = dff.AdaptiveFeedforward(baselines.make("dip-sfc", env), u.nominal_params, u.dt, 2.0, **(options or {}))
    c0, c1 = dff.rejection_feedforward(f)
    w, A = 2 * math.pi * f, math.radians(amplitude)
    _, _, th2 = dff.coefficients(dff.impedance(pendulum_chain(PendulumParams()), w))
    q, qd = [math.pi / 2, (th2 * A).imag, 0.0], [0.0, w * (th2 * A).real, A * w]
    o, _ = env.reset(seed=seed, options={"qpos": q, "qvel": qd})
    x = np.array(q + qd, np.float32)
    err, got, want = [], [], []
    for k in range(steps):
        start = np.array([k == 0])
        a, _ = hold.predict(x[None], episode_start=start)
        g, _ = est.predict(o[None], episode_start=start)
        b, _ = base.predict(o[None], episode_start=start)
        got.append(g[0, 0]), want.append(b[0, 0])
        assert est.ff_active[0] == (k + 1 >= est.window) or amplitude == 0 or options
        if est.ff_active[0]:
            err.append(est.omega_hat[0] / w - 1)
        o, _, _, _, info = env.step(np.clip(a[0] + (c0 * x[2] + c1 * x[5]) / 2.0, -1, 1))
        x = np.concatenate([info["qpos"], info["qvel"]]).astype(np.float32)
    return np.array(err), est, np.array(got), np.array(want)


@pytest.mark.parametrize("f", [0.1, 0.5, 1.0, 2.0])
def test_the_estimate_without_noise(f):
    """24°, 50 Hz, the default 2 s window (100 steps), 150 estimates after it: |ω̂/ω − 1| < 1e-3 (measured 1.8e-4
    at 0.1 Hz, below 1e-4 at 0.5-2 Hz; 4 Hz: 1.1e-3, where the servo's lag and the links' reaction bend θ3 most).
    Both channels' fits are exact for a sampled sinusoid of any window and phase; what is left is θ3 not being one."""
    err, est, _, _ = held_episode(f)
    assert len(err) == 151 and np.abs(err).max() < 1e-3
    assert est.frequency_hz[0] == pytest.approx(f, rel=1e-3)


def test_the_estimate_with_the_training_noise():
    """obs noise 0.004 rad / 0.04 rad/s (the training ranges' largest), two seeds, 150 estimates each.  Measured
    (3 seeds): max |ω̂/ω − 1| 0.146 at 0.1 Hz (rms 0.025), 0.0035 / 0.0040 / 0.0054 at 0.5 / 1 / 2 Hz.  At 0.1 Hz the
    2 s window sees a fifth of a period: the curvature of θ3 is small beside the noise; there c(f) is small too (the
    loop's |Θ1/θ3| with c of a 50 % error is 0.009).  Bounds: 0.3 at 0.1 Hz, 0.015 above.  (At 0.01 / 0.1, the
    largest held-out noise: 0.44 / 0.009 / 0.011 / 0.017, and 0.056 at 4 Hz.)"""
    for f, bound in ((0.1, 0.3), (0.5, 0.015), (1.0, 0.015), (2.0, 0.015)):
        err = np.concatenate([held_episode(f, (0.004, 0.04), seed, steps=200)[0] for seed in (0, 1)])
        assert np.abs(err).max() < bound, (f, np.abs(err).max())


def test_no_feedforward_without_a_disturbance():
    """amp-0: θ3 stays 0, the window's |θ3| below min_amplitude_deg, so no feedforward and the base's actions bit for
    bit; so too while the window fills, and with a threshold above the amplitude."""
    err, est, got, want = held_episode(0.5, amplitude=0.0, steps=120)
    assert len(err) == 0 and np.array_equal(got, want) and not est.ff_active.any()
    assert np.isnan(est.omega_hat).all() and (est.ff_coefficients == 0).all()
    _, est, got, want = held_episode(0.5, steps=120, options={"min_amplitude_deg": 25.0})
    assert np.array_equal(got, want) and not est.ff_active.any()
    _, est, got, want = held_episode(0.5, steps=120)
    assert np.array_equal(got[:99], want[:99]) and not np.array_equal(got[99:], want[99:])


class Sent(gym.Wrapper):
    """Records the actions the env receives."""

    def __init__(self, env):
        super().__init__(env)
        self.sent = []

    def step(self, action):
        self.sent.append(np.array(action, copy=True))
        return self.env.step(action)


@pytest.mark.parametrize("gated", [True, False], ids=["gated", "plain"])
def test_the_adaptive_prior_is_the_fixed_feedforward_of_its_estimate(gated):
    """BaselinePrior with feedforward {adaptive}: each step's env action is, bit for bit, BaselinePrior.combine of the
    baseline's action with the fixed feedforward [c0, c1] = c(ω̂) of that step (the controller's ff_coefficients), the
    same network action and observation; the feedforward acts (c changes with the estimate) after the window
    (1 s: 50 steps, the first estimate at the 50th)."""
    gate = {"gate": 3.0, "blend": True} if gated else {}
    kw = dict(KW, episode_s=6.0, disturbance={"frequency_hz": 1.0})
    sent = Sent(gym.make(PENDULUM_ID, **kw))
    env = BaselinePrior(sent, controller="dip-sfc", scale=0.5, feedforward={"adaptive": {"window_s": 1.0}}, **gate)
    assert env.kw["feedforward"] == {"adaptive": {"window_s": 1.0, "min_amplitude_deg": 3.0, "min_hz": 0.05,
                                                  "max_hz": 4.5}}
    base = baselines.make("dip-sfc", sent)
    obs, _ = env.reset(seed=7)
    rng = np.random.default_rng(7)
    cs = []
    for t in range(150):
        a = rng.uniform(-0.3, 0.3, 1).astype(np.float32)
        b, _ = base.predict(obs[None], episode_start=np.array([t == 0]))
        o = obs
        obs, _, te, tr, _ = env.step(a)
        c = [float(v) for v in env.controller.ff_coefficients[0]]
        want = BaselinePrior.combine(b[0], a, 0.5, o, feedforward=c, **gate)
        assert np.array_equal(sent.sent[-1], want), t
        cs.append(c)
        assert not (te or tr)
    cs = np.array(cs)
    assert (cs[:49] == 0).all() and (cs[49:] != 0).all() and np.ptp(cs[49:, 0]) > 0
    # not held here (a random start and residual; ungated, dip-sfc loses link 2 at 1 Hz): the links' reaction bends
    # θ3, so the estimate is rougher than on the orbit (measured 0.92 Hz ungated at the end, within 5 % gated)
    assert env.controller.frequency_hz[0] == pytest.approx(1.0, rel=0.05 if gated else 0.15)


def test_refusals_by_name():
    env = gym.make(PENDULUM_ID, **KW)
    for bad, msg in (({"adaptive": {"window": 2.0}}, r"unknown option\(s\) \['window'\]"),
                     ({"adaptive": {"window_s": 0.0}}, "window_s must be > 0"),
                     ({"adaptive": {"window_s": -1.0}}, "window_s must be > 0"),
                     ({"adaptive": {"window_s": "2"}}, "window_s must be a finite number"),
                     ({"adaptive": {"window_s": float("nan")}}, "window_s must be a finite number"),
                     ({"adaptive": {"min_amplitude_deg": -1}}, "min_amplitude_deg must be >= 0"),
                     ({"adaptive": {"min_hz": 1.0, "max_hz": 0.5}}, "max_hz must be > min_hz"),
                     ({"adaptive": [2.0]}, "options must be a mapping"),
                     ({"adaptiv": {}}, r"the one key 'adaptive'.*\['adaptiv'\]"),
                     ({"adaptive": {}, "window_s": 2.0}, "the one key 'adaptive'")):
        with pytest.raises(PriorError, match=msg):
            BaselinePrior.check_kwargs(controller="dip-sfc", feedforward=bad)
    with pytest.raises(PriorError, match="window_s = 0.1 s is 5 control steps"):
        BaselinePrior(env, controller="dip-sfc", feedforward={"adaptive": {"window_s": 0.1}})
    with pytest.raises(PriorError, match="max_hz must be <= a quarter of the control rate"):
        BaselinePrior(env, controller="dip-sfc", feedforward={"adaptive": {"max_hz": 13.0}})
    for arm in ("arm-ecc", "arm-mvc"):
        with pytest.raises(PriorError, match="feedforward is of the pendulum"):
            BaselinePrior.check_kwargs(controller=arm, feedforward={"adaptive": {}})
    assert BaselinePrior.check_kwargs(controller="dip-sfc", feedforward={"adaptive": None})["feedforward"] == \
        {"adaptive": dff.ADAPTIVE_DEFAULTS}
    with pytest.raises(dff.DisturbanceModelError, match="wraps a pendulum baseline"):
        dff.AdaptiveFeedforward(baselines.make("arm-ecc", gym.make("TwoLinkArmTracking-v0", engine="analytic")),
                                PendulumParams(), 0.02, 2.0)
    est = dff.AdaptiveFeedforward(baselines.make("dip-sfc", env), PendulumParams(), 0.02, 2.0)
    est.predict(np.zeros((2, 6), np.float32))
    with pytest.raises(ValueError, match="must start every row"):
        est.predict(np.zeros((3, 6), np.float32), episode_start=[True, False, True])
    with pytest.raises(dff.DisturbanceModelError, match="at least 8 samples"):
        dff.estimate_frequency(np.zeros((1, 5)), np.zeros((1, 5)), 0.02)


def test_rows_are_independent_of_the_batch():
    """A row's estimate (and so its action) is the same bit for bit alone and inside batches of other rows: the
    Policy and the vector wrapper rely on it (rows_independent: no padding)."""
    rng = np.random.default_rng(3)
    t = np.arange(100) * 0.02
    th = 0.4 * np.sin(2 * np.pi * rng.uniform(0.1, 4, (9, 1)) * t + rng.uniform(0, 6, (9, 1)))
    v = np.gradient(th, 0.02, axis=1) + 0.04 * rng.standard_normal(th.shape)
    th = th + 0.004 * rng.standard_normal(th.shape)
    full = dff.estimate_frequency(th, v, 0.02)
    for i in range(9):
        assert dff.estimate_frequency(th[i:i + 1], v[i:i + 1], 0.02)[0] == full[i]
    assert dff.estimate_frequency(th[3:7], v[3:7], 0.02).tolist() == full[3:7].tolist()
