"""The one declared controller interface of the testbed.

Every controller the testbed runs (the papers' baselines, the all-zero
reference, trained agents, a user's plug-in) implements :class:`Controller`:
stable-baselines3's ``PolicyPredictor`` signature, so one episode loop (and
``stable_baselines3.common.evaluation.evaluate_policy``) runs them all.

``predict(obs, state=None, episode_start=None, deterministic=True) -> (action, state)``

* ``obs``: one observation ``(obs_dim,)`` or a batch ``(n, obs_dim)``; the raw
  env observation (no normalisation: a controller applies its own).
* ``episode_start``: true on the first step of an episode (an array of one bool
  per batch row); a stateful controller resets its internal state then.
* returns the action in the env's action space (``Box(-1, 1)``), with the
  batch shape of ``obs``, and the recurrent state (``None`` for most).

A controller that can act on several episodes at once sets the class attribute
``batched = True`` (trained agents and the papers' baselines do: a baseline holds
its state per batch row and resets the rows whose ``episode_start`` is true); the
others are run one env at a time.
The episode loop pads every batch to a multiple of ``envs.episode.PAD_ROWS`` rows, because a
network's float32 products round differently at different batch sizes.  A batched controller whose
row i's action is the same bit for bit at any batch size sets ``rows_independent = True`` and is given
its rows unpadded: the papers' baselines and the zero controller (float64 array code, row by row) and
a feed-forward trained agent (:class:`agents.policy.Policy` pads its network's input itself); one that
does not say so (a recurrent agent, a plug-in) is padded.
``kind`` is ``"baseline"`` or ``"agent"`` (how reports group it), ``name`` its
display name.

This module lives in ``envs`` (the bottom of the package graph) so that every
package may import it.
"""
from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

__all__ = ["Controller", "ControllerError", "ZeroController", "check_controller"]


class ControllerError(TypeError):
    """An object offered as a controller does not implement :class:`Controller`."""


@runtime_checkable
class Controller(Protocol):
    """What every controller implements (see the module docstring)."""

    name: str

    def predict(self, obs: np.ndarray, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        ...


def check_controller(obj: Any, where: str = "controller") -> Any:
    """Return ``obj`` if it implements :class:`Controller`, else raise :class:`ControllerError`.

    ``where`` names the source in the message (e.g. ``"my_pkg.mod:make"``).
    """
    pred = getattr(obj, "predict", None)
    if pred is None or not callable(pred):
        raise ControllerError(f"{where}: {type(obj).__name__!s} has no predict(obs, state=None, "
                              "episode_start=None, deterministic=True) method (envs.controller.Controller)")
    if not isinstance(getattr(obj, "name", None), str):
        raise ControllerError(f"{where}: {type(obj).__name__!s} has no str attribute 'name' "
                              "(envs.controller.Controller)")
    return obj


class ZeroController:
    """The all-zero reference: zero torque on any env, one action or a batch of them.

    It must fail the pendulum (the pendulum falls onto the ankle stop) and shows on the arm what gravity
    alone does.  The evaluation's ``zero`` and ``python -m train.reward_terms``' ``zero`` are this class.
    """

    kind = "baseline"
    name = "zero"
    batched = True     # acts on a batch of observations too
    rows_independent = True   # each row's zeros alone: no padding (module docstring)

    def __init__(self, env):
        self.act_dim = int(np.prod(env.action_space.shape))

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(obs)
        a = np.zeros(self.act_dim, dtype=np.float32)
        return (a[None, :].repeat(obs.shape[0], 0) if obs.ndim == 2 else a), state
