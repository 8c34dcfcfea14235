"""Per-episode metrics (pure functions of a trace) and bootstrap interval estimates.

A *trace* is what :func:`eval.rollout.rollout` returns: a dict of numpy arrays.
State arrays hold N + 1 samples (the reset state, then the state after each of
the N control steps); ``action`` and ``torque`` hold N samples (the command of
step k and the mean applied torque during it).  Keys:

======================  =========================================================
``time``                (N+1,) s
``qpos``, ``qvel``      (N+1, n) true joint angles (rad) and rates (rad/s)
``action``              (N, n_act) commanded action in [−1, 1]
``torque``              (N, n_act) applied actuator torque, N·m
arm: ``error``          (N+1, 2) θd − θ, rad
pendulum: ``theta_v``   (N+1,) virtual-link angle, rad; also ``on_stop``,
                        ``upright``, ``balanced_now`` (N+1,) bool
scalars                 ``dt`` (s), ``episode_s``, ``dist_freq_hz`` (the
                        disturbance's frequency, or the env's default when it is
                        off), ``diverged`` (bool)
======================  =========================================================

Angle errors are wrapped into [−180°, 180°) (:func:`wrap_deg`): a joint
that spins round counts as at most 180° off, not as thousands of degrees.

Arm metrics (:func:`arm_metrics`)
    ``rms_error_deg``: RMS over time and both joints of θd − θ (deg);
    ``rms_error_j1_deg``, ``rms_error_j2_deg``; ``max_error_deg``: max |θd − θ|
    (the start's offset, up to the env's 1° start noise, included);
    ``rms_error_at_dist_freq_deg``: the RMS of the error's component at the
    disturbance frequency f (the amplitude a_j of a least-squares fit
    e_j ≈ c + a·sin(2πft) + b·cos(2πft), per joint, pooled as
    sqrt(mean_j a_j² / 2)) -- how much of the top disturbance leaks into the
    tracking error (rejection); ``torque_rms`` (N·m, pooled over joints);
    ``energy_j``: ∫ Σ_j |τ_j q̇_j| dt (J, q̇ at the end of each step);
    ``smoothness``: std of Δτ between consecutive steps (N·m, pooled);
    ``saturation_frac``: fraction of (step, joint) commands with |a| ≥ 1.

Pendulum metrics (:func:`pendulum_metrics`), with Δθ1 = θ1 − 90°
    ``success``: balanced in SPEC section 2's sense over the last 10 s
    (``window_s``) of the episode: |Δθ1| < 9.5° (never within 0.5° of the
    ankle stop) and |Δθ1|, |θv| < 12° at every sample, and the episode ran to
    its end without diverging (1.0 or 0.0);
    ``time_to_upright_s``: first time the pendulum is *balanced now* (both
    angles within 12° and link 1 off the stop) -- censored at the episode
    length when it never gets there, so the mean stays defined;
    ``settle_time_s``: the time from which it stays balanced now to the end
    (the episode length if it is not balanced at the end);
    ``frac_upright``: fraction of samples balanced now (leaning on the stop
    does not count, SPEC section 5);
    ``stop_contacts``: entries into the stop region (rising edges of
    ``on_stop``; starting on the stop is not an entry);
    ``rms_theta1_deg``, ``rms_theta_v_deg``: RMS of Δθ1 and θv over the last
    10 s (the quality of the balance); ``torque_rms``, ``energy_j``
    (∫|τ2 θ̇2| dt), ``smoothness``, ``saturation_frac`` as for the arm.

Interval estimates (:func:`bootstrap_ci`)
    Percentile bootstrap of the mean, seeded, 2000 resamples, 95 %.  The data
    of one record is a matrix *training seeds × episodes* (one row for a
    baseline).  Each resample draws the rows (training seeds) with
    replacement and then, within each drawn row, the episodes with
    replacement (a two-stage / hierarchical bootstrap), so the interval of an
    agent reflects both the spread between training runs and the spread
    between evaluation episodes; with one row it is the ordinary bootstrap
    over episodes.  ``stratified=True`` instead resamples the training seeds
    independently for each evaluation episode (rliable's stratified
    bootstrap, Agarwal et al. 2021, episodes as strata).  With the same
    evaluation seeds for every training run the stratified interval averages
    a run's offset away over the episodes and comes out about as narrow as
    pooling all episodes (tests/test_metrics.py measures it), which is why the
    two-stage bootstrap is the default.
"""
from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from envs.pendulum import BALANCE_WINDOW_S as WINDOW_S  # the criterion lives with the env
from envs.pendulum import STOP_DEV_DEG, UPRIGHT_DEG, window_balanced

