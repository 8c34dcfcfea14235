"""The controller interface shared by classical baselines and learned agents (SPEC section 4).

``predict(obs, state=None, episode_start=None, deterministic=True) -> (action, state)``,
the signature of stable-baselines3 policies, so one evaluation loop (and
``stable_baselines3.common.evaluation.evaluate_policy``) scores both.  A controller
sees only the observation; its internal state (integrators, parallel models) is
reset when ``episode_start`` is true (or on the first call).
"""
from __future__ import annotations

import numpy as np


class Controller:
    """Base class for the papers' controllers.

    Subclasses implement :meth:`reset` and :meth:`act` (one observation in, one
    action in [−1, 1] out).  ``predict`` accepts an observation of shape
    ``(obs_dim,)`` or ``(1, obs_dim)`` (a single, possibly vectorized env) and
    returns an action of the matching shape.
    """

    name = "controller"
    kind = "baseline"
    batched = False    # stateful: one env at a time (envs.controller.Controller)

    def __init__(self, obs_dim: int, act_dim: int):
        self.obs_dim, self.act_dim = int(obs_dim), int(act_dim)
        self._started = False

    def reset(self) -> None:  # pragma: no cover - overridden
        raise NotImplementedError

    def act(self, obs: np.ndarray) -> np.ndarray:  # pragma: no cover - overridden
        raise NotImplementedError

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(obs, dtype=np.float64)
        batched = obs.ndim == 2
        if batched:
            if obs.shape[0] != 1:
                raise ValueError(f"{self.name}: classical controllers are stateful and run one env; "
                                 f"got a batch of {obs.shape[0]} observations")
            obs = obs[0]
        if obs.shape != (self.obs_dim,):
            raise ValueError(f"{self.name}: observation must have shape ({self.obs_dim},), got {obs.shape}")
        if not np.all(np.isfinite(obs)):
            raise ValueError(f"{self.name}: observation contains NaN or infinity")
        start = bool(np.any(episode_start)) if episode_start is not None else False
        if start or not self._started:
            self.reset()
            self._started = True
        a = np.clip(np.asarray(self.act(obs), dtype=np.float64).reshape(self.act_dim), -1.0, 1.0)
        a = a.astype(np.float32)
        return (a[None, :] if batched else a), state
