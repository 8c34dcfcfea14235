"""The one definition of the judged window, of *balanced*, and of every per-episode metric.

Everything that scores an episode (the evaluation suites in ``eval/``, the
agents' quick score ``agents.score``, the baselines' random-start survey
``python -m baselines.pendulum``, the figure scripts) calls these functions on
a trace recorded by :mod:`envs.episode`.  The module lives at the bottom of the
package graph (``envs``) so that baselines and agents may import it; it imports
nothing of the project.

Trace
-----
A dict of numpy arrays (:class:`envs.episode.Recorder`).  State arrays hold
N + 1 samples (the reset state, then the state after each of the N control
steps); ``action`` and ``torque`` hold N samples (the command of step k and
the mean torque applied during it).

======================  =========================================================
``time``                (N+1,) s
``qpos``, ``qvel``      (N+1, n) true joint angles (rad) and rates (rad/s)
``action``              (N, n_act) commanded action in [−1, 1] (clipped)
``torque``              (N, n_act) applied actuator torque, N·m
``reward``              (N,) the env's reward
arm: ``error``          (N+1, 2) θd − θ, rad; ``reference``, ``reference_rate``
                        (N+1, 2) θd (rad), θ̇d (rad/s)
pendulum: ``theta_v``   (N+1,) virtual-link angle, rad; ``on_stop`` (N+1,) bool
scalars                 ``dt`` (s), ``episode_s`` (s), ``dist_freq_hz`` (the
                        disturbance's frequency, or the env's default when it is
                        off), ``diverged``, ``terminated`` (bool); pendulum:
                        ``stop_dev_deg`` (|θ1 − 90°| that counts as on the stop:
                        the plant's ankle limit − 0.5°), ``fall_deg`` (the
                        env's ``terminate_fall_deg`` or :data:`FALL_DEG`)
======================  =========================================================

The judged window (:func:`judged_window`)
    The states after each of the last ``window_s`` = 10 s of control steps:
    samples with ``time > T − window_s`` (half open: 10 s at 200 Hz is exactly
    2000 samples, at 50 Hz 500), with T the episode's nominal end
    ``episode_s``.  An episode that ended early (diverged, terminated by the
    env's fall threshold) fails every window criterion.

Pendulum (:func:`pendulum_metrics`), Δθ1 = θ1 − 90°, angles in degrees
    ``success``: *balanced* (SPEC section 2, :func:`balanced`): the episode ran
    to its end, and over the window link 1 never comes within 0.5° of the
    ankle stop (|Δθ1| < ``stop_dev_deg`` = 9.5° at every sample) and the upper
    body has not fallen (|θv| < ``fall_deg`` = 45° at every sample; the env's
    ``terminate_fall_deg`` when it is set: then such an episode has also ended
    early).  The paper's 12° hand-back region is *not* part of success (a
    larger disturbance link swings θv itself past 12°: the bound would judge
    the disturbance, not the controller);
    ``region12_frac``: the fraction of window samples with both |Δθ1| and |θv|
    below 12° (the paper's region, a separate metric);
    ``rms_theta1_deg``, ``rms_theta_v_deg``: RMS of Δθ1 and θv over the window
    (the quality of a balance); ``max_theta1_deg``, ``max_theta_v_deg``: their
    maxima of |·| over the window; ``on_stop_frac``: fraction of window samples
    on the stop;
    ``time_to_upright_s``: first time inside the 12° region and off the stop
    (censored at the episode length when never); ``settle_time_s``: the time
    from which it stays there to the end (the episode length if it is not there
    at the end); ``frac_upright``: fraction of all samples inside the region and
    off the stop; ``stop_contacts``: entries into the stop (rising edges;
    starting on it is not an entry); ``torque_rms``, ``energy_j``
    (∫|τ2 θ̇2| dt), ``smoothness``, ``saturation_frac`` as for the arm.

Arm (:func:`arm_metrics`), over the whole episode (the arm's task is tracking
from the first step)
    ``rms_error_deg``: RMS over time and both joints of θd − θ;
    ``rms_error_j1_deg``, ``rms_error_j2_deg``; ``max_error_deg``;
    ``rms_error_at_dist_freq_deg``: RMS of the error's component at the
    disturbance frequency f (least-squares fit e ≈ c + a sin 2πft + b cos 2πft
    per joint, pooled as sqrt(mean_j (a_j² + b_j²) / 2)); ``torque_rms`` (N·m,
    pooled); ``energy_j``: ∫ Σ|τ_j q̇_j| dt; ``smoothness``: std of Δτ between
    steps; ``saturation_frac``: fraction of (step, joint) commands with |a| ≥ 1.
    The arm's *success* is relative to the controller's own nominal error and
    is set by the suite (``eval.run.suites.ARM_SUCCESS``).

Angle errors are wrapped into [−180°, 180°) (:func:`wrap_deg`).
"""
from __future__ import annotations

