"""The analytic engine: the chain model of :mod:`envs.models` integrated by classical RK4, compiled.

One numba kernel (:func:`control_step`) advances a *batch* of N planar chains (n = 2 or
3 links) by one control step: ``n_sub`` physics sub-steps of RK4 at ``physics_dt``, each
with the disturbance servo evaluated once from the state at the sub-step's start and
held over the four RK4 stages (what the MuJoCo engine does: ``qfrc_applied`` set before
every ``mj_step``), the first-order torque lag per sub-step and the torque pulse
(as :meth:`envs.base.PlanarRobotEnv._physics_general`).  The dynamics are
``M(q) q̈ + N(q, q̇) + G(q) + F q̇ = τ + τ_stop`` (Han & Hong eq. 2, Nam & Yi eq. 1):
M from the links' CoM Jacobians, N + G by the recursive Newton–Euler pass of
:func:`envs.models.rnea` written out in scalar code.

Compiled with numba's ``error_model="numpy"``, cached on disk (:func:`envs.engines.jit.cached_njit`): a
blown-up state gives inf/NaN (which the envs flag as diverged), never an exception.  The kernel is a loop over envs of scalar code: each env's numbers depend on its own
inputs only, bit for bit the same whatever N and however episodes are split into
batches.  Every physical parameter is an array over the batch (:class:`ChainBatch`):
link masses, lengths, CoMs, inertias, friction, g, the stop, the servo's law and
limit, the lag and the pulse can differ per env.

The ankle stop (joint 1 of the pendulum) is MuJoCo's soft joint limit in acceleration
form, evaluated at every RK4 stage and unilateral: when joint 1 is past a limit by
``r`` (< 0) with velocity ``v`` (along the constraint), the constraint force is
``f = max(0, (a_ref − a0) / (A + R))`` with ``a_ref = −b v − k·d(r)·r``,
``b = 2 / (d_max τ_s)``, ``k = 1 / (d_max² τ_s² ζ²)``, ``A = (M⁻¹)₁₁``,
``R = (1 − d) / d · (M⁻¹(0))₁₁`` (MuJoCo's ``dof_invweight0``: M⁻¹ at q = 0), ``d(r)``
MuJoCo's impedance of ``solimp`` = (d0, d_max, width, mid, power), τ_s = 2·physics_dt,
ζ = 1 (:data:`envs.mjcf.STOP_SOLIMP` etc.); a0 is the unconstrained acceleration.  It is
MuJoCo's own model of the same limit (its Newton solver is exact for one constraint).

:class:`AnalyticWorld` is the N = 1 case behind :class:`envs.engines.base.World`.  It
does not render: :meth:`AnalyticWorld.render` raises :class:`EngineError`.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from .base import ChainSpec, EngineError, World
from .jit import cached_njit

__all__ = ["AnalyticWorld", "ChainBatch", "control_step", "SERVO_POSITION", "SERVO_TORQUE", "SERVO_FIELDS",
           "stop_constants", "invweight0"]

SERVO_POSITION, SERVO_TORQUE = 0, 1
# the servo array's columns (ChainBatch.servo): mode (SERVO_*), amplitude (rad, or N·m in torque mode),
# ω = 2πf (rad/s), phase (rad), kp (N·m/rad), kd (N·m·s/rad), torque limit (N·m)
SERVO_FIELDS = ("mode", "amplitude", "omega", "phase", "kp", "kd", "limit")
_MINVAL = 1e-15  # MuJoCo's mjMINVAL: the floor of the constraint's regularizer R


def stop_constants(physics_dt: float) -> np.ndarray:
    """The stop's softness as the kernel reads it: (τ_s s, ζ, d0, d_max, width rad, mid, power).

    From :mod:`envs.mjcf` (the MuJoCo engine's values): τ_s = STOP_TIMECONST_STEPS · physics_dt.
    """
    from ..mjcf import STOP_DAMPRATIO, STOP_SOLIMP, STOP_TIMECONST_STEPS
    return np.array((STOP_TIMECONST_STEPS * physics_dt, STOP_DAMPRATIO) + tuple(STOP_SOLIMP), float)


@cached_njit(error_model="numpy")
def _impedance(r, d0, dmax, width, mid, power):
    """MuJoCo's solimp impedance d(r) in (0, 1) of the violation |r| (getimpedance)."""
    x = abs(r) / width
    if x >= 1.0 or width <= 1e-15:
        return dmax
    if power == 1.0:
        y = x
    elif x <= mid:
        y = x ** power / mid ** (power - 1.0)
    else:
        y = 1.0 - (1.0 - x) ** power / (1.0 - mid) ** (power - 1.0)
    return d0 + y * (dmax - d0)


@cached_njit(error_model="numpy")
def _accel(n, q0, q1, q2, v0, v1, v2, u0, u1, u2, lk, fr, g, has_lim, lim, stop):
    """(q̈0, q̈1, q̈2) of one chain: M⁻¹(τ − N − G − F q̇) plus the soft stop on joint 0 (q̈2 = 0 if n = 2).

    ``lk`` (n, 4): mass kg, length m, com m, inertia about the CoM kg·m² per link; ``fr`` (n,)
    viscous friction N·m·s/rad; ``lim`` (lo rad, hi rad, invweight0); ``stop`` see
    :func:`stop_constants`.  Scalar code (no arrays made): M from the CoM Jacobians,
    M_ij = Σ_{k ≥ max(i, j)} m_k (C_k − J_i)·(C_k − J_j) + I_k, and N + G from the Newton–Euler
    pass of :func:`envs.models.rnea` with q̈ = 0.
    """
    m0, L0, cm0, I0 = lk[0, 0], lk[0, 1], lk[0, 2], lk[0, 3]
    m1, L1, cm1, I1 = lk[1, 0], lk[1, 1], lk[1, 2], lk[1, 3]
    p1 = q0 + q1
    c0, s0 = math.cos(q0), math.sin(q0)
    c1, s1 = math.cos(p1), math.sin(p1)
    j1x, j1z = L0 * c0, L0 * s0
    r00x, r00z = cm0 * c0, cm0 * s0              # C0 − J0
    r10x, r10z = j1x + cm1 * c1, j1z + cm1 * s1  # C1 − J0
    r11x, r11z = cm1 * c1, cm1 * s1              # C1 − J1
    W0 = v0
    W1 = v0 + v1
    # Newton-Euler forward pass (base accelerating up by g)
    e0x, e0z = -W0 * W0 * c0, -W0 * W0 * s0
    e1x, e1z = -W1 * W1 * c1, -W1 * W1 * s1
    acx0, acz0 = cm0 * e0x, g + cm0 * e0z
    ax1, az1 = L0 * e0x, g + L0 * e0z
    acx1, acz1 = ax1 + cm1 * e1x, az1 + cm1 * e1z
    M00 = m0 * (r00x * r00x + r00z * r00z) + I0 + m1 * (r10x * r10x + r10z * r10z) + I1
    M01 = m1 * (r10x * r11x + r10z * r11z) + I1
    M11 = m1 * (r11x * r11x + r11z * r11z) + I1
    fx = 0.0
    fz = 0.0
    nz = 0.0
    if n == 3:
        m2, cm2, I2 = lk[2, 0], lk[2, 2], lk[2, 3]
        p2 = p1 + q2
        c2, s2 = math.cos(p2), math.sin(p2)
        j2x, j2z = j1x + L1 * c1, j1z + L1 * s1
        r20x, r20z = j2x + cm2 * c2, j2z + cm2 * s2   # C2 − J0
        r21x, r21z = L1 * c1 + cm2 * c2, L1 * s1 + cm2 * s2  # C2 − J1
        r22x, r22z = cm2 * c2, cm2 * s2              # C2 − J2
        M00 += m2 * (r20x * r20x + r20z * r20z) + I2
        M01 += m2 * (r20x * r21x + r20z * r21z) + I2
        M11 += m2 * (r21x * r21x + r21z * r21z) + I2
        M02 = m2 * (r20x * r22x + r20z * r22z) + I2
        M12 = m2 * (r21x * r22x + r21z * r22z) + I2
        M22 = m2 * (r22x * r22x + r22z * r22z) + I2
        W2 = W1 + v2
        ax2, az2 = ax1 + L1 * e1x, az1 + L1 * e1z
        acx2, acz2 = ax2 + cm2 * (-W2 * W2 * c2), az2 + cm2 * (-W2 * W2 * s2)
        mx, mz = m2 * acx2, m2 * acz2
        nz = cm2 * c2 * mz - cm2 * s2 * mx
        fx, fz = mx, mz
        b2 = nz
    mx, mz = m1 * acx1, m1 * acz1
    nz = nz + (cm1 * c1 * mz - cm1 * s1 * mx) + (L1 * c1 * fz - L1 * s1 * fx)
    fx, fz = fx + mx, fz + mz
    b1 = nz
    mx, mz = m0 * acx0, m0 * acz0
    nz = nz + (cm0 * c0 * mz - cm0 * s0 * mx) + (L0 * c0 * fz - L0 * s0 * fx)
    b0 = nz
    h0 = u0 - b0 - fr[0] * v0
    h1 = u1 - b1 - fr[1] * v1
    if n == 3:
        h2 = u2 - b2 - fr[2] * v2
        k00 = M11 * M22 - M12 * M12
        k01 = M02 * M12 - M01 * M22
        k02 = M01 * M12 - M02 * M11
        k11 = M00 * M22 - M02 * M02
        k12 = M01 * M02 - M00 * M12
        k22 = M00 * M11 - M01 * M01
        inv = 1.0 / (M00 * k00 + M01 * k01 + M02 * k02)
        i00, i01, i02 = k00 * inv, k01 * inv, k02 * inv
        i11, i12, i22 = k11 * inv, k12 * inv, k22 * inv
        a0 = i00 * h0 + i01 * h1 + i02 * h2
        a1 = i01 * h0 + i11 * h1 + i12 * h2
        a2 = i02 * h0 + i12 * h1 + i22 * h2
    else:
        inv = 1.0 / (M00 * M11 - M01 * M01)
        i00, i01, i02 = M11 * inv, -M01 * inv, 0.0
        a0 = i00 * h0 + i01 * h1
        a1 = i01 * h0 + M00 * inv * h1
        a2 = 0.0
    if has_lim:
        # the soft joint limit on joint 0 (MuJoCo's, see the module docstring)
        r = q0 - lim[0]
        sign = 1.0
        if r >= 0.0:
            r = lim[1] - q0
            sign = -1.0
        if r < 0.0:
            dimp = _impedance(r, stop[2], stop[3], stop[4], stop[5], stop[6])
            tc, zeta, dmax = stop[0], stop[1], stop[3]
            kk = 1.0 / (dmax * dmax * tc * tc * zeta * zeta)
            bb = 2.0 / (dmax * tc)
            aref = -bb * (sign * v0) - kk * dimp * r
            R = (1.0 - dimp) / dimp * lim[2]
            if R < _MINVAL:
                R = _MINVAL
            f = (aref - sign * a0) / (i00 + R)
            if f > 0.0:
                a0 += i00 * sign * f
                a1 += i01 * sign * f
                a2 += i02 * sign * f
    return a0, a1, a2


@cached_njit(error_model="numpy")
def _rk4(n, q, qd, u0, u1, u2, lk, fr, g, has_lim, lim, stop, dt):
    """One RK4 step of one chain under constant torques (u0, u1, u2), in place on the rows q, qd."""
    x0, x1, x2 = q[0], q[1], (q[2] if n == 3 else 0.0)
    y0, y1, y2 = qd[0], qd[1], (qd[2] if n == 3 else 0.0)
    h = 0.5 * dt
    k1a0, k1a1, k1a2 = _accel(n, x0, x1, x2, y0, y1, y2, u0, u1, u2, lk, fr, g, has_lim, lim, stop)
    k2a0, k2a1, k2a2 = _accel(n, x0 + h * y0, x1 + h * y1, x2 + h * y2,
                              y0 + h * k1a0, y1 + h * k1a1, y2 + h * k1a2, u0, u1, u2, lk, fr, g, has_lim, lim, stop)
    k2v0, k2v1, k2v2 = y0 + h * k1a0, y1 + h * k1a1, y2 + h * k1a2
    k3v0, k3v1, k3v2 = y0 + h * k2a0, y1 + h * k2a1, y2 + h * k2a2
    k3a0, k3a1, k3a2 = _accel(n, x0 + h * k2v0, x1 + h * k2v1, x2 + h * k2v2,
                              k3v0, k3v1, k3v2, u0, u1, u2, lk, fr, g, has_lim, lim, stop)
    k4v0, k4v1, k4v2 = y0 + dt * k3a0, y1 + dt * k3a1, y2 + dt * k3a2
    k4a0, k4a1, k4a2 = _accel(n, x0 + dt * k3v0, x1 + dt * k3v1, x2 + dt * k3v2,
                              k4v0, k4v1, k4v2, u0, u1, u2, lk, fr, g, has_lim, lim, stop)
    s = dt / 6.0
    q[0] = x0 + s * (y0 + 2.0 * k2v0 + 2.0 * k3v0 + k4v0)
    q[1] = x1 + s * (y1 + 2.0 * k2v1 + 2.0 * k3v1 + k4v1)
    qd[0] = y0 + s * (k1a0 + 2.0 * k2a0 + 2.0 * k3a0 + k4a0)
    qd[1] = y1 + s * (k1a1 + 2.0 * k2a1 + 2.0 * k3a1 + k4a1)
    if n == 3:
        q[2] = x2 + s * (y2 + 2.0 * k2v2 + 2.0 * k3v2 + k4v2)
        qd[2] = y2 + s * (k1a2 + 2.0 * k2a2 + 2.0 * k3a2 + k4a2)


@cached_njit(error_model="numpy")
def control_step(q, qd, tau_act, t, tau_cmd, mask, links, fric, g, has_lim, lim, stop,
                 dj, servo, lag_alpha, general, pulse, act, n_sub, dt, applied):
    """One control step of every env ``e`` with ``mask[e]``: ``n_sub`` RK4 sub-steps of ``dt``.

    Parameters (N envs, n joints; arrays are modified in place where said)
    ----------
    q, qd : (N, n)         joint angles rad, rates rad/s (in place)
    tau_act : (N, n)       the lagged actuator torques N·m (in place; general envs only)
    t : (N,)               time at the step's start, s (the servo's clock; not advanced here)
    tau_cmd : (N, n)       commanded torques N·m (0 on joints not in ``act``)
    mask : (N,) bool       the envs to step
    links : (N, n, 4)      mass kg, length m, com m, inertia_com kg·m²
    fric : (N, n), g : (N,)
    has_lim : bool, lim : (N, 3)   the stop on joint 0: lo rad, hi rad, invweight0
    stop : (7,)            :func:`stop_constants`
    dj : int               the servo joint, −1 for none; servo (N, 7): :data:`SERVO_FIELDS`
    lag_alpha : (N,)       1 − exp(−dt / lag) (1: no lag)
    general : (N,) bool    lag or pulse on: sub-step torques from the lag and the pulse
    pulse : (N, 2 + n)     t_on s, t_off s, torque per joint N·m
    act : (n,) bool        the actuated joints
    applied : (N, n)       out: the mean applied actuator torque over the step, N·m
    """
    N = q.shape[0]
    n = q.shape[1]
    tau = np.zeros(3)
    acc = np.zeros(3)
    for e in range(N):
        if not mask[e]:
            continue
        qe = q[e]
        qde = qd[e]
        lk = links[e]
        fr = fric[e]
        ge = g[e]
        le = lim[e]
        gen = general[e]
        for j in range(n):
            tau[j] = tau_cmd[e, j]
            acc[j] = 0.0
        for sub in range(n_sub):
            ts = t[e] + sub * dt
            if gen:
                al = lag_alpha[e]
                for j in range(n):
                    tau[j] = 0.0
                for j in range(n):
                    if act[j]:
                        ta = tau_act[e, j] + al * (tau_cmd[e, j] - tau_act[e, j])
                        tau_act[e, j] = ta
                        tau[j] = ta
                        acc[j] += ta
                if pulse[e, 0] <= ts < pulse[e, 1]:
                    for j in range(n):
                        tau[j] += pulse[e, 2 + j]
            if dj >= 0:
                sv = servo[e]
                qj = qe[dj]
                qdj = qde[dj]
                if sv[0] == SERVO_POSITION:
                    x = sv[2] * ts + sv[3]
                    ts_ = sv[4] * (sv[1] * math.sin(x) - qj) + sv[5] * (sv[1] * sv[2] * math.cos(x) - qdj)
                    lm = sv[6]
                    tau[dj] = -lm if ts_ < -lm else (lm if ts_ > lm else ts_)
                else:
                    ts_ = -sv[4] * qj - sv[5] * qdj
                    lm = sv[6]
                    ts_ = -lm if ts_ < -lm else (lm if ts_ > lm else ts_)
                    tau[dj] = ts_ + sv[1] * math.sin(sv[2] * ts + sv[3])
            _rk4(n, qe, qde, tau[0], tau[1], tau[2], lk, fr, ge, has_lim, le, stop, dt)
        for j in range(n):
            if gen:
                applied[e, j] = acc[j] / n_sub if act[j] else 0.0
            else:
                applied[e, j] = tau_cmd[e, j] if act[j] else 0.0


def invweight0(links: np.ndarray) -> float:
    """(M⁻¹)₁₁ at q = 0 of one chain ``links`` (n, 4): MuJoCo's ``dof_invweight0`` of joint 1."""
    from ..models import PlanarChain
    from ..params import Link
    chain = PlanarChain([Link(mass=L[0], length=L[1], com=L[2], inertia_com=L[3]) for L in links], 0.0)
    return float(np.linalg.inv(chain.mass_matrix(np.zeros(len(links))))[0, 0])


class ChainBatch:
    """N chains of one layout (n joints, the same stop joint and servo joint), parameters per env.

    Parameters
    ----------
    num : int                 N
    n : int                   joints per chain (2 or 3)
    physics_dt : float        s
    has_limit : bool          joint 0 has the stop
    servo_joint : int or None the disturbance servo's joint
    actuated : sequence of int

    Every parameter array (``links``, ``fric``, ``g``, ``lim``, ``servo``, ``lag_alpha``,
    ``general``, ``pulse``) has the batch as its first axis; :meth:`set_env` fills one
    env's row from a :class:`ChainSpec` (at that env's reset).
    """

    def __init__(self, num: int, n: int, physics_dt: float, has_limit: bool, servo_joint, actuated):
        if n not in (2, 3):
            raise ValueError(f"the analytic engine takes chains of 2 or 3 links, got {n}")
        self.num, self.n, self.physics_dt = int(num), int(n), float(physics_dt)
        self.has_limit = bool(has_limit)
        self.dj = -1 if servo_joint is None else int(servo_joint)
        self.act = np.zeros(n, bool)
        self.act[list(actuated)] = True
        N = self.num
        self.q, self.qd = np.zeros((N, n)), np.zeros((N, n))
        self.tau_act, self.t = np.zeros((N, n)), np.zeros(N)
        self.links, self.fric, self.g = np.zeros((N, n, 4)), np.zeros((N, n)), np.zeros(N)
        self.lim = np.zeros((N, 3))
        self.servo = np.zeros((N, len(SERVO_FIELDS)))
        self.lag_alpha, self.general = np.ones(N), np.zeros(N, bool)
        self.pulse = np.zeros((N, 2 + n))
        self.applied = np.zeros((N, n))
        self.stop = stop_constants(physics_dt)
        self._spec_cache: tuple | None = None

    def set_spec(self, i, spec: ChainSpec) -> None:
        """Env ``i``'s (an int, or an index array) plant from a spec: links, friction, g, the stop."""
        if self._spec_cache is None or self._spec_cache[0] is not spec:
            links = np.array([[L.mass, L.length, L.com, L.inertia_com] for L in spec.links], float)
            lim = (0.0, 0.0, 0.0)
            if self.has_limit:
                lo, hi = spec.limits[0]
                lim = (lo, hi, invweight0(links))
            self._spec_cache = (spec, links, np.asarray(spec.friction, float), float(spec.g), np.array(lim))
        _, links, fric, g, lim = self._spec_cache
        self.links[i], self.fric[i], self.g[i], self.lim[i] = links, fric, g, lim

    def set_episode(self, i, servo_row, lag_s: float, pulse) -> None:
        """Env ``i``'s servo law (a :data:`SERVO_FIELDS` row), torque lag (s) and pulse (or None)."""
        self.servo[i] = servo_row
        self.lag_alpha[i] = 1.0 - math.exp(-self.physics_dt / lag_s) if lag_s > 0 else 1.0
        self.general[i] = lag_s > 0 or pulse is not None
        if pulse is None:
            self.pulse[i] = 0.0
            self.pulse[i, 0], self.pulse[i, 1] = 1.0, 0.0  # never on
        else:
            t_on, t_off, torque = pulse
            row = np.zeros(2 + self.n)
            row[0], row[1] = t_on, t_off
            row[2:2 + len(torque)] = torque
            self.pulse[i] = row

    def reset_state(self, i, q, qd) -> None:
        self.q[i], self.qd[i] = q, qd
        self.tau_act[i] = 0.0
        self.t[i] = 0.0

    def step(self, tau_cmd: np.ndarray, mask: np.ndarray, n_sub: int) -> None:
        """One control step of the masked envs (``t`` is the caller's: it is not advanced here)."""
        control_step(self.q, self.qd, self.tau_act, self.t, tau_cmd, mask, self.links, self.fric, self.g,
                     self.has_limit, self.lim, self.stop, self.dj, self.servo, self.lag_alpha, self.general,
                     self.pulse, self.act, int(n_sub), self.physics_dt, self.applied)


class AnalyticWorld(World):
    """One chain on the analytic engine (a :class:`ChainBatch` of one, the same kernel).

    Besides the interface (``set_torques``/``step``: one sub-step under the given torques),
    :meth:`configure` and :meth:`control_step` let the env run whole control steps
    (servo, lag, pulse) in the kernel, as the vector env does (``control_steps = True``).
    """

    engine = "analytic"
    control_steps = True

    def __init__(self, spec: ChainSpec, physics_dt: float):
        super().__init__(spec, physics_dt)
        if any(lim is not None for lim in spec.limits[1:]):
            raise EngineError("the analytic engine models a joint limit on the first joint only")
        self._b = ChainBatch(1, self.n, physics_dt, spec.limits[0] is not None, None, range(self.n))
        self._b.set_spec(0, spec)
        self._tau = np.zeros((1, self.n))
        self._mask = np.ones(1, bool)
        self._all = np.ones(self.n, bool)
        self._plain = np.zeros(1, bool)
        self._n_sub = 1
        self._act_idx = list(range(self.n))

    def load(self) -> None:
        self._b.reset_state(0, 0.0, 0.0)
        self._tau[:] = 0.0

    def reset_state(self, q: Sequence[float], qd: Sequence[float]) -> None:
        self._b.reset_state(0, [float(x) for x in q[: self.n]], [float(x) for x in qd[: self.n]])
        self._tau[:] = 0.0

    def set_torques(self, tau: Sequence[float]) -> None:
        self._tau[0] = tau

    def step(self) -> None:
        b = self._b
        control_step(b.q, b.qd, b.tau_act, b.t, self._tau, self._mask, b.links, b.fric, b.g, b.has_limit,
                     b.lim, b.stop, -1, b.servo, b.lag_alpha, self._plain, b.pulse, self._all, 1,
                     b.physics_dt, b.applied)

    def configure(self, actuated, servo_joint, servo_row, lag_s: float, pulse, n_sub: int) -> None:
        """The episode's control-step setup: actuated joints, the servo (joint or None, a
        :data:`SERVO_FIELDS` row), lag s, pulse (t_on, t_off, torques) or None, sub-steps per step."""
        b = self._b
        b.dj = -1 if servo_joint is None else int(servo_joint)
        b.act[:] = False
        b.act[list(actuated)] = True
        b.set_episode(0, servo_row, lag_s, pulse)
        b.tau_act[0] = 0.0
        self._act_idx = list(actuated)
        self._n_sub = int(n_sub)

    def control_step(self, tau_cmd: list, t0: float) -> list:
        """One control step under the commanded actuator torques (N·m); returns the mean applied ones."""
        b = self._b
        self._tau[0] = 0.0
        self._tau[0, self._act_idx] = tau_cmd
        b.t[0] = t0
        b.step(self._tau, self._mask, self._n_sub)
        return b.applied[0, self._act_idx].tolist()

    def joint_state(self, j: int) -> tuple[float, float]:
        return self._b.q.item(0, j), self._b.qd.item(0, j)

    def state_lists(self) -> tuple[list[float], list[float]]:
        return self._b.q[0].tolist(), self._b.qd[0].tolist()

    def com(self, link: int) -> np.ndarray:
        from ..models import PlanarChain
        return PlanarChain(self.spec.links, self.spec.g).com_positions(self._b.q[0])[link]

    def render(self, width: int, height: int, target: Sequence[float], distance: float) -> np.ndarray:
        raise EngineError("engine='analytic' does not render; use engine='pybullet' or 'mujoco' "
                          "(the same physics, to ~1e-9 rad for MuJoCo RK4) for images")

    def close(self) -> None:
        pass
