"""The PyBullet engine: one DIRECT client per env, one fixed-base planar chain.

Known traps handled here (SPEC section 5): PyBullet's default velocity motors are
disabled (they act as brakes); link damping (0.04 by default) is zeroed so the
analytic model holds; the default 100 rad/s joint-rate cap is lifted; inertias are taken from the URDF
(``URDF_USE_INERTIA_FROM_FILE``; without it Bullet recomputes them from collision
shapes); torques are re-sent before every ``stepSimulation`` (a TORQUE_CONTROL
force lasts one call).  Viscous friction is PyBullet's joint damping
(τ = −f·q̇, applied inside the step).  The ankle stop is the URDF joint limit
(Bullet's hard limit constraint).  PyBullet's banner lines (``argv[0]=``,
``pybullet build time``) are filtered out at the fd level (:mod:`._quiet`).
"""
from __future__ import annotations

import functools
from typing import Callable, Sequence

import numpy as np

from ._quiet import quiet_fds
from .base import ChainSpec, World

with quiet_fds(("pybullet build time",)):
    import pybullet as pb
    from pybullet_utils import bullet_client

__all__ = ["PyBulletWorld", "MAX_JOINT_RATE"]

MAX_JOINT_RATE = 1e4  # rad/s
_BANNERS = ("argv[0]=", "pybullet build time")


