"""``python -m eval.tools.disturbance_margins``: what the pendulum's disturbance asks of its motor.

The disturbance of ``DoublePendulumBalance-v0`` (:mod:`envs.pendulum`) is link 3, driven by its servo (joint 3,
|τ3| ≤ ``servo_torque_limit`` = 1 N·m) to follow θ3(t) = A·sin(2πft + φ).  Joint 1 (the ankle) is passive, with
its stop at ±10° about the vertical; joint 2 has the motor, |τ2| ≤ ``torque_limit`` = 2 N·m.  The question: how
much of the motor's torque does a periodic orbit that rides out the disturbance need, per amplitude and
frequency of the robustness suites' grid (:data:`DEFAULT_AMPLITUDES`, :data:`DEFAULT_FREQUENCIES`)?

The linear steady state at upright, q0 = (π/2, 0, 0), on the nominal plant (``PendulumParams()``, the suites'
plant) with the joints' viscous friction F = diag(f1, f2, 0) (:func:`envs.models.pendulum_chain`).  From
:meth:`envs.models.PlanarChain.linearize`, M = A, ∂N/∂q̇ = B (zero at rest) and ∂(N + G)/∂q = C, a phasor
θ(t) = Re(Θ e^{iωt}) needs the joint torques T = Z(ω) Θ with

    (1)  Z(ω) = C − ω² M + iω F.

θ3's phasor is prescribed, Θ3 = d (the amplitude, rad; its phase φ only shifts time).  Joint 1 is passive, τ1 = 0:

    (2)  Z11 Θ1 + Z12 Θ2 + Z13 d = 0   ⇒   Θ2 = −(Z11 Θ1 + Z13 d) / Z12

(Z12 = C12 − ω² M12 + 0·i ≠ 0 at every ω: C12 < 0 < M12 at upright).  Joint 2's row then gives its torque

    (3)  T2 = a Θ1 + b d,   a = Z21 − Z22 Z11 / Z12,   b = Z23 − Z22 Z13 / Z12,

and joint 3's row the servo's, T3 = Z31 Θ1 + Z32 Θ2 + Z33 d.  Per (amplitude, frequency) the tool prints:

* ``perfect rejection``, the orbit with θ1 ≡ 90° (Θ1 = 0): the motor's torque amplitude |b|·d (eq. 3), θ2's
  amplitude |Z13 / Z12|·d (eq. 2), and the servo's |Z32 Θ2 + Z33 d|;
* ``least τ2``: the least motor torque amplitude of any sinusoidal orbit at the forcing frequency (the linear
  steady state) with θ1's amplitude at most r (``--theta1-bound-deg``, default 9.5°, the suite's "balanced"
  band): over |Θ1| ≤ r with any phase, min |a Θ1 + b d| =

    (4)  max(0, |b| d − |a| r);

  and the θ1 amplitude at which the motor needs nothing, |b| d / |a| (the passive joint 2's forced orbit);

* each torque as a fraction of its limit, and whether the servo can follow the prescribed θ3 (its torque ≤ 1 N·m);
* ``nonlinear``: the perfect-rejection orbit of the full model (:func:`envs.models.rnea`, friction included), θ1 ≡
  90° and θ3 = d·cos ωt exactly, θ2 a Fourier series (``harmonics`` of them) whose joint-1 torque is zero at
  ``samples`` points of a period (least squares; the residual is in the JSON): the peaks of τ2 and of the servo's τ3.
  It checks the linear numbers at the suite's amplitudes (24°, 48°), where the small-angle model is stretched.

At zero frequency b = 0 exactly (C21 = C22 and C23 = C13 at upright: with link 1 vertical, links 2-3's gravity
torque about joint 1 is the one about joint 2), so the static disturbance costs no torque at all; |b| grows with ω.
What it leaves out: the transient to reach the orbit and the feedback that keeps it (the orbit is unstable
without one), the control period, delays, and the servo's own tracking (a PD without feed-forward torque, so
that the real θ3 is not exactly the prescribed one).  These are the numbers of an orbit that exists, not of a
controller that finds it.

``closed loop`` (second table): the controller that does find one near upright, the nominal gain k = k(0) of
Nam & Yi's state feedback (``dip-sfc``, :class:`baselines.pendulum.StateFeedback`; the prior of the residual
agents, :meth:`agents.wrappers.PendulumStateFeedback.controller`), τ2 = −k x + c0 θ3 + c1 θ̇3 with x = (Δθ1, θ̇1,
θv, θ̇v), θv = θ2 + κ θ3 (κ = dθ2n/dθ3 at 0, :func:`envs.models.virtual_angle`).  Rows 1-2 of eq. (1) with T2 =
−(k1 Θ1 + kv (Θ2 + κ d)) + (c0 + iω c1) d, k1 = k_θ1 + iω k_θ̇1, kv = k_θv + iω k_θ̇v, give the steady orbit's
phasors (:func:`closed_loop_phasors`): |Θ1/θ3|, the amplitudes of Δθ1, θ2, θv and τ2, and the residual prior's
gate exp(−(xᵀPx/V0)²) (``--gate`` V0, the agents' 3; :meth:`~agents.wrappers.PendulumStateFeedback.gate_of_states`
on the orbit's observations) -- its minimum over a cycle and the fraction of the cycle below 0.5.  Without a
feedforward (c = 0) the loop reads the orbit's θv swing as an error; the feedforward of
:func:`rejection_feedforward` makes the perfect-rejection orbit (Θ1 = 0) an orbit of the loop at
``--ff-design-hz`` (default 1 Hz): c0 + iω c1 = b + kv (Θ2/d + κ) there; the adaptive column designs it at each
row's own frequency (the adaptive feedforward, converged).  ``--condition NAME`` runs the loop on the plant of a
robustness-suite pendulum plant condition (e.g. ``length3-x1.25``), the gain and both feedforwards still designed on
the nominal model, as the agents' priors are.  The loop's continuous poles (θ3 ≡ 0,
:func:`closed_loop_poles`) are the design's four at −7.5.  The model the feedforward needs (:func:`impedance`,
:func:`coefficients`, :func:`rejection_feedforward`, κ, the gain k(0) of the nominal ``dip-sfc``) lives in
:mod:`baselines.disturbance_ff`, the one place of it (its frequency-adaptive feedforward reads it); this tool
re-exports it.  ``--json PATH`` also writes the rows (atomically,
:func:`envs.files.write_json_atomic`).
"""
from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

