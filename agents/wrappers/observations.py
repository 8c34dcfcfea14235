"""Observation wrappers: pure transforms of one observation (no state), applied identically at training time and
inside :class:`agents.policy.Policy`: the arm's tracking errors and the magnified small deviations."""
from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

__all__ = ["ArmTrackingError", "PendulumFineObs", "ArmFineError"]


class ArmTrackingError(gym.ObservationWrapper):
    """Append the tracking errors θd − θ and θ̇d − θ̇ to the arm's observation.

    ``TwoLinkArmTracking-v0``'s observation (12 values: θ, θ̇, θd, θ̇d, θ̈d, θp,
    θ̇p) holds the reference and the state separately; a network has to learn
    the difference itself, which at errors well under 1° against a ±57° range
    is hard.  This wrapper appends ``obs[4:6] − obs[0:2]`` and
    ``obs[6:8] − obs[2:4]`` (rad, rad/s), giving 16 values.

    Parameters
    ----------
    env : gym.Env
        A ``TwoLinkArmTracking-v0`` env (12-dimensional observation).
    """

    n_in = 12

    def __init__(self, env: gym.Env):
        super().__init__(env)
        if env.observation_space.shape != (self.n_in,):
            raise ValueError(f"ArmTrackingError needs a {self.n_in}-dim observation, got {env.observation_space.shape}")
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(self.n_in + 4,), dtype=np.float32)

    @staticmethod
    def transform(obs: np.ndarray) -> np.ndarray:
        """The wrapped observation for raw observations of shape (..., 12)."""
        obs = np.asarray(obs, dtype=np.float32)
        err = np.concatenate([obs[..., 4:6] - obs[..., 0:2], obs[..., 6:8] - obs[..., 2:4]], axis=-1)
        return np.concatenate([obs, err], axis=-1).astype(np.float32)

    def observation(self, observation):
        return self.transform(observation)


class PendulumFineObs(gym.ObservationWrapper):
    """Append saturating, magnified copies of the pendulum's small deviations to its observation.

    ``DoublePendulumBalance-v0``'s observation is (θ1, θ2, θ3, θ̇1, θ̇2, θ̇3) in rad, rad/s.
    VecNormalize scales each entry by its spread over training, which random starts
    (±10°, ±30°) and falls make wide: near upright, where the plain agents fail by a drift of
    1-2° (agents/README.md), the network's inputs differ by a few hundredths.  This wrapper
    appends ``tanh(Δθ1 / 2°)``, ``tanh(θ2 / 4°)``, ``tanh((Δθ1 + θ2) / 4°)`` (link 2 from the
    vertical), ``tanh(θ̇1 / 30°/s)`` and ``tanh(θ̇2 / 60°/s)`` (Δθ1 = θ1 − 90°), giving 11
    values: a gain near upright without a model (no virtual link, no controller).  The
    scales are fixed (the transform is a pure function of one observation, applied by
    :class:`agents.policy.Policy` as in training).

    Parameters
    ----------
    env : gym.Env
        A ``DoublePendulumBalance-v0`` env (6-dimensional observation).
    """

    n_in = 6
    SCALES = np.radians([2.0, 4.0, 4.0, 30.0, 60.0])  # rad, rad, rad, rad/s, rad/s

    def __init__(self, env: gym.Env):
        super().__init__(env)
        if env.observation_space.shape != (self.n_in,):
            raise ValueError(f"PendulumFineObs needs a {self.n_in}-dim observation, got {env.observation_space.shape}")
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(self.n_in + 5,), dtype=np.float32)

    @classmethod
    def transform(cls, obs: np.ndarray) -> np.ndarray:
        """The wrapped observation for raw observations of shape (..., 6)."""
        obs = np.asarray(obs, dtype=np.float32)
        d1 = obs[..., 0:1].astype(np.float64) - np.pi / 2
        t2 = obs[..., 1:2].astype(np.float64)
        dev = np.concatenate([d1, t2, d1 + t2, obs[..., 3:4], obs[..., 4:5]], axis=-1)
        return np.concatenate([obs, np.tanh(dev / cls.SCALES).astype(np.float32)], axis=-1).astype(np.float32)

    def observation(self, observation):
        return self.transform(observation)


class ArmFineError(gym.ObservationWrapper):
    """Append saturating, magnified tracking errors to the arm's observation (after :class:`ArmTrackingError`).

    VecNormalize's running statistics keep the spread of the whole training, and an
    early policy's errors of tens of degrees make it wide, so errors of 0.1° reach the
    network as a few thousandths.  This wrapper appends ``tanh(e / 0.5°)`` and
    ``tanh(ė / 10°/s)`` for both joints (e = θd − θ: entries 12-15 that
    :class:`ArmTrackingError` appended), giving 20 values.  A pure function of one
    observation with fixed scales, applied by :class:`agents.policy.Policy` as in training.

    Parameters
    ----------
    env : gym.Env
        A ``TwoLinkArmTracking-v0`` env wrapped by :class:`ArmTrackingError` (16 values).
    """

    n_in = 16
    SCALES = np.radians([0.5, 0.5, 10.0, 10.0])  # rad, rad, rad/s, rad/s

    def __init__(self, env: gym.Env):
        super().__init__(env)
        if env.observation_space.shape != (self.n_in,):
            raise ValueError(f"ArmFineError needs the {self.n_in}-dim observation of ArmTrackingError, "
                             f"got {env.observation_space.shape}")
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(self.n_in + 4,), dtype=np.float32)

    @classmethod
    def transform(cls, obs: np.ndarray) -> np.ndarray:
        """The wrapped observation for observations of shape (..., 16)."""
        obs = np.asarray(obs, dtype=np.float32)
        fine = np.tanh(obs[..., 12:16].astype(np.float64) / cls.SCALES).astype(np.float32)
        return np.concatenate([obs, fine], axis=-1).astype(np.float32)

    def observation(self, observation):
        return self.transform(observation)
