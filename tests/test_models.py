"""The analytic models against the papers' numbers, PyBullet, and their own derivatives."""
import math

import gymnasium as gym
import numpy as np
import pybullet as pb
import pytest

import envs  # noqa: F401  (registers the ids)
from envs.models import (arm_chain, arm_eq40, arm_payload_chain, pendulum_chain, virtual_chain,
                         virtual_link)
from envs.params import ArmParams, PayloadParams, PendulumParams

PAPER_LUMPED = {"a1": 3.82, "a2": 2.12, "a3": 0.71, "a4": 81.82, "a5": 24.06}


def test_lumped_parameters_match_the_paper():
    got = ArmParams().lumped()
    for k, v in PAPER_LUMPED.items():
        # the paper prints 2-3 significant digits; a3 = 0.7067 prints as 0.71 (0.47 % off),
        # so a3 is held to its printed rounding, the others to 0.2 %
        tol = 0.005 / v if k == "a3" else 0.002
        assert abs(got[k] - v) / v < tol, (k, got[k], v)


def test_chain_equals_printed_eq40():
    p, rng = ArmParams(), np.random.default_rng(1)
    chain = arm_chain(p)
    for _ in range(20):
        q, qd = rng.uniform(-3, 3, 2), rng.uniform(-4, 4, 2)
        M, N, G = arm_eq40(p, q, qd)
        np.testing.assert_allclose(chain.mass_matrix(q), M, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(chain.coriolis(q, qd), N, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(chain.gravity(q), G, rtol=1e-12, atol=1e-12)
    # batched: row i of a (n, 2) call equals the single call
    qs, qds = rng.uniform(-3, 3, (5, 2)), rng.uniform(-4, 4, (5, 2))
    Mb, Nb, Gb = arm_eq40(p, qs, qds)
    assert Mb.shape == (5, 2, 2) and Nb.shape == Gb.shape == (5, 2)
    for i in range(5):
        np.testing.assert_allclose(chain.mass_matrix(qs[i]), Mb[i], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(chain.coriolis(qs[i], qds[i]) + chain.gravity(qs[i]), Nb[i] + Gb[i],
                                   rtol=1e-12, atol=1e-12)


CASES = [
    ("TwoLinkArmTracking-v0", {"disturbance": None}),
    ("TwoLinkArmTracking-v0", {}),
    ("DoublePendulumBalance-v0", {}),
]


@pytest.mark.parametrize("env_id,kw", CASES)
def test_pybullet_mass_matrix_and_inverse_dynamics_match_model(env_id, kw):
    env = gym.make(env_id, **kw).unwrapped
    env.reset(seed=0)
    chain, w = env.plant_chain, env.world
    cid = w.client._client
    rng = np.random.default_rng(2)
    for _ in range(25):
        q, qd, qdd = (rng.uniform(-a, a, chain.n) for a in (3.0, 4.0, 10.0))
        M_pb = np.array(pb.calculateMassMatrix(w.body, list(q), physicsClientId=cid))
        tau_pb = np.array(pb.calculateInverseDynamics(w.body, list(q), list(qd), list(qdd), physicsClientId=cid))
        M = chain.mass_matrix(q)
        tau = chain.inverse_dynamics(q, qd, qdd, friction=False)
        assert np.max(np.abs(M_pb - M)) <= 1e-6 * np.max(np.abs(M))
        assert np.max(np.abs(tau_pb - tau)) <= 1e-6 * np.max(np.abs(tau))
        # gravity and Coriolis terms separately
        G_pb = np.array(pb.calculateInverseDynamics(w.body, list(q), [0.0] * chain.n, [0.0] * chain.n,
                                                    physicsClientId=cid))
        np.testing.assert_allclose(G_pb, chain.gravity(q), rtol=1e-6, atol=1e-9)
        NG_pb = np.array(pb.calculateInverseDynamics(w.body, list(q), list(qd), [0.0] * chain.n,
                                                     physicsClientId=cid))
        np.testing.assert_allclose(NG_pb - G_pb, chain.coriolis(q, qd), rtol=1e-6, atol=1e-9)
    env.close()


def engine_vs_rk4(physics_hz, torques, q0, friction=(0.0, 0.0), **engine_kw):
    """Max angle error after the torque sequence (one torque per 10 ms control step) against RK4 of the model.

    ``engine_kw`` selects the engine (default PyBullet; ``engine="mujoco", integrator=...`` for
    tests/test_mujoco.py).
    """
    env = gym.make("TwoLinkArmTracking-v0", disturbance=None, control_hz=100.0, physics_hz=physics_hz,
                   friction=friction, torque_limit=(250.0, 120.0), **engine_kw).unwrapped
    env.reset(seed=0, options={"qpos": q0, "qvel": [0.0, 0.0]})
    for tau in torques:
        env.step(np.asarray(tau) / env.torque_limit)
    err = np.max(np.abs(env.q - _rk4_reference(env.plant_params, q0, torques)))
    env.close()
    return err


_RK4_REFERENCE = {}


def _rk4_reference(params, q0, torques):
    """The angles of the model after ``torques`` from ``q0`` at rest, "exact": RK4 at 10 kHz.  The same for
    every engine and rate a test compares, so computed once per process for its arguments (1.4 CPU s each,
    most of a convergence test's time)."""
    key = (params, tuple(map(float, q0)), tuple(np.asarray(t, float).tobytes() for t in torques))
    if key not in _RK4_REFERENCE:
        chain = arm_chain(params)
        q, qd = np.array(q0, float), np.zeros(2)
        for tau in torques:
            q, qd = chain.rk4(q, qd, tau, dt=1e-4, steps=100)
        _RK4_REFERENCE[key] = q
    return _RK4_REFERENCE[key].copy()


@pytest.mark.parametrize("kind", ["torque-free", "random-torque", "friction"])
def test_pybullet_converges_to_the_analytic_model_at_first_order(kind):
    q0 = [0.5, -0.3]
    rng = np.random.default_rng(3)
    steps = 10  # 0.1 s
    if kind == "torque-free":
        torques = [np.zeros(2)] * steps
    else:
        torques = [rng.uniform(-60, 60, 2) for _ in range(steps)]
    friction = (2.0, 1.0) if kind == "friction" else (0.0, 0.0)
    e1 = engine_vs_rk4(1000.0, torques, q0, friction)
    e2 = engine_vs_rk4(2000.0, torques, q0, friction)
    e4 = engine_vs_rk4(4000.0, torques, q0, friction)
    # SPEC: about 1e-3 rad after 0.1 s at 1 kHz for the free arm (measured 1.26e-3 here)
    assert 2e-4 < e1 < 5e-3, e1
    # first order: the error halves when the physics rate doubles (measured ratios 2.00)
    assert 1.7 < e1 / e2 < 2.3, (e1, e2)
    assert 1.7 < e2 / e4 < 2.3, (e2, e4)


def test_linearization_matches_finite_differences():
    rng = np.random.default_rng(4)
    for chain in (arm_chain(ArmParams()), pendulum_chain(PendulumParams())):
        for _ in range(5):
            q, qd = rng.uniform(-2, 2, chain.n), rng.uniform(-3, 3, chain.n)
            A, B, C = chain.linearize(q, qd)
            np.testing.assert_allclose(A, chain.mass_matrix(q), rtol=1e-12)
            h = 1e-6
            for k in range(chain.n):
                e = np.zeros(chain.n)
                e[k] = h
                dN = (chain.coriolis(q, qd + e) - chain.coriolis(q, qd - e)) / (2 * h)
                dNG = ((chain.coriolis(q + e, qd) + chain.gravity(q + e))
                       - (chain.coriolis(q - e, qd) + chain.gravity(q - e))) / (2 * h)
                np.testing.assert_allclose(B[:, k], dN, rtol=1e-6, atol=1e-7)
                np.testing.assert_allclose(C[:, k], dNG, rtol=1e-6, atol=1e-7)
    # at rest the velocity matrix vanishes and C_I is the gravity stiffness
    A, B, C = arm_chain(ArmParams()).linearize([0.0, 0.0])
    a = ArmParams().lumped()
    assert np.all(B == 0)
    np.testing.assert_allclose(C, [[0, 0], [0, 0]], atol=1e-9)  # at θ = 0, ∂G/∂q ∝ sin 0
    A, B, C = arm_chain(ArmParams()).linearize([math.pi / 2, 0.0])
    np.testing.assert_allclose(C, -np.array([[a["a4"] + a["a5"], a["a5"]], [a["a5"], a["a5"]]]), rtol=1e-9)


def test_virtual_link_matches_pybullet_centre_of_mass():
    env = gym.make("DoublePendulumBalance-v0").unwrapped
    env.reset(seed=0)
    p = env.nominal_params
    rng = np.random.default_rng(5)
    for _ in range(20):
        q = np.array([rng.uniform(1.4, 1.75), rng.uniform(-1, 1), rng.uniform(-1.2, 1.2)])
        env.world.reset_state(q, np.zeros(3))
        com = (p.m2 * env.world.com(1) + p.m3 * env.world.com(2)) / (p.m2 + p.m3)
        joint2 = env.plant_chain.joint_positions(q)[1]
        d = com - joint2
        v = virtual_link(p, q[2])
        assert abs(np.hypot(*d) - v.l2n) < 1e-9
        ang = math.atan2(d[1], d[0]) - (q[0] + q[1])
        assert abs(math.remainder(ang - v.theta2n, 2 * math.pi)) < 1e-9
    # the paper's ±3.5° disturbance is θ3 = ±24° (SPEC section 2): measured 3.40°
    assert 3.2 < math.degrees(virtual_link(p, math.radians(24)).theta2n) < 3.6
    # eq. (9): the rate is dθ2n/dθ3 · θ̇3
    h = 1e-6
    for th3 in (-0.4, 0.0, 0.3):
        num = (virtual_link(p, th3 + h).theta2n - virtual_link(p, th3 - h).theta2n) / (2 * h)
        assert abs(virtual_link(p, th3, 1.0).theta2n_dot - num) < 1e-7
    env.close()


def test_virtual_chain_is_the_locked_three_link_pendulum():
    """With θ3 locked, the 2-link virtual model has the same gravity torque about the ankle."""
    p = PendulumParams()
    full = pendulum_chain(p)
    for th3 in (-0.42, 0.0, 0.42):
        v = virtual_link(p, th3)
        vc = virtual_chain(p, th3)
        for th1, th2 in ((1.6, 0.1), (1.4, -0.3)):
            g_full = full.gravity([th1, th2, th3])
            g_v = vc.gravity([th1, th2 + v.theta2n])
            np.testing.assert_allclose(g_v, g_full[:2], rtol=1e-10, atol=1e-12)
            # kinetic energy of a rigid motion (θ̇3 = 0) agrees
            qd = np.array([0.7, -1.1])
            ke_full = 0.5 * np.r_[qd, 0] @ full.mass_matrix([th1, th2, th3]) @ np.r_[qd, 0]
            ke_v = 0.5 * qd @ vc.mass_matrix([th1, th2 + v.theta2n]) @ qd
            assert abs(ke_full - ke_v) < 1e-12


def test_payload_chain_and_params_validation():
    chain = arm_payload_chain(ArmParams(), PayloadParams())
    assert chain.n == 3
    with pytest.raises(ValueError, match="m1 must be a finite number > 0"):
        ArmParams(m1=-1.0)
    with pytest.raises(ValueError, match="inertia"):
        PendulumParams(I3=0.0001)  # below m·lc² read about the joint
    with pytest.raises(TypeError, match="valid"):
        ArmParams().replace(mass1=3.0)
