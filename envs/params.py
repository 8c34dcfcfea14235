"""The papers' parameter tables as frozen dataclasses.

Units are SI and carried in the field comments: kg, m, kg·m², N·m, N·m·s/rad.
Every robot is a planar serial chain in the vertical plane; a link is described by
its mass, length, centre-of-mass distance from its joint (along the link) and its
inertia about the centre of mass (what PyBullet and the analytic model use).

Sources
-------
* Arm: Han & Hong (1998), section IV and eq. (40): uniform rods, CoM at mid-link,
  inertia about the joint m·l²/3, i.e. m·l²/12 about the CoM.
* Pendulum: Nam & Yi, Table 1.  The printed inertias are read as *about the joint
  axis* (SPEC section 2); ``inertia_reading="com"`` keeps the other reading.
* Disturbance links: SPEC section 3 (arm payload) and Nam & Yi section 3 (link 3).
"""
from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

G_STANDARD = 9.81  # m/s², the paper's lumped parameters a4, a5 imply g ≈ 9.8


@dataclass(frozen=True)
class Link:
    """One rigid link of a planar chain.

    Attributes
    ----------
    mass : float        kg
    length : float      m, joint to the next joint (or tip)
    com : float         m, joint to the centre of mass, along the link
    inertia_com : float kg·m², about the centre of mass, axis normal to the plane
    """

    mass: float
    length: float
    com: float
    inertia_com: float

    def __post_init__(self):
        for name in ("mass", "length", "com", "inertia_com"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise ValueError(f"Link.{name} must be a finite number, got {v!r}")
        if self.mass <= 0:
            raise ValueError(f"Link.mass must be > 0 kg, got {self.mass}")
        if self.length <= 0:
            raise ValueError(f"Link.length must be > 0 m, got {self.length}")
        if self.com < 0:
            raise ValueError(f"Link.com must be >= 0 m, got {self.com}")
        if self.inertia_com <= 0:
            raise ValueError(f"Link.inertia_com must be > 0 kg·m², got {self.inertia_com}")

    @property
    def inertia_joint(self) -> float:
        """Inertia about the joint axis (parallel-axis theorem), kg·m²."""
        return self.inertia_com + self.mass * self.com**2


def rod(mass: float, length: float) -> Link:
    """A uniform rod: CoM at mid-link, I_com = m l² / 12."""
    return Link(mass=mass, length=length, com=length / 2, inertia_com=mass * length**2 / 12)


def _replace_checked(obj, overrides: Mapping[str, Any], what: str):
    valid = [f.name for f in dataclasses.fields(obj)]
    unknown = sorted(set(overrides) - set(valid))
    if unknown:
        raise TypeError(f"unknown {what} parameter(s) {unknown}; valid: {valid}")
    return dataclasses.replace(obj, **dict(overrides))


# --------------------------------------------------------------------------- arm
@dataclass(frozen=True)
class ArmParams:
    """Han & Hong (1998) two-link manipulator, section IV.

    Angles: θ1 from the horizontal, θ2 relative to link 1 (θ = 0: arm stretched
    horizontally).  Both joints torque-actuated.
    """

    m1: float = 15.91          # kg
    m2: float = 11.36          # kg
    l1: float = 0.432          # m
    l2: float = 0.432          # m
    g: float = G_STANDARD      # m/s²
    friction: tuple = (0.0, 0.0)          # N·m·s/rad, viscous, per joint
    torque_limit: tuple = (250.0, 120.0)  # N·m, |τ| ≤ limit; action ±1 maps to ±limit

    def __post_init__(self):
        _check_common(self, ("m1", "m2", "l1", "l2", "g"), n_joints=2)

    def links(self) -> tuple[Link, ...]:
        """Uniform rods (eq. 40: inertia about the joint m·l²/3)."""
        return (rod(self.m1, self.l1), rod(self.m2, self.l2))

    def lumped(self) -> dict[str, float]:
        """The lumped parameters a1..a5 of eq. (40)-(43)."""
        m1, m2, l1, l2, g = self.m1, self.m2, self.l1, self.l2, self.g
        return {
            "a1": m1 * l1**2 / 3 + m2 * l2**2 / 3 + m2 * l1**2,
            "a2": m2 * l1 * l2,
            "a3": m2 * l2**2 / 3,
            "a4": (m1 / 2 + m2) * g * l1,
            "a5": m2 * g * l2 / 2,
        }

    def replace(self, **overrides) -> "ArmParams":
        return _replace_checked(self, overrides, "ArmParams")


@dataclass(frozen=True)
class PayloadParams:
    """The arm's disturbance link: a uniform rod on a servo at the tip (SPEC section 3)."""

    mass: float = 2.0      # kg
    length: float = 0.2    # m (CoM at length/2 = 0.1 m)

    def __post_init__(self):
        _positive(self, ("mass", "length"))

    def link(self) -> Link:
        return rod(self.mass, self.length)


# ---------------------------------------------------------------------- pendulum
_TABLE1 = {
    # link: (length m, CoG from joint m, mass kg, inertia kg·m² as printed)
    1: (0.195, 0.156, 0.449, 0.0132),
    2: (0.19, 0.151, 0.271, 0.0076),
    3: (0.165, 0.0825, 0.137, 0.0037),
}


@dataclass(frozen=True)
class PendulumParams:
    """Nam & Yi double inverted pendulum with the disturbance link (Table 1).

    Angles: θ1 from the horizontal (upright = 90°), θ2 of link 2 relative to
    link 1, θ3 of link 3 relative to link 2.  Joint 1 is passive with a hard stop
    at ±``ankle_limit`` about the vertical; joint 2 is torque-actuated (motor M1);
    joint 3 is driven by the disturbance servo (motor M2).

    ``inertia_reading`` says how Table 1's inertias are read: ``"joint"``
    (default, SPEC: about the joint axis, so I_com = I − m·lc²) or ``"com"``
    (as printed, about the centre of mass).
    """

    l1: float = _TABLE1[1][0]     # m
    l2: float = _TABLE1[2][0]     # m
    l3: float = _TABLE1[3][0]     # m
    lc1: float = _TABLE1[1][1]    # m
    lc2: float = _TABLE1[2][1]    # m
    lc3: float = _TABLE1[3][1]    # m
    m1: float = _TABLE1[1][2]     # kg
    m2: float = _TABLE1[2][2]     # kg
    m3: float = _TABLE1[3][2]     # kg
    I1: float = _TABLE1[1][3]     # kg·m², as printed in Table 1
    I2: float = _TABLE1[2][3]     # kg·m²
    I3: float = _TABLE1[3][3]     # kg·m²
    inertia_reading: str = "joint"
    g: float = G_STANDARD         # m/s²
    ankle_limit_deg: float = 10.0  # deg, hard stop about the vertical
    friction: tuple = (0.002, 0.002)  # N·m·s/rad viscous at joints 1, 2 (f1, f2: not given)
    torque_limit: tuple = (2.0,)   # N·m on joint 2 (motor M1)
    servo_torque_limit: float = 1.0  # N·m, motor M2 (the disturbance servo)

    def __post_init__(self):
        _check_common(self, ("l1", "l2", "l3", "lc1", "lc2", "lc3", "m1", "m2", "m3",
                             "I1", "I2", "I3", "g", "servo_torque_limit"), n_joints=1, n_friction=2)
        if self.inertia_reading not in ("joint", "com"):
            raise ValueError(f"inertia_reading must be 'joint' or 'com', got {self.inertia_reading!r}")
        if not 0 < self.ankle_limit_deg < 90:
            raise ValueError(f"ankle_limit_deg must be in (0, 90), got {self.ankle_limit_deg}")
        for i in (1, 2, 3):
            lc, l = getattr(self, f"lc{i}"), getattr(self, f"l{i}")
            if lc > l:
                raise ValueError(f"lc{i} = {lc} m exceeds l{i} = {l} m")
        self.links()  # raises if an inertia comes out non-positive

    def links(self) -> tuple[Link, ...]:
        return _pendulum_links(self)

    @property
    def ankle_limit(self) -> float:
        """Hard stop half-range about the vertical, rad."""
        return math.radians(self.ankle_limit_deg)

    def replace(self, **overrides) -> "PendulumParams":
        return _replace_checked(self, overrides, "PendulumParams")


@functools.lru_cache(maxsize=256)
def _pendulum_links(p: "PendulumParams") -> tuple[Link, ...]:
    out = []
    for i in (1, 2, 3):
        m, l, lc, I = (getattr(p, f"{k}{i}") for k in ("m", "l", "lc", "I"))
        icom = I - m * lc**2 if p.inertia_reading == "joint" else I
        if icom <= 0:
            raise ValueError(
                f"link {i}: inertia about the CoM comes out {icom:.3g} kg·m² "
                f"(I{i} = {I} read about the joint, m·lc² = {m * lc**2:.3g})")
        out.append(Link(mass=m, length=l, com=lc, inertia_com=icom))
    return tuple(out)


# ------------------------------------------------------------------- validation
def _positive(obj, names):
    for n in names:
        v = getattr(obj, n)
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(f"{type(obj).__name__}.{n} must be a finite number > 0, got {v!r}")


def _check_common(obj, positive, n_joints, n_friction=None):
    _positive(obj, positive)
    n_friction = n_joints if n_friction is None else n_friction
    fr, tl = tuple(obj.friction), tuple(obj.torque_limit)
    if len(fr) != n_friction or any(not math.isfinite(f) or f < 0 for f in fr):
        raise ValueError(f"{type(obj).__name__}.friction must be {n_friction} finite values >= 0, got {fr}")
    if len(tl) != n_joints or any(not math.isfinite(t) or t <= 0 for t in tl):
        raise ValueError(f"{type(obj).__name__}.torque_limit must be {n_joints} finite values > 0, got {tl}")
    object.__setattr__(obj, "friction", tuple(float(f) for f in fr))
    object.__setattr__(obj, "torque_limit", tuple(float(t) for t in tl))