from baselines.disturbance_ff import (UPRIGHT, DisturbanceModelError, coefficients, impedance, nominal_gain,
                                      rejection_feedforward)
from baselines.disturbance_ff import kappa as _kappa
from envs.files import write_json_atomic
from envs.models import pendulum_chain, rnea
from envs.params import PendulumParams
from envs.scoring import STOP_DEV_DEG

from ..run.suites import AMP_SCALES, FREQS, FRESH_PENDULUM, PEND_AMP

__all__ = ["DisturbanceMarginsError", "DEFAULT_AMPLITUDES", "DEFAULT_FREQUENCIES", "DEFAULT_THETA1_BOUND_DEG",
           "DEFAULT_GATE", "DEFAULT_FF_DESIGN_HZ", "UPRIGHT", "impedance", "coefficients", "margins",
           "nonlinear_rejection", "grid", "sfc_gain", "closed_loop_phasors", "rejection_feedforward",
           "closed_loop_poles", "closed_loop", "condition_plant", "closed_loop_grid", "main"]

#: the robustness suite's amplitude scales (× :data:`eval.run.suites.PEND_AMP` = 24°)
DEFAULT_AMPLITUDES = tuple(AMP_SCALES)
#: the robustness suite's frequencies (Hz) and the robustness-fresh suite's pendulum ones (3 Hz), sorted
DEFAULT_FREQUENCIES = tuple(sorted(set(FREQS) | {float(kw["disturbance"]["frequency_hz"]) for _, kw, _ in FRESH_PENDULUM
                                                  if "frequency_hz" in kw.get("disturbance", {})}))
