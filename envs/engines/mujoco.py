"""The MuJoCo engine: the chain as MJCF (:mod:`envs.mjcf`), one MjModel/MjData per env.

Torques are MuJoCo's applied generalized forces (``qfrc_applied``), held for one
``mj_step``, re-set before every step like PyBullet's; the disturbance servo is
evaluated in Python at every physics step from the joint state, exactly as in
PyBullet (no MuJoCo actuator: the same clipped PD law, the same time samples).
Viscous friction is the joint's ``damping``; the ankle stop a joint limit.
Integrators: ``"RK4"`` (default: 4th order, the analytic model to ~1e-11 rad),
``"Euler"`` (semi-implicit, damping implicit: first order like PyBullet's) or
``"implicitfast"``.  MuJoCo runs single-threaded and is deterministic: the same
calls give the same numbers, bit for bit.

A diverging simulation is the env's to flag (``info["diverged"]``): the MJCF disables
MuJoCo's auto-reset (``<flag autoreset="disable"/>``), which would otherwise put the
model back at its reference pose on a NaN, infinite or huge acceleration and let the
episode run on as if nothing had happened; the bad state stays in ``qpos``/``qvel``
where the env's check sees it.  MuJoCo's warnings ("Nan, Inf or huge value in QACC ...
The simulation is unstable") go to the Python logger ``envs.engines.mujoco`` at INFO
level instead of to stdout and a ``MUJOCO_LOG.TXT`` in the working directory
(:func:`install_warning_handler`, at import, unless a handler is already installed).

Rendering needs an OpenGL context: when ``MUJOCO_GL`` is unset and there is no
display, :func:`envs.engines.headless_gl_default` sets it to ``egl`` before MuJoCo is
first imported (headless GPU or Mesa EGL; it must precede any ``import mujoco``); the
model draws without shadows or multisampling, 1-3 ms a frame on Mesa's software
renderer (measured, llvmpipe).  If no GL can be had, :meth:`MuJoCoWorld.render` raises
:class:`EngineError` (rendering only: stepping needs no GL).
"""
from __future__ import annotations

import logging
import os
from typing import Callable, Sequence

import numpy as np

from .base import ChainSpec, EngineError, World

from . import headless_gl_default

headless_gl_default()

try:
    import mujoco
except ImportError as exc:  # pragma: no cover - depends on the install
    raise EngineError(f"engine='mujoco' needs the mujoco package (pip install mujoco; see requirements.txt): {exc}") from exc

__all__ = ["MuJoCoWorld", "install_warning_handler"]

log = logging.getLogger(__name__)


def _log_warning(msg: str) -> None:
    log.info("MuJoCo: %s", msg)


def install_warning_handler() -> None:
    """Send MuJoCo's warnings (``mju_warning``) to the ``envs.engines.mujoco`` logger.

    Without a handler MuJoCo prints each warning and appends it to ``MUJOCO_LOG.TXT`` in
    the working directory.  A handler the user installed (``mujoco.set_mju_user_warning``)
    is kept.  The handler is process-wide, as MuJoCo's callbacks are.
    """
    if mujoco.get_mju_user_warning() is None:
        mujoco.set_mju_user_warning(_log_warning)


install_warning_handler()