ARM_METRICS = ("rms_error_deg", "rms_error_j1_deg", "rms_error_j2_deg", "max_error_deg",
               "rms_error_at_dist_freq_deg", "torque_rms", "energy_j", "smoothness", "saturation_frac")
PENDULUM_METRICS = ("success", "time_to_upright_s", "settle_time_s", "frac_upright", "stop_contacts", "rms_theta1_deg",
                    "rms_theta_v_deg", "torque_rms", "energy_j", "smoothness", "saturation_frac")


def wrap_deg(x):
    """Angles (deg) wrapped into [−180°, 180°): an arm or link that spins round is 180° off at worst."""
    return (np.asarray(x, dtype=np.float64) + 180.0) % 360.0 - 180.0


def rms(x) -> float:
    """Root mean square of all entries (0 for an empty array)."""
    x = np.asarray(x, dtype=np.float64)
    return float(np.sqrt(np.mean(x * x))) if x.size else 0.0


def sinusoid_amplitude(t, x, freq_hz: float) -> float:
    """Amplitude of the component of ``x(t)`` at ``freq_hz`` (least squares with an offset).

    Fits x ≈ c + a·sin(2πft) + b·cos(2πft) and returns sqrt(a² + b²); for
    ``freq_hz`` = 0 it returns |mean(x)|.  Exact for a pure sinusoid plus a
    constant, and for components at other frequencies when the window holds a
    whole number of periods of each.
    """
    t = np.asarray(t, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    if t.shape != x.shape or t.ndim != 1:
        raise ValueError(f"t and x must be 1-D of equal length, got {t.shape} and {x.shape}")
    if not math.isfinite(freq_hz) or freq_hz < 0:
        raise ValueError(f"freq_hz must be a finite number >= 0, got {freq_hz!r}")
    if freq_hz == 0:
        return float(abs(np.mean(x)))
    w = 2 * math.pi * freq_hz
    basis = np.stack([np.ones_like(t), np.sin(w * t), np.cos(w * t)], axis=1)
    coef, *_ = np.linalg.lstsq(basis, x, rcond=None)
    return float(math.hypot(coef[1], coef[2]))


def _effort(trace: Mapping, joints) -> dict[str, float]:
    """Torque RMS, energy, smoothness and saturation of the actuated joints ``joints``."""
    tau = np.asarray(trace["torque"], dtype=np.float64).reshape(len(trace["torque"]), -1)
    act = np.asarray(trace["action"], dtype=np.float64).reshape(tau.shape)
    qd = np.asarray(trace["qvel"], dtype=np.float64)[1:, joints].reshape(tau.shape)
    dt = float(trace["dt"])
    dtau = np.diff(tau, axis=0)
    return {
        "torque_rms": rms(tau),
        "energy_j": float(np.sum(np.abs(tau * qd)) * dt),
        "smoothness": float(np.std(dtau)) if dtau.size else 0.0,
        "saturation_frac": float(np.mean(np.abs(act) >= 1.0 - 1e-6)) if act.size else 0.0,
    }


def arm_metrics(trace: Mapping) -> dict[str, float]:
    """Metrics of one arm episode (see the module docstring); angles in degrees."""
    e = wrap_deg(np.degrees(np.asarray(trace["error"], dtype=np.float64)))
    t = np.asarray(trace["time"], dtype=np.float64)
    f = float(trace["dist_freq_hz"])
    amps = [sinusoid_amplitude(t, e[:, j], f) for j in range(e.shape[1])]
    out = {
        "rms_error_deg": rms(e),
        "rms_error_j1_deg": rms(e[:, 0]),
        "rms_error_j2_deg": rms(e[:, 1]),
        "max_error_deg": float(np.max(np.abs(e))),
        "rms_error_at_dist_freq_deg": float(math.sqrt(np.mean(np.square(amps)) / 2.0)),
    }
    out.update(_effort(trace, [0, 1]))
    return out


def pendulum_metrics(trace: Mapping, window_s: float = WINDOW_S) -> dict[str, float]:
    """Metrics of one pendulum episode (see the module docstring); angles in degrees.

    The balanced criterion is SPEC section 2's: over the last ``window_s`` of the
    episode (the whole episode if it is shorter) |Δθ1| < 9.5° and |Δθ1|, |θv| < 12°.
    """
    t = np.asarray(trace["time"], dtype=np.float64)
    d1 = np.degrees(np.asarray(trace["qpos"], dtype=np.float64)[:, 0]) - 90.0
    tv = wrap_deg(np.degrees(np.asarray(trace["theta_v"], dtype=np.float64)))
    episode_s = float(trace["episode_s"])
    dt = float(trace["dt"])
    completed = (not bool(trace["diverged"])) and t[-1] >= episode_s - 0.5 * dt
    win = t >= t[-1] - window_s - 1e-9
    success = completed and window_balanced(d1[win], tv[win])
    on_stop = np.abs(d1) >= STOP_DEV_DEG
    balanced = (~on_stop) & (np.abs(d1) < UPRIGHT_DEG) & (np.abs(tv) < UPRIGHT_DEG)
    first = np.flatnonzero(balanced)
    last_out = np.flatnonzero(~balanced)
    if not balanced[-1]:
        settle = episode_s
    else:
        settle = float(t[last_out[-1] + 1]) if last_out.size else float(t[0])
    out = {
        "success": float(success),
        "time_to_upright_s": float(t[first[0]]) if first.size else episode_s,
        "settle_time_s": settle,
        "frac_upright": float(np.mean(balanced)),
        "stop_contacts": float(np.count_nonzero(on_stop[1:] & ~on_stop[:-1])),
        "rms_theta1_deg": rms(d1[win]),
        "rms_theta_v_deg": rms(tv[win]),
    }
    out.update(_effort(trace, [1]))
    return out


def episode_metrics(env_id: str, trace: Mapping) -> dict[str, float]:
    """Dispatch on the env id."""
    if env_id.startswith("TwoLinkArm"):
        return arm_metrics(trace)
    if env_id.startswith("DoublePendulum"):
        return pendulum_metrics(trace)
    raise ValueError(f"no metrics for env id {env_id!r}")


# ------------------------------------------------------------------ intervals
def bootstrap_ci(data, n_boot: int = 2000, confidence: float = 0.95, seed: int = 0,
                 stratified: bool = False) -> dict[str, float]:
    """Mean and percentile-bootstrap interval of ``data``.

    Parameters
    ----------
    data : array_like, shape (n_episodes,) or (n_seeds, n_episodes)
        One value per episode; rows are training seeds (one row for a baseline).
        NaNs are not allowed (metrics are defined for every episode).
    n_boot : int
        Number of resamples.
    confidence : float
        Coverage of the interval (0.95: the 2.5th and 97.5th percentiles).
    seed : int
        Seed of the resampling generator (same data, same seed -> same interval).
    stratified : bool
        False (default): two-stage bootstrap, rows then episodes within each row.
        True: rliable-style stratified bootstrap, rows resampled independently
        per episode (column).

    Returns
    -------
    dict with ``mean``, ``ci_low``, ``ci_high`` (floats).
    """
    x = np.asarray(data, dtype=np.float64)
    if x.ndim == 1:
        x = x[None, :]
    if x.ndim != 2 or x.size == 0:
        raise ValueError(f"data must be a non-empty 1-D or 2-D array, got shape {np.shape(data)}")
    if not np.all(np.isfinite(x)):
        raise ValueError("data contains NaN or infinity")
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    mean = float(np.mean(x))
    S, E = x.shape
    if x.size == 1 or np.all(x == x.flat[0]):
        return {"mean": mean, "ci_low": mean, "ci_high": mean}
    rng = np.random.default_rng(seed)
    if stratified:
        rows = rng.integers(0, S, size=(n_boot, S, E))
        cols = np.broadcast_to(np.arange(E), (n_boot, S, E))
    else:
        rows = np.broadcast_to(rng.integers(0, S, size=(n_boot, S))[:, :, None], (n_boot, S, E))
        cols = rng.integers(0, E, size=(n_boot, S, E))
    means = x[rows, cols].mean(axis=(1, 2))
    alpha = (1 - confidence) / 2
    lo, hi = np.percentile(means, [100 * alpha, 100 * (1 - alpha)])
    return {"mean": mean, "ci_low": float(min(lo, mean)), "ci_high": float(max(hi, mean))}
