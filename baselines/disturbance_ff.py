"""NOT the papers' (they have no model of the disturbance): the pendulum's disturbance link as a linear model, and a
θ3 feedforward that follows the disturbance's frequency online.

The linear model (the one place of it; :mod:`eval.tools.disturbance_margins` imports it from here and documents
the equations): at upright, q0 = (π/2, 0, 0), on a plant ``PendulumParams`` with the joints' viscous friction F,
a phasor θ(t) = Re(Θ e^{iωt}) needs the joint torques Z(ω) Θ, Z(ω) = C − ω² M + iω F (:func:`impedance`); with
joint 1 passive and θ3's phasor d prescribed, joint 2 needs T2 = a Θ1 + b d (:func:`coefficients`).  The nominal
state feedback τ2 = −k(0) x (x = (Δθ1, θ̇1, θv, θ̇v), θv = θ2 + κ θ3, :func:`nominal_gain`, :func:`kappa`) plus
``c0 θ3 + c1 θ̇3`` has the perfect-rejection orbit (Θ1 = 0) as its steady orbit at the frequency ω when
c0 + iω c1 = b + kv (Θ2/d + κ), kv = k_θv + iω k_θ̇v (:func:`rejection_feedforward`).  The design holds at one
frequency only: the suite's disturbance runs from 0.1 to 4 Hz, and c(f) changes sign over it.

:class:`AdaptiveFeedforward` wraps a pendulum baseline and adds ``(c0(f̂) θ3 + c1(f̂) θ̇3) / τmax`` to its action,
f̂ = ω̂/2π estimated per row from the observed θ3, θ̇3 over a sliding window (:func:`estimate_frequency`), and
c(f) interpolated in a table of :func:`rejection_feedforward` (:class:`FeedforwardTable`).

The estimator.  θ3 is servo-driven, a sinusoid A sin(ωt + φ) to within the servo's lag and the reaction of
the links below; the observation has white noise (the suite: up to 0.01 rad on angles and 0.1 rad/s on rates).
Over the window's N samples (spacing dt) two linear least-squares fits of the same ODE θ̈3 = −ω² θ3, in integral
form so that no noise is differentiated:

* the rate channel, θ̇3_k = a − g1 S_k, S the cumulative trapezoid integral of θ3: for a sampled sinusoid exact with
  g1 = ω² tan(ωdt/2)/(ωdt/2) (the trapezoid rule's factor on e^{iωt}), inverted by Newton's method;
* the angle channel, θ3_k = a + b t_k − g2 SS_k, SS the trapezoid integral of S: exact with g2 = ω² (tan(ωdt/2)/
  (ωdt/2))², inverted in closed form, ω = (2/dt) atan(√g2 dt/2).

Both are exact for any window length and phase (no partial-period bias, unlike the energy ratio Σθ̇²/Σθ², which
is also biased by the noise's variance; the finite-difference fit θ̈ ≈ Δθ̇/dt amplifies the rate noise by 1/dt).
The angle channel is the better one at low frequencies (θ3's curvature over the window is seen through a 0.4 rad
signal with 0.004-0.01 rad noise, while the rate changes little), the rate channel at high ones (the double
integral's noise, an integrated random walk, then rivals its signal A/ω²).  They are combined by the inverse of
each fit's variance of ω² (from its residuals), ω̂² = Σ q_i / v_i / Σ 1 / v_i, which picks the better channel at
each frequency without a hand-made crossover.  Measured (tests/test_disturbance_ff.py) on the env at 24°, 50 Hz,
2 s window, the largest |ω̂/ω − 1| after the window: below 1e-3 without noise at 0.1-2 Hz, and with the
training ranges' noise (0.004 rad, 0.04 rad/s) about 10 % at 0.1 Hz (where c(f) is tiny: a 50 % error costs
|Θ1/θ3| 0.009), 1-2 % at 0.25-4 Hz.

No feedforward (c = 0, bit for bit the baseline's action) before the window is full or while the window's largest
|θ3| is below ``min_amplitude_deg`` (then θ3 is ~0 and its frequency undefined: the suite's amp-0); f̂ is clipped to
the table's [``min_hz``, ``max_hz``].
"""
from __future__ import annotations

