"""Nam & Yi's controllers for the double inverted pendulum (section 2.2).

Observation (``DoublePendulumBalance-v0``): θ1, θ2, θ3, θ̇1, θ̇2, θ̇3 (rad, rad/s);
action: τ2 / torque_limit in [−1, 1].  The controllers read only the
observation and the env's nominal model parameters (``env.unwrapped.nominal_params``).

* :class:`StateFeedback` (``dip-sfc``): τ2 = −k x, x = (θ1 − 90°, θ̇1, θv, θ̇v)
  with the virtual link θv = θ2 + θ2n(θ3), θ̇v = θ̇2 + θ̇2n (eqs. 4, 9), all four
  poles of the linearized virtual-link model (eq. 8) at −λ = −7.5, the gain
  following the measured θ3 online (eq. 11, Ackermann:
  :func:`baselines.design.pendulum_sfc_gain`).
* :class:`NonlinearCompensator` (eqs. 12-14): collocated partial feedback
  linearization of the virtual link, τ2 = d̄·U + N2, U = θ̈2d + 2ζωn ė + ωn² e,
  e = θ2d − θv.
* :class:`~baselines.fuzzy.FuzzyReference` (Table 2) gives θ2d.
* :class:`SwitchingController` (``dip-hybrid``): SFC when both |θ1 − 90°| and
  |θv| are below 2°, fuzzy + NFC again once either exceeds 12° (hysteresis).

Readings and choices (the paper is silent or garbled)
-----------------------------------------------------
* Gains "online" (eq. 11): one linearization + ``control.acker`` per control
  step costs about 0.3 ms (measured; an env step is about 0.09 ms), so the
  default ``gain_mode="table"`` interpolates gains tabulated every 0.5° of |θ3|
  (the gain depends on cos θ3 only); ``"online"`` does the exact computation
  each step, ``"fixed"`` freezes the gain at θ3 = 0 (a variant that does *not*
  follow the disturbance, for comparison; not the paper's).
* The NFC model is the virtual-link two-link model of eqs. (2), (3) for the
  measured θ3 (θ3 frozen over a step, as the paper does).  Eliminating θ̈1
  with eq. (2) gives d̄ θ̈v + N2 = τ2 with d̄ = d22 − d12²/d11 and
  N2 = n2 − (d21/d11) n1 (n = Coriolis + gravity + friction terms), so
  τ2 = d̄ U + N2 gives θ̈v = U.  (The paper writes "− N2": its N2 has the other
  sign.)  The printed d̄ = (d22 − d12/d11)² is selectable (``dbar_form``).
  Eq. (3) prints the centrifugal term as −h θ̇v²; the derivative of the
  Lagrangian gives −h θ̇1² (checked against the analytic chain in the tests);
  ``coriolis_form="printed"`` keeps the printed term.
* The fuzzy reference θ2d is treated as piecewise constant: θ̇2d = θ̈2d = 0 in
  eq. (14) (the paper differentiates nothing; a numerical derivative of a
  fuzzy surface would inject noise).  ζ = 1 (critically damped), ωn = 25 rad/s:
  the inner loop must be clearly faster than the lower link's unstable pole
  (10.7 1/s, the largest open-loop eigenvalue of eq. 8 at θ3 = 0), and
  d̄·ωn²·e must stay inside the 2 N·m limit for errors up to the fuzzy
  universe (25°): d̄ ≈ 0.005 kg·m² gives 0.005·625·0.44 ≈ 1.4 N·m, plus
  ≈ 0.3 N·m of gravity in N2.  (ωn = 15 is only 1.4× the pole; the sensitivity
  of the paper's start to ωn and the universes is measured in the report.)
* The switch uses θ1 − 90° and θv ("both joint angles" read for the virtual
  link the SFC controls); ``switch_angles="joint"`` uses θ2 instead of θv.
  With the ankle stop at ±10°, the 12° hand-back can only come from the upper
  angle.

Findings (measured, see the report of issue 3)
---------------------------------------------
* From the paper's start with the default disturbance both ``dip-sfc`` and
  ``dip-hybrid`` end balanced (RMS(θ1 − 90°) 2.73° and 2.75°): SFC alone also
  recovers from that start, as SPEC's prototype did.
* From seeded random starts (``python -m baselines.pendulum --starts 50``) SFC
  alone balances 7/50 and the switching controller 33/50.  SFC's failures are
  the pole choice itself: four poles at −7.5 give a large transient (in the
  linear model a 1° tilt of link 1 at rest swings link 1 by 6.9° and θv by
  18°), so most starts reach the ±10° ankle stop; the linear model alone
  predicts 8/50 starts that stay inside the stop, and a 20 N·m torque limit
  does not change the count (7/50).  The paper's start lies along the
  closed loop's slow direction, which is why SFC holds it.
* The fuzzy + NFC recovery is sensitive to what the paper leaves open: from the
  paper's start with a random disturbance phase (20 seeds) it balances 15/20 at
  ωn = 25 rad/s, 2/20 at ωn = 20, 6/20 at ωn = 30, 6/20 with
  ``defuzz="weighted"``; from random starts ωn = 20 and 30 balance 2/50 and
  1/50 (ωn = 25: 33/50).  The recovery is a sequence of SFC entry attempts
  and is chaotic: ``gain_mode="online"`` instead of the table (gains equal to
  1e-6) gives the same SFC trace to 2e-4° but a different hybrid episode from
  the paper's start after 2.2 s, which there ends unbalanced.  Success rates
  over starts and phases are the meaningful figures, not one episode.
* With a disturbance phase drawn per episode (seeded), random starts: SFC
  10/50, switching 27/50.
* Not the paper's, selectable: ``entry="predicted"`` (SFC takes over when the
  linearized SFC loop from the measured state stays off the stop and inside
  12° for 2 s) balances 46/50 random starts (48/50 with random phase) and
  20/20 phases from the paper's start; ``entry="box+predicted"`` 31/50.

These counts were re-measured with the one loop (:mod:`envs.episode`) and the
2026-12 *balanced* of :mod:`envs.scoring` (off the stop, |θv| < 45°): unchanged
(7/50, 33/50, 46/50; random phase 10/50, 27/50, 48/50).  Run ``python -m
baselines.pendulum --starts 50`` for the seeded random-start table of the
report; ``--first-seed`` picks other seeds (docs/statistics.md compares them).
"""
from __future__ import annotations

