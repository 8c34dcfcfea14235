"""Multiple-model adaptive control of the double inverted pendulum (NOT the paper's).

Nam & Yi design every part of their controller on one model: the gain (eq. 11), the compensator's
dynamics (eqs. 12-14) and, in ``dip-hybrid-predicted``, the linearized loop that decides the switch.  The
testbed measures (``python -m eval.tools.plant_margins``, docs/pure-agents.md "Why lengths") that the
paper's gain is unstable once link 1's length is off by more than about 9 % or link 2's by more than about
10 %, while the same design on the true plant holds it near upright.  The controller here supplies that model online, the classical way: a bank of candidate
models, the one whose prediction fits the measured motion best chosen at each step, and the controller
designed on it applied (multiple-model adaptive control; e.g. Narendra & Balakrishnan, IEEE TAC 1997).

Identification (:func:`passive_row_features`, :func:`passive_row_weights`).  Joint 1 is passive, so its
row of the equations of motion holds with no torque but friction (and the stop's, on the stop):

    r = Σ_i [m_i (p_i × a_i) + I_ci α_i] + g Σ_i m_i p_i,x + f1 θ̇1 = 0,

the angular-momentum balance about the ankle (p_i, a_i the centre of mass and its acceleration of link
i, α_i its absolute angular acceleration, × the planar cross product).  It is linear in 16 features of the
measured motion (the products of the links' directions with their accelerations, the accelerations, the
gravity terms, θ̇1) with weights that depend only on the model, so every candidate is scored with one
matrix product.  Neither the commanded torque nor the actuator enters: a delayed or lagging motor, or the
torque limit, does not bias the fit.  Between two observations, q̈ is the change of the measured rates
over the control period and q, q̇ the midpoint.

Choice.  The features are smoothed by a first-order low-pass filter (``filter_s``; any weighted sum of
samples is zero for the true model, so filtering keeps the equation and averages the noise that
differencing the measured rates adds).  Each row keeps J_i = Σ_k λ^(N−k) ē_i,k², λ = exp(−dt /
``forget_s``), over the samples with link 1 off the stop at both ends (``stop_margin_deg``), ē_i the
filtered residual over the norm of the candidate's joint-1 row of the mass matrix (M11, M12, M13): white
noise on the three joints' accelerations then weighs on every candidate alike, and no candidate wins by
being insensitive to it.  It starts on the candidate nearest the nominal model.  It moves to the best
one when (a) at least ``min_samples`` samples were fitted, (b) the best J is below ``evidence`` times the
median candidate's (the data single it out: under noise alone every J is about the same) and (c) below
``switch_ratio`` times the current one's (hysteresis).  A candidate other than the nominal one whose J no
longer stands out by (b) hands back to the nominal one.

Control.  The candidate's own controller, built on its parameters exactly as the nominal one is built on
the nominal parameters: ``base="hybrid"`` (default) the switching controller with ``entry="predicted"``
(:class:`baselines.pendulum.SwitchingController`, the best classical controller of the robustness suite),
so its gain, its compensator and its capture prediction are the candidate's; ``base="sfc"`` the state
feedback alone.  The mode of the switching controller (fuzzy or SFC) is one state per row whatever the
candidate, so a change of model does not restart the recovery.

Choices where nothing is given (no paper describes this controller):

* The candidates are the plant scales every randomized recipe trains on, over the recipes' range: masses
  and lengths of links 1 and 2 × 0.7-1.1 in steps of 0.1 (5⁴ = 625 models; agents/hyperparams/randomized/),
  so that the robustness suite's held-out conditions (× 1.25, link 3, inertias) are held out for it as for
  the agents.  The scales are :mod:`envs.randomization`'s plant scales
  (:func:`envs.randomization.plant_factors`: a longer link is l, lc × f and its inertia about the CoM × f²,
  its mass unchanged; a heavier one m and the joint inertia × f).  ``scales`` and ``step`` take others.
  Lengths alone (81 models in steps of 0.05) were tried first: they cannot tell a lighter link from a
  shorter one, and the mass errors stayed where the nominal design leaves them.
* ``forget_s`` = 0.2 s, ``filter_s`` = 0.05 s, ``evidence`` = 0.2, ``min_samples`` = 10 (50 ms at 200 Hz)
  and ``switch_ratio`` = 0.8 were set on seeds 3000-3009 (the tuning seeds, apart from eval/seeds.json's
  1000-1099), never on the suite's seeds: with the gates open (``evidence`` 1, ``min_samples`` 1, no
  filter) the first noisy samples pick a wrong candidate that the episode then keeps, and the suite's
  measurement-noise conditions fall from 16/30 (dip-hybrid-predicted) to 0/30; with the defaults 15/30,
  while the mass and length conditions keep their gain (``python -m eval.tools.adaptive_fit --criteria
  "measurement noise" --episodes 10 [--kwargs '{"evidence": 1.0, "min_samples": 1, "filter_s": 0.0}']``).
* Candidates' controllers are built when a row first chooses them and shared by every instance of the
  process (:func:`member`); their gain tables are designed entry by entry as the gains are needed
  (``StateFeedback(lazy_table=True)``, the same gains bit for bit).  A batch runs one switching step for
  all its rows, each row with its own candidate's constants, gains and capture prediction
  (:class:`CandidateRows`), not one step per candidate: the robustness suite's batches mix conditions, so
  its rows hold many candidates at once.  Each row is its candidate's controller bit for bit.
"""
from __future__ import annotations