import functools
import math

import numpy as np

from envs.models import PlanarChain, pendulum_chain, virtual_angle, virtual_link_constants
from envs.params import PendulumParams

from .base import Controller, fresh

__all__ = ["DisturbanceModelError", "UPRIGHT", "impedance", "coefficients", "nominal_gain", "kappa",
           "rejection_feedforward", "FeedforwardTable", "feedforward_table", "TABLE_STEP_HZ", "ADAPTIVE_DEFAULTS",
           "check_adaptive_options", "estimate_frequency", "AdaptiveFeedforward"]

#: the linearization point, rad: joint 1 upright (θ1 = 90° from the horizontal), links 2 and 3 straight
UPRIGHT = (math.pi / 2, 0.0, 0.0)
#: the grid spacing of :class:`FeedforwardTable` (Hz): linear interpolation within 1.6e-4 N·m/rad of c0 and
#: 3.6e-5 N·m·s/rad of c1 of :func:`rejection_feedforward` at 0.05-5 Hz, which leaves |Θ1/θ3| ≤ 1.1e-4 of the
#: perfect rejection (tests/test_disturbance_ff.py)
TABLE_STEP_HZ = 0.025
#: the options of the adaptive feedforward (``BaselinePrior(feedforward={"adaptive": {...}})``) and their defaults
ADAPTIVE_DEFAULTS = {"window_s": 2.0, "min_amplitude_deg": 3.0, "min_hz": 0.05, "max_hz": 4.5}
_MIN_WINDOW_STEPS = 8


class DisturbanceModelError(ValueError):
    """A bad argument of the disturbance model or of the adaptive feedforward (named in the message)."""


def _check_frequency(frequency_hz) -> None:
    if not (isinstance(frequency_hz, (int, float, np.integer, np.floating)) and math.isfinite(frequency_hz)
            and frequency_hz > 0):
        raise DisturbanceModelError(f"frequency must be a finite number > 0 Hz, got {frequency_hz}")


def impedance(chain: PlanarChain, omega: float, q0=UPRIGHT) -> np.ndarray:
    """Z(ω) = C − ω² M + iω F at ``q0`` (3×3 complex, N·m/rad): the torques of the phasor θ = Re(Θ e^{iωt}) are
    Re(Z Θ e^{iωt}).  ∂N/∂q̇ (B) is left out: it is zero at rest (checked)."""
    M, B, C = chain.linearize(q0)
    if np.abs(B).max() > 1e-12:
        raise DisturbanceModelError(f"∂N/∂q̇ is not zero at q0 = {tuple(q0)} (not a state at rest?)")
    return C - omega**2 * M + 1j * omega * np.diag(chain.friction)


def coefficients(Z: np.ndarray) -> tuple[complex, complex, complex]:
    """(a, b, Θ2 per unit d at Θ1 = 0): T2 = a Θ1 + b d, Θ2 = −(Z11 Θ1 + Z13 d) / Z12 (joint 1 passive)."""
    if abs(Z[0, 1]) < 1e-12:
        raise DisturbanceModelError("Z12 = 0: joint 1's row does not fix θ2")
    a = Z[1, 0] - Z[1, 1] * Z[0, 0] / Z[0, 1]
    b = Z[1, 2] - Z[1, 1] * Z[0, 2] / Z[0, 1]
    return complex(a), complex(b), complex(-Z[0, 2] / Z[0, 1])


@functools.lru_cache(maxsize=None)
def _nominal_gain() -> tuple:
    from .pendulum import StateFeedback
    p = PendulumParams()
    # the nominal dip-sfc (make_sfc's controller on the nominal env); its lazy table designs only the entry it
    # needs, bit for bit the full table's (StateFeedback's docstring)
    return tuple(float(k) for k in StateFeedback(p, p.torque_limit[0], lazy_table=True).gain(0.0))


def nominal_gain() -> np.ndarray:
    """k(0), shape (4,): the gain of the nominal ``dip-sfc`` (:class:`baselines.pendulum.StateFeedback` on
    ``PendulumParams()``) at θ3 = 0, the residual agents' prior (equal to ``eval.tools.disturbance_margins.sfc_gain``,
    tests/test_disturbance_ff.py)."""
    return np.array(_nominal_gain())


