"""A thin PyBullet world: one DIRECT client per env, one fixed-base planar chain.

Known traps handled here (SPEC section 5): PyBullet's default velocity motors are
disabled (they act as brakes); link damping (0.04 by default) is zeroed so the
analytic model holds; the default 100 rad/s joint-rate cap is lifted; inertias are taken from the URDF
(``URDF_USE_INERTIA_FROM_FILE``; without it Bullet recomputes them from collision
shapes); torques are re-sent before every ``stepSimulation`` (a TORQUE_CONTROL
force lasts one call).  Viscous friction is PyBullet's joint damping
(τ = −f·q̇, applied inside the step).
"""
from __future__ import annotations

import functools
import math
from typing import Sequence

import numpy as np
import pybullet as pb
from pybullet_utils import bullet_client

from .urdf import write_cached


MAX_JOINT_RATE = 1e4  # rad/s


class World:
    """One robot in its own PyBullet client.

    Parameters
    ----------
    urdf_text : str          the robot (see :mod:`envs.urdf`)
    physics_dt : float       s, the physics step
    g : float                m/s²
    friction : sequence      N·m·s/rad per joint (joint damping)
    """

    def __init__(self, urdf_text: str, physics_dt: float, g: float, friction: Sequence[float]):
        self.path = write_cached(urdf_text)
        self.physics_dt = float(physics_dt)
        self.g = float(g)
        self.friction = tuple(float(f) for f in friction)
        self.client = bullet_client.BulletClient(connection_mode=pb.DIRECT)
        cid = self.cid = self.client._client
        # hot-path calls bound once, bypassing BulletClient's per-call partial()
        self._step = functools.partial(pb.stepSimulation, physicsClientId=cid)
        self._set = functools.partial(pb.setJointMotorControlArray, controlMode=pb.TORQUE_CONTROL,
                                      physicsClientId=cid)
        self._get = functools.partial(pb.getJointState, physicsClientId=cid)
        self._gets = functools.partial(pb.getJointStates, physicsClientId=cid)
        self.body = -1
        self.load()

    def load(self) -> None:
        """(Re)build the world from scratch: the same call gives the same state, bit for bit."""
        c = self.client
        c.resetSimulation()
        c.setGravity(0, 0, -self.g)
        c.setTimeStep(self.physics_dt)
        c.setPhysicsEngineParameter(numSubSteps=0, deterministicOverlappingPairs=1)
        self.body = c.loadURDF(self.path, useFixedBase=True, flags=pb.URDF_USE_INERTIA_FROM_FILE)
        self.n = c.getNumJoints(self.body)
        if self.n != len(self.friction):
            raise ValueError(f"URDF has {self.n} joints but {len(self.friction)} friction values were given")
        self.joints = list(range(self.n))
        c.setJointMotorControlArray(self.body, self.joints, pb.VELOCITY_CONTROL, forces=[0.0] * self.n)
        for link in [-1] + self.joints:
            c.changeDynamics(self.body, link, linearDamping=0.0, angularDamping=0.0)
        for j, f in zip(self.joints, self.friction):
            # PyBullet caps joint rates at 100 rad/s by default: lift the cap so a blow-up is seen
            # two calls: given together with maxJointVelocity, jointDamping is ignored (measured)
            c.changeDynamics(self.body, j, maxJointVelocity=MAX_JOINT_RATE)
            c.changeDynamics(self.body, j, jointDamping=f)

    def reset_state(self, q: Sequence[float], qd: Sequence[float]) -> None:
        for j in self.joints:
            self.client.resetJointState(self.body, j, float(q[j]), float(qd[j]))

    def set_torques(self, tau: Sequence[float]) -> None:
        """Torques (N·m) for every joint, for the next ``step`` only."""
        self._set(self.body, self.joints, forces=tau)

    def step(self) -> None:
        self._step()

    def joint_state(self, j: int) -> tuple[float, float]:
        s = self._get(self.body, j)
        return s[0], s[1]

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint angles (rad) and rates (rad/s) of every joint."""
        states = self._gets(self.body, self.joints)
        return (np.array([s[0] for s in states]), np.array([s[1] for s in states]))

    def state_lists(self) -> tuple[list[float], list[float]]:
        """Joint angles and rates as Python lists (the hot path)."""
        states = self._gets(self.body, self.joints)
        return [s[0] for s in states], [s[1] for s in states]

    def com(self, link: int) -> np.ndarray:
        """World position (x, z) of a link's centre of mass, m."""
        pos = self.client.getLinkState(self.body, link, computeForwardKinematics=1)[0]
        return np.array([pos[0], pos[2]])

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

    def close(self) -> None:
        try:
            self.client.disconnect()
        except Exception:  # already gone
            pass


def fov_distance(extent: float) -> float:
    """Camera distance that fits ``extent`` metres in a 45° field of view."""
    return extent / (2 * math.tan(math.radians(22.5)))