#: the suites' "balanced" band for θ1 about upright, deg (|Δθ1| < 9.5°, :data:`envs.scoring.STOP_DEV_DEG`)
DEFAULT_THETA1_BOUND_DEG = float(STOP_DEV_DEG)
#: the residual agents' gate V0 (``gate`` of PendulumStateFeedback / BaselinePrior in agents/trained/manifest.json)
DEFAULT_GATE = 3.0
#: the frequency (Hz) at which the θ3 feedforward of :func:`rejection_feedforward` is designed
DEFAULT_FF_DESIGN_HZ = 1.0


class DisturbanceMarginsError(DisturbanceModelError):
    """A bad argument of the tool (named in the message).  The linear model's own functions (:func:`impedance`,
    :func:`coefficients`, :func:`rejection_feedforward`: :mod:`baselines.disturbance_ff`, re-exported here) raise
    its base class, :class:`baselines.disturbance_ff.DisturbanceModelError`."""


def _check(frequency_hz=None, amplitude_deg=None, theta1_bound_deg=None, params: PendulumParams | None = None):
    """Raise :class:`DisturbanceMarginsError` naming the first bad argument."""
    if frequency_hz is not None and not (math.isfinite(frequency_hz) and frequency_hz > 0):
        raise DisturbanceMarginsError(f"frequency must be a finite number > 0 Hz, got {frequency_hz}")
    if amplitude_deg is not None and not (math.isfinite(amplitude_deg) and amplitude_deg >= 0):
        raise DisturbanceMarginsError(f"amplitude must be a finite number >= 0, got {amplitude_deg}")
    if theta1_bound_deg is not None:
        stop = (params or PendulumParams()).ankle_limit_deg
        if not (math.isfinite(theta1_bound_deg) and 0 < theta1_bound_deg < stop):
            raise DisturbanceMarginsError(f"theta1 bound must be in (0, {stop:g}) deg (inside the ankle stop), "
                                          f"got {theta1_bound_deg}")


def margins(amplitude_deg: float, frequency_hz: float, theta1_bound_deg: float = DEFAULT_THETA1_BOUND_DEG,
            params: PendulumParams | None = None) -> dict:
    """The linear numbers of one (amplitude of θ3 in deg, frequency in Hz), eqs. (1)-(4), on ``params``
    (default: the nominal plant).  Torques are amplitudes in N·m, angles in deg; ``*_ratio`` are fractions of
    the motor's (``torque_limit[0]``) or the servo's (``servo_torque_limit``) limit."""
    p = params or PendulumParams()
    _check(frequency_hz, amplitude_deg, theta1_bound_deg, p)
    w, d, r = 2 * math.pi * frequency_hz, math.radians(amplitude_deg), math.radians(theta1_bound_deg)
    Z = impedance(pendulum_chain(p), w)
    a, b, th2 = coefficients(Z)
    Th2 = th2 * d                                       # eq. (2) at Θ1 = 0
    servo = abs(Z[2, 1] * Th2 + Z[2, 2] * d)
    tau2 = abs(b) * d                                   # eq. (3) at Θ1 = 0
    least = max(0.0, abs(b) * d - abs(a) * r)           # eq. (4)
    limit, servo_limit = float(p.torque_limit[0]), float(p.servo_torque_limit)
    return {"amplitude_deg": float(amplitude_deg), "frequency_hz": float(frequency_hz),
            "theta1_bound_deg": float(theta1_bound_deg), "a_abs": abs(a), "b_abs": abs(b),
            "tau2": tau2, "tau2_ratio": tau2 / limit, "theta2_deg": math.degrees(abs(Th2)),
            "servo": float(servo), "servo_ratio": float(servo) / servo_limit, "servo_ok": bool(servo <= servo_limit),
            "least_tau2": least, "least_tau2_ratio": least / limit,
            "theta1_for_zero_tau2_deg": math.degrees(abs(b) * d / abs(a)) if abs(a) > 0 else math.inf}


