"""The disturbance's demand on the pendulum's motor (eval.tools.disturbance_margins).

Numbers measured with ``python -m eval.tools.disturbance_margins`` on the nominal plant: for θ3 at 24° and
1 / 2 / 4 Hz the perfect-rejection orbit (θ1 ≡ 90°) needs τ2 amplitudes of 0.0132 / 0.0715 / 0.3142 N·m
(0.7 / 3.6 / 15.7 % of the motor's 2 N·m), θ2 swinging 4.72 / 5.17 / 5.33°, and the servo 0.079 / 0.198 /
0.671 N·m (under its 1 N·m); the full model's orbit (harmonic balance) agrees: 0.0132 / 0.0716 / 0.3144 N·m,
servo 0.080 / 0.202 / 0.689 N·m.  The servo runs out before the motor: at 4 Hz and 1.5× / 2× (36°, 48°) it
needs 1.007 / 1.342 N·m (1.066 / 1.478 in the full model), while the motor needs 0.47 / 0.63 N·m.
"""
import json
import math

import numpy as np
import pytest

from envs.models import pendulum_chain, rnea
from envs.params import PendulumParams
from eval.tools import disturbance_margins as dm
from tests.cli import run_here

CHAIN = pendulum_chain(PendulumParams())


def test_the_defaults_are_the_suites_grid_and_plant():
    from envs.episode import make_env
    from eval.run.suites import AMP_SCALES, FREQS, FRESH_PENDULUM, PEND_AMP, get_suite
    assert dm.DEFAULT_AMPLITUDES == AMP_SCALES == (0.0, 0.5, 1.0, 1.5, 2.0) and PEND_AMP == 24.0
    assert FREQS == (0.1, 0.25, 0.5, 1.0, 2.0, 4.0)
    assert dm.DEFAULT_FREQUENCIES == (0.1, 0.25, 0.5, 1.0, 2.0, 3.0, 4.0)
    assert dict((n, kw) for n, kw, _ in FRESH_PENDULUM)["freq-3Hz"]["disturbance"]["frequency_hz"] == 3.0
    names = {c["name"] for t in get_suite("robustness")["scenarios"] if t["env_id"] == "DoublePendulumBalance-v0"
             for c in t["conditions"]}
    assert {"amp-1x-freq-1Hz", "amp-1x-freq-2Hz", "amp-2x-freq-4Hz", "amp-0"} <= names
    assert dm.DEFAULT_THETA1_BOUND_DEG == 9.5
    env = make_env("DoublePendulumBalance-v0", {"engine": "analytic"})
    try:
        u = env.unwrapped
        assert u.plant_params == PendulumParams()          # the tool's plant is the env's nominal one
        assert u.disturbance.amplitude == PEND_AMP and u.disturbance.mode == "position"
    finally:
        env.close()
    p = PendulumParams()
    assert (p.torque_limit[0], p.servo_torque_limit, p.ankle_limit_deg) == (2.0, 1.0, 10.0)


def _phasor_orbit(amplitude_deg, frequency_hz, n=400):
    """The linear perfect-rejection orbit (θ1 ≡ 90°, θ2 = Re(Θ2 e^{iωt}), θ3 = Re(d e^{iωt})) through the
    nonlinear model: (τ over one period, the cancelled term |Z13 d| of joint 1's row, |b| d, b d e^{iωt})."""
    w, d = 2 * math.pi * frequency_hz, math.radians(amplitude_deg)
    Z = dm.impedance(CHAIN, w)
    _, b, th2 = dm.coefficients(Z)
    t = np.arange(n) / n * 2 * math.pi / w
    e = np.exp(1j * w * t)
    q = np.stack([np.full(n, math.pi / 2), (th2 * d * e).real, (d * e).real], axis=1)
    qd = np.stack([np.zeros(n), (1j * w * th2 * d * e).real, (1j * w * d * e).real], axis=1)
    qdd = np.stack([np.zeros(n), (-w**2 * th2 * d * e).real, (-w**2 * d * e).real], axis=1)
    tau = rnea(CHAIN.links, CHAIN.g, q, qd, qdd) + CHAIN.friction * qd
    return tau, abs(Z[0, 2] * d), abs(b) * d, (b * d * e).real