import math
from typing import Mapping

import numpy as np

__all__ = ["WINDOW_S", "STOP_MARGIN_DEG", "STOP_DEV_DEG", "FALL_DEG", "REGION_DEG", "ARM_METRICS",
           "PENDULUM_METRICS", "ScoringError", "wrap_deg", "rms", "sinusoid_amplitude", "judged_window",
           "completed", "balanced", "pendulum_metrics", "arm_metrics", "episode_metrics"]

WINDOW_S = 10.0          # s: "balanced" is judged over the last 10 s of a 20 s episode
STOP_MARGIN_DEG = 0.5    # deg: "on the stop" = within this of the ankle limit
STOP_DEV_DEG = 10.0 - STOP_MARGIN_DEG  # deg: |θ1 − 90°| at or above this is on the (default ±10°) stop
FALL_DEG = 45.0          # deg: |θv| at or above this is a fall (unless the env's terminate_fall_deg says otherwise)
REGION_DEG = 12.0        # deg: the paper's hand-back region (a metric, not part of success)

ARM_METRICS = ("rms_error_deg", "rms_error_j1_deg", "rms_error_j2_deg", "max_error_deg",
               "rms_error_at_dist_freq_deg", "torque_rms", "energy_j", "smoothness", "saturation_frac")
PENDULUM_METRICS = ("success", "region12_frac", "rms_theta1_deg", "rms_theta_v_deg", "max_theta1_deg",
                    "max_theta_v_deg", "on_stop_frac", "time_to_upright_s", "settle_time_s", "frac_upright",
                    "stop_contacts", "torque_rms", "energy_j", "smoothness", "saturation_frac")


class ScoringError(ValueError):
    """A trace that cannot be scored (missing keys, wrong shapes, unknown env)."""


def wrap_deg(x):
    """Angles (deg) wrapped into [−180°, 180°): a link that spins round is 180° off at worst."""
    return (np.asarray(x, dtype=np.float64) + 180.0) % 360.0 - 180.0


def rms(x) -> float:
    """Root mean square of all entries (0 for an empty array)."""
    x = np.asarray(x, dtype=np.float64)
    return float(np.sqrt(np.mean(x * x))) if x.size else 0.0