import functools
import itertools
import math

import numpy as np

from types import SimpleNamespace

from envs.models import virtual_link_body_constants, virtual_link_constants, virtual_links_rows
from envs.params import PendulumParams
from envs.randomization import plant_factors

from .base import Controller, fresh
from .pendulum import (_SFC, _UNSET, MODES, StateFeedback, SwitchingController, _check_limit, _check_params,
                       _columns, _wrap, capture_predictions, gain_table_index, gain_table_rows,
                       state_feedback_torques, virtual_states)

__all__ = ["AdaptiveError", "DEFAULT_SCALES", "SCALE_STEP", "passive_row_features", "passive_row_weights",
           "inertia_features", "mass_row_weights", "candidate_params", "scale_grid", "member",
           "CandidateRows", "candidate_rows",
           "AdaptiveController", "make_adaptive", "ADAPTIVE_KWARGS"]

ENV_ID = "DoublePendulumBalance-v0"
#: the plant scales every randomized recipe trains on, over its range (agents/hyperparams/randomized/*.yml)
DEFAULT_SCALES = {"mass1": (0.7, 1.1), "length1": (0.7, 1.1), "mass2": (0.7, 1.1), "length2": (0.7, 1.1)}
SCALE_STEP = 0.1
MAX_CANDIDATES = 4096
_SCALE_KEYS = tuple(f"{k}{i}" for i in (1, 2, 3) for k in ("mass", "length", "inertia"))
_PAIRS = tuple(itertools.product(range(3), range(3)))   # (j, k) of the 9 direction × acceleration products


class AdaptiveError(ValueError):
    """A bad argument of the adaptive controller (names the argument and what it must be)."""


# ---------------------------------------------------------------- the passive row
def _angles(q, qd, qdd):
    """Absolute angles, rates and accelerations of links 1-3 from the joint ones, each (3, n)."""
    q, qd, qdd = (np.asarray(v, dtype=np.float64) for v in (q, qd, qdd))
    return np.cumsum(q, axis=0), np.cumsum(qd, axis=0), np.cumsum(qdd, axis=0)


def passive_row_features(q, qd, qdd, g: float) -> np.ndarray:
    """The 16 features of joint 1's equation of motion at (q, q̇, q̈), (16, n).

    Parameters
    ----------
    q, qd, qdd : array_like, (3, n)
        θ1, θ2, θ3 (θ1 from the horizontal, θ2, θ3 relative), their rates and accelerations (rad, rad/s,
        rad/s²).
    g : float
        m/s².

    Returns
    -------
    F : ndarray, (16, n)
        α_k cos(φ_j − φ_k) + ω_k² sin(φ_j − φ_k) for the 9 pairs (j, k) of :data:`_PAIRS` (u_j × the
        acceleration direction of link k), α_1..α_3, g cos φ_1..3, θ̇1; φ, ω, α absolute.
    """
    phi, om, al = _angles(q, qd, qdd)
    rows = [al[k] * np.cos(phi[j] - phi[k]) + om[k] ** 2 * np.sin(phi[j] - phi[k]) for j, k in _PAIRS]
    return np.stack(rows + [al[0], al[1], al[2], g * np.cos(phi[0]), g * np.cos(phi[1]), g * np.cos(phi[2]),
                            np.asarray(qd, dtype=np.float64)[0]])


