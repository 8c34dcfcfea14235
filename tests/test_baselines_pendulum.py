"""Nam & Yi's pendulum baselines: SFC gains (eqs. 8, 10, 11), NFC (eqs. 12-14), switching, closed loop."""
import math

import gymnasium as gym
import numpy as np
import pytest

import baselines
import envs  # noqa: F401
from baselines.design import acker, nfc_dbar, pendulum_linearization, pendulum_sfc_gain, pendulum_sfc_gain_table
from baselines.pendulum import (NonlinearCompensator, StateFeedback, balance_metrics, rollout, virtual_dynamics,
                                virtual_state)
from envs.models import virtual_chain
from envs.params import PendulumParams

P = PendulumParams()
LAM = 7.5
TH3 = [0.0, math.radians(24.0), -math.radians(24.0)]


@pytest.mark.parametrize("th3", TH3)
def test_sfc_closed_loop_poles_all_at_minus_7_5(th3):
    A, B = pendulum_linearization(P, th3)
    assert np.sum(np.linalg.eigvals(A).real > 0) == 2  # eq. (8) "has two unstable poles"
    K = pendulum_sfc_gain(P, th3)
    Acl = A - B @ K
    # characteristic polynomial (s + 7.5)^4 = s^4 + 30 s^3 + 337.5 s^2 + 1687.5 s + 3164.0625:
    # measured max relative coefficient error 1.7e-13 (θ3 = 0), 4.9e-13 (±24°)
    coeffs = np.poly(Acl)
    target = np.poly([-LAM] * 4)
    assert np.allclose(coeffs, target, rtol=1e-9, atol=0)
    # a 4-fold root is ill-conditioned: a relative coefficient error δ moves it by about δ^(1/4)
    # relative, (5e-13)^(1/4) = 8e-4; measured max |λ + 7.5| / 7.5 = 4.8e-4 (θ3 = 0), 7.8e-4 (±24°)
    eig = np.linalg.eigvals(Acl)
    assert np.max(np.abs(eig + LAM)) / LAM < 2e-3


def test_sfc_gain_follows_theta3():
    k0, k24, km24 = (pendulum_sfc_gain(P, t)[0] for t in TH3)
    assert np.allclose(k24, km24, rtol=1e-12)  # the virtual link is even in θ3
    assert np.max(np.abs(k24 - k0) / np.abs(k0)) > 0.005  # and the gain does move (measured 1.4 %)
    grid, table = pendulum_sfc_gain_table(P, step_deg=0.5)
    sfc = StateFeedback(P, 2.0)
    # table interpolation vs the exact online gain off the grid: measured max rel. error 1.2e-6 (|θ3| <= 60°)
    for th in np.radians([3.3, 17.1, -24.0, 101.7]):
        exact = pendulum_sfc_gain(P, th)[0]
        assert np.allclose(sfc.gain(th), exact, rtol=1e-4)


def test_acker_is_python_controls_to_the_last_bit():
    """baselines.design.acker gives python-control's ``acker`` gains exactly (the same operations), over the
    whole gain table (|θ3| from 0 to 180°, with and without friction) and at other pole sets."""
    import control
    for friction in (True, False):
        for th in np.radians(np.arange(0.0, 180.25, 0.5)):
            A, B = pendulum_linearization(P, th, friction)
            assert np.array_equal(acker(A, B, [-LAM] * 4), control.acker(A, B, [-LAM] * 4)), (friction, th)
    A, B = pendulum_linearization(P, 0.3)
    for poles in ([-1.0, -2.0, -3.0, -4.0], [-2.0 + 1.0j, -2.0 - 1.0j, -5.0, -6.0]):
        assert np.array_equal(acker(A, B, poles), control.acker(A, B, poles)), poles
    with pytest.raises(ValueError, match="not reachable"):
        acker(np.eye(2), [1.0, 1.0], [-1.0, -2.0])
    with pytest.raises(ValueError, match="poles: 4 expected"):
        acker(A, B, [-1.0, -2.0])
    with pytest.raises(ValueError, match="one input column"):
        acker(A, np.ones((4, 2)), [-1.0] * 4)


def test_making_a_baseline_does_not_import_python_control():
    """python-control costs about 1.8 CPU s to import: no baseline's construction pays it."""
    import subprocess
    import sys
    code = ("import sys, gymnasium as gym, baselines, envs; "
            "[baselines.make(n, gym.make(e)) for n, e in (('dip-hybrid', 'DoublePendulumBalance-v0'), "
            "('arm-mvc', 'TwoLinkArmTracking-v0'))]; print('control' in sys.modules)")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0 and p.stdout.strip() == "False", p.stderr[-2000:]


