"""Analytic dynamics of both robots (numpy): one place for every formula.

Both robots are planar serial chains in the vertical plane with relative joint
angles, ``q_i`` measured counter-clockwise, link 1's angle from the horizontal
(+x), gravity along −z.  One recursive Newton–Euler routine (:func:`rnea`) gives
the inverse dynamics ``τ = M(q) q̈ + N(q, q̇) + G(q)`` (Han & Hong eq. 2/39,
Nam & Yi eq. 1); M, N and G are read off it.  It is written so that it also runs
on complex numbers, which gives exact (complex-step) derivatives for the
linearization of Han & Hong eq. (10).

What lives here
---------------
* :class:`PlanarChain` -- M, N, G, inverse/forward dynamics, CoM positions,
  linearization ``(A_I, B_I, C_I)`` at an operating point, RK4 integration.
* :func:`arm_chain`, :func:`arm_payload_chain`, :func:`arm_eq40` -- the
  manipulator as a chain, with the payload link, and the paper's printed
  closed form (40) (used to check the chain).
* :func:`pendulum_chain`, :func:`virtual_link`, :func:`virtual_chain` -- the
  double inverted pendulum and the "virtual link" of Nam & Yi eqs. (4), (5), (9).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .params import ArmParams, Link, PayloadParams, PendulumParams


def _cross(a0, a1, b0, b1):
    return a0 * b1 - a1 * b0


def rnea(links: Sequence[Link], g: float, q, qd, qdd, gravity: bool = True):
    """Planar recursive Newton–Euler inverse dynamics (no friction).

    Parameters
    ----------
    links : sequence of Link
    g : float            gravitational acceleration, m/s²
    q, qd, qdd : (..., n) relative joint angles (rad), rates, accelerations; leading
                         (batch) axes broadcast, row by row the same arithmetic as one call
    gravity : bool       include gravity

    Returns
    -------
    tau : (..., n) joint torques, N·m.  Works for real or complex inputs.
    """
    n = len(links)
    dtype = np.result_type(np.asarray(q), np.asarray(qd), np.asarray(qdd), float)
    phi = np.cumsum(np.asarray(q, dtype=dtype), axis=-1)
    w = np.cumsum(np.asarray(qd, dtype=dtype), axis=-1)
    a = np.cumsum(np.asarray(qdd, dtype=dtype), axis=-1)
    c, s = np.cos(phi), np.sin(phi)
    if phi.ndim == w.ndim == a.ndim == 1:
        shape = (n,)            # one call: x[i] below is a numpy scalar, as it always was
    else:                       # a batch: x[i] is the column (...,) of joint i
        shape = np.broadcast_shapes(phi.shape, w.shape, a.shape)
        a, c, s, w = (x if x.ndim == 1 else np.moveaxis(x, -1, 0) for x in (a, c, s, w))
    # w²: a numpy scalar's ** 2 is libm pow; a column's ** 2 would be w·w (an ulp off at times), so real
    # batch columns take pow explicitly and every row keeps the one-call arithmetic
    w2 = [np.float_power(w[i], 2) for i in range(n)] if w.ndim > 1 and dtype == np.float64 else [w[i] ** 2 for i in range(n)]
    # forward pass: joint and CoM accelerations (base accelerating up by g = gravity)
    ax, az = dtype.type(0), dtype.type(g if gravity else 0.0)
    acx, acz = [None] * n, [None] * n
    for i, L in enumerate(links):
        acx[i] = ax + L.com * (-a[i] * s[i] - w2[i] * c[i])
        acz[i] = az + L.com * (a[i] * c[i] - w2[i] * s[i])
        ax = ax + L.length * (-a[i] * s[i] - w2[i] * c[i])
        az = az + L.length * (a[i] * c[i] - w2[i] * s[i])
    # backward pass: forces and moments about each joint
    tau = np.zeros(shape, dtype=dtype)
    fx, fz, nz = dtype.type(0), dtype.type(0), dtype.type(0)
    for i in range(n - 1, -1, -1):
        L = links[i]
        mx, mz = L.mass * acx[i], L.mass * acz[i]
        nz = (L.inertia_com * a[i] + nz
              + _cross(L.com * c[i], L.com * s[i], mx, mz)
              + _cross(L.length * c[i], L.length * s[i], fx, fz))
        fx, fz = fx + mx, fz + mz
        tau[..., i] = nz
    return tau


class PlanarChain:
    """Rigid planar serial chain in the vertical plane.

    ``M(q) q̈ + N(q, q̇) + G(q) + F q̇ = τ`` with viscous friction ``F = diag(friction)``.

    Parameters
    ----------
    links : sequence of Link
    g : float, m/s²
    friction : sequence of float, N·m·s/rad per joint (default zeros)
    """

    def __init__(self, links: Sequence[Link], g: float, friction: Sequence[float] | None = None):
        self.links = tuple(links)
        self.n = len(self.links)
        self.g = float(g)
        f = np.zeros(self.n) if friction is None else np.asarray(friction, dtype=float)
        if f.shape != (self.n,):
            raise ValueError(f"friction needs {self.n} values, got {f.shape}")
        self.friction = f

    # -- the three terms of eq. (2) --------------------------------------------
    def mass_matrix(self, q) -> np.ndarray:
        """M(q), (n, n), kg·m²; for a batch q of shape (..., n), (..., n, n)."""
        z = np.zeros(self.n)
        cols = [rnea(self.links, self.g, q, z, np.eye(self.n)[k], gravity=False) for k in range(self.n)]
        return np.stack(cols, axis=-1)

    def coriolis(self, q, qd) -> np.ndarray:
        """N(q, q̇): centrifugal and Coriolis torques, (n,), N·m."""
        return rnea(self.links, self.g, q, qd, np.zeros(self.n), gravity=False)

    def gravity(self, q) -> np.ndarray:
        """G(q), (n,), N·m."""
        z = np.zeros(self.n)
        return rnea(self.links, self.g, q, z, z, gravity=True)

    def inverse_dynamics(self, q, qd, qdd, friction: bool = True) -> np.ndarray:
        tau = rnea(self.links, self.g, q, qd, qdd)
        return tau + self.friction * np.asarray(qd) if friction else tau

    def forward_dynamics(self, q, qd, tau) -> np.ndarray:
        """q̈ = M⁻¹ (τ − N − G − F q̇)."""
        rhs = np.asarray(tau, float) - rnea(self.links, self.g, q, qd, np.zeros(self.n)) - self.friction * qd
        return np.linalg.solve(self.mass_matrix(q), rhs)

    # -- linearization, Han & Hong eq. (10) -------------------------------------
    def linearize(self, q_p, qd_p=None, qdd_p=None, h: float = 1e-20):
        """Linearized model at the operating point P = (q_p, q̇_p, q̈_p).

        Returns ``(A_I, B_I, C_I)`` with A_I = M(q_p), B_I = ∂N/∂q̇ and
        C_I = ∂(N + G)/∂q at P (Han & Hong eq. 10, with M(q_p + Δq) ≈ M(q_p) as in
        eq. 7), so that ``τ − T_p ≈ A_I θ̈ + B_I θ̇ + C_I θ`` (eq. 8).  Friction is
        not part of the paper's model and is left out.  The derivatives are
        complex-step derivatives of :func:`rnea`: exact to rounding.

        The paper's printed B_I, C_I (eqs. 42, 43) carry stray velocity terms and
        are not the derivative of (40) (SPEC section 1); this is the derivative.
        """
        q_p = np.asarray(q_p, float)
        qd_p = np.zeros(self.n) if qd_p is None else np.asarray(qd_p, float)
        z = np.zeros(self.n)
        A = self.mass_matrix(q_p)
        B = np.empty((self.n, self.n))
        C = np.empty((self.n, self.n))
        for k in range(self.n):
            dq = np.zeros(self.n, complex)
            dq[k] = 1j * h
            B[:, k] = rnea(self.links, self.g, q_p, qd_p + dq, z, gravity=False).imag / h
            C[:, k] = rnea(self.links, self.g, q_p + dq, qd_p, z, gravity=True).imag / h
        return A, B, C

    def operating_torque(self, q_p, qd_p=None, qdd_p=None) -> np.ndarray:
        """T_p of Han & Hong eq. (3): the torque that holds the operating point (q_p may be a (..., n) batch)."""
        z = np.zeros(self.n)
        qd_p = z if qd_p is None else qd_p
        qdd_p = z if qdd_p is None else qdd_p
        return rnea(self.links, self.g, q_p, qd_p, qdd_p)

    # -- kinematics ------------------------------------------------------------
    def joint_positions(self, q) -> np.ndarray:
        """(n + 1, 2) positions (x, z) of each joint and the tip, m."""
        phi = np.cumsum(q)
        pts = [np.zeros(2)]
        for L, p in zip(self.links, phi):
            pts.append(pts[-1] + L.length * np.array([np.cos(p), np.sin(p)]))
        return np.array(pts)

    def com_positions(self, q) -> np.ndarray:
        """(n, 2) centre-of-mass positions (x, z) of each link, m."""
        phi = np.cumsum(q)
        joints = self.joint_positions(q)
        return np.array([joints[i] + L.com * np.array([np.cos(p), np.sin(p)])
                         for i, (L, p) in enumerate(zip(self.links, phi))])

    def energy(self, q, qd) -> float:
        """Kinetic + potential energy, J (potential zero at z = 0)."""
        qd = np.asarray(qd, float)
        pe = sum(L.mass * self.g * c[1] for L, c in zip(self.links, self.com_positions(q)))
        return 0.5 * qd @ self.mass_matrix(q) @ qd + pe

    # -- integration -----------------------------------------------------------
    def rk4(self, q, qd, tau, dt: float, steps: int = 1):
        """Integrate ``steps`` RK4 steps of size dt under constant torque."""
        x = np.concatenate([np.asarray(q, float), np.asarray(qd, float)])
        n = self.n

        def f(x):
            return np.concatenate([x[n:], self.forward_dynamics(x[:n], x[n:], tau)])

        for _ in range(steps):
            k1 = f(x)
            k2 = f(x + 0.5 * dt * k1)
            k3 = f(x + 0.5 * dt * k2)
            k4 = f(x + dt * k3)
            x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        return x[:n], x[n:]


# ----------------------------------------------------------------------- arm
def arm_chain(p: ArmParams) -> PlanarChain:
    """The manipulator of Han & Hong section IV (no payload): eq. (40) as a chain."""
    return PlanarChain(p.links(), p.g, p.friction)


def arm_payload_chain(p: ArmParams, payload: PayloadParams) -> PlanarChain:
    """The manipulator with the disturbance link at the tip (joint 3, servo-driven)."""
    return PlanarChain(p.links() + (payload.link(),), p.g, tuple(p.friction) + (0.0,))


def arm_eq40(p: ArmParams, q, qd):
    """Han & Hong eq. (40) as printed (M, N, G of the two-link arm).

    Written with the lumped parameters a1..a5 (section IV).  ``q``, ``qd`` may be
    batched, shape (..., 2); then M has shape (..., 2, 2) and N, G (..., 2).  The
    closed form is what the agents' computed-torque feed-forward
    (:class:`agents.wrappers.ArmComputedTorque`) uses; the tests check it
    against the chain to 1e-12.
    """
    a = p.lumped()
    a1, a2, a3, a4, a5 = (a[k] for k in ("a1", "a2", "a3", "a4", "a5"))
    q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
    t1, t2 = q[..., 0], q[..., 1]
    d1, d2 = qd[..., 0], qd[..., 1]
    c2, s2 = np.cos(t2), np.sin(t2)
    m12 = a3 + 0.5 * a2 * c2
    M = np.stack([np.stack([a1 + a2 * c2, m12], -1),
                  np.stack([m12, np.full_like(c2, a3)], -1)], -2)
    N = np.stack([-a2 * s2 * d1 * d2 - 0.5 * a2 * s2 * d2**2,
                  0.5 * a2 * s2 * d1**2], -1)
    G = np.stack([a4 * np.cos(t1) + a5 * np.cos(t1 + t2),
                  a5 * np.cos(t1 + t2)], -1)
    return M, N, G


# ------------------------------------------------------------------ pendulum
def pendulum_chain(p: PendulumParams) -> PlanarChain:
    """The three-link pendulum (links 1-3 of Table 1), friction f1, f2 on joints 1, 2."""
    return PlanarChain(p.links(), p.g, tuple(p.friction) + (0.0,))


@dataclass(frozen=True)
class VirtualLink:
    """Links 2 and 3 as one link (Nam & Yi eqs. 4, 5, 9), for a given θ3.

    Attributes
    ----------
    theta2n : rad, angle of the virtual link's CoM direction relative to link 2
    theta2n_dot : rad/s
    l2n : m, joint 2 to the combined centre of mass
    mass : kg, m2 + m3
    inertia_com : kg·m², combined inertia about the combined CoM
    """

    theta2n: float
    theta2n_dot: float
    l2n: float
    mass: float
    inertia_com: float


def virtual_link(p: PendulumParams, theta3: float, theta3_dot: float = 0.0) -> VirtualLink:
    """Nam & Yi eqs. (4), (5), (9), from the geometry of the combined CoM.

    With C1 = m3·lc3, C2 = m2·lc2 + m3·l2, C3 = m3·lc3:
    θ2n = atan2(C1 sin θ3, C2 + C3 cos θ3),
    l2n = √((C2 + C3 cos θ3)² + (C1 sin θ3)²) / (m2 + m3),
    θ̇2n = θ̇3 · (C1·C3 + C1·C2 cos θ3) / ((C2 + C3 cos θ3)² + C1² sin² θ3)  (eq. 9).

    The printed constants C1 = m2·lc3, C3 = m3·lc2 (and C4, C5 of eq. 5) are
    garbled in print; these are the geometric ones (SPEC section 2), checked
    against PyBullet's centre of mass in the tests.  eq. (9) prints dθ2n/dθ3;
    the rate is that times θ̇3.
    """
    C1, C2, C3 = virtual_link_constants(p)
    theta2n, theta2n_dot = virtual_angle(C1, C2, C3, theta3, theta3_dot)
    l2n, m, inertia_com = _virtual_link_body(virtual_link_body_constants(p), C1, C2, C3, np.cos(theta3),
                                             np.sin(theta3), float)
    return VirtualLink(theta2n, theta2n_dot, l2n, m, float(inertia_com))


def virtual_links(p: PendulumParams, theta3, theta3_dot) -> VirtualLink:
    """:func:`virtual_link` for arrays θ3, θ̇3 (a batch of rows): a VirtualLink whose fields are arrays.

    The same formulas and the same operations in the same order, so each row equals the scalar
    call bit for bit (θ2n through ``math.atan2`` per entry: numpy's ``arctan2`` differs from it by
    an ulp on about 7 % of arguments).
    """
    return virtual_links_rows(virtual_link_constants(p), virtual_link_body_constants(p), theta3, theta3_dot)


def virtual_links_rows(constants, body, theta3, theta3_dot) -> VirtualLink:
    """:func:`virtual_links` from the models' constants, which may differ from row to row: ``constants``
    C1, C2, C3 (:func:`virtual_link_constants`) and ``body`` (:func:`virtual_link_body_constants`), each
    entry a float or an (n,) array (one model per row, as :mod:`baselines.adaptive` runs them).  Each row
    equals :func:`virtual_link` on its own model bit for bit: the constants are the scalar path's floats,
    and what follows is the same element-wise arithmetic."""
    theta3 = np.asarray(theta3, dtype=np.float64)
    C1, C2, C3 = constants
    theta2n, theta2n_dot = virtual_angles(C1, C2, C3, theta3, theta3_dot)
    l2n, m, inertia_com = _virtual_link_body(body, C1, C2, C3, np.cos(theta3), np.sin(theta3), np.asarray)
    return VirtualLink(theta2n, theta2n_dot, l2n, m, inertia_com)


def virtual_link_body_constants(p: PendulumParams) -> tuple[float, float, float, float, float]:
    """The parts of eq. (5) and of the combined inertia that do not depend on θ3, as floats: m2 + m3,
    l2² + lc3², 2·l2·lc3, I2 (about joint 2) + I3 (about its CoM), m3."""
    L1, L2, L3 = p.links()
    return (L2.mass + L3.mass, L2.length**2 + L3.com**2, 2 * L2.length * L3.com,
            L2.inertia_joint + L3.inertia_com, L3.mass)


def _virtual_link_body(body, C1, C2, C3, c, s, kind):
    """l2n (eq. 5), m2 + m3 and the combined inertia about the combined CoM, from c = cos θ3, s = sin θ3
    (``kind`` float or np.asarray) and ``body`` (:func:`virtual_link_body_constants`).  l2n² is
    ``pow(l2n, 2)`` for both (numpy's array ``** 2`` is l2n·l2n, which differs from ``pow`` by an ulp on
    about 0.1 % of arguments)."""
    m, r3_const, r3_cos, inertia_const, m3 = body
    l2n = kind(np.hypot(C2 + C3 * c, C1 * s) / m)
    r3_sq = r3_const + r3_cos * c
    inertia_joint = inertia_const + m3 * r3_sq
    return l2n, m, inertia_joint - m * (l2n ** 2 if kind is float else np.float_power(l2n, 2))


def _atan2_rows(y, x):
    """``math.atan2`` entry by entry (float64 array out): the scalar path's arctangent, bit for bit."""
    return _ATAN2(y, x).astype(np.float64)


