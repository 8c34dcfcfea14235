"""The one registry of learning algorithms the testbed trains and loads.

``ALGOS`` maps a short name (the ``--algo`` of ``python -m train``, the ``algo`` of a
manifest entry or a sweep file) to the class that implements it: PPO, SAC and TD3
from stable-baselines3, TQC, CrossQ and RecurrentPPO (``ppo-lstm``: PPO with an LSTM in the actor and
critic, policy ``MlpLstmPolicy``; :data:`RECURRENT`) from sb3-contrib, and, optional, SBX's SAC, TQC and CrossQ (``sbx-sac``, ``sbx-tqc``,
``sbx-crossq``: the JAX implementations of the package ``sbx-rl``, installed by ``make setup-sbx`` from requirements-sbx.txt; not in
requirements.txt).  :func:`algo_class` is
the only place that imports them, so training, sweeps and :class:`agents.policy.Policy`
agree on what a name means.

Examples
--------
>>> from agents.algos import OFF_POLICY, algo_class
>>> algo_class("tqc").__name__, "tqc" in OFF_POLICY
('TQC', True)
>>> from agents.algos import RECURRENT
>>> algo_class("ppo-lstm").__name__, "ppo-lstm" in RECURRENT, "ppo-lstm" in OFF_POLICY
('RecurrentPPO', True, False)
"""
from __future__ import annotations

import importlib

__all__ = ["ALGOS", "OFF_POLICY", "RECURRENT", "OPTIONAL", "AlgoError", "MissingPackageError", "algo_class"]

#: short name -> (module, class name)
_REGISTRY = {
    "ppo": ("stable_baselines3", "PPO"),
    "sac": ("stable_baselines3", "SAC"),
    "td3": ("stable_baselines3", "TD3"),
    "tqc": ("sb3_contrib", "TQC"),          # truncated quantile critics (Kuznetsov et al. 2020)
    "crossq": ("sb3_contrib", "CrossQ"),    # batch-normalised critics, no target nets (Bhatt et al. 2024)
    "ppo-lstm": ("sb3_contrib", "RecurrentPPO"),  # PPO with LSTM actor/critic (on-policy, sequence minibatches)
    "sbx-sac": ("sbx", "SAC"),              # SAC in JAX (optional package sbx-rl)
    "sbx-tqc": ("sbx", "TQC"),              # TQC in JAX (optional package sbx-rl)
    "sbx-crossq": ("sbx", "CrossQ"),        # CrossQ in JAX (optional package sbx-rl)
}
#: algorithms whose package is not in requirements.txt: short name -> (pip package, how to install it)
OPTIONAL = {name: ("sbx-rl", "make setup-sbx (pip install -r requirements-sbx.txt)")
            for name in ("sbx-sac", "sbx-tqc", "sbx-crossq")}
ALGOS = tuple(_REGISTRY)
#: algorithms with a replay buffer (off-policy hyperparameters, replay-buffer checkpoints)
OFF_POLICY = ("sac", "td3", "tqc", "crossq", "sbx-sac", "sbx-tqc", "sbx-crossq")
#: algorithms whose policy holds a recurrent state (an LSTM's hidden and cell states): their ``predict`` takes
#: and returns ``state`` and resets the rows whose ``episode_start`` is true (:class:`agents.policy.Policy`)
RECURRENT = ("ppo-lstm",)


class AlgoError(ValueError):
    """An algorithm name the testbed does not know."""


class MissingPackageError(AlgoError):
    """A known algorithm whose optional package (:data:`OPTIONAL`) is not installed."""


def algo_class(algo: str):
    """The class implementing ``algo`` (one of :data:`ALGOS`).

    Raises
    ------
    AlgoError
        ``algo`` is not a known name (the message lists the valid ones).
    MissingPackageError
        ``algo`` is optional (:data:`OPTIONAL`) and its package is not installed (the message names it).
    """
    if algo not in _REGISTRY:
        raise AlgoError(f"unknown algo {algo!r}; valid: {list(ALGOS)}")
    module, name = _REGISTRY[algo]
    try:
        mod = importlib.import_module(module)
    except ModuleNotFoundError as e:
        if algo not in OPTIONAL or e.name != module:
            raise
        package, how = OPTIONAL[algo]
        raise MissingPackageError(f"algo {algo!r} needs the optional package {package!r} (module {module!r}), "
                                  f"which is not installed: {how}") from None
    return getattr(mod, name)