def kappa(p: PendulumParams) -> float:
    """κ = dθ2n/dθ3 at θ3 = 0 (θ̇2n per unit θ̇3, Nam & Yi eq. 9)."""
    return virtual_angle(*virtual_link_constants(p), 0.0, 1.0)[1]


def rejection_feedforward(frequency_hz: float = 1.0, params: PendulumParams | None = None):
    """(c0 N·m/rad, c1 N·m·s/rad) with which the perfect-rejection orbit at ``frequency_hz`` is the steady orbit of
    the loop τ2 = −k(0) x + c0 θ3 + c1 θ̇3 on ``params`` (default nominal; k is always the nominal prior's)."""
    p = params or PendulumParams()
    _check_frequency(frequency_hz)
    w, K = 2 * math.pi * frequency_hz, nominal_gain()
    _, b, th2 = coefficients(impedance(pendulum_chain(p), w))
    u = b + (K[2] + 1j * w * K[3]) * (th2 + kappa(p))
    return float(u.real), float(u.imag / w)


class FeedforwardTable:
    """c(f) = :func:`rejection_feedforward` (f, params) on the grid ``min_hz``, ``min_hz`` + step, ... up to
    ``max_hz`` (its last point), linearly interpolated; f outside the grid takes the end values."""

    def __init__(self, params: PendulumParams | None = None, min_hz: float = ADAPTIVE_DEFAULTS["min_hz"],
                 max_hz: float = ADAPTIVE_DEFAULTS["max_hz"], step_hz: float = TABLE_STEP_HZ):
        _check_frequency(min_hz)
        _check_frequency(step_hz)
        if not (isinstance(max_hz, (int, float)) and math.isfinite(max_hz) and max_hz > min_hz):
            raise DisturbanceModelError(f"max_hz must be a finite number > min_hz = {min_hz} Hz, got {max_hz}")
        n = int(math.ceil((max_hz - min_hz) / step_hz - 1e-9)) + 1
        self.frequencies = np.linspace(min_hz, max_hz, max(n, 2))
        c = np.array([rejection_feedforward(float(f), params) for f in self.frequencies])
        self.c0, self.c1 = c[:, 0].copy(), c[:, 1].copy()
        for a in (self.frequencies, self.c0, self.c1):
            a.setflags(write=False)

    def __call__(self, frequency_hz):
        """(c0, c1) at the frequencies (array or number, Hz), each of their shape."""
        f = np.asarray(frequency_hz, dtype=np.float64)
        return np.interp(f, self.frequencies, self.c0), np.interp(f, self.frequencies, self.c1)


@functools.lru_cache(maxsize=16)
def feedforward_table(params: PendulumParams | None = None, min_hz: float = ADAPTIVE_DEFAULTS["min_hz"],
                      max_hz: float = ADAPTIVE_DEFAULTS["max_hz"]) -> FeedforwardTable:
    """The :class:`FeedforwardTable` of these arguments, built once per process (about 0.5 s)."""
    return FeedforwardTable(params, min_hz, max_hz)


def _number(name, v, lo=None, lo_open=True, hi=None):
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not math.isfinite(float(v)):
        raise DisturbanceModelError(f"adaptive feedforward {name} must be a finite number, got {v!r}")
    v = float(v)
    if lo is not None and (v <= lo if lo_open else v < lo):
        raise DisturbanceModelError(f"adaptive feedforward {name} must be {'>' if lo_open else '>='} {lo:g}, got {v!r}")
    if hi is not None and v > hi:
        raise DisturbanceModelError(f"adaptive feedforward {name} must be <= {hi:g}, got {v!r}")
    return v


