"""Physics engines behind one interface (:mod:`envs.engines.base`).

``make_world(engine, spec, physics_dt, **engine_opts)`` returns a world of the
named engine: ``"pybullet"`` (default), ``"mujoco"`` (``integrator=`` "RK4",
"Euler" or "implicitfast") or ``"analytic"`` (the chain model of :mod:`envs.models`, RK4,
compiled: :mod:`envs.engines.analytic`, the vector envs' engine).  The env classes call only this and the interface.
"""
from __future__ import annotations

import os

from .base import ChainSpec, EngineError, World, arm_spec, fov_distance, pendulum_spec

__all__ = ["headless_gl_default", "ENGINES", "RUN_ENGINE", "ENGINE_OPTIONS", "make_world", "check_engine", "ChainSpec", "EngineError", "World",
           "arm_spec", "pendulum_spec", "fov_distance"]

ENGINES = ("pybullet", "mujoco", "analytic")
#: the physics of ``python -m eval`` and ``python -m train`` when none is asked for (``--engine``): the
#: analytic engine, whose vector envs run a batch of episodes as arrays (docs/engines.md: the decision and
#: its data).  ``gym.make``'s own default stays ``"pybullet"`` (:data:`envs.base.COMMON_DEFAULTS`).
RUN_ENGINE = "analytic"


def headless_gl_default() -> None:
    """MUJOCO_GL=egl when it is unset and there is no display (MuJoCo reads it once, on import)."""
    if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
        os.environ["MUJOCO_GL"] = "egl"


headless_gl_default()
ENGINE_OPTIONS = {"pybullet": {}, "mujoco": {"integrator": ("RK4", "Euler", "implicitfast")}, "analytic": {}}
DEFAULT_INTEGRATOR = "RK4"


def check_engine(engine, integrator) -> dict:
    """Validate ``engine`` and its options; return the options to pass to the world."""
    if engine not in ENGINES:
        raise ValueError(f"unknown engine {engine!r}; valid: {list(ENGINES)}")
    if engine in ("pybullet", "analytic"):
        if integrator is not None:
            raise ValueError(f"integrator= is a MuJoCo option ({engine} has one integrator); "
                             f"got integrator={integrator!r} with engine={engine!r}")
        return {}
    integrator = DEFAULT_INTEGRATOR if integrator is None else integrator
    valid = ENGINE_OPTIONS["mujoco"]["integrator"]
    if integrator not in valid:
        raise ValueError(f"unknown MuJoCo integrator {integrator!r}; valid: {list(valid)}")
    return {"integrator": integrator}


def make_world(engine: str, spec: ChainSpec, physics_dt: float, integrator: str | None = None) -> World:
    """A world of the named engine for the chain ``spec`` (options checked by :func:`check_engine`)."""
    opts = check_engine(engine, integrator)
    if engine == "pybullet":
        from .pybullet import PyBulletWorld
        return PyBulletWorld(spec, physics_dt)
    if engine == "analytic":
        try:
            from .analytic import AnalyticWorld
        except ImportError as exc:  # pragma: no cover - depends on the install
            raise EngineError(f"engine='analytic' needs numba (see requirements.txt): {exc}") from exc
        return AnalyticWorld(spec, physics_dt)
    try:
        from .mujoco import MuJoCoWorld
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise EngineError(f"engine='mujoco' needs the mujoco package (see requirements.txt): {exc}") from exc
    return MuJoCoWorld(spec, physics_dt, **opts)