def nonlinear_rejection(amplitude_deg: float, frequency_hz: float, params: PendulumParams | None = None,
                        harmonics: int = 9, samples: int = 64) -> dict:
    """The full model's perfect-rejection orbit: θ1 ≡ 90°, θ3 = d cos ωt, θ2 = Σ_k Re(c_k e^{ikωt}) (k = 1..
    ``harmonics``) with joint 1's torque (:func:`envs.models.rnea` + F q̇) zero at ``samples`` times of a period
    in the least-squares sense, started from the linear Θ2 (eq. 2).  Returns the peaks over those times: ``tau2``,
    ``servo`` (N·m), ``theta2_deg``, and ``residual`` (the largest |τ1| left, N·m)."""
    from scipy.optimize import least_squares

    p = params or PendulumParams()
    _check(frequency_hz, amplitude_deg, None, p)
    chain = pendulum_chain(p)
    w, d = 2 * math.pi * frequency_hz, math.radians(amplitude_deg)
    t = np.arange(samples) / samples * (2 * math.pi / w)
    k = np.arange(1, harmonics + 1)
    E = np.exp(1j * w * np.outer(t, k))
    q1 = np.full(samples, UPRIGHT[0])
    q3, qd3, qdd3 = d * np.cos(w * t), -d * w * np.sin(w * t), -d * w**2 * np.cos(w * t)
    z = np.zeros(samples)

    def torques(x):
        c = x[:harmonics] + 1j * x[harmonics:]
        q2, qd2, qdd2 = ((E * c * (1j * k * w) ** n).real.sum(axis=1) for n in (0, 1, 2))
        q, qd, qdd = (np.stack(v, axis=1) for v in ((q1, q2, q3), (z, qd2, qd3), (z, qdd2, qdd3)))
        return rnea(chain.links, chain.g, q, qd, qdd) + chain.friction * qd, q2

    _, _, th2 = coefficients(impedance(chain, w))
    x0 = np.zeros(2 * harmonics)
    x0[0], x0[harmonics] = (th2 * d).real, (th2 * d).imag
    sol = least_squares(lambda x: torques(x)[0][:, 0], x0, xtol=1e-15, ftol=1e-15, gtol=1e-15)
    tau, q2 = torques(sol.x)
    return {"tau2": float(np.abs(tau[:, 1]).max()), "servo": float(np.abs(tau[:, 2]).max()),
            "theta2_deg": math.degrees(float(np.abs(q2).max())), "residual": float(np.abs(tau[:, 0]).max())}


def grid(amplitudes=DEFAULT_AMPLITUDES, frequencies=DEFAULT_FREQUENCIES,
         theta1_bound_deg: float = DEFAULT_THETA1_BOUND_DEG, params: PendulumParams | None = None) -> list[dict]:
    """:func:`margins` and :func:`nonlinear_rejection` per (amplitude scale × 24°, frequency), amplitude-major;
    each row also has ``amplitude_scale`` and ``nonlinear`` (zeros at zero amplitude, where the orbit is rest)."""
    for s in amplitudes:
        if not (math.isfinite(s) and s >= 0):
            raise DisturbanceMarginsError(f"--amplitudes must be finite scales >= 0 (× {PEND_AMP:g}°), got {s}")
    for f in frequencies:
        if not (math.isfinite(f) and f > 0):
            raise DisturbanceMarginsError(f"--frequencies must be finite numbers > 0 Hz, got {f}")
    _check(theta1_bound_deg=theta1_bound_deg, params=params)
    rows = []
    for s in amplitudes:
        for f in frequencies:
            r = {"amplitude_scale": float(s), **margins(s * PEND_AMP, f, theta1_bound_deg, params)}
            r["nonlinear"] = (nonlinear_rejection(s * PEND_AMP, f, params) if s > 0 else
                              {"tau2": 0.0, "servo": 0.0, "theta2_deg": 0.0, "residual": 0.0})
            rows.append(r)
    return rows


