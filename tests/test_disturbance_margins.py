"""The disturbance's demand on the pendulum's motor (eval.tools.disturbance_margins).

Numbers measured with ``python -m eval.tools.disturbance_margins`` on the nominal plant: for θ3 at 24° and
1 / 2 / 4 Hz the perfect-rejection orbit (θ1 ≡ 90°) needs τ2 amplitudes of 0.0132 / 0.0715 / 0.3142 N·m
(0.7 / 3.6 / 15.7 % of the motor's 2 N·m), θ2 swinging 4.72 / 5.17 / 5.33°, and the servo 0.079 / 0.198 /
0.671 N·m (under its 1 N·m); the full model's orbit (harmonic balance) agrees: 0.0132 / 0.0716 / 0.3144 N·m,
servo 0.080 / 0.202 / 0.689 N·m.  The servo runs out before the motor: at 4 Hz and 1.5× / 2× (36°, 48°) it
needs 1.007 / 1.342 N·m (1.066 / 1.478 in the full model), while the motor needs 0.47 / 0.63 N·m.

The closed loop of the nominal gain k(0) (dip-sfc, the residual agents' prior), θ3 as its input: |Θ1/θ3| =
0.007 / 0.158 / 0.420 / 0.578 at 0.1 / 0.5 / 1 / 2 Hz, so 24° at 1 Hz swings θ1 by 10.07° (past 9.5°) and the
prior's gate falls to 0.28 (below 0.5 for 38 % of a cycle); the θ3 feedforward designed at 1 Hz (0.3437 θ3 +
0.0839 θ̇3) removes that swing.  Checked against a time integration of the linear closed loop.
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
    assert sum(ln.startswith("| ") and "×" in ln and "amplitude" not in ln for ln in lines) == 70   # 2 tables
    row = next(ln for ln in lines if ln.startswith("| 1× (24°) | 1 | 0.420 |"))
    assert "| 10.07 | **no** |" in row and row.endswith("| 0.00 | yes | 0.00 |")
    assert lines[-1].startswith("35 rows, ") and lines[-1].endswith(" CPU s")
    assert float(lines[-1].split()[2]) < 4.0          # about 1 s, + 1.7 s if python-control (the gate's P) is new
    doc = json.loads(out.read_text())
    assert len(doc["rows"]) == 35 and doc["torque_limit"] == 2.0 and len(doc["closed_loop"]["rows"]) == 35
    assert len(doc["closed_loop"]["poles"]) == 4 and doc["closed_loop"]["feedforward"][0] == pytest.approx(0.3437, abs=1e-4)
    one = next(x for x in doc["rows"] if x["amplitude_scale"] == 1.0 and x["frequency_hz"] == 1.0)
    assert one["tau2"] == pytest.approx(0.0132, rel=2e-3)
    r = run_here("eval.tools.disturbance_margins", "--amplitudes", "1", "--frequencies", "2", "4",
                 "--theta1-bound-deg", "2")
    assert r.returncode == 0 and "least τ2, θ1 within ±2°" in r.stdout and "| 1× (24°) | 4 |" in r.stdout
    r = run_here("eval.tools.disturbance_margins", "--sections", "closed-loop", "--amplitudes", "1", "--frequencies", "1")
    assert r.returncode == 0 and "least τ2" not in r.stdout and "Closed loop" in r.stdout, r.stderr
    for args, msg in ((("--frequencies", "0"), "--frequencies must be finite numbers > 0 Hz"),
                      (("--frequencies", "1", "-2"), "--frequencies must be finite numbers > 0 Hz"),
                      (("--amplitudes", "-0.5"), "--amplitudes must be finite scales >= 0"),
                      (("--theta1-bound-deg", "0"), "--theta1-bound-deg must be in (0, 10)"),
                      (("--theta1-bound-deg", "10"), "--theta1-bound-deg must be in (0, 10)"),
                      (("--gate", "0"), "--gate must be a finite number > 0"),
                      (("--ff-design-hz", "-1"), "--ff-design-hz must be a finite number > 0 Hz"),
                      (("--sections", "none"), "invalid choice")):
        r = run_here("eval.tools.disturbance_margins", *args)
        assert r.returncode == 2 and msg in r.stderr and "Traceback" not in r.stderr, args
    with pytest.raises(dm.DisturbanceMarginsError, match="frequency must be"):
        dm.margins(24.0, -1.0)
    with pytest.raises(dm.DisturbanceMarginsError, match="theta1 bound"):
        dm.margins(24.0, 1.0, theta1_bound_deg=12.0)
    with pytest.raises(dm.DisturbanceMarginsError, match="gate must be"):
        dm.closed_loop(24.0, 1.0, gate=-3.0)


def _simulated_orbit(amplitude_deg, frequency_hz, feedforward=(0.0, 0.0), periods=6):
    """The linear closed loop integrated in time (scipy), from rest, θ3 = d sin ωt: built here from the chain's
    M, C, friction, the baseline's design gain and eq. 9's κ, not from the tool.  Returns the last two periods'
    (amplitudes of Δθ1, θ2 and τ2 by a sine fit, the observations (θ1..θ̇3) at 360 times of the last period)."""
    from scipy.integrate import solve_ivp
    from baselines.design import pendulum_sfc_gain
    from envs.models import virtual_link_constants
    p = PendulumParams()
    M, _, C = CHAIN.linearize(dm.UPRIGHT)
    F, K = np.diag(CHAIN.friction), pendulum_sfc_gain(p, 0.0)[0]
    C1, C2, C3 = virtual_link_constants(p)
    kn = (C1 * C3 + C1 * C2) / (C2 + C3) ** 2
    w, d = 2 * math.pi * frequency_hz, math.radians(amplitude_deg)

    def tau2(t, z):
        q3, qd3 = d * math.sin(w * t), d * w * math.cos(w * t)
        return -K @ [z[0], z[2], z[1] + kn * q3, z[3] + kn * qd3] + feedforward[0] * q3 + feedforward[1] * qd3

    def rhs(t, z):
        q3, qdd3 = d * math.sin(w * t), -d * w**2 * math.sin(w * t)
        f = np.array([0.0, tau2(t, z)]) - C[:2, :2] @ z[:2] - F[:2, :2] @ z[2:] - C[:2, 2] * q3 - M[:2, 2] * qdd3
        return np.concatenate([z[2:], np.linalg.solve(M[:2, :2], f)])

    T = periods / frequency_hz
    t = T - 2 / frequency_hz + np.arange(720) / 360 / frequency_hz
    z = solve_ivp(rhs, (0, T), np.zeros(4), t_eval=t, rtol=1e-10, atol=1e-12, method="DOP853").y
    basis = np.stack([np.sin(w * t), np.cos(w * t), np.ones_like(t)], axis=1)
    amp = [math.hypot(*np.linalg.lstsq(basis, v, rcond=None)[0][:2])
           for v in (z[0], z[1], [tau2(ti, zi) for ti, zi in zip(t, z.T)])]
    last = slice(360, 720)
    obs = np.stack([z[0, last] + math.pi / 2, z[1, last], d * np.sin(w * t[last]),
                    z[2, last], z[3, last], d * w * np.cos(w * t[last])], axis=1)
    return (math.degrees(amp[0]), math.degrees(amp[1]), amp[2]), obs


def test_the_closed_loop_orbit_is_the_time_simulations():
    """24° at 1 Hz: the phasor orbit's Δθ1, θ2, τ2 amplitudes within 1 % of the integrated linear loop's
    (measured: within 1e-10), the gate minimum along the simulated orbit (the agents' own gate of its observations)
    within 1e-3 (2e-13); and the numbers of the diagnosis: |Θ1/θ3| 0.420 (10.07° > 9.5°), gate min 0.28, 38 % below 0.5."""
    from agents.wrappers import PendulumStateFeedback as PSF
    r = dm.closed_loop(24.0, 1.0)
    (th1, th2, tau2), obs = _simulated_orbit(24.0, 1.0)
    assert r["dtheta1_deg"] == pytest.approx(th1, rel=1e-2) and r["gain"] == pytest.approx(th1 / 24.0, rel=1e-2)
    assert r["theta2_deg"] == pytest.approx(th2, rel=1e-2) and r["tau2"] == pytest.approx(tau2, rel=1e-2)
    assert r["gate_min"] == pytest.approx(PSF.gate_of_states(PSF.states(obs), 3.0).min(), abs=1e-3)
    assert r["gain"] == pytest.approx(0.420, abs=1e-3) and r["dtheta1_deg"] == pytest.approx(10.07, abs=0.01)
    assert not r["dtheta1_ok"] and r["gate_min"] == pytest.approx(0.28, abs=0.01)
    assert r["gate_below_half"] == pytest.approx(0.378, abs=0.01)
    gains = [dm.closed_loop(24.0, f)["gain"] for f in (0.1, 0.5, 2.0)]
    assert gains == pytest.approx([0.007, 0.158, 0.578], abs=1e-3)
    assert dm.closed_loop(24.0, 0.5)["dtheta1_ok"] and dm.closed_loop(24.0, 0.5)["gate_min"] > 0.9


def test_the_closed_loop_poles_are_the_designs():
    """The 3-link plant with θ3 ≡ 0 is the virtual-link design model at θ3 = 0: its loop's characteristic
    polynomial is (s + λ)⁴, λ = 7.5 (baselines.design.PENDULUM_LAMBDA, StateFeedback's default), to 1e-6 (1e-12)
    (the quadruple root itself splits by ~ε^(1/4): within 0.02 of −7.5)."""
    from baselines.design import PENDULUM_LAMBDA, pendulum_linearization, pendulum_sfc_gain
    from baselines.pendulum import StateFeedback
    p = PendulumParams()
    assert PENDULUM_LAMBDA == 7.5 and StateFeedback(p, 2.0).lam == 7.5
    np.testing.assert_array_equal(dm.sfc_gain(), pendulum_sfc_gain(p, 0.0)[0])
    poles = dm.closed_loop_poles()
    assert poles.shape == (4,) and np.all(poles.real < 0) and np.abs(poles + 7.5).max() < 0.02
    np.testing.assert_allclose(np.poly(poles).real, np.poly([-7.5] * 4), rtol=1e-6)
    A, B = pendulum_linearization(p, 0.0)
    np.testing.assert_allclose(np.poly(A - B @ pendulum_sfc_gain(p, 0.0)), np.poly(poles).real, rtol=1e-6)


def test_the_feedforward_removes_the_swing_at_its_design_frequency():
    """c = (0.3437, 0.0839) at 1 Hz; its orbit is the perfect-rejection one (τ2 = the margins' |b| d); in the
    integrated loop Δθ1's amplitude falls below 1e-3 of the one without (1e-10); at 2 Hz (detuned) it still cuts 13.87°
    to 3.57°, at 0.1 Hz it costs 5.5° (the static part c0 θ3 of a rejection that the static case does not need)."""
    ff = dm.rejection_feedforward(1.0)
    assert ff == pytest.approx((0.3437, 0.0839), abs=1e-4)
    th1, _, _, T2 = dm.closed_loop_phasors(1.0, feedforward=ff)
    assert abs(th1) < 1e-12 and abs(T2) * math.radians(24) == pytest.approx(dm.margins(24.0, 1.0)["tau2"], rel=1e-9)
    (sim1, _, _), _ = _simulated_orbit(24.0, 1.0, ff)
    (sim0, _, _), _ = _simulated_orbit(24.0, 1.0)
    assert sim1 < 1e-3 * sim0
    r = dm.closed_loop(24.0, 2.0)
    assert r["ff_dtheta1_deg"] == pytest.approx(3.57, abs=0.01) and r["dtheta1_deg"] == pytest.approx(13.87, abs=0.01)
    assert dm.closed_loop(24.0, 0.1)["ff_dtheta1_deg"] == pytest.approx(5.52, abs=0.01)


def test_adaptive_feedforward_column_and_a_conditions_plant(capsys):
    """The closed loop's adaptive column (the rejection design at the row's own frequency) is the perfect rejection
    on the nominal plant at every frequency; on a plant-error condition of the suite (``--condition``) the gain and
    both feedforwards stay nominal: on link 3 × 1.25 at 24° / 0.5 Hz the orbit swings θ1 by 6.52° without a
    feedforward and 1.94° with the adaptive one (the model's reading of ppo-res-hist-1f-id-aff's loss there: not
    the linear loop).  An unknown condition is refused by name."""
    for f in (0.1, 0.5, 1.0, 2.0, 4.0):
        assert dm.closed_loop(24.0, f)["aff_dtheta1_deg"] < 1e-12
    plant = dm.condition_plant("length3-x1.25")
    nominal = PendulumParams()
    assert plant.l3 == pytest.approx(1.25 * nominal.l3) and plant.m3 == nominal.m3
    r = dm.closed_loop(24.0, 0.5, params=plant)
    assert r["dtheta1_deg"] == pytest.approx(6.52, abs=0.01) and r["aff_dtheta1_deg"] == pytest.approx(1.94, abs=0.01)
    assert r["ff_dtheta1_deg"] == pytest.approx(2.53, abs=0.01)
    assert dm.main(["--sections", "closed-loop", "--amplitudes", "1", "--frequencies", "0.5", "--condition",
                    "length3-x1.25"]) == 0
    out = capsys.readouterr().out
    assert "condition length3-x1.25" in out and "| 6.52 |" in out and "| 1.94 |" in out
    assert dm.main(["--sections", "closed-loop", "--condition", "bogus"]) == 2
    assert "--condition 'bogus': not one of" in capsys.readouterr().err
