"""Han & Hong's manipulator controllers: gain design (eqs. 17-30, 37) and closed-loop tracking.

Closed-loop figures are whole-episode RMS joint errors in degrees, 8 s episodes at the
env's defaults (200 Hz control, seeded reset with seed 0, i.e. a start up to 1° off the
reference), measured with this file's ``_episode`` and quoted beside each bound.
"""
import math

import gymnasium as gym
import numpy as np
import pytest

import baselines
import envs  # noqa: F401  (registers the ids)
from baselines.arm import ErrorCompensationController, MultivariableController, make_ecc, make_mvc
from baselines.design import (arm_design_params, arm_target_poles, closed_loop_matrix,
                              closed_loop_system, damping_and_frequency, decoupling_pid,
                              ecc_closed_loop_matrix, pole_placement_pd)
from envs.models import arm_chain
from envs.params import ArmParams

CHAIN = arm_chain(ArmParams())
# operating points (q_p, q̇_p): the paper's P, the reference's far end, moving, folded back
POINTS = [((0.0, 0.0), (0.0, 0.0)),
          ((math.radians(57.5), math.radians(35.0)), (0.0, 0.0)),
          ((0.5, 0.3), (1.0, -2.0)),
          ((-0.4, 1.2), (-0.7, 0.9))]


def _gains(q, qd, reading="swapped"):
    E, F, K = arm_design_params(reading)
    A, B, C = CHAIN.linearize(np.array(q), np.array(qd))
    K_P, K_D = pole_placement_pd(A, B, C, E, F)
    Q_P, Q_I, Q_D = decoupling_pid(A, E, F, K)
    return (A, B, C), (K_P, K_D, Q_P, Q_I, Q_D), (E, F, K)


# --------------------------------------------------------------------- design
@pytest.mark.parametrize("reading", ["swapped", "printed"])
@pytest.mark.parametrize("q,qd", POINTS)
def test_closed_loop_poles_are_eq30(q, qd, reading):
    (A, B, C), gains, (E, F, K) = _gains(q, qd, reading)
    got = np.sort_complex(np.linalg.eigvals(closed_loop_matrix(A, B, C, *gains)))
    want = arm_target_poles(E, F, K)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-6)
    # and, independently of any root finding, the characteristic polynomial's coefficients
    # equal those of Π(s² + e_i s + f_i)·Π(s + k_i) expanded (k = 100 is a double root,
    # which np.roots would only resolve to ~1e-4)
    poly = np.array([1.0])
    for e, f, k in zip(np.diag(E), np.diag(F), np.diag(K)):
        poly = np.polymul(poly, np.polymul([1.0, e, f], [1.0, k]))
    np.testing.assert_allclose(np.poly(closed_loop_matrix(A, B, C, *gains)).real, poly, rtol=1e-9)


def test_gains_from_another_point_miss_the_poles():
    # the eq. (30) check discriminates: P = 0 gains on the arm linearized at (57.5°, 35°)
    (A, B, C), _, (E, F, K) = _gains(*POINTS[1])
    _, gains0, _ = _gains(*POINTS[0])
    got = np.sort_complex(np.linalg.eigvals(closed_loop_matrix(A, B, C, *gains0)))
    assert np.max(np.abs(got - arm_target_poles(E, F, K))) > 0.5


def test_printed_sign_of_eq28_would_be_unstable():
    # eq. (28) prints −A23 in the (2, 3) block; with the printed γ̇ = θ_d − θ that is unstable
    (A, B, C), gains, _ = _gains(*POINTS[0])
    A_cl = closed_loop_matrix(A, B, C, *gains)
    assert np.max(np.linalg.eigvals(A_cl).real) < 0
    flipped = A_cl.copy()
    flipped[2:4, 4:6] *= -1
    assert np.max(np.linalg.eigvals(flipped).real) > 0.1