def sfc_gain() -> np.ndarray:
    """k(0), shape (4,): the gain of the residual agents' prior (their nominal ``dip-sfc``) at θ3 = 0:
    :func:`baselines.disturbance_ff.nominal_gain`, the gain :func:`rejection_feedforward` designs with
    (tests/test_disturbance_ff.py checks it against the agents' ``PendulumStateFeedback``)."""
    return nominal_gain()


def closed_loop_phasors(frequency_hz: float, params: PendulumParams | None = None, feedforward=(0.0, 0.0)):
    """(Θ1, Θ2, Θv, T2) per unit θ3 phasor (d = 1 rad; T2 in N·m/rad) of the linear loop τ2 = −k(0) x + c0 θ3 +
    c1 θ̇3 on ``params`` (default nominal; the gain is always the nominal prior's), ``feedforward`` = (c0, c1)."""
    p = params or PendulumParams()
    _check(frequency_hz, params=p)
    w, K, kn = 2 * math.pi * frequency_hz, sfc_gain(), _kappa(p)
    Z = impedance(pendulum_chain(p), w)
    k1, kv, u = K[0] + 1j * w * K[1], K[2] + 1j * w * K[3], feedforward[0] + 1j * w * feedforward[1]
    A = Z[:2, :2].astype(complex)
    A[1] += (k1, kv)
    th1, th2 = np.linalg.solve(A, -Z[:2, 2] + np.array([0.0, u - kv * kn]))
    return complex(th1), complex(th2), complex(th2 + kn), complex(-(k1 * th1 + kv * (th2 + kn)) + u)


def closed_loop_poles(params: PendulumParams | None = None) -> np.ndarray:
    """The continuous loop's eigenvalues (1/s, θ3 ≡ 0, state (θ1, θ2, θ̇1, θ̇2)), sorted."""
    chain = pendulum_chain(params or PendulumParams())
    M, _, C = chain.linearize(UPRIGHT)
    K, Mi, F = sfc_gain(), np.linalg.inv(M[:2, :2]), np.diag(chain.friction[:2])
    Kp, Kd = np.array([[0.0, 0.0], [K[0], K[2]]]), np.array([[0.0, 0.0], [K[1], K[3]]])
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-Mi @ (C[:2, :2] + Kp), -Mi @ (F + Kd)]])
    return np.sort_complex(np.linalg.eigvals(A))