@pytest.mark.parametrize("frequency_hz", [1.0, 4.0])
def test_the_phasor_solution_holds_in_the_nonlinear_model(frequency_hz):
    """At 0.5°: joint 1's torque vanishes and joint 2's is b·d.  Bounds: the model is odd about upright
    (mirroring q mirrors τ), so what the linearization leaves is third order, ≈ 0.13·d² relative (d = 0.0087 rad:
    1e-5 measured at both frequencies, 2.2 % at 24°, the ratio (24/0.5)² = 2304 to 1 %).  Joint 1: below 1e-4
    of |Z13 d| (the term Z12 Θ2 cancels, the row's largest; 3.7 mN·m at 1 Hz, 45 mN·m at 4 Hz).  Joint 2: its
    amplitude within 0.1 % of |b| d (measured 0.008 % and 0.004 %), and pointwise within 0.1 % of |b| d."""
    tau, term, bd, lin = _phasor_orbit(0.5, frequency_hz)
    ratio = np.abs(tau[:, 0]).max() / term
    assert ratio < 1e-4
    assert np.abs(tau[:, 1]).max() == pytest.approx(bd, rel=1e-3)
    assert np.abs(tau[:, 1] - lin).max() < 1e-3 * bd
    assert np.abs(tau[:, 1]).max() > 10 * np.abs(tau[:, 0]).max()     # joint 1's residual is no τ2-sized term
    big, term24, _, _ = _phasor_orbit(24.0, frequency_hz)              # the residual is cubic in the amplitude
    assert np.abs(big[:, 0]).max() / term24 / ratio == pytest.approx((24 / 0.5) ** 2, rel=0.05)


def test_the_suites_24_deg_at_1_2_4_hz_is_far_inside_the_motors_limit():
    """Measured: τ2 0.0132 / 0.0715 / 0.3142 N·m (bound: a quarter of the 2 N·m limit), θ2 4.72 / 5.17 / 5.33°,
    servo 0.079 / 0.198 / 0.671 N·m (bound: its 1 N·m).  The full model's orbit, joint 1's torque at most 1e-8 N·m
    left (measured 3e-13 to 5e-12): τ2 within 1 % of the linear number (0.38 / 0.09 / 0.04 % above it), the servo
    within 4 % (0.7 / 2.1 / 2.7 % above: 0.080 / 0.202 / 0.689)."""
    want = {1.0: (0.0132, 4.72, 0.0795), 2.0: (0.0715, 5.17, 0.198), 4.0: (0.3142, 5.33, 0.671)}
    for f, (tau2, th2, servo) in want.items():
        m = dm.margins(24.0, f)
        assert m["tau2"] < 0.5 and m["tau2_ratio"] < 0.25 and m["servo"] < 1.0 and m["servo_ok"], f
        assert m["tau2"] == pytest.approx(tau2, rel=2e-3), f
        assert m["theta2_deg"] == pytest.approx(th2, abs=0.01), f
        assert m["servo"] == pytest.approx(servo, rel=5e-3), f
        assert m["least_tau2"] == 0.0                                   # θ1 within ±9.5° can absorb it all
        assert m["theta1_for_zero_tau2_deg"] < 9.5
        nl = dm.nonlinear_rejection(24.0, f)
        assert nl["residual"] < 1e-8, f
        assert nl["tau2"] == pytest.approx(m["tau2"], rel=1e-2) and nl["tau2"] < 0.5, f
        assert nl["servo"] == pytest.approx(m["servo"], rel=0.04) and nl["servo"] < 1.0, f
    # the servo is what runs out first: at 1.5x and 2x, 4 Hz, it cannot follow θ3 (1.007 and 1.342 N·m linear)
    assert not dm.margins(36.0, 4.0)["servo_ok"] and dm.nonlinear_rejection(36.0, 4.0)["servo"] > 1.0
    assert dm.margins(48.0, 4.0)["tau2"] == pytest.approx(0.6285, rel=2e-3)


