"""Observation entries the running normalization leaves alone: :class:`PinnedMeanStd` and :func:`fixed_obs_dims`.

stable-baselines3's VecNormalize scales every observation entry by its spread over training.  An entry that is
almost always one value (the identified plant of :class:`agents.wrappers.IdentifiedPlant` on a task whose plant is
mostly nominal) gets a tiny spread, and a value it rarely takes then reaches the network many training stds away
(docs/pure-agents.md, "The identified plant as a pure agent's input").  A wrapper that encodes its entries with a
fixed scale of its own declares them (``own_fixed_dims``); wrappers that rearrange the observation map them
(``map_fixed_dims``); :func:`fixed_obs_dims` walks a built env's wrappers and gives their indices in the final
observation, and :class:`PinnedMeanStd`, installed as the VecNormalize's ``obs_rms``, keeps mean 0 and variance 1
there whatever the data.  The pinned values are in the saved statistics, so :class:`agents.policy.Policy`, which
applies the saved statistics, sees the same network input as training without knowing about them.
"""
from __future__ import annotations

import numpy as np
from stable_baselines3.common.running_mean_std import RunningMeanStd

__all__ = ["NormalizationError", "PinnedMeanStd", "fixed_obs_dims"]


class NormalizationError(ValueError):
    """A wrapper stack whose fixed-scale entries cannot be placed (names the wrapper)."""


class PinnedMeanStd(RunningMeanStd):
    """Running mean and variance with ``dims`` pinned at mean 0, variance 1 (the other entries as VecNormalize's).

    Parameters
    ----------
    shape : tuple of int
        The observation's shape (1-D).
    dims : sequence of int
        Indices of the entries that keep their own scale.
    epsilon : float
        As :class:`RunningMeanStd`.
    """

    def __init__(self, shape, dims, epsilon: float = 1e-4):
        super().__init__(epsilon=epsilon, shape=tuple(shape))
        dims = np.asarray(sorted(set(int(d) for d in dims)), dtype=np.int64)
        n = int(np.prod(self.mean.shape))
        if len(self.mean.shape) != 1 or (dims.size and (dims[0] < 0 or dims[-1] >= n)):
            raise NormalizationError(f"pinned dims {dims.tolist()} do not index a 1-D observation of shape {shape}")
        self.dims = dims
        self._pin()

    def _pin(self) -> None:
        self.mean[self.dims] = 0.0
        self.var[self.dims] = 1.0

    def update_from_moments(self, batch_mean, batch_var, batch_count) -> None:
        super().update_from_moments(batch_mean, batch_var, batch_count)
        self._pin()

    def copy(self) -> "PinnedMeanStd":
        new = PinnedMeanStd(self.mean.shape, self.dims)
        new.mean, new.var, new.count = self.mean.copy(), self.var.copy(), float(self.count)
        return new


def _space_shape(env):
    space = getattr(env, "single_observation_space", None)
    if space is None:
        space = env.observation_space
    return tuple(space.shape)


def _chain(env) -> list:
    """The env's wrappers, innermost (the base env) first: gymnasium Wrappers and VectorWrappers by ``.env``."""
    import gymnasium as gym
    from gymnasium.vector import VectorWrapper
    chain = [env]
    while isinstance(chain[-1], (gym.Wrapper, VectorWrapper)):
        chain.append(chain[-1].env)
    return chain[::-1]


def fixed_obs_dims(env) -> tuple[int, ...]:
    """Indices of the built env's final observation that wrappers encode with a fixed scale (empty: none).

    ``env`` is a single env or a gymnasium vector env with its wrappers (the base env has none).  A wrapper
    with ``own_fixed_dims()`` adds its entries; one with ``map_fixed_dims(dims)`` moves the inner ones; any other
    wrapper must keep the observation's shape, else a :class:`NormalizationError` names it (it could move them).
    """
    chain = _chain(env)
    dims: tuple[int, ...] = ()
    for inner, w in zip(chain, chain[1:]):
        cls = type(w)
        if hasattr(cls, "own_fixed_dims"):
            dims = tuple(dims) + tuple(w.own_fixed_dims())
        elif hasattr(cls, "map_fixed_dims"):
            dims = tuple(w.map_fixed_dims(dims))
        elif dims and _space_shape(w) != _space_shape(inner):
            raise NormalizationError(f"{cls.__name__} changes the observation from {_space_shape(inner)} to "
                                     f"{_space_shape(w)} outside entries with a fixed scale (indices {list(dims)}) "
                                     f"and does not say where they go (map_fixed_dims)")
    return tuple(sorted(set(dims)))
