"""The papers' controllers as classical baselines.

``make(name, env)`` builds one for an environment instance, reading the nominal
model parameters and the control period from it; ``names()`` lists them.
This package imports only ``envs`` of the project.
"""
from __future__ import annotations

import importlib

# name -> (module, factory function, env id it runs on, one-line description[, factory kwargs])
_REGISTRY = {
    "arm-mvc": ("baselines.arm", "make_mvc", "TwoLinkArmTracking-v0",
                "Han & Hong multivariable pole-placement PD + decoupling PID, fixed operating point"),
    "arm-mvc-scheduled": ("baselines.arm", "make_mvc_scheduled", "TwoLinkArmTracking-v0",
                          "the same, re-linearized at the measured state every step"),
    "arm-ecc": ("baselines.arm", "make_ecc", "TwoLinkArmTracking-v0",
                "Han & Hong error-compensation controller (parallel linear model, eq. 35-36)"),
    "dip-sfc": ("baselines.pendulum", "make_sfc", "DoublePendulumBalance-v0",
                "Nam & Yi state feedback, poles at -7.5, gains following theta3 (eq. 11)"),
    "dip-hybrid": ("baselines.pendulum", "make_hybrid", "DoublePendulumBalance-v0",
                   "Nam & Yi fuzzy reference + nonlinear compensator, switching to state feedback"),
    "dip-hybrid-predicted": ("baselines.pendulum", "make_hybrid", "DoublePendulumBalance-v0",
                             "NOT the paper's: dip-hybrid whose switch to state feedback also requires the "
                             "linearized loop to predict staying off the stop (entry='predicted')",
                             {"entry": "predicted"}),
    "dip-hybrid-adaptive": ("baselines.adaptive", "make_adaptive", "DoublePendulumBalance-v0",
                            "NOT the paper's: dip-hybrid-predicted on the candidate model (masses and lengths of links "
                            "1-2 x 0.7-1.1) that best fits the passive ankle's motion, chosen online "
                            "(multiple-model adaptive)"),
}


def names(env_id: str | None = None) -> list[str]:
    """The baseline names, optionally only those for one env id."""
    return sorted(n for n, r in _REGISTRY.items() if env_id is None or r[2] == env_id)


def env_id_of(name: str) -> str:
    _check(name)
    return _REGISTRY[name][2]


def describe(name: str) -> str:
    _check(name)
    return _REGISTRY[name][3]


def _check(name: str) -> None:
    if name not in _REGISTRY:
        raise ValueError(f"unknown controller {name!r}; valid baselines: {names()}")


def make(name: str, env, **kwargs):
    """Build baseline ``name`` for ``env`` (a Gymnasium env, wrapped or not)."""
    _check(name)
    module, factory, env_id = _REGISTRY[name][:3]
    preset = dict(_REGISTRY[name][4]) if len(_REGISTRY[name]) > 4 else {}
    unwrapped = getattr(env, "unwrapped", env)
    if getattr(unwrapped, "env_id", None) != env_id:
        raise ValueError(f"controller {name!r} runs on {env_id}, not on {getattr(unwrapped, 'env_id', env)!r}")
    ctrl = getattr(importlib.import_module(module), factory)(unwrapped, **{**preset, **kwargs})
    ctrl.name = name
    return ctrl
