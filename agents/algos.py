"""The one registry of learning algorithms the testbed trains and loads.

``ALGOS`` maps a short name (the ``--algo`` of ``python -m train``, the ``algo`` of a
manifest entry or a sweep file) to the class that implements it: PPO, SAC and TD3
from stable-baselines3, TQC and CrossQ from sb3-contrib.  :func:`algo_class` is
the only place that imports them, so training, sweeps and :class:`agents.policy.Policy`
agree on what a name means.

Examples
--------
>>> from agents.algos import OFF_POLICY, algo_class
>>> algo_class("tqc").__name__, "tqc" in OFF_POLICY
('TQC', True)
"""
from __future__ import annotations

import importlib

__all__ = ["ALGOS", "OFF_POLICY", "AlgoError", "algo_class"]

#: short name -> (module, class name)
_REGISTRY = {
    "ppo": ("stable_baselines3", "PPO"),
    "sac": ("stable_baselines3", "SAC"),
    "td3": ("stable_baselines3", "TD3"),
    "tqc": ("sb3_contrib", "TQC"),          # truncated quantile critics (Kuznetsov et al. 2020)
    "crossq": ("sb3_contrib", "CrossQ"),    # batch-normalised critics, no target nets (Bhatt et al. 2024)
}
ALGOS = tuple(_REGISTRY)
#: algorithms with a replay buffer (off-policy hyperparameters, replay-buffer checkpoints)
OFF_POLICY = ("sac", "td3", "tqc", "crossq")


class AlgoError(ValueError):
    """An algorithm name the testbed does not know."""


def algo_class(algo: str):
    """The class implementing ``algo`` (one of :data:`ALGOS`).

    Raises
    ------
    AlgoError
        ``algo`` is not a known name (the message lists the valid ones).
    """
    if algo not in _REGISTRY:
        raise AlgoError(f"unknown algo {algo!r}; valid: {list(ALGOS)}")
    module, name = _REGISTRY[algo]
    return getattr(importlib.import_module(module), name)