def test_monotone_in_frequency_and_zero_at_rest():
    fs = np.linspace(0.5, 8.0, 76)
    rows = [dm.margins(24.0, f) for f in fs]
    for key in ("tau2", "servo", "theta2_deg"):
        v = np.array([r[key] for r in rows])
        assert np.all(np.diff(v) > 0), key
    # the static disturbance costs nothing: b -> 0 with ω (C21 = C22 = C12 and C23 = C13 at upright)
    _, _, C = CHAIN.linearize(dm.UPRIGHT)
    assert C[1, 0] == pytest.approx(C[1, 1], rel=1e-12) and C[1, 2] == pytest.approx(C[0, 2], rel=1e-12)
    assert dm.margins(24.0, 1e-6)["b_abs"] < 1e-8
    for f in (0.1, 1.0, 4.0):
        m = dm.margins(0.0, f)
        assert m["tau2"] == m["servo"] == m["least_tau2"] == m["theta2_deg"] == 0.0
    rows = dm.grid([0.0], [1.0])
    assert rows[0]["nonlinear"]["tau2"] == 0.0 and rows[0]["tau2"] == 0.0


def test_least_torque_is_eq_4():
    m = dm.margins(48.0, 4.0, theta1_bound_deg=1.0)          # θ1 within ±1°: the motor must supply the rest
    assert m["least_tau2"] == pytest.approx(m["tau2"] - m["a_abs"] * math.radians(1.0))
    assert 0 < m["least_tau2"] < m["tau2"]
    assert dm.margins(48.0, 4.0, theta1_bound_deg=m["theta1_for_zero_tau2_deg"] * 1.001)["least_tau2"] == 0.0


def test_the_cli(tmp_path):
    out = tmp_path / "sub" / "dm.json"
    r = run_here("eval.tools.disturbance_margins", "--json", out)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    row = next(ln for ln in lines if ln.startswith("| 1× (24°) | 1 |"))
    assert "| 0.0132 | 0.7 % | 4.72 | 0.079 | yes |" in row
    assert sum(ln.startswith("| ") and "×" in ln and "amplitude" not in ln for ln in lines) == 35
    assert lines[-1].startswith("35 rows, ") and lines[-1].endswith(" CPU s")
    assert float(lines[-1].split()[2]) < 2.0
    doc = json.loads(out.read_text())
    assert len(doc["rows"]) == 35 and doc["torque_limit"] == 2.0
    one = next(x for x in doc["rows"] if x["amplitude_scale"] == 1.0 and x["frequency_hz"] == 1.0)
    assert one["tau2"] == pytest.approx(0.0132, rel=2e-3)
    r = run_here("eval.tools.disturbance_margins", "--amplitudes", "1", "--frequencies", "2", "4",
                 "--theta1-bound-deg", "2")
    assert r.returncode == 0 and "least τ2, θ1 within ±2°" in r.stdout and "| 1× (24°) | 4 |" in r.stdout
    for args, msg in ((("--frequencies", "0"), "--frequencies must be finite numbers > 0 Hz"),
                      (("--frequencies", "1", "-2"), "--frequencies must be finite numbers > 0 Hz"),
                      (("--amplitudes", "-0.5"), "--amplitudes must be finite scales >= 0"),
                      (("--theta1-bound-deg", "0"), "--theta1-bound-deg must be in (0, 10)"),
                      (("--theta1-bound-deg", "10"), "--theta1-bound-deg must be in (0, 10)")):
        r = run_here("eval.tools.disturbance_margins", *args)
        assert r.returncode == 2 and msg in r.stderr and "Traceback" not in r.stderr, args
    with pytest.raises(dm.DisturbanceMarginsError, match="frequency must be"):
        dm.margins(24.0, -1.0)
    with pytest.raises(dm.DisturbanceMarginsError, match="theta1 bound"):
        dm.margins(24.0, 1.0, theta1_bound_deg=12.0)