def check_adaptive_options(options=None) -> dict:
    """The adaptive feedforward's options checked and completed with :data:`ADAPTIVE_DEFAULTS`: ``window_s`` (s,
    in (0, 20]: the sliding window of the frequency estimate), ``min_amplitude_deg`` (deg >= 0: no feedforward while
    the window's largest |θ3| is below it), ``min_hz`` and ``max_hz`` (Hz, 0 < min < max: the table's range, f̂
    clipped to it).  Unknown keys are refused by name (:class:`DisturbanceModelError`)."""
    if options is None:
        options = {}
    if not isinstance(options, dict):
        raise DisturbanceModelError(f"adaptive feedforward options must be a mapping of {sorted(ADAPTIVE_DEFAULTS)}, "
                                    f"got {options!r}")
    unknown = sorted(str(k) for k in set(options) - set(ADAPTIVE_DEFAULTS))
    if unknown:
        raise DisturbanceModelError(f"adaptive feedforward: unknown option(s) {unknown}; valid: "
                                    f"{sorted(ADAPTIVE_DEFAULTS)}")
    o = {**ADAPTIVE_DEFAULTS, **options}
    out = {"window_s": _number("window_s", o["window_s"], 0.0, hi=20.0),
           "min_amplitude_deg": _number("min_amplitude_deg", o["min_amplitude_deg"], 0.0, lo_open=False),
           "min_hz": _number("min_hz", o["min_hz"], 0.0),
           "max_hz": _number("max_hz", o["max_hz"], 0.0)}
    if out["max_hz"] <= out["min_hz"]:
        raise DisturbanceModelError(f"adaptive feedforward max_hz must be > min_hz ({out['min_hz']:g}), "
                                    f"got {out['max_hz']!r}")
    return out


def _cumtrapz(x: np.ndarray, dt: float) -> np.ndarray:
    """The cumulative trapezoid integral along the last axis, 0 at the first sample."""
    c = np.zeros_like(x)
    np.cumsum((x[:, 1:] + x[:, :-1]) * (dt / 2), axis=1, out=c[:, 1:])
    return c


def estimate_frequency(theta3, theta3_dot, dt: float, with_parts: bool = False):
    """ω̂ (rad/s, (n,)) of the windows ``theta3``, ``theta3_dot`` (n, N) sampled every ``dt`` s (module docstring:
    the rate and angle channels' fits of θ̈ = −ω² θ, combined by the inverse of their variances).  ``with_parts``:
    also (ω̂ of the rate channel, ω̂ of the angle channel)."""
    # contiguous rows and per-row reductions only (no matrix products, whose rounding depends on the batch): each
    # row's estimate is the same bit for bit at any batch size (rows_independent)
    th = np.ascontiguousarray(theta3, dtype=np.float64)
    v = np.ascontiguousarray(theta3_dot, dtype=np.float64)
    n, N = th.shape
    if N < _MIN_WINDOW_STEPS:
        raise DisturbanceModelError(f"the window needs at least {_MIN_WINDOW_STEPS} samples, got {N}")
    S = _cumtrapz(th, dt)
    SS = _cumtrapz(S, dt)
    with np.errstate(divide="ignore", invalid="ignore"):
        # rate channel: v = a − g1 S
        Sc = S - S.mean(axis=1, keepdims=True)
        vc = v - v.mean(axis=1, keepdims=True)
        sxx1 = (Sc * Sc).sum(axis=1)
        g1 = -(Sc * vc).sum(axis=1) / sxx1
        r1 = vc + g1[:, None] * Sc
        var1 = (r1 * r1).sum(axis=1) / (N - 2) / sxx1
        # angle channel: θ = a + b t − g2 SS (1 and t projected out)
        SSp, thp = _detrend(SS), _detrend(th)
        sxx2 = (SSp * SSp).sum(axis=1)
        g2 = -(SSp * thp).sum(axis=1) / sxx2
        r2 = thp + g2[:, None] * SSp
        var2 = (r2 * r2).sum(axis=1) / (N - 3) / sxx2
        # to ω: y tan y = g1 dt²/4 (y = ω dt/2, Newton from above: y tan y >= y², monotone convergence)
        r = np.maximum(g1, 0.0) * (dt * dt / 4)
        y = np.minimum(np.sqrt(r), 1.5)
        for _ in range(8):
            t = np.tan(y)
            y = y - (y * t - r) / (t + y * (1.0 + t * t))
        w1 = 2 * y / dt
        w2 = (2 / dt) * np.arctan(np.sqrt(np.maximum(g2, 0.0)) * (dt / 2))
        # the variances in ω²: dq/dg (q = ω²), 1 at ω → 0
        y1, y2 = w1 * (dt / 2), w2 * (dt / 2)
        t1, t2 = np.tan(y1), np.tan(y2)
        d1 = np.where(w1 > 0, 2 * w1 / ((2 / dt) * t1 + w1 * (1 + t1 * t1)), 1.0)
        d2 = np.where(w2 > 0, w2 / ((2 / dt) * t2 * (1 + t2 * t2)), 1.0)
        q1 = np.where(g1 > 0, w1 * w1, g1)           # a negative fit kept as it is (its weight decides)
        q2 = np.where(g2 > 0, w2 * w2, g2)
        v1 = np.nan_to_num(var1 * d1 * d1, nan=np.inf) + 1e-300
        v2 = np.nan_to_num(var2 * d2 * d2, nan=np.inf) + 1e-300
        q = (q1 / v1 + q2 / v2) / (1 / v1 + 1 / v2)
    w = np.sqrt(np.maximum(np.nan_to_num(q, nan=0.0), 0.0))
    return (w, w1, w2) if with_parts else w


