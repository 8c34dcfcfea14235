"""The testbed's robots and tasks as Gymnasium environments.

Importing this package registers:

* ``TwoLinkArmTracking-v0`` -- :class:`envs.arm.TwoLinkArmTrackingEnv`
* ``DoublePendulumBalance-v0`` -- :class:`envs.pendulum.DoublePendulumBalanceEnv`

Both take ``engine="pybullet"`` (default), ``"mujoco"`` or ``"analytic"`` (:mod:`envs.engines`,
docs/engines.md), and both have a vector entry point (:mod:`envs.vector`, the analytic engine):
``gym.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point", **kwargs)`` (also what
``gym.make_vec`` picks with no mode, Gymnasium's rule; ``vectorization_mode="sync"`` gives a
``SyncVectorEnv`` of single envs on any engine).
This package imports nothing else of the project.
"""
from gymnasium.envs.registration import register, registry

ENV_IDS = ("TwoLinkArmTracking-v0", "DoublePendulumBalance-v0")

if "TwoLinkArmTracking-v0" not in registry:
    register(id="TwoLinkArmTracking-v0", entry_point="envs.arm:TwoLinkArmTrackingEnv",
             vector_entry_point="envs.vector:TwoLinkArmTrackingVectorEnv")
if "DoublePendulumBalance-v0" not in registry:
    register(id="DoublePendulumBalance-v0", entry_point="envs.pendulum:DoublePendulumBalanceEnv",
             vector_entry_point="envs.vector:DoublePendulumBalanceVectorEnv")