def sinusoid_amplitude(t, x, freq_hz: float) -> float:
    """Amplitude of the component of ``x(t)`` at ``freq_hz`` (least squares with an offset).

    Fits x ≈ c + a·sin(2πft) + b·cos(2πft) and returns sqrt(a² + b²); for
    ``freq_hz`` = 0 it returns |mean(x)|.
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


def judged_window(time, episode_s: float, window_s: float = WINDOW_S) -> np.ndarray:
    """Boolean mask of the judged window: samples with ``time > episode_s − window_s``.

    ``episode_s`` is the episode's nominal length (a run that stopped early has
    fewer samples in its window, and fails by :func:`completed`).  With
    ``window_s >= episode_s`` every sample after the reset state is judged.
    """
    t = np.asarray(time, dtype=np.float64)
    if not (math.isfinite(window_s) and window_s > 0):
        raise ScoringError(f"window_s must be a finite number > 0, got {window_s!r}")
    return t > float(episode_s) - float(window_s) + 1e-9


def completed(trace: Mapping) -> bool:
    """True when the episode ran to its nominal end without diverging or being terminated."""
    t_end = float(np.asarray(trace["time"])[-1])
    dt = float(trace["dt"])
    return (not bool(trace["diverged"]) and not bool(trace.get("terminated", False))
            and t_end >= float(trace["episode_s"]) - 0.5 * dt)


def balanced(dev1_deg, theta_v_deg, stop_dev_deg: float = STOP_DEV_DEG, fall_deg: float = FALL_DEG) -> bool:
    """SPEC section 2's *balanced* on the samples of the judged window (degrees).

    True when link 1 never comes within 0.5° of the ankle stop
    (|θ1 − 90°| < ``stop_dev_deg`` at every sample) and the upper body never
    falls (|θv| < ``fall_deg`` at every sample).  An empty window is not
    balanced.  The episode's completeness is checked by :func:`completed`.
    """
    a1 = np.abs(np.asarray(dev1_deg, dtype=np.float64))
    av = np.abs(wrap_deg(theta_v_deg))
    if a1.size == 0:
        return False
    return bool(np.all(a1 < stop_dev_deg) and np.all(av < fall_deg))


def _need(trace: Mapping, keys) -> None:
    missing = [k for k in keys if k not in trace]
    if missing:
        raise ScoringError(f"trace lacks {missing} (record it with envs.episode)")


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
    _need(trace, ("time", "error", "torque", "action", "qvel", "dt", "dist_freq_hz"))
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
    """Metrics of one pendulum episode (see the module docstring); angles in degrees."""
    _need(trace, ("time", "qpos", "theta_v", "torque", "action", "qvel", "dt", "episode_s", "diverged"))
    t = np.asarray(trace["time"], dtype=np.float64)
    d1 = np.degrees(np.asarray(trace["qpos"], dtype=np.float64)[:, 0]) - 90.0
    tv = wrap_deg(np.degrees(np.asarray(trace["theta_v"], dtype=np.float64)))
    episode_s = float(trace["episode_s"])
    stop_dev = float(trace.get("stop_dev_deg", STOP_DEV_DEG))
    fall = float(trace.get("fall_deg") or FALL_DEG)
    win = judged_window(t, episode_s, window_s)
    a1, av = np.abs(d1), np.abs(tv)
    on_stop = a1 >= stop_dev
    inside = (~on_stop) & (a1 < REGION_DEG) & (av < REGION_DEG)
    region = (a1 < REGION_DEG) & (av < REGION_DEG)
    first = np.flatnonzero(inside)
    last_out = np.flatnonzero(~inside)
    if not inside[-1]:
        settle = episode_s
    else:
        settle = float(t[last_out[-1] + 1]) if last_out.size else float(t[0])
    nw = int(np.count_nonzero(win))
    out = {
        "success": float(completed(trace) and balanced(d1[win], tv[win], stop_dev, fall)),
        "region12_frac": float(np.mean(region[win])) if nw else 0.0,
        "rms_theta1_deg": rms(d1[win]),
        "rms_theta_v_deg": rms(tv[win]),
        "max_theta1_deg": float(np.max(a1[win])) if nw else 0.0,
        "max_theta_v_deg": float(np.max(av[win])) if nw else 0.0,
        "on_stop_frac": float(np.mean(on_stop[win])) if nw else 1.0,
        "time_to_upright_s": float(t[first[0]]) if first.size else episode_s,
        "settle_time_s": settle,
        "frac_upright": float(np.mean(inside)),
        "stop_contacts": float(np.count_nonzero(on_stop[1:] & ~on_stop[:-1])),
    }
    out.update(_effort(trace, [1]))
    return out


def episode_metrics(env_id: str, trace: Mapping) -> dict[str, float]:
    """The metrics of one episode of ``env_id`` (dispatch on the env id's family)."""
    if env_id.startswith("TwoLinkArm"):
        return arm_metrics(trace)
    if env_id.startswith("DoublePendulum"):
        return pendulum_metrics(trace)
    raise ScoringError(f"no metrics for env id {env_id!r}")