import math
from bisect import bisect_right

import numpy as np

from envs.files import atomic_write
from envs.models import virtual_angle, virtual_angles, virtual_link, virtual_link_constants, virtual_links
from envs.params import PendulumParams
from envs.episode import make_env, rollout as _rollout
from envs.scoring import WINDOW_S, pendulum_metrics

from .base import Controller, OneEnv, fresh
from .design import (PENDULUM_LAMBDA, nfc_dbar, nfc_dbar_rows, pendulum_linearization, pendulum_sfc_gain,
                     pendulum_sfc_gain_grid, pendulum_sfc_gain_table)
from .fuzzy import (DEFAULT_HALF_CENTRES, DEFAULT_OUTPUT_RANGE_DEG, DEFAULT_THETA1_RANGE_DEG,
                    DEFAULT_THETA2_RANGE_DEG, FuzzyReference)

__all__ = ["StateFeedback", "NonlinearCompensator", "SwitchingController", "make_sfc", "make_hybrid",
           "virtual_state", "virtual_dynamics", "rollout", "balance_metrics", "survey_starts", "summarize_survey",
           "SURVEY", "MODES", "gain_table_index", "gain_table_rows", "state_feedback_torques",
           "capture_predictions", "virtual_states"]

HALF_PI = math.pi / 2

#: the switching controller's modes; in batch form ``mode`` is an (n,) array of these strings
MODES = ("fuzzy", "sfc")


def _wrap(a):
    """Angle (float or array) wrapped to [−π, π), rad."""
    return (a + math.pi) % (2 * math.pi) - math.pi


def _check_params(params):
    if not isinstance(params, PendulumParams):
        raise ValueError(f"params must be envs.params.PendulumParams, got {type(params).__name__}")


def _check_limit(torque_limit):
    tl = float(np.asarray(torque_limit, float).reshape(-1)[0])
    if not (math.isfinite(tl) and tl > 0):
        raise ValueError(f"torque_limit must be a finite number > 0 (N·m), got {torque_limit!r}")
    return tl


def virtual_state(params: PendulumParams, obs) -> np.ndarray:
    """x = (θ1 − π/2, θ̇1, θv, θ̇v) from an observation (eqs. 4, 9), rad and rad/s."""
    th1, th2, th3, w1, w2, w3 = (float(v) for v in obs)
    v = virtual_link(params, th3, w3)
    return _state_vector(th1, th2, w1, w2, v.theta2n, v.theta2n_dot)


def _state_vector(th1, th2, w1, w2, theta2n, theta2n_dot) -> np.ndarray:
    """x = (θ1 − π/2, θ̇1, θv, θ̇v) from floats, (4,); from (n,) arrays, (n, 4)."""
    if isinstance(th1, np.ndarray):
        return np.stack([th1 - HALF_PI, w1, _wrap(th2 + theta2n), w2 + theta2n_dot], axis=-1)
    return np.array([th1 - HALF_PI, w1, _wrap(th2 + theta2n), w2 + theta2n_dot])


def _columns(obs) -> list:
    """The six observation columns of a batch (n, 6) as (n,) arrays (the rows' ``_obs_floats``)."""
    return list(np.ascontiguousarray(obs.T))


def _obs_floats(obs) -> list:
    """The six observation entries as Python floats (one conversion per control step)."""
    return obs.tolist() if isinstance(obs, np.ndarray) else [float(v) for v in obs]


def virtual_dynamics(params: PendulumParams, obs, coriolis_form="exact"):
    """Terms of the virtual-link model, eqs. (2), (3), at the observed state.

    Returns ``(d11, d12, d22, n1, n2)``: the mass matrix in (θ1, θv) and the
    remaining terms n = Coriolis/centrifugal + gravity + friction, so that
    ``d11 θ̈1 + d12 θ̈v + n1 = 0`` and ``d21 θ̈1 + d22 θ̈v + n2 = τ2``.  Link 2 is
    the virtual link (mass m2 + m3, CoM distance l2n, its inertia about its CoM),
    with θ3 frozen; friction f2 acts on the joint rate θ̇2.

    ``coriolis_form="exact"``: n2 has −h θ̇1² (the Lagrangian's);
    ``"printed"``: −h θ̇v² as printed in eq. (3).
    """
    th1, th2, th3, w1, w2, w3 = (float(v) for v in obs)
    v = virtual_link(params, th3, w3)
    return _virtual_dynamics(params, params.links()[0], v, th1, th2, w1, w2, coriolis_form)