def _lever_arms(p: PendulumParams) -> list[tuple[float, float, float]]:
    """Link i's centre of mass as Σ_j L_j u_j (u_j the direction of link j): the L of links 1-3."""
    (L1, L2, L3) = p.links()
    return [(L1.com, 0.0, 0.0), (L1.length, L2.com, 0.0), (L1.length, L2.length, L3.com)]


def passive_row_weights(params) -> np.ndarray:
    """The weights of :func:`passive_row_features` for each model: r = W @ F, (M, 16).

    ``params`` is one :class:`envs.params.PendulumParams` or a sequence of them.  r is joint 1's
    generalized force residual (N·m): zero for the model that moves so, off the stop.
    """
    plist = [params] if isinstance(params, PendulumParams) else list(params)
    W = np.zeros((len(plist), 16))
    for m_i, p in enumerate(plist):
        _check_params(p)
        links, arms = p.links(), _lever_arms(p)
        for (j, k), col in zip(_PAIRS, range(9)):
            W[m_i, col] = sum(L.mass * a[j] * a[k] for L, a in zip(links, arms))
        W[m_i, 9:12] = [L.inertia_com for L in links]
        W[m_i, 12:15] = [sum(L.mass * a[j] for L, a in zip(links, arms)) for j in range(3)]
        W[m_i, 15] = p.friction[0]
    return W


def inertia_features(q) -> np.ndarray:
    """cos(φ_j − φ_k) for the 9 pairs and 1, (10, n): joint 1's row of the mass matrix is linear in them
    (:func:`mass_row_weights`)."""
    phi = np.cumsum(np.asarray(q, dtype=np.float64), axis=0)
    return np.stack([np.cos(phi[j] - phi[k]) for j, k in _PAIRS] + [np.ones_like(phi[0])])


def mass_row_weights(params) -> np.ndarray:
    """The weights of :func:`inertia_features` for M11, M12, M13 (kg·m², joint 1's row of the mass matrix:
    ∂r/∂q̈_k), (3, M, 10).

    The passive row's coefficient of link k's absolute acceleration α_k is Σ_j W_jk cos(φ_j − φ_k) + I_ck,
    and α_k = q̈_1 + ... + q̈_k, so M1k is the sum of those coefficients over the links k..3.
    """
    W = passive_row_weights(params)
    per_link = np.zeros((3, W.shape[0], 10))
    for col, (j, k) in enumerate(_PAIRS):
        per_link[k, :, col] = W[:, col]
    for k in range(3):
        per_link[k, :, 9] = W[:, 9 + k]
    return np.stack([per_link[k:].sum(axis=0) for k in range(3)])


# ------------------------------------------------------------------- candidates
def scale_grid(scales=None, step: float = SCALE_STEP) -> list[dict]:
    """The candidates' plant scales: every combination of ``scales`` ({key: (lo, hi)}) in steps of ``step``.

    Keys are :mod:`envs.randomization`'s plant scales (mass<i>, length<i>, inertia<i>).  The grid runs
    from lo to hi (hi included when the steps reach it to within 1e-9).
    """
    scales = dict(DEFAULT_SCALES if scales is None else scales)
    if not scales:
        raise AdaptiveError("scales: at least one plant scale, e.g. {'length1': (0.7, 1.1)}")
    if not (isinstance(step, (int, float)) and math.isfinite(step) and step > 0):
        raise AdaptiveError(f"step must be a finite number > 0, got {step!r}")
    axes = []
    for key, rng in scales.items():
        if key not in _SCALE_KEYS:
            raise AdaptiveError(f"scales: unknown plant scale {key!r}; valid: {list(_SCALE_KEYS)}")
        try:
            lo, hi = (float(v) for v in rng)
        except (TypeError, ValueError):
            raise AdaptiveError(f"scales[{key!r}] must be (lo, hi), got {rng!r}") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= hi):
            raise AdaptiveError(f"scales[{key!r}] must satisfy 0 < lo <= hi, got {rng!r}")
        n = int(math.floor((hi - lo) / step + 1e-9)) + 1
        axes.append([round(lo + i * step, 10) for i in range(n)])
    count = math.prod(len(a) for a in axes)
    if count > MAX_CANDIDATES:
        raise AdaptiveError(f"scales and step give {count} candidates; at most {MAX_CANDIDATES}")
    return [dict(zip(scales, c)) for c in itertools.product(*axes)]