def closed_loop(amplitude_deg: float, frequency_hz: float, theta1_bound_deg: float = DEFAULT_THETA1_BOUND_DEG,
                gate: float = DEFAULT_GATE, ff_design_hz: float = DEFAULT_FF_DESIGN_HZ,
                params: PendulumParams | None = None, samples: int = 360) -> dict:
    """The loop's steady orbit at one (θ3 amplitude deg, Hz): ``gain`` |Θ1/θ3|, amplitudes ``dtheta1_deg``,
    ``theta2_deg``, ``thetav_deg``, ``tau2`` (N·m), ``gate_min`` and ``gate_below_half`` (fraction of ``samples``
    times of a cycle) of the prior's gate, ``ff_dtheta1_deg`` with :func:`rejection_feedforward` at
    ``ff_design_hz`` and ``aff_dtheta1_deg`` with it at ``frequency_hz`` itself (the adaptive feedforward of
    :class:`baselines.disturbance_ff.AdaptiveFeedforward` once its estimate has converged), both designed on the
    nominal model as the agents' priors are, on the plant ``params``; ``*_ok``: the amplitude below
    ``theta1_bound_deg``.  The gate reads the orbit's joint
    angles as the agents do (θv with the full θ2n(θ3) of eq. 4, not κ θ3: at 24° / 1 Hz 0.28, 38 % of the cycle,
    against 0.29, 36 % with the linear θv); the prior's k(|θ3|) is taken at θ3 = 0 (its change is second order)."""
    from agents.wrappers import PendulumStateFeedback as PSF

    p = params or PendulumParams()
    _check(frequency_hz, amplitude_deg, theta1_bound_deg, p)
    _check(ff_design_hz)
    if not (math.isfinite(gate) and gate > 0):
        raise DisturbanceMarginsError(f"gate must be a finite number > 0, got {gate}")
    w, d = 2 * math.pi * frequency_hz, math.radians(amplitude_deg)
    th1, th2, thv, T2 = closed_loop_phasors(frequency_hz, p)
    # the feedforwards are designed on the nominal model, as the agents' priors design them, whatever the plant
    ff1 = closed_loop_phasors(frequency_hz, p, rejection_feedforward(ff_design_hz))[0]
    aff1 = closed_loop_phasors(frequency_hz, p, rejection_feedforward(frequency_hz))[0]
    e = np.exp(1j * w * np.arange(samples) / samples / frequency_hz) * d
    obs = np.stack([(z * e * s).real for s in (1, 1j * w) for z in (th1, th2, 1.0)], axis=1)
    obs[:, 0] += math.pi / 2
    g = PSF.gate_of_states(PSF.states(obs), gate)
    r = theta1_bound_deg
    return {"amplitude_deg": float(amplitude_deg), "frequency_hz": float(frequency_hz), "theta1_bound_deg": float(r),
            "gate": float(gate), "ff_design_hz": float(ff_design_hz), "gain": abs(th1),
            "dtheta1_deg": abs(th1) * amplitude_deg, "dtheta1_ok": bool(abs(th1) * amplitude_deg < r),
            "theta2_deg": abs(th2) * amplitude_deg, "thetav_deg": abs(thv) * amplitude_deg, "tau2": abs(T2) * d,
            "gate_min": float(g.min()), "gate_below_half": float(np.mean(g < 0.5)),
            "ff_dtheta1_deg": abs(ff1) * amplitude_deg, "ff_dtheta1_ok": bool(abs(ff1) * amplitude_deg < r),
            "aff_dtheta1_deg": abs(aff1) * amplitude_deg, "aff_dtheta1_ok": bool(abs(aff1) * amplitude_deg < r)}


def condition_plant(name: str) -> PendulumParams:
    """The simulated plant of the robustness suite's pendulum condition ``name``, one that changes the plant only
    (a mass, length or inertia error: ``plant_error``), built as the env builds it.  DisturbanceMarginsError for
    another name, naming the valid ones."""
    from envs.episode import PENDULUM_ID, make_env

    from ..run.suites import PENDULUM_PLANT_ERRORS, scenario_conditions
    conds = {c["name"]: c for c in scenario_conditions("robustness", PENDULUM_ID, list(PENDULUM_PLANT_ERRORS))
             if c["criterion"] is not None}
    if name not in conds:
        raise DisturbanceMarginsError(f"--condition {name!r}: not one of the robustness suite's pendulum plant "
                                      f"conditions; valid: {sorted(conds)}")
    env = make_env(PENDULUM_ID, {**conds[name]["kwargs"], "engine": "analytic"})
    try:
        return env.unwrapped.plant_params
    finally:
        env.close()


def closed_loop_grid(amplitudes=DEFAULT_AMPLITUDES, frequencies=DEFAULT_FREQUENCIES,
                     theta1_bound_deg: float = DEFAULT_THETA1_BOUND_DEG, gate: float = DEFAULT_GATE,
                     ff_design_hz: float = DEFAULT_FF_DESIGN_HZ, params: PendulumParams | None = None) -> list[dict]:
    """:func:`closed_loop` per (amplitude scale × 24°, frequency), amplitude-major, with ``amplitude_scale``."""
    return [{"amplitude_scale": float(s), **closed_loop(s * PEND_AMP, f, theta1_bound_deg, gate, ff_design_hz, params)}
            for s in amplitudes for f in frequencies]