def _virtual_dynamics(params, L1, v, th1, th2, w1, w2, coriolis_form):
    """:func:`virtual_dynamics` from an evaluated virtual link ``v`` (envs.models.VirtualLink) and link 1.

    Floats, or (n,) arrays for a batch of rows (``v`` from :func:`envs.models.virtual_links`): the same
    operations in the same order either way.
    """
    cos, sin = (np.cos, np.sin) if isinstance(th1, np.ndarray) else (math.cos, math.sin)
    qv, wv = th2 + v.theta2n, w2 + v.theta2n_dot
    m2, lc, I2 = v.mass, v.l2n, v.inertia_com
    m1, lc1, I1, l1 = L1.mass, L1.com, L1.inertia_com, L1.length
    g = params.g
    c2 = cos(qv)
    d22 = m2 * lc * lc + I2
    d12 = m2 * (lc * lc + l1 * lc * c2) + I2
    d11 = m1 * lc1 * lc1 + I1 + m2 * (l1 * l1 + lc * lc + 2 * l1 * lc * c2) + I2
    h = -m2 * l1 * lc * sin(qv)
    g2 = m2 * lc * g * cos(th1 + qv)
    g1 = (m1 * lc1 + m2 * l1) * g * cos(th1) + g2
    f1, f2 = params.friction
    n1 = 2 * h * w1 * wv + h * wv * wv + f1 * w1 + g1
    cent = w1 * w1 if coriolis_form == "exact" else wv * wv
    n2 = -h * cent + f2 * w2 + g2
    return d11, d12, d22, n1, n2


def gain_table_index(grid, a):
    """Where the (n,) array ``a`` of |θ3| falls in a gain table's ``grid``: the interval j (bisect_right − 1,
    inside the grid), the entry k an end or grid value takes, and which entries take it (``exact``)."""
    j = np.clip(np.searchsorted(grid, a, side="right") - 1, 0, len(grid) - 2)
    k = np.where((a >= grid[-1]), len(grid) - 1, np.where(a <= grid[0], 0, j))
    exact = (a >= grid[-1]) | (a <= grid[0]) | (grid[j] == a)
    return j, k, exact


def gain_table_rows(grid, a, j, k, exact, table_j, table_k, slopes_j):
    """The gains at ``a`` from :func:`gain_table_index`'s j, k, exact and the table's rows at them (one table,
    or each row's own: :mod:`baselines.adaptive`): ``np.interp``'s arithmetic, all four columns, (n, 4)."""
    between = slopes_j * (a - grid[j])[:, None] + table_j
    return np.where(exact[:, None], table_k, between)


def state_feedback_torques(gains, x):
    """τ2 = −k x per row from gains (n, 4) and states (n, 4), (n,) N·m (stacked products: each row bit for
    bit the scalar ``-k @ x``)."""
    return (-gains[:, None, :] @ x[:, :, None])[:, 0, 0]


def capture_predictions(predict_rows, limits, x) -> np.ndarray:
    """:meth:`SwitchingController.predicted_captures` from the 2 s transition rows ``predict_rows``
    ((1, 201, 2, 4) for one model, (n, 201, 2, 4) for a model per row) and the limits (2,): (n,) bool.

    The products are ``numpy.einsum``'s sum over the four states in order, the same floats as the stacked
    ``predict_rows @ x`` it replaced and as the scalar path's ``(201, 2, 4) @ x`` (tests/test_speed_equivalence.py)."""
    if predict_rows.shape[0] == 1:
        y = np.einsum("tij,nj->nti", predict_rows[0], x)
    else:
        y = np.einsum("ntij,nj->nti", predict_rows, x)
    peaks = np.max(np.abs(y), axis=1)
    return np.all(peaks < limits, axis=1)


def virtual_states(C1, C2, C3, o) -> np.ndarray:
    """x (eqs. 4, 9), (n, 4), from a batch's observation columns ``o`` and the virtual-link constants
    (floats, or (n,) arrays for a model per row: the same element-wise arithmetic)."""
    t2n, t2n_dot = virtual_angles(C1, C2, C3, o[2], o[5])
    return _state_vector(o[0], o[1], o[3], o[4], t2n, t2n_dot)


