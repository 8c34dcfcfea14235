"""The one engine interface: what an env needs from a physics engine.

An env describes its robot as a :class:`ChainSpec` (built from the parameter
tables of :mod:`envs.params`) and asks :func:`envs.engines.make_world` for a
:class:`World`; it never imports an engine itself.  A world holds one fixed-base
planar chain whose joint positions *are* the papers' angles (see
:mod:`envs.urdf`), steps it at a fixed physics step and applies joint torques
that last one physics step.

The interface
-------------
=====================================  =========================================================
``World(spec, physics_dt, **opts)``    build the model from the spec (the engine's own format)
``load()``                             back to the freshly built state, bit for bit
``reset_state(q, qd)``                 set joint angles (rad) and rates (rad/s)
``set_torques(tau)``                   joint torques (N·m, one per joint) for the next step only
``step()``                             one physics step
``run(tau, n_sub, servo, dj, t0)``     ``n_sub`` steps under ``tau``, the servo joint ``dj`` (or
                                       None) re-evaluated at every step: ``tau[dj] = servo(t, q, q̇)``
``joint_state(j)``                     (q, q̇) of one joint
``state()`` / ``state_lists()``        all joints' angles and rates (arrays / lists)
``com(link)``                          world (x, z) of a link's centre of mass, m
``render(w, h, target, distance)``     an RGB image (h, w, 3) seen from −y
``close()``                            free the engine's resources
``rebuild(spec)``                      optional: the same world for another chain (True if done)
=====================================  =========================================================

``run`` is the hot path (one call per control step); an engine may override it
with a faster loop that makes exactly the same calls in the same order.  An engine
whose world says ``control_steps = True`` (the analytic one) also takes whole control
steps, servo, lag and pulse included: ``configure(actuated, servo_joint, servo_row,
lag_s, pulse, n_sub)`` at each reset, then ``control_step(tau_cmd, t0)`` returning the
mean applied torques (:mod:`envs.engines.analytic`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from ..params import ArmParams, Link, PayloadParams, PendulumParams

__all__ = ["ChainSpec", "World", "EngineError", "arm_spec", "pendulum_spec", "fov_distance"]


class EngineError(RuntimeError):
    """An engine cannot be made (unknown name, not installed, no OpenGL for rendering)."""


@dataclass(frozen=True)
class ChainSpec:
    """A fixed-base planar chain as every engine needs it.

    Attributes
    ----------
    name : str
    links : tuple of Link                 mass kg, length m, com m, inertia_com kg·m²
    joint_names : tuple of str
    limits : tuple of (lo, hi) rad or None per joint (None: continuous)
    friction : tuple of float              N·m·s/rad per joint, viscous (τ = −f·q̇)
    g : float                              m/s², along −z
    radius : float                         m, the links' drawn radius
    base_size : float                      m, the drawn base plate
    """

    name: str
    links: tuple
    joint_names: tuple
    limits: tuple
    friction: tuple
    g: float
    radius: float
    base_size: float

    def __post_init__(self):
        n = len(self.links)
        for field, v in (("joint_names", self.joint_names), ("limits", self.limits), ("friction", self.friction)):
            if len(v) != n:
                raise ValueError(f"ChainSpec.{field} needs {n} entries (one per link), got {len(v)}")
        if not all(isinstance(L, Link) for L in self.links):
            raise TypeError("ChainSpec.links must be envs.params.Link objects")

    @property
    def n(self) -> int:
        return len(self.links)


class World:
    """Base class of the engines' worlds (see the module docstring).

    Subclasses implement ``load``, ``reset_state``, ``set_torques``, ``step``,
    ``joint_state``, ``state_lists``, ``com``, ``render`` and ``close``; ``run``
    and ``state`` are built on them here.
    """

    engine = "abstract"
    n: int

    def __init__(self, spec: ChainSpec, physics_dt: float):
        self.spec = spec
        self.physics_dt = float(physics_dt)
        self.n = spec.n
        self.joints = list(range(self.n))

    def load(self) -> None:  # pragma: no cover - interface
        raise NotImplementedError

    def reset_state(self, q: Sequence[float], qd: Sequence[float]) -> None:  # pragma: no cover
        raise NotImplementedError

    def set_torques(self, tau: Sequence[float]) -> None:  # pragma: no cover
        raise NotImplementedError

    def step(self) -> None:  # pragma: no cover
        raise NotImplementedError

    def joint_state(self, j: int) -> tuple[float, float]:  # pragma: no cover
        raise NotImplementedError

    def state_lists(self) -> tuple[list[float], list[float]]:  # pragma: no cover
        raise NotImplementedError

    def com(self, link: int) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    def render(self, width: int, height: int, target: Sequence[float], distance: float) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    def close(self) -> None:  # pragma: no cover
        raise NotImplementedError

    def rebuild(self, spec: ChainSpec) -> bool:
        """Rebuild this world in place for another chain (a randomized plant); False if the engine cannot.

        The caller then closes it and makes a new world.  After a rebuild the world is as a new
        world of ``spec`` would be, bit for bit (tests/test_randomization.py).
        """
        return False

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint angles (rad) and rates (rad/s) of every joint, as arrays."""
        q, qd = self.state_lists()
        return np.array(q), np.array(qd)

    def run(self, tau: list, n_sub: int, servo: Callable | None, dj: int | None, t0: float) -> None:
        """``n_sub`` physics steps under ``tau`` (a list, one per joint; ``tau[dj]`` is overwritten)."""
        dt = self.physics_dt
        for k in range(n_sub):
            if dj is not None:
                q, qd = self.joint_state(dj)
                tau[dj] = servo(t0 + k * dt, q, qd)
            self.set_torques(tau)
            self.step()


def fov_distance(extent: float) -> float:
    """Camera distance that fits ``extent`` metres in a 45° field of view."""
    return extent / (2 * math.tan(math.radians(22.5)))


def arm_spec(p: ArmParams, payload: PayloadParams | None) -> ChainSpec:
    """Han & Hong's arm (plus the payload link on its servo joint, friction-free)."""
    links = p.links() + ((payload.link(),) if payload is not None else ())
    names = ("shoulder", "elbow", "payload")[: len(links)]
    friction = tuple(p.friction) + ((0.0,) if payload is not None else ())
    return ChainSpec("two_link_arm" + ("_payload" if payload else ""), links, names, (None,) * len(links),
                     friction, p.g, radius=0.03, base_size=0.15)


def pendulum_spec(p: PendulumParams) -> ChainSpec:
    """Nam & Yi's pendulum: the ankle's hard stop at 90° ± ``ankle_limit``; f1, f2 on joints 1, 2."""
    up, lim = math.pi / 2, p.ankle_limit
    return ChainSpec("double_inverted_pendulum", p.links(), ("ankle", "m1", "m2"),
                     ((up - lim, up + lim), None, None), tuple(p.friction) + (0.0,), p.g,
                     radius=0.008, base_size=0.12)