class MuJoCoWorld(World):
    """One robot in its own MuJoCo model and data.

    Parameters
    ----------
    spec : ChainSpec       the robot (written as MJCF by :mod:`envs.mjcf`)
    physics_dt : float     s, the physics step (MuJoCo's ``timestep``)
    integrator : str       "RK4" (default), "Euler" or "implicitfast"
    """

    engine = "mujoco"

    def __init__(self, spec: ChainSpec, physics_dt: float, integrator: str = "RK4"):
        from ..mjcf import spec_mjcf
        super().__init__(spec, physics_dt)
        self.integrator = integrator
        self.xml = spec_mjcf(spec, physics_dt, integrator)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        if self.model.nv != self.n:
            raise ValueError(f"MJCF has {self.model.nv} joints but the spec has {self.n}")
        self.data = mujoco.MjData(self.model)
        self._renderer = None
        self._bind()

    def _bind(self) -> None:
        d = self.data
        # views into MjData's buffers, taken once (each attribute access builds a new array)
        self._qpos, self._qvel, self._qfrc = d.qpos, d.qvel, d.qfrc_applied

    def load(self) -> None:
        """Back to the freshly built state (``mj_resetData``): bit for bit the same."""
        mujoco.mj_resetData(self.model, self.data)
        mujoco.mj_forward(self.model, self.data)

    def reset_state(self, q: Sequence[float], qd: Sequence[float]) -> None:
        self._qpos[:] = [float(x) for x in q[: self.n]]
        self._qvel[:] = [float(x) for x in qd[: self.n]]
        self._qfrc[:] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def set_torques(self, tau: Sequence[float]) -> None:
        """Torques (N·m) for every joint, for the next ``step`` only."""
        self._qfrc[:] = tau

    def step(self) -> None:
        mujoco.mj_step(self.model, self.data)

    def run(self, tau: list, n_sub: int, servo: Callable | None, dj: int | None, t0: float) -> None:
        m, d, qfrc, step = self.model, self.data, self._qfrc, mujoco.mj_step
        qfrc[:] = tau
        if dj is None:
            step(m, d, n_sub)  # constant torque over the period: qfrc_applied persists across steps
            return
        qpos, qvel, dt = self._qpos, self._qvel, self.physics_dt
        for k in range(n_sub):
            qfrc[dj] = servo(t0 + k * dt, qpos.item(dj), qvel.item(dj))
            step(m, d)

    def joint_state(self, j: int) -> tuple[float, float]:
        return self._qpos.item(j), self._qvel.item(j)

    def state_lists(self) -> tuple[list[float], list[float]]:
        return self._qpos.tolist(), self._qvel.tolist()

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        return self._qpos.copy(), self._qvel.copy()

    def com(self, link: int) -> np.ndarray:
        """World position (x, z) of a link's centre of mass (``xipos``), m."""
        mujoco.mj_kinematics(self.model, self.data)
        p = self.data.xipos[link + 1]
        return np.array([p[0], p[2]])

    def mass_matrix(self, q=None) -> np.ndarray:
        """MuJoCo's dense joint-space mass matrix (``mj_fullM``) at the current state, kg·m²."""
        M = np.zeros((self.model.nv, self.model.nv))
        mujoco.mj_fullM(self.model, self.data, M)  # MuJoCo >= 3.4 signature (m, d, dst)
        return M

    def render(self, width: int, height: int, target: Sequence[float], distance: float) -> np.ndarray:
        """An RGB image (height, width, 3) from the −y side (``mujoco.Renderer``; needs OpenGL)."""
        from ..mjcf import OFFSCREEN
        if width > OFFSCREEN[0] or height > OFFSCREEN[1]:
            raise EngineError(f"render_size ({width}, {height}) exceeds MuJoCo's offscreen buffer {OFFSCREEN} "
                              f"(envs.mjcf.OFFSCREEN)")
        if self._renderer is None or (self._renderer.width, self._renderer.height) != (width, height):
            try:
                self._renderer = mujoco.Renderer(self.model, height=height, width=width)
            except Exception as exc:
                raise EngineError(
                    f"MuJoCo rendering needs an OpenGL context (MUJOCO_GL={os.environ.get('MUJOCO_GL')!r}); "
                    f"set MUJOCO_GL=egl or osmesa, or use render_mode=None: {exc}") from exc
            self._camera = mujoco.MjvCamera()
        cam = self._camera
        cam.lookat[:] = target
        cam.distance, cam.azimuth, cam.elevation = distance, 90.0, 0.0
        mujoco.mj_forward(self.model, self.data)
        self._renderer.update_scene(self.data, camera=cam)
        return self._renderer.render().copy()

    def close(self) -> None:
        if self._renderer is not None:
            try:
                self._renderer.close()
            except Exception:  # already gone
                pass
            self._renderer = None