class StateFeedback(Controller):
    """Nam & Yi state feedback (eqs. 8, 10, 11): τ2 = −k(θ3) x, poles at −λ.

    Parameters
    ----------
    params : PendulumParams
        The nominal model.
    torque_limit : float
        N·m; the action is τ2 / torque_limit (clipped to [−1, 1]).
    lam : float, default 7.5
        All four poles at −lam.
    friction : bool, default True
        Friction f1, f2 in the linearization.
    gain_mode : {"table", "online", "fixed"}
        See the module docstring.
    step_deg : float, default 0.5
        Grid spacing of the gain table (gain_mode="table").
    lazy_table : bool, default False
        Design each table entry the first time a gain needs it (the same gains bit for bit; for the
        candidates of :mod:`baselines.adaptive`, most of which see a few |θ3| only).
    """

    name = "dip-sfc"

    def __init__(self, params, torque_limit, lam=PENDULUM_LAMBDA, friction=True, gain_mode="table",
                 step_deg=0.5, lazy_table=False):
        super().__init__(obs_dim=6, act_dim=1)
        _check_params(params)
        if gain_mode not in ("table", "online", "fixed"):
            raise ValueError(f"gain_mode must be 'table', 'online' or 'fixed', got {gain_mode!r}")
        self.params, self.torque_limit = params, _check_limit(torque_limit)
        self.lam, self.friction, self.gain_mode = float(lam), bool(friction), gain_mode
        self.K0 = pendulum_sfc_gain(params, 0.0, lam, friction)
        self._lazy = bool(lazy_table) and gain_mode == "table"
        if self._lazy:
            # the same grid and entries, each designed the first time a gain needs it (baselines.adaptive's
            # candidates: most are visited at a few |θ3| only); bit-identical to the full table
            self.grid = pendulum_sfc_gain_grid(step_deg)
            self.table = np.full((len(self.grid), 4), np.nan)
            self._slopes = np.full((len(self.grid) - 1, 4), np.nan)
            self._filled = np.zeros(len(self.grid), dtype=bool)
            self._grid_list = self.grid.tolist()
        elif gain_mode == "table":
            self.grid, self.table = pendulum_sfc_gain_table(params, lam, friction, step_deg)
            # np.interp's own arithmetic, all four columns at once (bit-identical, tests/test_speed_equivalence.py)
            self._grid_list = self.grid.tolist()
            self._slopes = (self.table[1:] - self.table[:-1]) / (self.grid[1:] - self.grid[:-1])[:, None]
        self._C = virtual_link_constants(params)
        self.last_tau = 0.0

    def gain(self, theta3: float) -> np.ndarray:
        """The gain row k(θ3), shape (4,)."""
        if self.gain_mode == "fixed":
            return self.K0[0]
        if self.gain_mode == "online":
            return pendulum_sfc_gain(self.params, float(theta3), self.lam, self.friction)[0]
        return self._table_gain(abs(_wrap(float(theta3))))

    def _table_gain(self, a: float) -> np.ndarray:
        """``np.interp(a, grid, table[:, k])`` for k = 0..3 in one go (numpy's compiled_base.c arithmetic:
        the end values outside the grid and on a grid point, else slope·(a − x_j) + y_j)."""
        g = self._grid_list
        if a >= g[-1]:
            if self._lazy:
                self._fill(np.array([len(g) - 1]))
            return self.table[-1]
        if a <= g[0]:
            if self._lazy:
                self._fill(np.array([0]))
            return self.table[0]
        j = bisect_right(g, a) - 1
        if self._lazy:
            self._fill(np.array([j, j + 1]))
        if g[j] == a:
            return self.table[j]
        return self._slopes[j] * (a - g[j]) + self.table[j]

    def _fill(self, idx) -> None:
        """Design the lazy table's entries ``idx`` (and the slopes between filled neighbours) not yet designed:
        the same calls and arithmetic as :func:`baselines.design.pendulum_sfc_gain_table` and ``__init__``."""
        new = idx[~self._filled[idx]]        # the indices are inside the grid (the callers' own)
        if not new.size:
            return
        new = np.unique(new)
        for i in new:
            self.table[i] = pendulum_sfc_gain(self.params, self.grid[i], self.lam, self.friction)[0]
        self._filled[new] = True
        js = np.unique(np.concatenate([new - 1, new]))
        js = js[(js >= 0) & (js < len(self.grid) - 1)]
        js = js[self._filled[js] & self._filled[js + 1]]
        self._slopes[js] = (self.table[js + 1] - self.table[js]) / (self.grid[js + 1] - self.grid[js])[:, None]

    def gains(self, theta3) -> np.ndarray:
        """The gain rows k(θ3) for an array of θ3, shape (..., 4) (what :meth:`gain` gives per entry, bit
        for bit; ``gain_mode="online"`` runs the design, one Ackermann per entry)."""
        theta3 = np.asarray(theta3, dtype=np.float64)
        if self.gain_mode == "fixed":
            return np.broadcast_to(self.K0[0], theta3.shape + (4,)).copy()
        if self.gain_mode == "online":
            return np.array([self.gain(t) for t in theta3.reshape(-1)]).reshape(theta3.shape + (4,))
        return self._table_gains(np.abs(_wrap(theta3)).reshape(-1)).reshape(theta3.shape + (4,))

    def _table_gains(self, a: np.ndarray) -> np.ndarray:
        """:meth:`_table_gain` for an (n,) array of |θ3|: the same cases and arithmetic per entry, (n, 4)."""
        j, k, exact = gain_table_index(self.grid, a)
        if self._lazy:
            self._fill(np.concatenate([j, j + 1, k]))
        return gain_table_rows(self.grid, a, j, k, exact, self.table[j], self.table[k], self._slopes[j])

    def _state(self, o) -> np.ndarray:
        """x (eqs. 4, 9) from the observation as Python floats; θ2n, θ̇2n by envs.models.virtual_angle."""
        C1, C2, C3 = self._C
        t2n, t2n_dot = virtual_angle(C1, C2, C3, o[2], o[5])
        return _state_vector(o[0], o[1], o[3], o[4], t2n, t2n_dot)

    def _states(self, o) -> np.ndarray:
        """:meth:`_state` for a batch's observation columns ``o`` (six (n,) arrays): x, (n, 4)."""
        return virtual_states(*self._C, o)

    def torque(self, obs) -> float:
        o = _obs_floats(obs)
        return self._torque(o, self._state(o))

    def _torque(self, o, x) -> float:
        return float(-self.gain(o[2]) @ x)

    def _torques(self, o, x) -> np.ndarray:
        """:meth:`_torque` for a batch: τ2 = −k(θ3) x per row, (n,) N·m (stacked products, bit-identical)."""
        return state_feedback_torques(self.gains(o[2]), x)

    def reset(self) -> None:
        self.last_tau = 0.0

    def reset_rows(self, rows, n) -> None:
        self.last_tau = fresh(self.last_tau, rows, n)

    def act(self, obs):
        self.last_tau = self.torque(obs)
        return np.array([self.last_tau / self.torque_limit])

    def act_rows(self, obs):
        o = _columns(obs)
        self.last_tau = self._torques(o, self._states(o))
        return (self.last_tau / self.torque_limit)[:, None]