def candidate_params(nominal: PendulumParams, scales: dict) -> PendulumParams:
    """The nominal model with the plant scales ``scales`` applied as the env applies them."""
    factors = plant_factors(nominal, scales, ENV_ID)
    return nominal.replace(**{k: getattr(nominal, k) * f for k, f in factors.items()})


@functools.lru_cache(maxsize=1024)
def member(params: PendulumParams, torque_limit: float, base: str):
    """The controller of one candidate (shared by every adaptive controller of the process)."""
    if base == "hybrid":
        return SwitchingController(params, torque_limit, entry="predicted", sfc={"lazy_table": True})
    return StateFeedback(params, torque_limit, lazy_table=True)


class CandidateRows:
    """The candidates' controllers as arrays over the candidates, for one switching step with a model per
    row (:meth:`SwitchingController.switch_rows`): a batch whose rows chose different candidates runs
    once per step, not once per candidate.

    Each row's numbers are its candidate's :func:`member` bit for bit: the constants are the member's
    floats, the gain-table entries and the 2 s capture prediction are copied from the member the first time
    a row needs them (the member designs them), and what follows is the same element-wise arithmetic
    (tests/test_adaptive.py).  The switch, its thresholds and the fuzzy reference are the same for every
    candidate and are the first candidate's.
    """

    def __init__(self, params: tuple, torque_limit: float, base: str):
        self.params, self.torque_limit, self.base = tuple(params), float(torque_limit), base
        if len({p.g for p in self.params}) != 1:
            raise AdaptiveError("the candidates must share g")
        M = len(self.params)
        self.C = np.array([virtual_link_constants(p) for p in self.params]).T            # (3, M)
        self.body = np.array([virtual_link_body_constants(p) for p in self.params]).T    # (5, M)
        L1 = [p.links()[0] for p in self.params]
        self.L1 = {k: np.array([getattr(L, k) for L in L1]) for k in ("mass", "com", "inertia_com", "length")}
        self.friction = np.array([tuple(p.friction) for p in self.params]).T              # (2, M)
        self.g = self.params[0].g
        first = self.member(0)
        self.switch = first if base == "hybrid" else None
        sfc = first.sfc if base == "hybrid" else first
        self.grid = sfc.grid
        self.table = np.full((M, len(self.grid), 4), np.nan)
        self.slopes = np.full((M, len(self.grid) - 1, 4), np.nan)
        self.filled = np.zeros((M, len(self.grid)), dtype=bool)
        if base == "hybrid":
            self.predict_lim = first._predict_lim
            self.predict = np.full((M,) + first._predict_rows.shape, np.nan)
            self.predicted = np.zeros(M, dtype=bool)

    def member(self, m: int):
        return member(self.params[m], self.torque_limit, self.base)

    def states(self, m, o) -> np.ndarray:
        """x (n, 4) of rows with the candidates ``m`` (n,)."""
        return virtual_states(self.C[0][m], self.C[1][m], self.C[2][m], o)

    def gains(self, m, theta3) -> np.ndarray:
        """Each row's candidate's gain at its θ3, (n, 4) (:meth:`StateFeedback.gains`)."""
        a = np.abs(_wrap(theta3))
        j, k, exact = gain_table_index(self.grid, a)
        mm, jj = np.concatenate([m, m, m]), np.concatenate([j, j + 1, k])
        missing = ~self.filled[mm, jj]
        if missing.any():
            for c in np.unique(mm[missing]):
                sfc = self.member(c).sfc if self.base == "hybrid" else self.member(c)
                sfc._fill(jj[mm == c])
                self.table[c], self.slopes[c], self.filled[c] = sfc.table, sfc._slopes, sfc._filled
        return gain_table_rows(self.grid, a, j, k, exact, self.table[m, j], self.table[m, k], self.slopes[m, j])

    def sfc_torques(self, m, o, x) -> np.ndarray:
        return state_feedback_torques(self.gains(m, o[2]), x)

    def captures(self, m, x) -> np.ndarray:
        """Each row's candidate's 2 s capture prediction (:meth:`SwitchingController.predicted_captures`)."""
        missing = ~self.predicted[m]
        if missing.any():
            for c in np.unique(m[missing]):
                self.predict[c], self.predicted[c] = self.member(c)._predict_rows, True
        return capture_predictions(self.predict[m], self.predict_lim, x)

    def compensate(self, m, o, x, theta2d) -> np.ndarray:
        """Each row's candidate's compensator torque towards θ2d (:class:`NonlinearCompensator`)."""
        v = virtual_links_rows(self.C[:, m], self.body[:, m], o[2], o[5])
        model = SimpleNamespace(g=self.g, friction=(self.friction[0][m], self.friction[1][m]))
        L1 = SimpleNamespace(**{k: a[m] for k, a in self.L1.items()})
        return self.switch.nfc.torque_of(model, L1, o, v, x, theta2d)

    def step(self, model, o, old):
        """The new mode codes, τ2 and θ2d of a batch whose row i runs candidate ``model[i]``."""
        if self.base == "sfc":
            return np.full(len(model), _SFC, dtype=np.int8), self.sfc_torques(model, o, self.states(model, o)), \
                np.full(len(model), math.nan)
        return self.switch.switch_rows(
            o, old, lambda o: self.states(model, o), lambda rows, x: self.captures(model[rows], x),
            lambda rows, o, x: self.sfc_torques(model[rows], o, x),
            lambda rows, o, x, td: self.compensate(model[rows], o, x, td))