def _table(rows, p: PendulumParams) -> str:
    limit, servo_limit = float(p.torque_limit[0]), float(p.servo_torque_limit)
    bound = rows[0]["theta1_bound_deg"] if rows else DEFAULT_THETA1_BOUND_DEG
    out = [f"Amplitudes (peaks) of the steady periodic orbits at upright; motor limit {limit:g} N·m, servo "
           f"{servo_limit:g} N·m.  θ1 ≡ 0: the perfect-rejection orbit (eqs. 2-3); least τ2: any orbit with θ1 "
           f"within ±{bound:g}° (eq. 4); nonlinear: the full model's θ1 ≡ 0 orbit.\n",
           "| amplitude | f (Hz) | τ2, θ1 ≡ 0 (N·m) | of limit | θ2 (deg) | servo τ3 (N·m) | servo ≤ limit "
           f"| least τ2, θ1 within ±{bound:g}° (N·m) | of limit | θ1 for τ2 = 0 (deg) | nonlinear τ2 (N·m) "
           "| nonlinear servo (N·m) |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        nl = r["nonlinear"]
        out.append(f"| {r['amplitude_scale']:g}× ({r['amplitude_deg']:g}°) | {r['frequency_hz']:g} | "
                   f"{r['tau2']:.4f} | {100 * r['tau2_ratio']:.1f} % | {r['theta2_deg']:.2f} | {r['servo']:.3f} | "
                   f"{'yes' if r['servo_ok'] else '**no**'} | {r['least_tau2']:.4f} | "
                   f"{100 * r['least_tau2_ratio']:.1f} % | {r['theta1_for_zero_tau2_deg']:.2f} | "
                   f"{nl['tau2']:.4f} | {nl['servo']:.3f} |")
    return "\n".join(out)


def _closed_table(rows, poles, ff, condition: str | None = None) -> str:
    plant = (f"  The plant: the robustness suite's condition {condition} (the gain and the feedforwards still the "
             "nominal model's)." if condition else "")
    bound = rows[0]["theta1_bound_deg"] if rows else DEFAULT_THETA1_BOUND_DEG
    gate, fd = (rows[0]["gate"], rows[0]["ff_design_hz"]) if rows else (DEFAULT_GATE, DEFAULT_FF_DESIGN_HZ)
    out = [f"\nClosed loop of the nominal state-feedback gain k(0) (dip-sfc, the residual prior), θ3 as the input: "
           f"the steady orbit's amplitudes, the prior's gate exp(−(xᵀPx/{gate:g})²) along it; continuous poles "
           + ", ".join(f"{z.real:.2f}{z.imag:+.2f}j" for z in poles)
           + f".  FF: τ2 = −k x + {ff[0]:.4f}·θ3 + {ff[1]:.4f}·θ̇3 (perfect rejection at {fd:g} Hz); adaptive FF: the "
           f"same design at the row's own frequency (both on the nominal model).{plant}\n",
           f"| amplitude | f (Hz) | \\|Θ1/θ3\\| | Δθ1 (deg) | Δθ1 < {bound:g}° | θ2 (deg) | θv (deg) | τ2 (N·m) "
           f"| gate min | gate < 0.5 | Δθ1 with FF (deg) | with FF < {bound:g}° | Δθ1 with adaptive FF (deg) |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['amplitude_scale']:g}× ({r['amplitude_deg']:g}°) | {r['frequency_hz']:g} | {r['gain']:.3f} | "
                   f"{r['dtheta1_deg']:.2f} | {'yes' if r['dtheta1_ok'] else '**no**'} | {r['theta2_deg']:.2f} | "
                   f"{r['thetav_deg']:.2f} | {r['tau2']:.3f} | {r['gate_min']:.2f} | "
                   f"{100 * r['gate_below_half']:.0f} % | {r['ff_dtheta1_deg']:.2f} | "
                   f"{'yes' if r['ff_dtheta1_ok'] else '**no**'} | {r['aff_dtheta1_deg']:.2f} |")
    return "\n".join(out)


#: the tables of the command line (``--sections``)
SECTIONS = ("margins", "closed-loop")


def _parse(argv):
    p = argparse.ArgumentParser(prog="python -m eval.tools.disturbance_margins", description=__doc__.split("\n")[0])
    p.add_argument("--amplitudes", type=float, nargs="+", default=list(DEFAULT_AMPLITUDES),
                   help=f"θ3 amplitudes as scales of {PEND_AMP:g}° (default: the robustness suite's)")
    p.add_argument("--frequencies", type=float, nargs="+", default=list(DEFAULT_FREQUENCIES),
                   help="θ3 frequencies, Hz > 0 (default: the robustness suites')")
    p.add_argument("--theta1-bound-deg", type=float, default=DEFAULT_THETA1_BOUND_DEG,
                   help="θ1's amplitude bound about upright for the least τ2, deg, inside the ankle stop")
    p.add_argument("--sections", nargs="+", choices=SECTIONS, default=list(SECTIONS),
                   help="the tables to print (default: both)")
    p.add_argument("--gate", type=float, default=DEFAULT_GATE, help="the prior's gate V0 (> 0; the agents' 3)")
    p.add_argument("--ff-design-hz", type=float, default=DEFAULT_FF_DESIGN_HZ,
                   help="frequency at which the θ3 feedforward rejects θ3 perfectly, Hz > 0")
    p.add_argument("--condition", default=None, help="closed loop on the plant of this robustness-suite pendulum "
                                                     "condition (a mass, length or inertia error, e.g. length3-x1.25); "
                                                     "the gain and the feedforwards stay nominal")
    p.add_argument("--json", default=None, help="also write the rows here")
    a = p.parse_args(argv)
    if any(not (math.isfinite(s) and s >= 0) for s in a.amplitudes):
        p.error(f"--amplitudes must be finite scales >= 0 (× {PEND_AMP:g}°), got {a.amplitudes}")
    if any(not (math.isfinite(f) and f > 0) for f in a.frequencies):
        p.error(f"--frequencies must be finite numbers > 0 Hz, got {a.frequencies}")
    stop = PendulumParams().ankle_limit_deg
    if not (math.isfinite(a.theta1_bound_deg) and 0 < a.theta1_bound_deg < stop):
        p.error(f"--theta1-bound-deg must be in (0, {stop:g}) (inside the ankle stop), got {a.theta1_bound_deg}")
    if not (math.isfinite(a.gate) and a.gate > 0):
        p.error(f"--gate must be a finite number > 0, got {a.gate}")
    if not (math.isfinite(a.ff_design_hz) and a.ff_design_hz > 0):
        p.error(f"--ff-design-hz must be a finite number > 0 Hz, got {a.ff_design_hz}")
    return a


def main(argv=None) -> int:
    a = _parse(argv)
    c0 = time.process_time()
    params = PendulumParams()
    rows, closed, doc = [], [], {}
    try:
        if "margins" in a.sections:
            rows = grid(a.amplitudes, a.frequencies, a.theta1_bound_deg, params)
            print(_table(rows, params))
        if "closed-loop" in a.sections:
            plant = condition_plant(a.condition) if a.condition else params
            closed = closed_loop_grid(a.amplitudes, a.frequencies, a.theta1_bound_deg, a.gate, a.ff_design_hz, plant)
            poles, ff = closed_loop_poles(plant), rejection_feedforward(a.ff_design_hz, params)
            print(_closed_table(closed, poles, ff, a.condition))
            doc = {"gain": sfc_gain().tolist(), "poles": [[z.real, z.imag] for z in poles.tolist()],
                   "feedforward": list(ff)}
    except DisturbanceModelError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    cpu = time.process_time() - c0
    print(f"\n{max(len(rows), len(closed))} rows, {cpu:.2f} CPU s")
    if a.json:
        write_json_atomic(a.json, {"args": vars(a), "torque_limit": float(params.torque_limit[0]),
                                   "servo_torque_limit": float(params.servo_torque_limit), "rows": rows,
                                   "closed_loop": {**doc, "rows": closed}, "cpu_s": cpu}, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