class NonlinearCompensator:
    """Nam & Yi eqs. (12)-(14): τ2 = d̄ U + N2, U = θ̈2d + 2ζωn ė + ωn² e, e = θ2d − θv.

    Parameters
    ----------
    params : PendulumParams
    zeta : float, default 1.0
    omega_n : float, default 25.0 (rad/s)
    dbar_form : {"spec", "printed"}
        See :func:`baselines.design.nfc_dbar`.
    coriolis_form : {"exact", "printed"}
        See :func:`virtual_dynamics`.
    """

    def __init__(self, params, zeta=1.0, omega_n=25.0, dbar_form="spec", coriolis_form="exact"):
        _check_params(params)
        for name, v in (("zeta", zeta), ("omega_n", omega_n)):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        if dbar_form not in ("spec", "printed"):
            raise ValueError(f"dbar_form must be 'spec' or 'printed', got {dbar_form!r}")
        if coriolis_form not in ("exact", "printed"):
            raise ValueError(f"coriolis_form must be 'exact' or 'printed', got {coriolis_form!r}")
        self.params, self.zeta, self.omega_n = params, float(zeta), float(omega_n)
        self.dbar_form, self.coriolis_form = dbar_form, coriolis_form
        self._L1 = params.links()[0]

    def torque(self, obs, theta_d, theta_d_dot=0.0, theta_d_ddot=0.0) -> float:
        """τ2 (N·m) that drives θv towards ``theta_d`` (rad)."""
        o = _obs_floats(obs)
        v = virtual_link(self.params, o[2], o[5])
        x = _state_vector(o[0], o[1], o[3], o[4], v.theta2n, v.theta2n_dot)
        return self._torque(o, v, x, theta_d, theta_d_dot, theta_d_ddot)

    def _torque(self, o, v, x, theta_d, theta_d_dot=0.0, theta_d_ddot=0.0) -> float:
        """:meth:`torque` from the observation as floats, its virtual link ``v`` and state ``x``; for a
        batch, the observation columns (n,) arrays, ``v`` from :func:`envs.models.virtual_links`, x (n, 4),
        ``theta_d`` (n,): τ2 (n,)."""
        return self.torque_of(self.params, self._L1, o, v, x, theta_d, theta_d_dot, theta_d_ddot)

    def torque_of(self, params, L1, o, v, x, theta_d, theta_d_dot=0.0, theta_d_ddot=0.0):
        """:meth:`_torque` with this compensator's gains (ζ, ωn, the readings) on the model ``params``
        (g, friction) and link 1 ``L1`` given apart; for a batch their fields may be (n,) arrays, one model
        per row (:mod:`baselines.adaptive`), each row as the scalar path on its own model bit for bit."""
        d11, d12, d22, n1, n2 = _virtual_dynamics(params, L1, v, o[0], o[1], o[3], o[4], self.coriolis_form)
        xv, xvd = (x[2], x[3]) if x.ndim == 1 else (x[:, 2], x[:, 3])    # θv, θ̇v
        e, edot = theta_d - xv, theta_d_dot - xvd
        U = theta_d_ddot + 2 * self.zeta * self.omega_n * edot + self.omega_n ** 2 * e
        N2 = n2 - d12 / d11 * n1
        dbar = nfc_dbar_rows if x.ndim == 2 else nfc_dbar
        return dbar(d11, d12, d22, self.dbar_form) * U + N2


_UNSET, _FUZZY, _SFC = -1, 0, 1     # per-row mode codes (indices into MODES)