_ATAN2 = np.frompyfunc(math.atan2, 2, 1)


def virtual_link_constants(p: PendulumParams) -> tuple[float, float, float]:
    """C1 = m3·lc3, C2 = m2·lc2 + m3·l2, C3 = m3·lc3 (the geometric reading of eq. 4)."""
    L1, L2, L3 = p.links()
    return L3.mass * L3.com, L2.mass * L2.com + L3.mass * L2.length, L3.mass * L3.com


def virtual_angle(C1: float, C2: float, C3: float, theta3: float, theta3_dot: float = 0.0):
    """θ2n (eq. 4) and θ̇2n (eq. 9) from the constants C1..C3; rad, rad/s (scalar, fast).

    Plain scalar code on purpose: :mod:`envs.vector` compiles this very source with numba (which cannot
    take ``math.atan2`` as an argument), and :func:`virtual_angles` is the same formula for rows."""
    c, s = math.cos(theta3), math.sin(theta3)
    x, y = C2 + C3 * c, C1 * s
    return math.atan2(y, x), theta3_dot * (C1 * C3 + C1 * C2 * c) / (x * x + y * y)


def virtual_angles(C1: float, C2: float, C3: float, theta3, theta3_dot):
    """:func:`virtual_angle` for arrays θ3, θ̇3 (rows of a batch); each entry equals the scalar call bit for bit."""
    theta3 = np.asarray(theta3, dtype=np.float64)
    return _virtual_angle(C1, C2, C3, np.cos(theta3), np.sin(theta3), _atan2_rows,
                          np.asarray(theta3_dot, dtype=np.float64))


def _virtual_angle(C1, C2, C3, c, s, atan2, theta3_dot):
    """Eqs. (4), (9) from c = cos θ3, s = sin θ3 (floats or arrays; ``atan2`` of the matching kind)."""
    x, y = C2 + C3 * c, C1 * s
    return atan2(y, x), theta3_dot * (C1 * C3 + C1 * C2 * c) / (x * x + y * y)


def virtual_chain(p: PendulumParams, theta3: float) -> PlanarChain:
    """The two-link model of Nam & Yi eqs. (2), (3) for a fixed θ3.

    Coordinates (θ1, θv) with θv = θ2 + θ2n; link 2 is the virtual link.  Its
    M, N, G are the paper's d11, d12, d22, h, g1, g2 with m2 → m2 + m3,
    l2 → l2n and I2 → the combined inertia.  Friction f1, f2 as in eqs. (2), (3).
    """
    L1 = p.links()[0]
    v = virtual_link(p, theta3)
    lv = Link(mass=v.mass, length=max(v.l2n, 1e-9), com=v.l2n, inertia_com=v.inertia_com)
    return PlanarChain((L1, lv), p.g, p.friction)