def _detrend(x: np.ndarray) -> np.ndarray:
    """The rows of ``x`` (n, N) with their least-squares constant and linear trend removed (per-row sums)."""
    q0, q1 = _basis(x.shape[1]).T
    return x - (x * q0).sum(axis=1, keepdims=True) * q0 - (x * q1).sum(axis=1, keepdims=True) * q1


@functools.lru_cache(maxsize=64)
def _basis(N: int) -> np.ndarray:
    """An orthonormal basis (N, 2) of the constant and the linear sequence."""
    k = np.arange(N, dtype=np.float64)
    Q, _ = np.linalg.qr(np.stack([np.ones(N), k - k.mean()], axis=1))
    Q.setflags(write=False)
    return Q


class AdaptiveFeedforward(Controller):
    """A pendulum baseline plus the θ3 feedforward at the estimated disturbance frequency (module docstring).

    ``predict`` gives, per row, the baseline's action (its own ``predict``: saturated to [−1, 1], float32) plus
    ``(c0 θ3 + c1 θ̇3) / torque_limit`` as float64, not saturated: the same numbers as
    ``agents.wrappers.BaselinePrior.combine``'s fixed ``feedforward=[c0, c1]`` adds to the baseline's action, with
    (c0, c1) the row's c(f̂) at this step (before the gate's saturation).  The window holds the last N =
    round(``window_s`` / dt) observations of (θ3, θ̇3) of each row, the current one included; a row started
    (``episode_start``) empties its window.  After each call, per row: ``omega_hat`` (rad/s, NaN while no
    feedforward), ``frequency_hz`` (f̂ clipped to the table, NaN likewise), ``ff_coefficients`` (n, 2) the (c0, c1)
    used (0 while none), ``ff_active``.  Any other attribute is the baseline's (``chosen_scales``, ``mode``...).

    Parameters
    ----------
    base : Controller
        A batched pendulum baseline (``obs_dim`` 6: θ3 and θ̇3 are entries 2 and 5).
    params : PendulumParams
        The model of the feedforward's design (the env's nominal one).
    dt : float
        s, the control period.
    torque_limit : float
        N·m, τmax of the feedforward's share of the action.
    window_s, min_amplitude_deg, min_hz, max_hz
        :func:`check_adaptive_options`.
    """

    kind = "baseline"
    batched = True
    rows_independent = True

    def __init__(self, base: Controller, params: PendulumParams, dt: float, torque_limit: float, **options):
        if not isinstance(base, Controller) or base.obs_dim != 6 or base.act_dim != 1:
            raise DisturbanceModelError(f"the adaptive feedforward wraps a pendulum baseline (6 observations, 1 "
                                        f"action), got {getattr(base, 'name', base)!r}")
        super().__init__(obs_dim=6, act_dim=1)
        o = check_adaptive_options(options)
        self.base, self.options = base, o
        self.name = f"{base.name}+adaptive-ff"
        self.dt = _number("dt", dt, 0.0)
        self.torque_limit = _number("torque_limit", torque_limit, 0.0)
        self.window = int(round(o["window_s"] / self.dt))
        if self.window < _MIN_WINDOW_STEPS:
            raise DisturbanceModelError(f"adaptive feedforward window_s = {o['window_s']:g} s is "
                                        f"{self.window} control steps of {self.dt:g} s; it needs at least "
                                        f"{_MIN_WINDOW_STEPS}")
        if o["max_hz"] > 0.25 / self.dt:
            raise DisturbanceModelError(f"adaptive feedforward max_hz must be <= a quarter of the control rate "
                                        f"({0.25 / self.dt:g} Hz), got {o['max_hz']:g}")
        self.min_amplitude = math.radians(o["min_amplitude_deg"])
        self.table = feedforward_table(params, o["min_hz"], o["max_hz"])

    def __getattr__(self, attr):
        if attr.startswith("_") or attr == "base":    # the baseline's public attributes only
            raise AttributeError(attr)
        return getattr(self.base, attr)

    # -- state -----------------------------------------------------------------------
    def reset_rows(self, rows, n) -> None:
        """Empty the windows of the rows where ``rows`` is true (allocate n rows if the state has another size)."""
        self._buf = fresh(getattr(self, "_buf", None), rows, n, shape=(self.window, 2))
        self._count = fresh(getattr(self, "_count", None), rows, n, value=0, dtype=np.int64)

    def reset(self) -> None:
        self.reset_rows(np.ones(1, dtype=bool), 1)

    # -- control ---------------------------------------------------------------------
    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        o = np.asarray(obs)
        single = o.ndim == 1
        if single:       # the scalar form: a batch of one row (the baseline's two forms are the same numbers)
            self._check_obs(np.asarray(o, np.float64), (self.obs_dim,))
            start = bool(np.any(episode_start)) if episode_start is not None else False
            start = np.array([start or self.rows != 1])
            o = o[None]
        else:
            if o.ndim != 2 or o.shape[0] < 1:
                raise ValueError(f"{self.name}: observation must have shape (6,) or (n, 6), got {o.shape}")
            start = self._start_rows(episode_start, o.shape[0])
        n = o.shape[0]
        if self.rows is not None and self.rows != n and not start.all():
            raise ValueError(f"{self.name}: the batch state has {self.rows} rows, got {n}; a batch of another size "
                             "must start every row (episode_start all true)")
        b, _ = self.base.predict(o, episode_start=start)      # checks the observation's shape and values
        if self.rows != n:
            self.reset_rows(np.ones(n, dtype=bool), n)
            self.rows = n
        elif start.any():
            self.reset_rows(start, n)
        x = np.asarray(o, dtype=np.float64)
        buf = self._buf
        buf[:, :-1] = buf[:, 1:]
        buf[:, -1, 0], buf[:, -1, 1] = x[:, 2], x[:, 5]
        self._count = self._count + 1
        c0, c1 = np.zeros(n), np.zeros(n)
        self.omega_hat, self.frequency_hz = np.full(n, np.nan), np.full(n, np.nan)
        full = self._count >= self.window
        if full.any():
            win = buf[full]
            active = np.abs(win[:, :, 0]).max(axis=1) >= self.min_amplitude
            rows = np.flatnonzero(full)[active]
            if rows.size:
                w = estimate_frequency(win[active, :, 0], win[active, :, 1], self.dt)
                f = np.clip(w / (2 * math.pi), self.table.frequencies[0], self.table.frequencies[-1])
                c0[rows], c1[rows] = self.table(f)
                self.omega_hat[rows], self.frequency_hz[rows] = w, f
        self.ff_coefficients = np.stack([c0, c1], axis=1)
        self.ff_active = ~np.isnan(self.omega_hat)
        # what BaselinePrior.combine adds for feedforward=[c0, c1] (the same expression, per row)
        a = np.asarray(b, dtype=np.float64).reshape(n, 1) + ((c0 * x[:, 2] + c1 * x[:, 5]) / self.torque_limit)[:, None]
        return (a[0] if single else a), state
