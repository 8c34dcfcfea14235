"""Joint references of Han & Hong section IV: trapezoidal velocity and cosine.

Both go from θ = (0, 0) to the amplitude A = (57.5°, 35°) and back, repeatedly.
The paper pins neither the cosine's frequency nor the trapezoid's phases; the
defaults (SPEC section 1) are f = 0.25 Hz (peak at 2 s) and 25 % acceleration /
50 % cruise / 25 % deceleration over a 2 s move.  Each function returns the
reference angle, rate and acceleration at time t (rad, rad/s, rad/s²).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

PAPER_AMPLITUDE_DEG = (57.5, 35.0)


@dataclass(frozen=True)
class CosineReference:
    """θ_di(t) = (A_i / 2)(1 − cos 2πft)  (eq. 45, with the amplitude of section IV)."""

    amplitude_deg: tuple = PAPER_AMPLITUDE_DEG
    frequency_hz: float = 0.25

    def __post_init__(self):
        _check_amp(self.amplitude_deg)
        if not (math.isfinite(self.frequency_hz) and self.frequency_hz > 0):
            raise ValueError(f"cosine reference frequency_hz must be > 0, got {self.frequency_hz}")

    def __call__(self, t: float):
        """(θd, θ̇d, θ̈d) at time t, each a pair (joint 1, joint 2): rad, rad/s, rad/s²."""
        a1, a2 = self.amplitude_deg
        h1, h2 = math.radians(a1) / 2, math.radians(a2) / 2
        w = 2 * math.pi * self.frequency_hz
        c, s = math.cos(w * t), math.sin(w * t)
        return ((h1 * (1 - c), h2 * (1 - c)), (h1 * w * s, h2 * w * s), (h1 * w * w * c, h2 * w * w * c))


@dataclass(frozen=True)
class TrapezoidReference:
    """Trapezoidal-velocity moves 0 → A → 0 → ..., each ``move_s`` long.

    A move accelerates for ``accel_fraction`` of its time, cruises, and decelerates
    for ``decel_fraction``: v_max = A / (T (1 − (f_a + f_d)/2)).
    """

    amplitude_deg: tuple = PAPER_AMPLITUDE_DEG
    move_s: float = 2.0
    accel_fraction: float = 0.25
    decel_fraction: float = 0.25

    def __post_init__(self):
        _check_amp(self.amplitude_deg)
        if not (math.isfinite(self.move_s) and self.move_s > 0):
            raise ValueError(f"trapezoid move_s must be > 0, got {self.move_s}")
        fa, fd = self.accel_fraction, self.decel_fraction
        if not (0 < fa and 0 < fd and fa + fd <= 1):
            raise ValueError(f"trapezoid fractions need 0 < accel, 0 < decel, accel + decel <= 1; got {fa}, {fd}")

    def __call__(self, t: float):
        """(θd, θ̇d, θ̈d) at time t, each a pair (joint 1, joint 2): rad, rad/s, rad/s²."""
        A1, A2 = (math.radians(a) for a in self.amplitude_deg)
        T = self.move_s
        ta, td = self.accel_fraction * T, self.decel_fraction * T
        v = 1.0 / (T - (ta + td) / 2)            # unit displacement
        k, tau = divmod(max(t, 0.0), T)
        if tau < ta:
            s, ds, dds = 0.5 * v / ta * tau**2, v / ta * tau, v / ta
        elif tau < T - td:
            s, ds, dds = 0.5 * v * ta + v * (tau - ta), v, 0.0
        else:
            r = T - tau
            s, ds, dds = 1 - 0.5 * v / td * r**2, v / td * r, -v / td
        if int(k) % 2 == 1:                      # the move back
            s, ds, dds = 1 - s, -ds, -dds
        return (A1 * s, A2 * s), (A1 * ds, A2 * ds), (A1 * dds, A2 * dds)


REFERENCES = {"cosine": CosineReference, "trapezoid": TrapezoidReference}


def make_reference(kind: str, **kwargs):
    if kind not in REFERENCES:
        raise ValueError(f"unknown reference {kind!r}; valid: {sorted(REFERENCES)}")
    try:
        return REFERENCES[kind](**kwargs)
    except TypeError as exc:
        raise TypeError(f"{kind} reference: {exc}") from None


def _check_amp(a):
    if len(a) != 2 or not all(math.isfinite(x) for x in a):
        raise ValueError(f"reference amplitude_deg must be two finite numbers, got {a}")
