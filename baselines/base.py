"""The controller interface shared by classical baselines and learned agents (SPEC section 4).

``predict(obs, state=None, episode_start=None, deterministic=True) -> (action, state)``,
the signature of stable-baselines3 policies, so one evaluation loop (and
``stable_baselines3.common.evaluation.evaluate_policy``) scores both.  A controller
sees only the observation; its internal state (integrators, parallel models) is
reset when ``episode_start`` is true (or on the first call).
"""
from __future__ import annotations

import numpy as np

__all__ = ["Controller", "OneEnv", "fresh"]


class Controller:
    """Base class for the papers' controllers.

    Subclasses implement the scalar form, :meth:`reset` and :meth:`act` (one
    observation in, one action in [−1, 1] out), and the batch form,
    :meth:`reset_rows` and :meth:`act_rows` (an ``(n, obs_dim)`` batch in,
    ``(n, act_dim)`` out, the internal state held per row).

    ``predict`` takes an observation of shape ``(obs_dim,)`` (the scalar form,
    returns ``(act_dim,)``) or a batch ``(n, obs_dim)`` (the batch form, returns
    ``(n, act_dim)``; ``n = 1`` is a batch too).  In batch form ``episode_start``
    is one bool per row (or one bool for all rows) and resets just those rows;
    the state is sized by the first batch call and every row starts then; a
    later call with another ``n`` must start every row.  Switching between the
    two forms starts the controller afresh.  Per-row attributes (``mode``,
    ``gamma``, ``last_tau``, ...) are arrays with one entry per row after a
    batch call and keep their scalar values after a scalar call.
    """

    name = "controller"
    kind = "baseline"
    batched = True     # predict also takes (n, obs_dim) batches, state per row (envs.controller.Controller)
    # row i's action is the same bit for bit at any batch size (the batch form equals the scalar form row
    # for row: tests/test_baselines_batched.py, at 8 rows and at 1), so the episode loop does not pad
    rows_independent = True

    def __init__(self, obs_dim: int, act_dim: int):
        self.obs_dim, self.act_dim = int(obs_dim), int(act_dim)
        self._started = False
        self.rows = None     # number of rows of the batch state (None: no batch state)

    def reset(self) -> None:  # pragma: no cover - overridden
        raise NotImplementedError

    def act(self, obs: np.ndarray) -> np.ndarray:  # pragma: no cover - overridden
        raise NotImplementedError

    def reset_rows(self, rows: np.ndarray, n: int) -> None:  # pragma: no cover - overridden
        """Reset the batch state of the rows where the (n,) bool mask ``rows`` is true (allocate it if
        ``self.rows != n``, then every row is true)."""
        raise NotImplementedError

    def act_rows(self, obs: np.ndarray) -> np.ndarray:  # pragma: no cover - overridden
        """Actions (n, act_dim) for the batch ``obs`` (n, obs_dim), updating the per-row state."""
        raise NotImplementedError

    def _check_obs(self, obs, shape):
        if obs.shape != shape:
            raise ValueError(f"{self.name}: observation must have shape ({self.obs_dim},) or (n, {self.obs_dim}), "
                             f"got {obs.shape}")
        if not np.all(np.isfinite(obs)):
            bad = np.flatnonzero(~np.all(np.isfinite(obs.reshape(-1, self.obs_dim)), axis=1))
            raise ValueError(f"{self.name}: observation contains NaN or infinity"
                             + (f" (rows {bad[:8].tolist()})" if obs.ndim == 2 else ""))

    def _start_rows(self, episode_start, n: int) -> np.ndarray:
        if episode_start is None:
            return np.zeros(n, dtype=bool)
        s = np.asarray(episode_start)
        if s.ndim == 0:
            return np.full(n, bool(s))
        s = s.reshape(-1)
        if s.shape != (n,):
            raise ValueError(f"{self.name}: episode_start must be one bool or one per row ({n}), got shape "
                             f"{np.shape(episode_start)}")
        return s.astype(bool)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(obs, dtype=np.float64)
        if obs.ndim == 2:
            return self._predict_batch(obs, episode_start), state
        self._check_obs(obs, (self.obs_dim,))
        start = bool(np.any(episode_start)) if episode_start is not None else False
        if start or not self._started:
            self.rows = None
            self.reset()
            self._started = True
        a = np.clip(np.asarray(self.act(obs), dtype=np.float64).reshape(self.act_dim), -1.0, 1.0)
        return a.astype(np.float32), state

    def _predict_batch(self, obs, episode_start):
        n = obs.shape[0]
        if n < 1:
            raise ValueError(f"{self.name}: a batch needs at least one row, got shape {obs.shape}")
        self._check_obs(obs, (n, self.obs_dim))
        start = self._start_rows(episode_start, n)
        if self.rows != n:
            if self.rows is not None and not start.all():
                raise ValueError(f"{self.name}: the batch state has {self.rows} rows, got {n}; a batch of "
                                 "another size must start every row (episode_start all true)")
            self._started = False        # the scalar state is dropped: the next scalar call starts afresh
            self.reset_rows(np.ones(n, dtype=bool), n)
            self.rows = n
        elif start.any():
            self.reset_rows(start, n)
        a = np.clip(np.asarray(self.act_rows(obs), dtype=np.float64).reshape(n, self.act_dim), -1.0, 1.0)
        return a.astype(np.float32)


def fresh(x: np.ndarray, rows: np.ndarray, n: int, value=0.0, shape=(), dtype=np.float64) -> np.ndarray:
    """Per-row state ``x`` with the rows where ``rows`` is true set to ``value``; a new (n, *shape) array
    (every row ``value``) when ``x`` does not hold n rows."""
    if not isinstance(x, np.ndarray) or x.shape != (n, *shape):
        return np.full((n, *shape), value, dtype=dtype)
    x = x.copy()
    x[rows] = value
    return x


class OneEnv:
    """A baseline driven one env at a time on its scalar form (``batched = False``).

    :mod:`envs.episode` runs a ``batched`` controller's single episode as a
    batch of one row (baselines are ``rows_independent``: not padded) and
    records its attributes as they are after ``predict`` (per-row arrays in
    batch form).
    Wrapping the controller runs its scalar form instead: the same actions (the
    two forms are bit-identical, tests/test_baselines_batched.py), today's cost
    per step, and ``mode`` etc. recorded as the scalar values.  Every other
    attribute is the wrapped controller's.
    """

    batched = False

    def __init__(self, controller: Controller):
        if not isinstance(controller, Controller):
            raise TypeError(f"OneEnv wraps a baselines.base.Controller, got {type(controller).__name__}")
        self.controller = controller

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(obs, dtype=np.float64)
        if obs.ndim != 1:
            raise ValueError(f"{self.controller.name}: OneEnv takes one observation ({self.controller.obs_dim},), "
                             f"got shape {obs.shape}")
        return self.controller.predict(obs, state, episode_start, deterministic)

    def __getattr__(self, attr):
        if attr == "controller":
            raise AttributeError(attr)
        return getattr(self.controller, attr)