class SwitchingController(Controller):
    """Nam & Yi's switching controller (section 2.2): fuzzy + NFC, SFC near upright.

    SFC takes over when |θ1 − 90°| < ``enter_deg`` and |θv| < ``enter_deg``;
    fuzzy + NFC take it back when either exceeds ``exit_deg``.  After each
    :meth:`act`, ``mode`` is ``"sfc"`` or ``"fuzzy"`` (the controller that
    produced that action) and ``theta2d`` the fuzzy reference (rad, NaN in SFC).

    Parameters
    ----------
    params : PendulumParams
    torque_limit : float, N·m
    enter_deg, exit_deg : float, default 2, 12
    switch_angles : {"virtual", "joint"}
        Upper angle of the switch: θv (default) or the joint angle θ2.
    fuzzy_input : {"theta2", "theta_v"}
        The fuzzy controller's second input: θ2 as printed (default) or θv.
    entry : {"box", "predicted", "box+predicted"}
        When SFC takes over.  ``"box"`` (default, the paper's): both angles
        inside ±``enter_deg``.  The others are *not the paper's* (improved
        variants, for comparison): ``"predicted"``: whenever the linearized
        closed loop (eq. 8 under the SFC gain, θ3 = 0, no disturbance), started
        from the measured state, keeps |θ1 − 90°| < 9.5° (off the ankle stop)
        and |θv| < ``exit_deg`` over the next 2 s; ``"box+predicted"``: both.
        The 2° box alone admits states whose SFC transient leaves the 12°
        region again (the paper's Fig. 2 (b)-(c)): a 1° tilt of link 1 at rest
        swings θv by 18° under the poles at −7.5.
    sfc : dict
        Keyword arguments of :class:`StateFeedback` (lam, friction, gain_mode, step_deg).
    nfc : dict
        Keyword arguments of :class:`NonlinearCompensator`.
    fuzzy : dict
        Keyword arguments of :class:`~baselines.fuzzy.FuzzyReference`.
    """

    name = "dip-hybrid"

    def __init__(self, params, torque_limit, enter_deg=2.0, exit_deg=12.0, switch_angles="virtual",
                 fuzzy_input="theta2", entry="box", sfc=None, nfc=None, fuzzy=None):
        super().__init__(obs_dim=6, act_dim=1)
        _check_params(params)
        if not (0 < enter_deg < exit_deg):
            raise ValueError(f"need 0 < enter_deg < exit_deg, got {enter_deg!r}, {exit_deg!r}")
        if switch_angles not in ("virtual", "joint"):
            raise ValueError(f"switch_angles must be 'virtual' or 'joint', got {switch_angles!r}")
        if fuzzy_input not in ("theta2", "theta_v"):
            raise ValueError(f"fuzzy_input must be 'theta2' or 'theta_v', got {fuzzy_input!r}")
        self.params, self.torque_limit = params, _check_limit(torque_limit)
        self.enter, self.exit = math.radians(enter_deg), math.radians(exit_deg)
        self.switch_angles, self.fuzzy_input = switch_angles, fuzzy_input
        if entry not in ("box", "predicted", "box+predicted"):
            raise ValueError(f"entry must be 'box', 'predicted' or 'box+predicted', got {entry!r}")
        self.entry = entry
        self.sfc = StateFeedback(params, torque_limit, **(sfc or {}))
        self.nfc = NonlinearCompensator(params, **(nfc or {}))
        self.fuzzy = FuzzyReference(**(fuzzy or {}))
        if entry != "box":
            from scipy.linalg import expm

            A, B = pendulum_linearization(params, 0.0, self.sfc.friction)
            Acl = A - B @ pendulum_sfc_gain(params, 0.0, self.sfc.lam, self.sfc.friction)
            step = expm(Acl * 0.01)
            T = [np.eye(4)]
            for _ in range(200):  # 2 s in 10 ms steps
                T.append(step @ T[-1])
            self._predict_rows = np.stack(T)[:, [0, 2], :]  # (201, 2, 4): θ1 − 90° and θv
            self._predict_lim = np.array([math.radians(9.5), self.exit])
        self.reset()

    def predicted_capture(self, x) -> bool:
        """Would the linearized SFC loop from x stay off the stop and inside the exit region for 2 s?"""
        peaks = np.max(np.abs(self._predict_rows @ x), axis=0)
        return bool(np.all(peaks < self._predict_lim))

    def predicted_captures(self, x) -> np.ndarray:
        """:meth:`predicted_capture` for a batch x (n, 4): (n,) bool."""
        return capture_predictions(self._predict_rows[None], self._predict_lim, x)

    def reset(self) -> None:
        self.mode = None
        self.theta2d = math.nan
        self.last_tau = 0.0
        self.switches = 0

    def reset_rows(self, rows, n) -> None:
        """Per-row state: the mode (unset on a starting row), switch count, θ2d and τ2 of each row."""
        self._mode_rows = fresh(getattr(self, "_mode_rows", None), rows, n, value=_UNSET, dtype=np.int8)
        self.switches = fresh(self.switches, rows, n, value=0, dtype=np.int64)
        self.theta2d = fresh(self.theta2d, rows, n, value=math.nan)
        self.last_tau = fresh(self.last_tau, rows, n)
        self.mode = None

    def act_rows(self, obs):
        """:meth:`act` on a batch (n, 6); afterwards ``mode`` is an (n,) array of ``MODES`` strings,
        ``theta2d``, ``last_tau`` (n,) floats and ``switches`` (n,) ints."""
        old = self._mode_rows
        new, tau, theta2d = self.step_rows(_columns(obs), old)
        self.switches = self.switches + ((old != _UNSET) & (new != old))
        self._mode_rows = new
        self.mode = np.asarray(MODES)[new]
        self.theta2d, self.last_tau = theta2d, tau
        return (tau / self.torque_limit)[:, None]

    def step_rows(self, o, old):
        """One control step of a batch that leaves the controller's state alone: the observation columns
        ``o`` (six (n,) arrays) and the rows' mode codes ``old`` (int8, -1 unset, 0 fuzzy, 1 SFC) in;
        the new mode codes, τ2 (n,) N·m and θ2d (n,) rad (NaN in SFC) out."""
        return self.switch_rows(o, old, self.sfc._states, lambda rows, x: self.predicted_captures(x),
                                lambda rows, o, x: self.sfc._torques(o, x), self._compensate_rows)

    def _compensate_rows(self, rows, o, x, theta2d):
        return self.nfc._torque(o, virtual_links(self.params, o[2], o[5]), x, theta2d)

    def switch_rows(self, o, old, states, captures, sfc_torques, nfc_torques):
        """:meth:`step_rows` with the model-dependent parts given: ``states(o)`` the virtual-link states
        x (n, 4); ``captures(rows, x[rows])`` the 2 s prediction; ``sfc_torques(rows, o[rows], x[rows])``
        and ``nfc_torques(rows, o[rows], x[rows], θ2d[rows])`` the two controllers' τ2 (``rows`` the
        batch's row indices).  The switch (its angles, thresholds and entry) and the fuzzy reference are
        this controller's.  :mod:`baselines.adaptive` runs it with a model per row."""
        x = states(o)
        upper = x[:, 2] if self.switch_angles == "virtual" else _wrap(o[1])
        dev = np.maximum(np.abs(x[:, 0]), np.abs(upper))
        if self.entry == "box":
            inside = dev < self.enter
        else:   # the 2 s prediction only on the rows whose other condition holds (as the scalar `and`)
            need = (old != _SFC) if self.entry == "predicted" else (dev < self.enter)
            inside = np.zeros(len(dev), dtype=bool)
            rows = np.flatnonzero(need)
            if rows.size:
                inside[rows] = captures(rows, x[rows])
        new = np.where(old == _UNSET, np.where(inside, _SFC, _FUZZY), old)
        new = np.where((old == _FUZZY) & inside, _SFC, new)
        new = np.where((old == _SFC) & (dev > self.exit), _FUZZY, new).astype(np.int8)
        tau, theta2d = np.empty(len(new)), np.full(len(new), math.nan)
        s = np.flatnonzero(new == _SFC)
        if s.size:
            tau[s] = sfc_torques(s, [c[s] for c in o], x[s])
        f = np.flatnonzero(new == _FUZZY)
        if f.size:
            of, xf = [c[f] for c in o], x[f]
            second = _wrap(of[1]) if self.fuzzy_input == "theta2" else xf[:, 2]
            theta2d[f] = self.fuzzy.rows(xf[:, 0], second)
            tau[f] = nfc_torques(f, of, xf, theta2d[f])
        return new, tau, theta2d

    def act(self, obs):
        o = _obs_floats(obs)
        x = self.sfc._state(o)      # the virtual-link state, once per step
        upper = x[2] if self.switch_angles == "virtual" else _wrap(o[1])
        dev = max(abs(x[0]), abs(upper))
        if self.entry == "box":
            inside = dev < self.enter
        elif self.entry == "predicted":
            inside = self.mode != "sfc" and self.predicted_capture(x)
        else:
            inside = dev < self.enter and self.predicted_capture(x)
        new = self.mode
        if self.mode is None:
            new = "sfc" if inside else "fuzzy"
        elif self.mode == "fuzzy" and inside:
            new = "sfc"
        elif self.mode == "sfc" and dev > self.exit:
            new = "fuzzy"
        if self.mode is not None and new != self.mode:
            self.switches += 1
        self.mode = new
        if new == "sfc":
            self.theta2d = math.nan
            tau = self.sfc._torque(o, x)
        else:
            second = _wrap(o[1]) if self.fuzzy_input == "theta2" else x[2]
            self.theta2d = self.fuzzy(x[0], second)
            tau = self.nfc._torque(o, virtual_link(self.params, o[2], o[5]), x, self.theta2d)
        self.last_tau = tau
        return np.array([tau / self.torque_limit])