class PyBulletWorld(World):
    """One robot in its own PyBullet client.

    Parameters
    ----------
    spec : ChainSpec           the robot (written as URDF by :mod:`envs.urdf`)
    physics_dt : float         s, the physics step
    """

    engine = "pybullet"

    def __init__(self, spec: ChainSpec, physics_dt: float):
        from ..urdf import spec_urdf, write_cached
        super().__init__(spec, physics_dt)
        self.path = write_cached(spec_urdf(spec))
        self.g = float(spec.g)
        self.friction = tuple(float(f) for f in spec.friction)
        with quiet_fds(_BANNERS):
            self.client = bullet_client.BulletClient(connection_mode=pb.DIRECT)
        cid = self.cid = self.client._client
        # hot-path calls bound once, bypassing BulletClient's per-call partial()
        self._step = functools.partial(pb.stepSimulation, physicsClientId=cid)
        self._set = functools.partial(pb.setJointMotorControlArray, controlMode=pb.TORQUE_CONTROL,
                                      physicsClientId=cid)
        self._get = functools.partial(pb.getJointState, physicsClientId=cid)
        self._gets = functools.partial(pb.getJointStates, physicsClientId=cid)
        self.body = -1
        self._last = None  # the joint state last read by state_lists(), while nothing has moved since
        self._saved = None  # the saved state of the freshly built world
        self.load()

    def load(self) -> None:
        """Back to the freshly built world: the same call gives the same state, bit for bit.

        The first call builds it (resetSimulation, loadURDF, dynamics settings) and saves
        the state; later calls restore that saved state (``restoreState``: 50x cheaper than
        a rebuild, and the traces stay bit-identical to a rebuild's, tests/test_envs.py).
        """
        self._last = None
        if self._saved is not None:
            self.client.restoreState(self._saved)
            return
        self._build()
        self._saved = self.client.saveState()

    def _build(self) -> None:
        c = self.client
        c.resetSimulation()
        c.setGravity(0, 0, -self.g)
        c.setTimeStep(self.physics_dt)
        c.setPhysicsEngineParameter(numSubSteps=0, deterministicOverlappingPairs=1)
        self.body = c.loadURDF(self.path, useFixedBase=True, flags=pb.URDF_USE_INERTIA_FROM_FILE)
        n = c.getNumJoints(self.body)
        if n != self.n:
            raise ValueError(f"URDF has {n} joints but the spec has {self.n}")
        c.setJointMotorControlArray(self.body, self.joints, pb.VELOCITY_CONTROL, forces=[0.0] * self.n)
        for link in [-1] + self.joints:
            c.changeDynamics(self.body, link, linearDamping=0.0, angularDamping=0.0)
        for j, f in zip(self.joints, self.friction):
            # PyBullet caps joint rates at 100 rad/s by default: lift the cap so a blow-up is seen
            # two calls: given together with maxJointVelocity, jointDamping is ignored (measured)
            c.changeDynamics(self.body, j, maxJointVelocity=MAX_JOINT_RATE)
            c.changeDynamics(self.body, j, jointDamping=f)

    def reset_state(self, q: Sequence[float], qd: Sequence[float]) -> None:
        self._last = None
        for j in self.joints:
            self.client.resetJointState(self.body, j, float(q[j]), float(qd[j]))

    def set_torques(self, tau: Sequence[float]) -> None:
        """Torques (N·m) for every joint, for the next ``step`` only."""
        self._set(self.body, self.joints, forces=tau)

    def step(self) -> None:
        self._last = None
        self._step()

    def run(self, tau: list, n_sub: int, servo: Callable | None, dj: int | None, t0: float) -> None:
        # direct PyBullet calls (no partial()): exactly the calls a bare loop makes
        body, joints, cid, mode = self.body, self.joints, self.cid, pb.TORQUE_CONTROL
        put, step, get, dt = pb.setJointMotorControlArray, pb.stepSimulation, pb.getJointState, self.physics_dt
        if dj is None:
            for _ in range(n_sub):
                put(body, joints, mode, forces=tau, physicsClientId=cid)
                step(physicsClientId=cid)
        else:
            last = self._last
            if last is not None:  # nothing moved since the last full read: the servo's first sample is in it
                tau[dj] = servo(t0, last[0][dj], last[1][dj])
                put(body, joints, mode, forces=tau, physicsClientId=cid)
                step(physicsClientId=cid)
            for k in range(0 if last is None else 1, n_sub):
                s = get(body, dj, physicsClientId=cid)
                tau[dj] = servo(t0 + k * dt, s[0], s[1])
                put(body, joints, mode, forces=tau, physicsClientId=cid)
                step(physicsClientId=cid)
        self._last = None

    def joint_state(self, j: int) -> tuple[float, float]:
        s = self._get(self.body, j)
        return s[0], s[1]

    def state_lists(self) -> tuple[list[float], list[float]]:
        """Joint angles and rates as Python lists (the hot path)."""
        states = self._gets(self.body, self.joints)
        last = self._last = [s[0] for s in states], [s[1] for s in states]
        return last

    def com(self, link: int) -> np.ndarray:
        """World position (x, z) of a link's centre of mass, m."""
        pos = self.client.getLinkState(self.body, link, computeForwardKinematics=1)[0]
        return np.array([pos[0], pos[2]])

    def mass_matrix(self, q) -> np.ndarray:
        """PyBullet's joint-space mass matrix at q (for the tests), kg·m²."""
        return np.array(pb.calculateMassMatrix(self.body, [float(x) for x in q], physicsClientId=self.cid))

    def render(self, width: int, height: int, target: Sequence[float], distance: float) -> np.ndarray:
        """An RGB image (height, width, 3) from the −y side, TinyRenderer (headless)."""
        c = self.client
        view = c.computeViewMatrix(cameraEyePosition=[target[0], -distance, target[2]],
                                   cameraTargetPosition=list(target), cameraUpVector=[0, 0, 1])
        proj = c.computeProjectionMatrixFOV(fov=45, aspect=width / height, nearVal=0.05, farVal=10.0)
        img = c.getCameraImage(width, height, view, proj, renderer=pb.ER_TINY_RENDERER,
                               lightDirection=[0.3, -1, 0.8])
        rgba = np.reshape(np.asarray(img[2], dtype=np.uint8), (height, width, 4))
        return rgba[:, :, :3].copy()

    def rebuild(self, spec: ChainSpec) -> bool:
        """Load another chain into the same physics client (a new client costs ~13 ms, this ~4 ms)."""
        from ..urdf import spec_urdf, write_cached
        World.__init__(self, spec, self.physics_dt)
        self.path = write_cached(spec_urdf(spec))
        self.g = float(spec.g)
        self.friction = tuple(float(f) for f in spec.friction)
        if self._saved is not None:
            self.client.removeState(self._saved)
        self._saved = None
        self.load()
        return True

    def close(self) -> None:
        try:
            self.client.disconnect()
        except Exception:  # already gone
            pass
