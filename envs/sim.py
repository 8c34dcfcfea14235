"""Kept importable for old code: the PyBullet world now lives in :mod:`envs.engines.pybullet`."""
from .engines.base import fov_distance
from .engines.pybullet import MAX_JOINT_RATE, PyBulletWorld

World = PyBulletWorld

__all__ = ["World", "PyBulletWorld", "MAX_JOINT_RATE", "fov_distance"]