# ------------------------------------------------------------------ factories
SFC_KWARGS = ("lam", "friction", "gain_mode", "step_deg")
NFC_KWARGS = ("zeta", "omega_n", "dbar_form", "coriolis_form")
FUZZY_KWARGS = ("theta1_range_deg", "theta2_range_deg", "output_range_deg", "half_centres", "defuzz")
HYBRID_KWARGS = ("enter_deg", "exit_deg", "switch_angles", "fuzzy_input", "entry")


def _reject_unknown(kw, valid, who):
    unknown = sorted(set(kw) - set(valid))
    if unknown:
        raise TypeError(f"{who}: unknown keyword argument(s) {unknown}; valid: {sorted(valid)}")


def make_sfc(env, **kw) -> StateFeedback:
    """``dip-sfc`` for an env: keyword arguments lam, friction, gain_mode, step_deg."""
    _reject_unknown(kw, SFC_KWARGS, "dip-sfc")
    u = getattr(env, "unwrapped", env)
    return StateFeedback(u.nominal_params, u.torque_limit[0], **kw)


def make_hybrid(env, **kw) -> SwitchingController:
    """``dip-hybrid`` for an env.

    Keyword arguments: enter_deg, exit_deg, switch_angles, fuzzy_input,
    entry (the switch; entry other than "box" is not the paper's); lam, friction, gain_mode, step_deg (SFC); zeta, omega_n, dbar_form,
    coriolis_form (NFC); theta1_range_deg, theta2_range_deg, output_range_deg,
    half_centres, defuzz (fuzzy).
    """
    _reject_unknown(kw, SFC_KWARGS + NFC_KWARGS + FUZZY_KWARGS + HYBRID_KWARGS, "dip-hybrid")
    u = getattr(env, "unwrapped", env)
    pick = lambda keys: {k: kw[k] for k in keys if k in kw}  # noqa: E731
    return SwitchingController(u.nominal_params, u.torque_limit[0], sfc=pick(SFC_KWARGS), nfc=pick(NFC_KWARGS),
                               fuzzy=pick(FUZZY_KWARGS), **pick(HYBRID_KWARGS))


# ------------------------------------------------------------ rollouts, metrics
def rollout(env, controller, seed=None, options=None) -> dict:
    """One episode on the testbed's one loop (:func:`envs.episode.rollout`); return its trace.

    The trace is :mod:`envs.scoring`'s (``time``, ``qpos``, ``theta_v``,
    ``on_stop``: N + 1 samples from the reset state on; ``torque``, ``reward``:
    N), plus ``mode`` (the switching controller's mode after each of the N
    steps, ``None`` entries for other controllers), ``t`` = ``time[1:]`` and
    ``tau`` = the applied τ2 per step (N·m), the per-step views the figures use.
    """
    if isinstance(controller, Controller):   # the scalar form: one env, ``mode`` per step as a str
        controller = OneEnv(controller)
    tr, _ = _rollout(env, controller, seed, options=options, attrs=("mode",))
    tr["t"] = tr["time"][1:]
    tr["tau"] = tr["torque"][:, 0]
    return tr


def balance_metrics(trace: dict) -> dict:
    """:func:`envs.scoring.pendulum_metrics` of a trace, with ``balanced`` (bool) for ``success``.

    Balanced is SPEC section 2's (the one definition, :func:`envs.scoring.balanced`):
    over the last 10 s link 1 never within 0.5° of the ankle stop and the upper
    body not fallen (|θv| < 45°).  Also: rms/max of θ1 − 90° and θv over the
    window, ``region12_frac`` (the paper's 12° region), ``final_theta1_deg``,
    ``final_theta_v_deg``.
    """
    m = pendulum_metrics(trace)
    m["balanced"] = bool(m["success"])
    m["final_theta1_deg"] = float(math.degrees(trace["qpos"][-1, 0] - HALF_PI))
    m["final_theta_v_deg"] = float(math.degrees(trace["theta_v"][-1]))
    return m


# ------------------------------------------------------- random-start survey
#: Controllers of the survey: label -> (factory, keyword arguments).  Besides the
#: paper's two, ``dip-sfc-fixed`` freezes the gain at θ3 = 0 (does not follow the
#: disturbance; not the paper's design, a comparison).
SURVEY = {
    "dip-sfc": ("make_sfc", {}),
    "dip-hybrid": ("make_hybrid", {}),
    "dip-sfc-fixed": ("make_sfc", {"gain_mode": "fixed"}),
    "dip-hybrid-predicted": ("make_hybrid", {"entry": "predicted"}),
    "dip-hybrid-box+predicted": ("make_hybrid", {"entry": "box+predicted"}),
}


