"""Han & Hong (1998): the manipulator's controllers as baselines for ``TwoLinkArmTracking-v0``.

Three controllers, each reading only the observation (layout in :mod:`envs.arm`:
θ, θ̇, θ_d, θ̇_d, θ̈_d, payload angle and rate) and the nominal arm model
``env.unwrapped.nominal_params`` (never the plant's parameters, never the payload):

* :class:`MultivariableController` (``arm-mvc``): pole-placement PD (eqs. 14-18) plus
  decoupling PID (eqs. 21-26), i.e. the full law (34), linearized once at a fixed
  operating point P (default θ = 0, θ̇ = 0, as in the paper's simulation).
* :class:`MultivariableController` with ``scheduled=True`` (``arm-mvc-scheduled``): the
  same law re-linearized at the measured state every control step (the paper's
  remark below eq. 10 that A_I, B_I, C_I "can be computed online").
* :class:`ErrorCompensationController` (``arm-ecc``): the controller of section III.2,
  a linear model (eq. 12) run in parallel with the arm and driven by the same
  torque, whose torque error (eq. 35) is subtracted from the command, and the
  PID (36) with the gains (44) as the outer loop.

Common choices (the paper is silent on them)
---------------------------------------------
* **Time.**  The controllers run at the env's control period ``env.unwrapped.dt``
  (5 ms by default); the torque is held over the period (zero-order hold).
* **Integral** ∫e: backward rectangle, γ_k = γ_{k−1} + dt·e_k (the torque at t_k
  includes the error at t_k), reset to zero at ``episode_start``.
* **Error rate** ė = θ̇_d − θ̇ from the observed rates: no numerical differentiation.
* **Torque** T is clipped to ±``torque_limit`` (the env's) and sent as the action
  T / torque_limit.
* **Anti-windup**: none by default, as in the paper (the default scenarios never
  saturate: peak |T| is well inside the limits, see tests).  ``anti_windup="freeze"``
  keeps the integrator at its previous value on any step whose unclipped torque
  exceeds the limit on some joint (conditional integration).
* **Design parameters** E, F, K: SPEC's "swapped" reading by default, the printed one
  by ``reading="printed"``; explicit ``E``, ``F``, ``K`` override the reading
  ((2,) diagonals or (2, 2) arrays).  See :func:`baselines.design.arm_design_params`.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm

from envs.models import arm_chain

from .base import Controller, fresh
from .design import _diag_param, arm_design_params, decoupling_pid, pole_placement_pd

__all__ = ["MultivariableController", "ErrorCompensationController", "make_mvc", "make_mvc_scheduled", "make_ecc",
           "OBS_DIM", "ACT_DIM", "ANTI_WINDUP"]

OBS_DIM, ACT_DIM = 12, 2
ANTI_WINDUP = ("none", "freeze")


def _mv(M, v):
    """M v for one vector (2,) or a batch of rows (n, 2), M (2, 2) or per row (n, 2, 2).

    Rows go through numpy's stacked matmul, whose per-row products equal the one-vector ``M @ v``
    bit for bit (tests/test_baselines_batched.py), so the scalar and batch forms read the same law.
    """
    return M @ v if v.ndim == 1 else (M @ v[..., None])[..., 0]


def _point(name, value):
    v = np.asarray(value, dtype=float).reshape(-1) if value is not None else np.zeros(2)
    if v.shape != (2,) or not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be 2 finite numbers (rad or rad/s), got {value!r}")
    return v


def _design(reading, E, F, K):
    E0, F0, K0 = arm_design_params(reading)
    return (E0 if E is None else E), (F0 if F is None else F), (K0 if K is None else K)


_ZERO2 = np.zeros(2)
_ZERO2.flags.writeable = False


class _ArmController(Controller):
    """Shared parts: the nominal model, design matrices, integrator and torque output."""

    def __init__(self, chain, dt, torque_limit, *, reading="swapped", E=None, F=None, K=None,
                 anti_windup="none"):
        super().__init__(OBS_DIM, ACT_DIM)
        dt = float(dt)
        if not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"dt (the control period) must be a finite number > 0 s, got {dt!r}")
        lim = np.asarray(torque_limit, dtype=float).reshape(-1)
        if lim.size == 1:
            lim = np.repeat(lim, 2)
        if lim.shape != (2,) or not np.all(np.isfinite(lim)) or np.any(lim <= 0):
            raise ValueError(f"torque_limit must be 2 finite numbers > 0 N·m, got {torque_limit!r}")
        if anti_windup not in ANTI_WINDUP:
            raise ValueError(f"anti_windup must be one of {ANTI_WINDUP}, got {anti_windup!r}")
        if getattr(chain, "n", None) != 2:
            raise ValueError("chain must be the two-link arm model (envs.models.arm_chain)")
        self.chain, self.dt, self.torque_limit, self.anti_windup = chain, dt, lim, anti_windup
        self.reading = reading
        self.E, self.F, self.K = (_diag_param(nm, X, 2) for nm, X in zip("EFK", _design(reading, E, F, K)))
        # validate the design matrices once, on the model at rest
        A_I, B_I, C_I = chain.linearize(np.zeros(2), np.zeros(2))
        pole_placement_pd(A_I, B_I, C_I, self.E, self.F)
        decoupling_pid(A_I, self.E, self.F, self.K)
        self.gamma = np.zeros(2)
        self.last_torque = np.zeros(2)

    @staticmethod
    def _split(obs):
        return obs[..., 0:2], obs[..., 2:4], obs[..., 4:6], obs[..., 6:8]

    def reset(self) -> None:
        self.gamma = np.zeros(2)
        self.last_torque = np.zeros(2)

    def reset_rows(self, rows, n) -> None:
        self.gamma = fresh(self.gamma, rows, n, shape=(2,))
        self.last_torque = fresh(self.last_torque, rows, n, shape=(2,))

    def _integrate(self, e):
        """The candidate integral γ_k = γ_{k−1} + dt·e_k (committed by :meth:`_output`)."""
        return self.gamma + self.dt * e

    def _output(self, T, T_without_integral, gamma_new, Q_I):
        """Clip, apply anti-windup, commit the integrator; return (action, applied torque)."""
        if T.ndim == 2:                                     # a batch: the same, row by row
            if self.anti_windup == "freeze":
                held = np.any(np.abs(T) > self.torque_limit, axis=1)
                T = np.where(held[:, None], T_without_integral + _mv(Q_I, self.gamma), T)
                gamma_new = np.where(held[:, None], self.gamma, gamma_new)
            self.gamma = gamma_new
        elif self.anti_windup == "freeze" and np.any(np.abs(T) > self.torque_limit):
            T = T_without_integral + Q_I @ self.gamma       # integrator held at its old value
        else:
            self.gamma = gamma_new
        T_applied = np.clip(T, -self.torque_limit, self.torque_limit)
        self.last_torque = T_applied
        return T_applied / self.torque_limit, T_applied


class MultivariableController(_ArmController):
    """Han & Hong's multivariable controller, eq. (34).

    ``T = T_p − K_P θ − K_D θ̇ + Q_P e + Q_I ∫e dt + Q_D ė``, with θ, θ̇ the deviations
    from the operating point P = (q_p, q̇_p), e = θ_d − θ (the reference measured from
    the same point, so e = q_d − q), K_P, K_D from eq. (18), Q_P, Q_I, Q_D from eq. (24)
    and T_p = M(q_p)·0 + N(q_p, q̇_p) + G(q_p), the torque that holds P (eq. 3, with
    q̈_p = 0), all from the nominal model.  On the linearized arm the closed loop has
    the poles Π(s² + e_i s + f_i)·Π(s + k_i) (eq. 30) and θ(s)/θ_d(s) = K/(s + K)
    (eq. 21), so the tracking error is about θ̇_d / k_i.

    Parameters
    ----------
    chain : envs.models.PlanarChain
        The nominal two-link arm model (``arm_chain(env.unwrapped.nominal_params)``).
    dt : float
        Control period, s.
    torque_limit : array_like, (2,)
        N·m; the action is T / torque_limit, clipped to [−1, 1].
    operating_point : (q_p, q̇_p), optional
        Fixed operating point, rad and rad/s; default ((0, 0), (0, 0)), the paper's P.
    scheduled : bool
        Re-linearize at the measured state every step (gain scheduling).  Reading:
        with P = (q, q̇) measured, the deviations θ = q − q_p and θ̇ = q̇ − q̇_p are
        identically zero, so the pole-placement terms −K_P θ − K_D θ̇ vanish; the error
        e = q_d − q and ė = q̇_d − q̇ do not depend on P, and ∫e is accumulated over
        the episode as before.  The law becomes
        ``T = N(q, q̇) + G(q) + M(q) K (ė + E e + F ∫e)``: a computed-torque PID with
        the state-dependent gains (24), whose error obeys
        ``ë + K ė + E K e + F K ∫e = θ̈_d`` on the nominal model (poles of
        s³ + k_i s² + e_i k_i s + f_i k_i, not those of eq. 30, because the inner PD
        has nothing to act on).  q̈_p is taken as 0 (the measured state has no
        acceleration), so T_p holds no acceleration feed-forward.
    reading, E, F, K, anti_windup
        See the module docstring.
    """

    name = "arm-mvc"

    def __init__(self, chain, dt, torque_limit, *, operating_point=None, scheduled=False, **kw):
        super().__init__(chain, dt, torque_limit, **kw)
        self.scheduled = bool(scheduled)
        if self.scheduled:
            self.name = "arm-mvc-scheduled"
            if operating_point is not None:
                raise ValueError("operating_point has no meaning with scheduled=True "
                                 "(the operating point is the measured state)")
        qp, qdp = (None, None) if operating_point is None else operating_point
        self.q_p, self.qd_p = _point("operating_point q_p", qp), _point("operating_point q̇_p", qdp)
        self._gains_at(self.q_p, self.qd_p)

    def _gains_at(self, q_p, qd_p):
        A_I, B_I, C_I = self.chain.linearize(q_p, qd_p)
        self.A_I, self.B_I, self.C_I = A_I, B_I, C_I
        self.K_P, self.K_D = pole_placement_pd(A_I, B_I, C_I, self.E, self.F)
        self.Q_P, self.Q_I, self.Q_D = decoupling_pid(A_I, self.E, self.F, self.K)
        self.T_p = self.chain.operating_torque(q_p, qd_p)

    def _scheduled_gains_at(self, q, qd):
        """The terms of the scheduled law at the measured state (the per-step path).

        With θ = θ̇ = 0 the pole-placement terms −K_P θ − K_D θ̇ vanish, so only
        A_I = M(q), T_p and the decoupling gains (24) are re-evaluated: the
        products of :func:`~baselines.design.decoupling_pid` on the design matrices
        validated at construction (bit-identical to :meth:`_gains_at`'s; B_I, C_I,
        K_P, K_D keep their values at the last full linearization).
        """
        A_I = self.chain.mass_matrix(q)          # (2, 2), or (n, 2, 2) for a batch of rows
        self.A_I = A_I
        self.Q_P, self.Q_I, self.Q_D = A_I @ self.E @ self.K, A_I @ self.F @ self.K, A_I @ self.K
        self.T_p = self.chain.operating_torque(q, qd)

    def act(self, obs):
        return self._law(obs)

    def act_rows(self, obs):
        """:meth:`act` on a batch (n, 12): the same law (34) row by row; with ``scheduled`` the gains
        (``A_I``, ``Q_P``, ``Q_I``, ``Q_D``, ``T_p``) become per-row arrays (n, 2, 2), (n, 2)."""
        return self._law(obs)

    def _law(self, obs):
        """Eq. (34) for one observation (12,) or a batch (n, 12)."""
        q, qd, q_ref, qd_ref = self._split(obs)
        if self.scheduled:
            self._scheduled_gains_at(q, qd)
            th, thd = (_ZERO2, _ZERO2) if q.ndim == 1 else (np.zeros_like(q), np.zeros_like(q))
        else:
            th, thd = q - self.q_p, qd - self.qd_p
        e = q_ref - q                  # θ_d − θ, both measured from P
        ed = qd_ref - qd               # θ̇_d − θ̇
        gamma_new = self._integrate(e)
        T0 = self.T_p - _mv(self.K_P, th) - _mv(self.K_D, thd) + _mv(self.Q_P, e) + _mv(self.Q_D, ed)
        a, _ = self._output(T0 + _mv(self.Q_I, gamma_new), T0, gamma_new, self.Q_I)
        return a


class ErrorCompensationController(_ArmController):
    """Han & Hong's controller with the error-compensation loop (section III.2, Fig. 2).

    Reading of the paper (Fig. 2 is lost in print; the text around it is explicit):

    * **Parallel model.**  The linearized arm (12) at the fixed operating point P
      (default θ = 0 at rest) is integrated alongside the arm, exactly (zero-order
      hold, matrix exponential), driven by the *same* torque deviation τ = T − T_p
      that the arm receives (after clipping).  It starts each episode at the measured
      state, so θ_er(0) = 0.
    * **Torque error** (eq. 35): τ_er = A_I θ̈_er + B_I θ̇_er + C_I θ_er with
      θ_er = θ − θ_m.  Because the model obeys A_I θ̈_m + B_I θ̇_m + C_I θ_m = τ,
      τ_er = (A_I θ̈ + B_I θ̇ + C_I θ) − τ: the torque by which the real arm's motion
      departs from the linear model's prediction -- nonlinearity, modelling and load
      error, the payload's reaction.  The text says the result is "reflected directly
      in the control input" to cancel that error, so the command is
      τ = τ_PID − τ_er: the arm then obeys, up to the one-step lag of the estimate,
      the linear model driven by τ_PID (a disturbance observer built on the linear
      model).
    * **Outer loop** (eq. 36): τ_PID = Q_P e + Q_I ∫e + Q_D ė with the gains (44),
      Q_P = A_I E K, Q_I = A_I F K, Q_D = A_I K.  Eq. (37)-(38) derive the closed
      loop of this PID with the *open-loop* linear model (12): there is no inner
      pole-placement PD in this controller, and the paper says the gains should come
      from (38) but takes (44) instead.  So by default T = T_p + τ_PID − τ_er, and the
      nominal error dynamics are ë + K ė + E K e + F K ∫e = θ̈_d (at P, where
      B_I = C_I = 0): poles of s³ + k_i s² + e_i k_i s + f_i k_i
      (:func:`baselines.design.ecc_closed_loop_matrix`).  ``inner_pd=True`` adds the
      MVC's −K_P θ − K_D θ̇ (eq. 18) as well, i.e. eq. (34) plus the compensation
      (another reading of Fig. 2; its nominal poles are those of eq. 30).
    * **Acceleration** θ̈_er: backward difference of θ̇_er = θ̇ − θ̇_m over one control
      period, through a first-order low-pass filter of time constant
      ``accel_filter_s`` (backward-Euler discretization, y_k = y_{k−1} + α(x_k − y_{k−1}),
      α = dt / (accel_filter_s + dt); 0 disables it).  The difference at t_k is the
      mean acceleration over the previous period, so τ_er lags by half a period plus
      the filter.  On the first step of an episode θ̈_er = 0.

    Gains: with ``reading="printed"`` Q_P = A_I E K is about ten times the swapped
    reading's (≈ 85 000 N·m/rad on joint 1), so a 1° start offset saturates both
    actuators, and from some seeded starts the arm is lost (tests: seed 2, RMS 81° /
    365°); from the exact start θ = (0, 0) it tracks.  The default swapped reading does
    not saturate in the paper's scenarios.

    Limitation: the parallel model runs open loop.  At the default P it is a double
    integrator (B_I = C_I = 0), whose state grows polynomially and harmlessly; at an
    operating point where C_I makes it unstable (θ1 > 0 in the vertical plane) it
    diverges exponentially and τ_er loses precision over long episodes.

    Parameters
    ----------
    chain, dt, torque_limit, operating_point
        As for :class:`MultivariableController` (fixed operating point only).
    accel_filter_s : float
        Time constant of the θ̈_er filter, s (>= 0); default 0.01 (two control periods).
    inner_pd : bool
        Add the pole-placement PD of eq. (18) (default False, see above).
    reading, E, F, K, anti_windup
        See the module docstring.
    """

    name = "arm-ecc"

    def __init__(self, chain, dt, torque_limit, *, operating_point=None, accel_filter_s=0.01,
                 inner_pd=False, **kw):
        super().__init__(chain, dt, torque_limit, **kw)
        tf = float(accel_filter_s)
        if not (math.isfinite(tf) and tf >= 0):
            raise ValueError(f"accel_filter_s must be a finite number >= 0 s, got {accel_filter_s!r}")
        self.accel_filter_s = tf
        self.alpha = self.dt / (tf + self.dt)
        self.inner_pd = bool(inner_pd)
        qp, qdp = (None, None) if operating_point is None else operating_point
        self.q_p, self.qd_p = _point("operating_point q_p", qp), _point("operating_point q̇_p", qdp)
        A_I, B_I, C_I = chain.linearize(self.q_p, self.qd_p)
        self.A_I, self.B_I, self.C_I = A_I, B_I, C_I
        self.K_P, self.K_D = pole_placement_pd(A_I, B_I, C_I, self.E, self.F)
        if not self.inner_pd:
            self.K_P, self.K_D = np.zeros((2, 2)), np.zeros((2, 2))
        self.Q_P, self.Q_I, self.Q_D = decoupling_pid(A_I, self.E, self.F, self.K)
        self.T_p = chain.operating_torque(self.q_p, self.qd_p)
        # eq. (12), discretized exactly under a zero-order hold of τ
        Ainv = np.linalg.inv(A_I)
        Z, I = np.zeros((2, 2)), np.eye(2)
        A = np.block([[Z, I], [-Ainv @ C_I, -Ainv @ B_I]])
        B = np.vstack([Z, Ainv])
        aug = np.zeros((6, 6))
        aug[:4, :4], aug[:4, 4:] = A, B
        Phi = expm(aug * self.dt)
        self.Phi, self.Gam = Phi[:4, :4], Phi[:4, 4:]
        self.reset()

    def reset(self) -> None:
        super().reset()
        self.x_m = None                  # model state (θ_m, θ̇_m), set from the first observation
        self.prev_thd_er = None
        self.acc_er = np.zeros(2)        # filtered θ̈_er
        self.tau_er = np.zeros(2)

    def reset_rows(self, rows, n) -> None:
        """Per-row state: ``x_m`` (n, 4), ``prev_thd_er``, ``acc_er``, ``tau_er`` (n, 2); a starting row's
        model is set from its next observation (``model_set`` (n,) false) and its θ̈_er is 0 there."""
        super().reset_rows(rows, n)
        self.x_m = fresh(self.x_m, rows, n, shape=(4,))
        self.prev_thd_er = fresh(self.prev_thd_er, rows, n, shape=(2,))
        self.acc_er = fresh(self.acc_er, rows, n, shape=(2,))
        self.tau_er = fresh(self.tau_er, rows, n, shape=(2,))
        self.model_set = fresh(getattr(self, "model_set", None), rows, n, value=False, dtype=bool)

    def act(self, obs):
        q, qd, q_ref, qd_ref = self._split(obs)
        th, thd = q - self.q_p, qd - self.qd_p
        if self.x_m is None:
            self.x_m = np.concatenate([th, thd])
        th_er, thd_er = th - self.x_m[:2], thd - self.x_m[2:]
        if self.prev_thd_er is not None:
            self.acc_er = self._filtered_acc(thd_er, self.prev_thd_er, self.acc_er)
        self.prev_thd_er = thd_er
        return self._compensated(th, thd, th_er, thd_er, q, qd, q_ref, qd_ref)

    def act_rows(self, obs):
        """:meth:`act` on a batch (n, 12), the state per row (see :meth:`reset_rows`)."""
        q, qd, q_ref, qd_ref = self._split(obs)
        th, thd = q - self.q_p, qd - self.qd_p
        new = ~self.model_set
        self.x_m = np.where(new[:, None], np.concatenate([th, thd], axis=1), self.x_m)
        th_er, thd_er = th - self.x_m[:, :2], thd - self.x_m[:, 2:]
        self.acc_er = np.where(new[:, None], self.acc_er, self._filtered_acc(thd_er, self.prev_thd_er, self.acc_er))
        self.prev_thd_er = thd_er
        self.model_set = np.ones_like(new)
        return self._compensated(th, thd, th_er, thd_er, q, qd, q_ref, qd_ref)

    def _filtered_acc(self, thd_er, prev_thd_er, acc_er):
        """The low-passed backward difference θ̈_er (see the class docstring)."""
        raw = (thd_er - prev_thd_er) / self.dt
        return acc_er + self.alpha * (raw - acc_er)

    def _compensated(self, th, thd, th_er, thd_er, q, qd, q_ref, qd_ref):
        """Eqs. (35), (36) and the model update, for one observation's terms or a batch's rows."""
        self.tau_er = _mv(self.A_I, self.acc_er) + _mv(self.B_I, thd_er) + _mv(self.C_I, th_er)   # eq. (35)
        e, ed = q_ref - q, qd_ref - qd
        gamma_new = self._integrate(e)
        T0 = (self.T_p - _mv(self.K_P, th) - _mv(self.K_D, thd) + _mv(self.Q_P, e) + _mv(self.Q_D, ed) - self.tau_er)
        a, T_applied = self._output(T0 + _mv(self.Q_I, gamma_new), T0, gamma_new, self.Q_I)
        self.x_m = _mv(self.Phi, self.x_m) + _mv(self.Gam, T_applied - self.T_p)   # same torque as the arm
        return a


# -------------------------------------------------------------------- factories
_COMMON_KW = ("reading", "E", "F", "K", "anti_windup")
_MVC_KW = _COMMON_KW + ("operating_point",)
_SCHED_KW = _COMMON_KW
_ECC_KW = _COMMON_KW + ("operating_point", "accel_filter_s", "inner_pd")


def _check_kw(name, kw, valid):
    unknown = sorted(set(kw) - set(valid))
    if unknown:
        raise TypeError(f"{name}: unknown keyword argument(s) {unknown}; valid: {sorted(valid)}")


def _env_parts(env):
    u = getattr(env, "unwrapped", env)
    for attr in ("nominal_params", "dt", "torque_limit"):
        if not hasattr(u, attr):
            raise ValueError(f"env has no {attr!r}: pass a TwoLinkArmTracking-v0 environment")
    return arm_chain(u.nominal_params), float(u.dt), np.asarray(u.torque_limit, float)


def make_mvc(env, **kw):
    """``arm-mvc``: :class:`MultivariableController` at a fixed operating point.

    Keyword arguments: ``reading``, ``E``, ``F``, ``K``, ``anti_windup``,
    ``operating_point``; unknown ones raise TypeError listing these.
    """
    _check_kw("arm-mvc", kw, _MVC_KW)
    return MultivariableController(*_env_parts(env), **kw)


def make_mvc_scheduled(env, **kw):
    """``arm-mvc-scheduled``: :class:`MultivariableController` re-linearized every step.

    Keyword arguments: ``reading``, ``E``, ``F``, ``K``, ``anti_windup``.
    """
    _check_kw("arm-mvc-scheduled", kw, _SCHED_KW)
    return MultivariableController(*_env_parts(env), scheduled=True, **kw)


def make_ecc(env, **kw):
    """``arm-ecc``: :class:`ErrorCompensationController`.

    Keyword arguments: ``reading``, ``E``, ``F``, ``K``, ``anti_windup``,
    ``operating_point``, ``accel_filter_s``, ``inner_pd``.
    """
    _check_kw("arm-ecc", kw, _ECC_KW)
    return ErrorCompensationController(*_env_parts(env), **kw)