def test_closed_loop_input_matrix_gives_unit_dc_gain():
    # eq. (21): θ/θ_d = K/(s + K), so a constant reference is tracked exactly
    (A, B, C), gains, _ = _gains(*POINTS[1])
    A_cl, B_cl = closed_loop_system(A, B, C, *gains)
    x_ss = -np.linalg.solve(A_cl, B_cl[:, :2])           # θ̇_d = 0
    np.testing.assert_allclose(x_ss[:2], np.eye(2), atol=1e-9)


def test_design_readings():
    E, F, K = arm_design_params()
    np.testing.assert_array_equal(np.diag(E), [18, 16])
    np.testing.assert_array_equal(np.diag(F), [144, 100])
    np.testing.assert_array_equal(np.diag(K), [100, 100])
    zeta, omega, _ = damping_and_frequency(E, F)
    np.testing.assert_allclose(zeta, [0.75, 0.8])
    np.testing.assert_allclose(omega, [12.0, 10.0])
    Ep, Fp, Kp = arm_design_params("printed")
    np.testing.assert_array_equal(np.diag(Ep), [144, 100])
    np.testing.assert_array_equal(np.diag(Fp), [18, 16])
    zeta, omega, roots = damping_and_frequency(Ep, Fp)
    assert abs(zeta[0] - 17.0) < 0.05                    # 144 / (2·√18) = 16.97
    assert abs(np.max(roots[0].real) + 0.125) < 0.001    # the slow pole at −0.125 rad/s
    poles = arm_target_poles(Ep, Fp, Kp)
    assert abs(np.max(poles.real) + 0.125) < 0.001


def test_ecc_closed_loop_is_the_pid_alone():
    (A, B, C), (K_P, K_D, Q_P, Q_I, Q_D), (E, F, K) = _gains(*POINTS[0])
    A37 = ecc_closed_loop_matrix(A, B, C, Q_P, Q_I, Q_D)
    Z = np.zeros((2, 2))
    np.testing.assert_allclose(A37, closed_loop_matrix(A, B, C, Z, Z, Q_P, Q_I, Q_D), atol=1e-12)
    # at P = 0 (B_I = C_I = 0): Π(s³ + k s² + e k s + f k)
    want = np.sort_complex(np.concatenate([np.roots([1, k, e * k, f * k]) for e, f, k in
                                           zip(np.diag(E), np.diag(F), np.diag(K))]))
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(A37)), want, rtol=1e-8)