def survey_starts(seeds, controllers=("dip-sfc", "dip-hybrid"), env_kwargs=None, progress=False) -> list[dict]:
    """Seeded random starts (the env's ``start="random"``), one row per (controller, seed).

    Each row: controller, seed, the start (dtheta1_deg, theta2_deg, on_stop_start),
    and :func:`balance_metrics`' figures, plus ``sfc_fraction`` (share of the
    last 10 s the switching controller spent in SFC; NaN for others).
    """
    rows = []
    env = make_env("DoublePendulumBalance-v0", dict(env_kwargs or {}))
    try:
        for label in controllers:
            if label not in SURVEY:
                raise ValueError(f"unknown survey controller {label!r}; valid: {sorted(SURVEY)}")
            factory, kw = SURVEY[label]
            ctrl = globals()[factory](env, **kw)
            for seed in seeds:
                tr = rollout(env, ctrl, seed=int(seed))
                q0 = tr["qpos"][0]
                m = balance_metrics(tr)
                win = tr["time"][1:] > tr["episode_s"] - WINDOW_S + 1e-9  # envs.scoring.judged_window, per step
                modes = [x for x, w in zip(tr["mode"], win) if w]
                sfc_frac = float(np.mean([x == "sfc" for x in modes])) if modes and modes[0] is not None else math.nan
                rows.append(dict(controller=label, seed=int(seed), dtheta1_deg=math.degrees(q0[0] - HALF_PI),
                                 theta2_deg=math.degrees(q0[1]),
                                 on_stop_start=bool(abs(q0[0] - HALF_PI) >= math.radians(tr["stop_dev_deg"])),
                                 sfc_fraction=sfc_frac, **m))
                if progress:
                    print(f"  {label} seed {seed}: start ({rows[-1]['dtheta1_deg']:+.1f}°, "
                          f"{rows[-1]['theta2_deg']:+.1f}°) balanced={m['balanced']} "
                          f"rms θ1={m['rms_theta1_deg']:.2f}°", flush=True)
    finally:
        env.close()
    return rows


def summarize_survey(rows, theta1_bins=(-10, -5, 0, 5, 10.001), theta2_bins=(-30, -10, 10, 30.001)) -> str:
    """A plain-text table: per controller, success fraction, RMS, and success per start region."""
    out = []
    for label in dict.fromkeys(r["controller"] for r in rows):
        rs = [r for r in rows if r["controller"] == label]
        ok = [r for r in rs if r["balanced"]]
        rms = [r["rms_theta1_deg"] for r in ok]
        out.append(f"{label}: balanced {len(ok)}/{len(rs)} = {len(ok) / len(rs):.2f}; "
                   f"RMS θ1-90° over the last 10 s of balanced episodes: "
                   + (f"mean {np.mean(rms):.2f}°, max {np.max(rms):.2f}°" if rms else "n/a"))
        stop = [r for r in rs if r["on_stop_start"]]
        if stop:
            out.append(f"  starts on the ankle stop (|Δθ1| ≥ 9.5°): {sum(r['balanced'] for r in stop)}/{len(stop)}")
        header = "  θ2 \\ Δθ1  " + "".join(f"[{a:+.0f},{b:+.0f})".rjust(12) for a, b in zip(theta1_bins, theta1_bins[1:]))
        out.append(header)
        for a2, b2 in zip(theta2_bins, theta2_bins[1:]):
            cells = []
            for a1, b1 in zip(theta1_bins, theta1_bins[1:]):
                cell = [r for r in rs if a1 <= r["dtheta1_deg"] < b1 and a2 <= r["theta2_deg"] < b2]
                cells.append((f"{sum(r['balanced'] for r in cell)}/{len(cell)}" if cell else "-").rjust(12))
            out.append(f"  [{a2:+.0f},{b2:+.0f})".ljust(12) + "".join(cells))
        fails = [f"{r['seed']}({r['dtheta1_deg']:+.1f},{r['theta2_deg']:+.1f})" for r in rs if not r["balanced"]]
        out.append("  failed seeds (Δθ1°, θ2°): " + (", ".join(fails) if fails else "none"))
    return "\n".join(out)


def main(argv=None) -> int:
    import argparse
    import json

    ap = argparse.ArgumentParser(prog="python -m baselines.pendulum",
                                 description="Seeded random-start survey of Nam & Yi's controllers "
                                             "(DoublePendulumBalance-v0, start='random').")
    ap.add_argument("--starts", type=int, default=50, help="number of seeds (default 50)")
    ap.add_argument("--first-seed", type=int, default=0,
                    help="seeds FIRST..FIRST+N-1 (default 0; agents.score uses 900000, eval/seeds.json 1000)")
    ap.add_argument("--controllers", default="dip-sfc,dip-hybrid",
                    help=f"comma-separated, from {sorted(SURVEY)}")
    ap.add_argument("--no-disturbance", action="store_true", help="disturbance=None")
    ap.add_argument("--random-phase", action="store_true",
                    help="draw the disturbance phase per episode from the env's seeded generator")
    ap.add_argument("--json", default=None, help="also write the rows to this JSON file")
    ap.add_argument("-v", "--verbose", action="store_true", help="print every episode")
    a = ap.parse_args(argv)
    if a.starts < 1:
        ap.error("--starts must be >= 1")
    env_kwargs = {"disturbance": None} if a.no_disturbance else {}
    if a.random_phase and not a.no_disturbance:
        env_kwargs = {"disturbance": {"phase": "random"}}
    if a.first_seed < 0:
        ap.error("--first-seed must be >= 0")
    seeds = range(a.first_seed, a.first_seed + a.starts)
    rows = survey_starts(seeds, a.controllers.split(","), env_kwargs, progress=a.verbose)
    print(f"DoublePendulumBalance-v0, start='random' (Δθ1 ~ U±10°, θ2 ~ U±30°, at rest), seeds {seeds[0]}..{seeds[-1]}, "
          f"disturbance={'None' if a.no_disturbance else 'default (θ3 = 24° sin πt)'}"
          f"{', phase drawn per episode' if a.random_phase and not a.no_disturbance else ''}")
    print(summarize_survey(rows))
    if a.json:
        atomic_write(a.json, json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