def test_design_bad_arguments():
    with pytest.raises(ValueError, match="params"):
        pendulum_sfc_gain("not params", 0.0)
    with pytest.raises(ValueError, match="theta3"):
        pendulum_linearization(P, float("nan"))
    with pytest.raises(ValueError, match="lam"):
        pendulum_sfc_gain(P, 0.0, lam=-7.5)
    with pytest.raises(ValueError, match="step_deg"):
        pendulum_sfc_gain_table(P, step_deg=0)
    with pytest.raises(ValueError, match="form"):
        nfc_dbar(1.0, 0.1, 0.1, form="squared")


def test_virtual_dynamics_closed_form_matches_chain():
    """eqs. (2), (3) as written in virtual_dynamics == the analytic chain (RNEA) for frozen θ3."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        th1 = math.pi / 2 + rng.uniform(-0.2, 0.2)
        th2, th3 = rng.uniform(-0.6, 0.6), rng.uniform(-0.5, 0.5)
        w1, w2 = rng.uniform(-3, 3, 2)
        obs = np.array([th1, th2, th3, w1, w2, 0.0])  # θ̇3 = 0: the chain's θ3 is frozen
        d11, d12, d22, n1, n2 = virtual_dynamics(P, obs)
        x = virtual_state(P, obs)
        ch = virtual_chain(P, th3)
        q, qd = np.array([th1, x[2]]), np.array([w1, x[3]])
        assert np.allclose([[d11, d12], [d12, d22]], ch.mass_matrix(q), rtol=1e-12)
        assert np.allclose([n1, n2], ch.inverse_dynamics(q, qd, np.zeros(2)), rtol=1e-10, atol=1e-12)
        # the printed eq. (3) (−h θ̇v² for −h θ̇1²) differs when θ̇1 ≠ θ̇v
        n2p = virtual_dynamics(P, obs, coriolis_form="printed")[4]
        assert abs(n2p - n2) > 1e-6 or abs(abs(w1) - abs(x[3])) < 1e-3


def test_nfc_linearizes_the_virtual_link():
    """τ2 = d̄ U + N2 (eqs. 12-14) gives θ̈v = U on the virtual-link model; the printed d̄ does not."""
    nfc = NonlinearCompensator(P, zeta=1.0, omega_n=25.0)
    printed = NonlinearCompensator(P, dbar_form="printed")
    obs = np.array([math.radians(97.0), math.radians(-18.0), math.radians(10.0), 0.4, -1.1, 0.0])
    x = virtual_state(P, obs)
    ch = virtual_chain(P, obs[2])
    q, qd = np.array([obs[0], x[2]]), np.array([obs[3], x[3]])
    theta_d = math.radians(-5.0)
    U = 2 * 1.0 * 25.0 * (0 - x[3]) + 25.0 ** 2 * (theta_d - x[2])
    acc = ch.forward_dynamics(q, qd, np.array([0.0, nfc.torque(obs, theta_d)]))
    assert acc[1] == pytest.approx(U, rel=1e-9)
    acc_p = ch.forward_dynamics(q, qd, np.array([0.0, printed.torque(obs, theta_d)]))
    assert abs(acc_p[1] - U) > 0.5 * abs(U)  # (d22 − d12/d11)² is ~40× the Schur complement


def _paper_env(**kw):
    return gym.make("DoublePendulumBalance-v0", start="paper", **kw)


def test_hybrid_balances_from_paper_start_with_disturbance():
    """SPEC: from (100°, −25°) with the ±24° disturbance, balanced over the last 10 s of 20 s.

    Measured: RMS(θ1 − 90°) = 2.75°, max |θ1 − 90°| = 3.8°, max |θv| = 10.0°, SFC in
    charge for all of the last 10 s after 35 switches.  The margin is thin in time:
    the final SFC entry comes at 9.84 s, 0.16 s before the judged window opens
    (deterministic, so the test is stable; with the disturbance phase drawn at
    random the same start balances 15 of 20 seeds, and gain_mode="online" -- gains
    equal to 1e-6 -- sends the switching sequence elsewhere after 2.2 s and ends
    unbalanced: the recovery is chaotic, see the issue-3 report).
    """
    env = _paper_env()
    ctrl = baselines.make("dip-hybrid", env)
    tr = rollout(env, ctrl, seed=0)
    m = balance_metrics(tr)
    print(f"\ndip-hybrid, paper start, disturbance on: {m}")
    assert m["balanced"]
    assert not any(tr["on_stop"][-2000:])
    assert m["rms_theta1_deg"] < 3.5
    assert set(tr["mode"]) == {"sfc", "fuzzy"}
    assert all(x == "sfc" for x in tr["mode"][-2000:])
    assert tr["mode"][0] == "fuzzy"  # the start is outside the 2° region


def test_hybrid_settles_without_disturbance():
    """disturbance=None: within 0.5° over the last 10 s (measured: 0.000° at the end)."""
    env = _paper_env(disturbance=None)
    ctrl = baselines.make("dip-hybrid", env)
    tr = rollout(env, ctrl, seed=0)
    m = balance_metrics(tr)
    print(f"\ndip-hybrid, paper start, no disturbance: {m}")
    assert m["balanced"]
    assert m["max_theta1_deg"] < 0.5 and m["max_theta_v_deg"] < 0.5


def test_sfc_alone_from_paper_start():
    """SPEC's prototype figure: SFC alone holds the paper's start (measured RMS 2.73°, max 3.81°)."""
    env = _paper_env()
    tr = rollout(env, baselines.make("dip-sfc", env), seed=0)
    m = balance_metrics(tr)
    print(f"\ndip-sfc, paper start, disturbance on: {m}")
    assert m["balanced"] and 2.0 < m["rms_theta1_deg"] < 3.5


def test_factories_and_interface():
    env = _paper_env(episode_s=0.05)
    with pytest.raises(TypeError, match="valid"):
        baselines.make("dip-sfc", env, poles=-7.5)
    with pytest.raises(TypeError, match="omega_n"):
        baselines.make("dip-hybrid", env, omegan=20)
    with pytest.raises(ValueError, match="gain_mode"):
        baselines.make("dip-sfc", env, gain_mode="sometimes")
    ctrl = baselines.make("dip-hybrid", env, omega_n=20.0, defuzz="weighted")
    obs, _ = env.reset(seed=0)
    a, state = ctrl.predict(obs, episode_start=True)
    assert a.shape == (1,) and a.dtype == np.float32 and -1 <= a[0] <= 1 and state is None
    assert ctrl.mode == "fuzzy" and math.isfinite(ctrl.theta2d)
    a2, _ = ctrl.predict(obs[None, :], episode_start=np.array([True]))
    assert a2.shape == (1, 1) and a2[0, 0] == a[0]  # reset on episode_start: same first action
    upright = np.array([math.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0], dtype=np.float32)
    ctrl.predict(upright, episode_start=True)
    assert ctrl.mode == "sfc"


def test_same_seed_same_actions():
    env = gym.make("DoublePendulumBalance-v0", episode_s=1.0, disturbance={"phase": "random"})
    ctrl = baselines.make("dip-hybrid", env)
    a, b = rollout(env, ctrl, seed=7), rollout(env, ctrl, seed=7)
    assert np.array_equal(a["qpos"], b["qpos"]) and np.array_equal(a["tau"], b["tau"]) and a["mode"] == b["mode"]
    c = rollout(env, ctrl, seed=8)
    assert not np.array_equal(a["qpos"], c["qpos"])


def test_predicted_entry_variant():
    """The non-paper entry="predicted": the linear SFC loop's 2-s peak decides (checked on known states)."""
    env = _paper_env(episode_s=0.05)
    ctrl = baselines.make("dip-hybrid", env, entry="predicted")
    assert ctrl.predicted_capture(np.zeros(4))
    # a 1° tilt of link 1 at rest: θv peaks at 18° under poles at −7.5 (linear model) -> refused
    assert not ctrl.predicted_capture(np.radians([1.0, 0.0, 0.0, 0.0]))
    # the balanced posture direction (θv ≈ −2.6·(θ1 − 90°)) is accepted at 1° but refused on the stop
    assert ctrl.predicted_capture(np.radians([1.0, 0.0, -2.6, 0.0]))
    assert not ctrl.predicted_capture(np.radians([10.0, 0.0, -25.0, 0.0]))
    with pytest.raises(ValueError, match="entry"):
        baselines.make("dip-hybrid", env, entry="always")
