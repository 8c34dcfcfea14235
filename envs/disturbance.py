"""The periodic top disturbance: a link on top of each robot, driven by its own servo.

Its reaction forces act on the robot through the physics (SPEC section 3).  Two
modes:

* ``"position"`` (default): the link follows θ_d(t) = A·sin(2πft + φ) through a
  stiff PD servo (natural frequency ``servo_omega``, critically damped, gains from
  the link's inertia about its joint).  Pendulum default A = 24° at 0.5 Hz: that
  swings the virtual-link angle θ2n by ±3.5°, the paper's stated disturbance.
* ``"torque"``: τ = a·sin(2πft + φ) N·m on top of the same servo holding the link
  at 0 (the paper's eq. 15 read literally, a = 0.02 N·m: a tiny swing).

The phase φ is a number (rad) or ``"random"``: drawn once per episode from the
env's seeded generator.  The target is evaluated at every physics sub-step.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, Mapping

VALID_MODES = ("position", "torque")


@dataclass(frozen=True)
class Disturbance:
    """A periodic drive of the top link.

    Attributes
    ----------
    mode : "position" or "torque"
    amplitude : deg (position mode) or N·m (torque mode)
    frequency_hz : Hz, >= 0 (0 holds the link still at the phase's angle)
    phase : rad, or "random" (seeded, per episode)
    servo_omega : rad/s, servo natural frequency
    mass, length : kg, m -- the arm's payload link only (None: the default payload)
    """

    mode: str = "position"
    amplitude: float = 24.0
    frequency_hz: float = 0.5
    phase: Any = 0.0
    servo_omega: float = 80.0
    mass: float | None = None
    length: float | None = None

    def __post_init__(self):
        if self.mode not in VALID_MODES:
            raise ValueError(f"disturbance mode must be one of {VALID_MODES}, got {self.mode!r}")
        for name in ("amplitude", "frequency_hz", "servo_omega"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise ValueError(f"disturbance {name} must be a finite number, got {v!r}")
        if self.frequency_hz < 0:
            raise ValueError(f"disturbance frequency_hz must be >= 0, got {self.frequency_hz}")
        if self.servo_omega <= 0:
            raise ValueError(f"disturbance servo_omega must be > 0, got {self.servo_omega}")
        if not (self.phase == "random" or (isinstance(self.phase, (int, float)) and math.isfinite(self.phase))):
            raise ValueError(f"disturbance phase must be a finite number (rad) or 'random', got {self.phase!r}")
        for name in ("mass", "length"):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"disturbance {name} must be > 0, got {v!r}")

    def target(self, t: float, phase: float):
        """Servo target (angle rad, rate rad/s) and feed-through torque (N·m) at time t."""
        w = 2 * math.pi * self.frequency_hz
        s, c = math.sin(w * t + phase), math.cos(w * t + phase)
        if self.mode == "position":
            A = math.radians(self.amplitude)
            return A * s, A * w * c, 0.0
        return 0.0, 0.0, self.amplitude * s

    def servo_row(self, phase: float, inertia: float, limit: float) -> tuple:
        """The servo law's numbers: (mode 0 position / 1 torque, amplitude rad or N·m, ω = 2πf rad/s,
        phase rad, kp = I·ω_s² N·m/rad, kd = 2·I·ω_s N·m·s/rad, limit N·m) -- what :meth:`servo_law`
        evaluates and the analytic engine's kernel reads (``envs.engines.analytic.SERVO_FIELDS``)."""
        w = 2 * math.pi * self.frequency_hz
        kp = inertia * self.servo_omega**2
        kd = 2.0 * inertia * self.servo_omega
        if self.mode == "position":
            return 0, math.radians(self.amplitude), w, float(phase), kp, kd, float(limit)
        return 1, float(self.amplitude), w, float(phase), kp, kd, float(limit)

    def servo_law(self, phase: float, inertia: float, limit: float):
        """The servo torque law as a closure ``f(t, q, q̇) -> τ`` (N·m), for one episode.

        PD on the target with kp = I·ω², kd = 2·I·ω (critically damped at ``servo_omega``
        for the link's inertia I about its joint), clipped to ±limit; in torque mode the
        PD holds 0 and the drive a·sin(2πft + φ) is added on top (not clipped).
        """
        _, amp, w, _, kp, kd, _ = self.servo_row(phase, inertia, limit)
        sin, cos = math.sin, math.cos
        if self.mode == "position":
            A = amp

            def law(t, q, qd):
                x = w * t + phase
                tau = kp * (A * sin(x) - q) + kd * (A * w * cos(x) - qd)
                return -limit if tau < -limit else (limit if tau > limit else tau)
        else:
            a = amp

            def law(t, q, qd):
                tau = -kp * q - kd * qd
                tau = -limit if tau < -limit else (limit if tau > limit else tau)
                return tau + a * sin(w * t + phase)
        return law


def parse_disturbance(value, defaults: Mapping[str, Any], allowed: tuple[str, ...]) -> Disturbance | None:
    """Turn an env kwarg (None, "default", a mapping or a Disturbance) into a Disturbance.

    ``defaults`` are the robot's default fields; ``allowed`` the keys a user may set.
    Unknown keys raise a TypeError listing the valid ones.
    """
    if value is None:
        return None
    if isinstance(value, Disturbance):
        return value
    if isinstance(value, str):
        if value != "default":
            raise ValueError(f"disturbance must be None, 'default' or a dict; got {value!r}")
        value = {}
    if not isinstance(value, Mapping):
        raise TypeError(f"disturbance must be None, 'default' or a dict, got {type(value).__name__}")
    unknown = sorted(set(value) - set(allowed))
    if unknown:
        raise TypeError(f"unknown disturbance key(s) {unknown}; valid: {sorted(allowed)}")
    merged = dict(defaults)
    if value.get("mode") == "torque" and "amplitude" not in value:
        merged["amplitude"] = defaults.get("torque_amplitude", 0.02)
    merged.pop("torque_amplitude", None)
    merged.update(value)
    return Disturbance(**{k: v for k, v in merged.items() if k in {f.name for f in fields(Disturbance)}})