def test_design_bad_arguments():
    A, B, C = CHAIN.linearize(np.zeros(2))
    E, F, K = arm_design_params()
    with pytest.raises(ValueError, match="reading"):
        arm_design_params("swaped")
    with pytest.raises(ValueError, match="square"):
        pole_placement_pd(A[:1], B, C, E, F)
    with pytest.raises(ValueError, match="C_I"):
        pole_placement_pd(A, B, np.zeros((3, 3)), E, F)
    with pytest.raises(ValueError, match="positive definite"):
        pole_placement_pd(-A, B, C, E, F)
    with pytest.raises(ValueError, match="symmetric"):
        decoupling_pid(A + np.array([[0, 1.0], [0, 0]]), E, F, K)
    with pytest.raises(ValueError, match="NaN"):
        decoupling_pid(A, E, np.array([np.nan, 1.0]), K)
    with pytest.raises(ValueError, match="K"):
        decoupling_pid(A, E, F, [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="f_i"):
        damping_and_frequency(E, [-1.0, 4.0])


# ------------------------------------------------------------ controller units
def _obs(q=(0, 0), qd=(0, 0), qref=(0, 0), qdref=(0, 0)):
    return np.concatenate([q, qd, qref, qdref, [0, 0], [0, 0]]).astype(float)


def test_scheduled_law_is_computed_torque_pid():
    # the documented reading: T = N(q, q̇) + G(q) + M(q) K (ė + E e + F ∫e)
    ctrl = MultivariableController(CHAIN, 0.005, (1e6, 1e6), scheduled=True)
    q, qd, qr, qdr = np.array([0.4, -0.2]), np.array([0.5, 1.0]), np.array([0.41, -0.19]), np.array([0.6, 0.8])
    a, _ = ctrl.predict(_obs(q, qd, qr, qdr), episode_start=True)
    E, F, K = arm_design_params()
    e, ed = qr - q, qdr - qd
    T = CHAIN.coriolis(q, qd) + CHAIN.gravity(q) + CHAIN.mass_matrix(q) @ K @ (ed + E @ e + F @ (0.005 * e))
    np.testing.assert_allclose(a.astype(float) * 1e6, T, rtol=1e-5)


def test_ecc_model_tracks_a_linear_plant_exactly():
    # a plant that *is* the linear model: the torque error (35) must stay ~0
    ctrl = ErrorCompensationController(CHAIN, 0.005, (1e6, 1e6), accel_filter_s=0.0)
    x = np.array([0.01, -0.02, 0.0, 0.0])
    worst = 0.0
    for k in range(200):
        t = 0.005 * k
        qr, qdr = 0.3 * np.array([math.sin(t), math.cos(t)]), 0.3 * np.array([math.cos(t), -math.sin(t)])
        a, _ = ctrl.predict(_obs(x[:2], x[2:], qr, qdr), episode_start=(k == 0))
        x = ctrl.Phi @ x + ctrl.Gam @ (a.astype(float) * 1e6 - ctrl.T_p)   # float32 action: ~1e-7 rel.
        worst = max(worst, float(np.max(np.abs(ctrl.tau_er))))
    # what remains is the float32 rounding of the action (≈ 1e-5 N·m); a model driven by T
    # instead of T − T_p, or started at 0 instead of the measured state, gives ~1e2 N·m here
    assert worst < 1e-2, worst


def test_anti_windup_freeze_holds_the_integrator():
    big = _obs(qref=(1.0, 1.0))                     # 57° error: saturates
    for mode, frozen in (("none", False), ("freeze", True)):
        ctrl = MultivariableController(CHAIN, 0.005, (250.0, 120.0), anti_windup=mode)
        a, _ = ctrl.predict(big, episode_start=True)
        assert np.all(np.abs(a) == 1.0)
        assert np.all(ctrl.gamma == 0.0) == frozen


def test_controller_bad_arguments():
    env = gym.make("TwoLinkArmTracking-v0", disturbance=None)
    try:
        with pytest.raises(TypeError, match="valid.*accel_filter_s"):
            make_ecc(env, acel_filter_s=0.1)
        with pytest.raises(TypeError, match="valid"):
            make_mvc(env, inner_pd=True)
        with pytest.raises(TypeError, match="operating_point"):
            baselines.make("arm-mvc-scheduled", env, operating_point=((0, 0), (0, 0)))
        with pytest.raises(ValueError, match="accel_filter_s"):
            make_ecc(env, accel_filter_s=-0.01)
        with pytest.raises(ValueError, match="anti_windup"):
            make_mvc(env, anti_windup="clamp")
        with pytest.raises(ValueError, match="reading"):
            make_mvc(env, reading="typo")
        with pytest.raises(ValueError, match="operating_point"):
            make_mvc(env, operating_point=((0, 0, 0), (0, 0)))
        with pytest.raises(ValueError, match="E"):
            make_ecc(env, E=[1.0, 2.0, 3.0])
        with pytest.raises(ValueError, match="observation"):
            make_mvc(env).predict(np.zeros(5))
        # explicit E overrides the reading
        ctrl = make_mvc(env, reading="printed", E=[18.0, 16.0])
        np.testing.assert_array_equal(np.diag(ctrl.E), [18.0, 16.0])
        np.testing.assert_array_equal(np.diag(ctrl.F), [18.0, 16.0])
    finally:
        env.close()


# ---------------------------------------------------------------- closed loop
def _episode(name, reference, disturbance, seed=0, episode_s=None, env_kw=None, **kw):
    """(per-joint RMS error deg, max |torque| N·m, torque increments RMS N·m, actions)."""
    ekw = dict(reference=reference, disturbance=disturbance, **(env_kw or {}))
    if episode_s is not None:
        ekw["episode_s"] = episode_s
    env = gym.make("TwoLinkArmTracking-v0", **ekw)
    try:
        ctrl = baselines.make(name, env, **kw)
        obs, _ = env.reset(seed=seed)
        errs, torques, actions = [], [], []
        for t in range(env.unwrapped.max_steps):
            a, _ = ctrl.predict(obs, episode_start=(t == 0))
            obs, _, term, trunc, info = env.step(a)
            errs.append(info["error"])
            torques.append(info["torque"])
            actions.append(a)
            assert not info["diverged"]
            if term or trunc:
                break
    finally:
        env.close()
    e, T = np.degrees(np.array(errs)), np.array(torques)
    return (np.sqrt(np.mean(e**2, axis=0)), np.max(np.abs(T), axis=0),
            np.sqrt(np.mean(np.diff(T, axis=0) ** 2, axis=0)), np.array(actions))


_CACHE = {}


def _rms(name, reference, disturbance):
    key = (name, reference, disturbance)
    if key not in _CACHE:
        _CACHE[key] = _episode(name, reference, disturbance)
    return _CACHE[key]


# Disturbance off.  Measured (seed 0, 8 s), joint 1 / joint 2, deg:
#   arm-mvc   cosine 0.321 / 0.101   trapezoid 0.314 / 0.099
#   arm-ecc   cosine 0.018 / 0.030   trapezoid 0.020 / 0.031
# MVC: on the linear model θ/θ_d = K/(s + K) (eq. 21), so e ≈ θ̇_d/k: for joint 1 on the
# cosine the RMS of θ̇_d/100 is 28.75°·(π/2)/√2/100 = 0.319°, and the trapezoid's cruise
# 38.3°/s gives ~0.38° over three quarters of the time: bound 0.35 (measured + 10 %).
# Joint 2 (measured 0.10) is held to 0.15.  ECC: the compensated arm behaves like the
# linear model under the PID alone, e ≈ θ̈_d/(f k) < 0.01°; what remains is the start
# transient from the up-to-1° start offset (0.265° on joint 1, 0.45° on joint 2 at
# t = 0): bound 0.05.
NODIST_BOUNDS = {"arm-mvc": (0.35, 0.15), "arm-ecc": (0.05, 0.05)}


@pytest.mark.parametrize("reference", ["cosine", "trapezoid"])
@pytest.mark.parametrize("name", ["arm-mvc", "arm-ecc"])
def test_tracking_without_disturbance(name, reference):
    rms, tmax, _, _ = _rms(name, reference, None)
    assert np.all(rms < NODIST_BOUNDS[name]), rms
    # no saturation in the paper's scenarios: peak |T| 118 / 28 N·m (MVC), 120 / 28 (ECC),
    # limits 250 / 120 N·m, which is why no anti-windup is needed by default
    assert np.all(tmax < 0.6 * np.array([250.0, 120.0])), tmax


# Payload disturbance on (2 kg, 0.2 m, 45°·sin(πt)).  Measured, joint 1 / joint 2, deg:
#   arm-mvc            cosine 0.341 / 0.191   trapezoid 0.334 / 0.194
#   arm-mvc-scheduled  cosine 0.026 / 0.190   trapezoid 0.026 / 0.191
#   arm-ecc            cosine 0.020 / 0.046   trapezoid 0.022 / 0.047
# The paper's claim holds: the error compensation removes most of the payload's effect
# (ECC joint 2 goes 0.030 -> 0.046 while the MVC's goes 0.10 -> 0.19).  Asserted: ECC below
# half the MVC's error on both joints (measured ratios 0.06 and 0.24), and below the
# scheduled MVC's on joint 2 (measured 0.24) -- the gain of the compensation loop over a
# re-linearized model that does not know the payload.
@pytest.mark.parametrize("reference", ["cosine", "trapezoid"])
def test_ecc_beats_mvc_under_the_payload(reference):
    ecc, _, _, _ = _rms("arm-ecc", reference, "default")
    mvc, _, _, _ = _rms("arm-mvc", reference, "default")
    assert np.all(ecc < 0.5 * mvc), (ecc, mvc)
    assert np.all(ecc < 0.08), ecc
    assert np.all(mvc > 0.15), mvc          # the payload does cost the MVC (joint 2: 0.10 -> 0.19)


def test_ecc_beats_scheduled_mvc_under_the_payload():
    ecc, _, _, _ = _rms("arm-ecc", "cosine", "default")
    sched, _, _, _ = _rms("arm-mvc-scheduled", "cosine", "default")
    assert ecc[1] < 0.5 * sched[1], (ecc, sched)


def test_acceleration_filter_trades_tracking_for_smoothness():
    # θ̈_er by backward difference through a first-order filter (accel_filter_s).
    # Payload on, no noise, 4 s cosine: joint-2 RMS 0.0352° (no filter), 0.0457° (10 ms,
    # default), 0.106° (100 ms): a slower filter compensates later.
    j2 = [_episode("arm-ecc", "cosine", "default", episode_s=4.0, accel_filter_s=tf)[0][1]
          for tf in (0.0, 0.01, 0.1)]
    assert j2[0] < j2[1] < j2[2], j2
    assert j2[2] > 1.5 * j2[0], j2
    # With measurement noise (3e-4 rad, 3e-3 rad/s) the raw difference amplifies the rate
    # noise by 1/dt: RMS torque step of joint 1 14.6 N·m unfiltered, 8.3 N·m with 10 ms.
    noisy = {"obs_noise": (3e-4, 3e-3)}
    raw = _episode("arm-ecc", "cosine", "default", episode_s=4.0, env_kw=noisy, accel_filter_s=0.0)[2]
    filt = _episode("arm-ecc", "cosine", "default", episode_s=4.0, env_kw=noisy, accel_filter_s=0.01)[2]
    assert np.all(filt < 0.75 * raw), (filt, raw)


@pytest.mark.parametrize("name", ["arm-mvc", "arm-mvc-scheduled", "arm-ecc"])
def test_predict_resets_on_episode_start(name):
    env = gym.make("TwoLinkArmTracking-v0", reference="cosine", episode_s=1.0)
    try:
        ctrl = baselines.make(name, env)
        runs = []
        for start_flag in (True, True, False):
            obs, _ = env.reset(seed=3)
            acts = []
            for t in range(env.unwrapped.max_steps):
                a, _ = ctrl.predict(obs, episode_start=(t == 0) and start_flag)
                obs, *_ = env.step(a)
                acts.append(a)
            runs.append(np.array(acts))
    finally:
        env.close()
    np.testing.assert_array_equal(runs[0], runs[1])
    # without the reset the integrator (and the ECC's model) carry over: the actions differ
    assert np.max(np.abs(runs[2] - runs[0])) > 1e-3


def test_printed_reading_saturates_and_can_lose_the_arm():
    # reading="printed" (E = diag(144, 100), F = diag(18, 16)) makes Q_P = A_I E K ten times
    # larger than the swapped reading's (about 85 000 N·m/rad on joint 1): a 1° start offset
    # asks for ~1500 N·m.  Measured, no disturbance, cosine, 8 s:
    #   seed 2 (start offset ~1°): ECC printed RMS 81° / 365°, torque saturated 100 % of the
    #   time (the arm is lost); ECC swapped 0.02° / 0.03°; MVC printed 0.32° / 0.25°.
    #   exact start θ = (0, 0): ECC printed 0.003° / 0.003° (it tracks when nothing saturates).
    # (with the payload, seeds 0, 2, 3 lose the arm under the printed ECC, seed 3 also under
    # the printed MVC: 7.6° / 34.9°.)  A finding about the printed gains, kept selectable.
    lost = _episode("arm-ecc", "cosine", None, seed=2, reading="printed")[0]
    fine = _episode("arm-ecc", "cosine", None, seed=2)[0]
    mvc = _episode("arm-mvc", "cosine", None, seed=2, reading="printed")[0]
    assert np.all(lost > 10.0), lost
    assert np.all(fine < 0.05), fine
    assert np.all(mvc < 0.4), mvc