@functools.lru_cache(maxsize=16)
def candidate_rows(params: tuple, torque_limit: float, base: str) -> CandidateRows:
    """The :class:`CandidateRows` of a bank (shared by every adaptive controller of the process)."""
    return CandidateRows(params, torque_limit, base)


# -------------------------------------------------------------------- controller
class AdaptiveController(Controller):
    """Multiple-model adaptive control: the candidate that predicts the ankle best, its controller applied.

    Parameters
    ----------
    params : PendulumParams
        The nominal model (the candidates are scaled from it).
    torque_limit : float
        N·m.
    dt : float
        s, the control period (the env's ``dt``).
    scales : dict, optional
        {plant scale: (lo, hi)} of the candidates; default :data:`DEFAULT_SCALES`.
    step : float, default 0.05
        Grid step of the scales.
    forget_s : float, default 0.2
        s, time constant of the fit's exponential forgetting.
    filter_s : float, default 0
        s, time constant of the first-order low-pass filter on the features (0: none).
    switch_ratio : float in (0, 1], default 0.8
        Move to the best candidate when its J is below this times the current one's.
    evidence : float in (0, 1], default 0.2
        ... and below this times the median candidate's J.
    min_samples : int, default 10
        ... and at least this many samples were fitted.
    stop_margin_deg : float, default 9.0
        Samples with |θ1 − 90°| at or beyond this (near the ±10° stop) are not fitted.
    base : {"hybrid", "sfc"}
        Each candidate's controller (module docstring).

    After each step ``model`` is the chosen candidate's index into ``candidates`` (per row in batch form),
    ``mode`` the switching controller's mode, ``model_switches`` the number of changes of model, ``fitted`` the
    number of samples fitted so far (a step adds one when link 1 is off the stop at both ends).
    """

    name = "dip-hybrid-adaptive"

    def __init__(self, params, torque_limit, dt, scales=None, step=SCALE_STEP, forget_s=0.2, filter_s=0.05,
                 switch_ratio=0.8, evidence=0.2, min_samples=10, stop_margin_deg=9.0, base="hybrid"):
        super().__init__(obs_dim=6, act_dim=1)
        _check_params(params)
        self.torque_limit = _check_limit(torque_limit)
        for name, v in (("dt", dt), ("forget_s", forget_s), ("stop_margin_deg", stop_margin_deg)):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise AdaptiveError(f"{name} must be a finite number > 0, got {v!r}")
        if not (isinstance(filter_s, (int, float)) and math.isfinite(filter_s) and filter_s >= 0):
            raise AdaptiveError(f"filter_s must be a finite number >= 0, got {filter_s!r}")
        if not (isinstance(switch_ratio, (int, float)) and 0 < switch_ratio <= 1):
            raise AdaptiveError(f"switch_ratio must be in (0, 1], got {switch_ratio!r}")
        if base not in ("hybrid", "sfc"):
            raise AdaptiveError(f"base must be 'hybrid' or 'sfc', got {base!r}")
        self.params, self.dt, self.base = params, float(dt), base
        self.forget = math.exp(-float(dt) / float(forget_s))
        self.smooth = math.exp(-float(dt) / float(filter_s)) if filter_s > 0 else 0.0
        if not (isinstance(evidence, (int, float)) and 0 < evidence <= 1):
            raise AdaptiveError(f"evidence must be in (0, 1], got {evidence!r}")
        if not (isinstance(min_samples, int) and min_samples >= 1):
            raise AdaptiveError(f"min_samples must be an int >= 1, got {min_samples!r}")
        self.evidence, self.min_samples = float(evidence), int(min_samples)
        self.switch_ratio, self.stop_margin = float(switch_ratio), math.radians(stop_margin_deg)
        self.candidates = scale_grid(scales, step)
        self.candidate_params = [candidate_params(params, c) for c in self.candidates]
        self.W = passive_row_weights(self.candidate_params)
        self.V = mass_row_weights(self.candidate_params)      # (3, M, 10): M11, M12, M13
        # start on the candidate nearest the nominal model (every scale 1)
        dist = [sum((v - 1.0) ** 2 for v in c.values()) for c in self.candidates]
        self.start_model = int(np.argmin(dist))
        self._rows = candidate_rows(tuple(self.candidate_params), self.torque_limit, base)
        self.reset()

    # -- state -------------------------------------------------------------------
    def reset(self) -> None:
        self.reset_rows(np.ones(1, dtype=bool), 1)

    def reset_rows(self, rows, n) -> None:
        """Per row: the previous observation, the fits J, the chosen model, the mode, the counters."""
        M = len(self.candidates)
        self._prev = fresh(getattr(self, "_prev", None), rows, n, value=math.nan, shape=(6,))
        self.J = fresh(getattr(self, "J", None), rows, n, shape=(M,))
        self._count = fresh(getattr(self, "_count", None), rows, n, value=0, dtype=np.int64)
        self._Fbar = fresh(getattr(self, "_Fbar", None), rows, n, shape=(16,))
        self._Gbar = fresh(getattr(self, "_Gbar", None), rows, n, shape=(10,))
        self._model = fresh(getattr(self, "_model", None), rows, n, value=self.start_model, dtype=np.int64)
        self._mode_rows = fresh(getattr(self, "_mode_rows", None), rows, n, value=_UNSET, dtype=np.int8)
        self._switches = fresh(getattr(self, "_switches", None), rows, n, value=0, dtype=np.int64)
        self._model_switches = fresh(getattr(self, "_model_switches", None), rows, n, value=0, dtype=np.int64)
        self._theta2d = fresh(getattr(self, "_theta2d", None), rows, n, value=math.nan)
        self._tau = fresh(getattr(self, "_tau", None), rows, n)
        self.model, self.mode = self._model.copy(), None
        self.switches, self.model_switches = self._switches.copy(), self._model_switches.copy()
        self.theta2d, self.last_tau, self.fitted = self._theta2d.copy(), self._tau.copy(), self._count.copy()

    # -- identification ------------------------------------------------------------
    def samples(self, prev, obs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The features of the passive row and of M11 between two observations, (n, 16) and (n, 10), and the
        rows where the sample counts (both ends off the stop), (n,) bool."""
        q0, qd0, q1, qd1 = prev[:, :3].T, prev[:, 3:].T, obs[:, :3].T, obs[:, 3:].T
        q, qd, qdd = 0.5 * (q0 + q1), 0.5 * (qd0 + qd1), (qd1 - qd0) / self.dt
        F = passive_row_features(q, qd, qdd, self.params.g)
        G = inertia_features(q)
        ok = np.isfinite(prev[:, 0]) & (np.abs(prev[:, 0] - math.pi / 2) < self.stop_margin) & (
            np.abs(obs[:, 0] - math.pi / 2) < self.stop_margin)
        return F.T, G.T, ok

    def fit_errors(self, Fbar, Gbar) -> np.ndarray:
        """The candidates' residuals on (filtered) features, each over the norm of the candidate's joint-1 row
        of the mass matrix, (n, M), rad/s² (module docstring)."""
        m1 = Gbar @ self.V.transpose(0, 2, 1)          # (3, n, M)
        return (Fbar @ self.W.T) / np.sqrt((m1 ** 2).sum(axis=0))

    def _identify(self, obs) -> None:
        F, G, ok = self.samples(self._prev, obs)
        if ok.any():
            r = np.flatnonzero(ok)
            b = self.smooth
            self._Fbar[r] = b * self._Fbar[r] + (1 - b) * F[r]
            self._Gbar[r] = b * self._Gbar[r] + (1 - b) * G[r]
            e = self.fit_errors(self._Fbar[r], self._Gbar[r])
            self.J[r] = self.forget * self.J[r] + e ** 2
            self._count[r] += 1
            jr, cur = self.J[r], self._model[r]
            i = np.arange(len(r))
            best = np.argmin(jr, axis=1)
            typical = self._median(jr)
            jb, jc = jr[i, best], jr[i, cur]
            evident = (jb < self.evidence * typical) & (self._count[r] >= self.min_samples)
            new = np.where(evident & (jb < self.switch_ratio * jc), best, cur)
            # a candidate other than the nominal one is kept only while its fit stands out
            fade = (new == cur) & (cur != self.start_model) & ~(jc < self.evidence * typical)
            new = np.where(fade, self.start_model, new)
            self._model_switches[r] += (new != cur)
            self._model[r] = new
        self._prev = obs.copy()

    @staticmethod
    def _median(J) -> np.ndarray:
        """``np.median(J, axis=1)`` (the same values) by one partial sort of the middle entries."""
        M = J.shape[1]
        k = M // 2
        if M % 2:
            return np.partition(J, k, axis=1)[:, k]
        part = np.partition(J, (k - 1, k), axis=1)
        return (part[:, k - 1] + part[:, k]) / 2

    # -- control -------------------------------------------------------------------
    def act_rows(self, obs):
        self._identify(obs)
        o = _columns(obs)
        old = self._mode_rows
        new, tau, theta2d = self._rows.step(self._model, o, old)
        self._switches = self._switches + ((old != _UNSET) & (new != old))
        self._mode_rows, self._theta2d, self._tau = new, theta2d, tau
        self.mode = np.asarray(MODES)[new]
        # _model, _model_switches and _count change in place at the next step: what is read after this one is a copy
        self.model, self.model_switches, self.fitted = self._model.copy(), self._model_switches.copy(), self._count.copy()
        self.switches, self.theta2d, self.last_tau = self._switches, theta2d, tau
        return (tau / self.torque_limit)[:, None]

    def act(self, obs):
        """The scalar form: the batch form on one row (the same numbers), the attributes as scalars."""
        a = self.act_rows(np.asarray(obs, dtype=np.float64)[None, :])
        self.mode, self.model = str(self.mode[0]), int(self.model[0])
        self.theta2d, self.last_tau = float(self.theta2d[0]), float(self.last_tau[0])
        self.switches, self.model_switches = int(self._switches[0]), int(self._model_switches[0])
        self.fitted = int(self._count[0])
        return a[0]

    def chosen_scales(self) -> list[dict]:
        """The plant scales of each row's chosen candidate."""
        return [self.candidates[int(m)] for m in np.atleast_1d(self.model)]


# ------------------------------------------------------------------- factories
ADAPTIVE_KWARGS = ("scales", "step", "forget_s", "filter_s", "switch_ratio", "evidence", "min_samples", "stop_margin_deg", "base")


def make_adaptive(env, **kw) -> AdaptiveController:
    """``dip-hybrid-adaptive`` for an env: keyword arguments scales, step, forget_s, switch_ratio,
    stop_margin_deg, base (refused by name otherwise)."""
    unknown = sorted(set(kw) - set(ADAPTIVE_KWARGS))
    if unknown:
        raise TypeError(f"dip-hybrid-adaptive: unknown keyword argument(s) {unknown}; valid: {sorted(ADAPTIVE_KWARGS)}")
    u = getattr(env, "unwrapped", env)
    return AdaptiveController(u.nominal_params, u.torque_limit[0], u.dt, **kw)
