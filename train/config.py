"""Hyperparameter files in rl-baselines3-zoo's conventions, and their resolution into sb3 arguments.

``agents/hyperparams/<algo>.yml`` maps an env id to the zoo's keys: ``n_envs``,
``n_timesteps``, ``policy``, ``normalize`` (bool or a string of a dict of
VecNormalize kwargs), ``env_wrapper``, ``policy_kwargs`` (a string evaluated with
``dict`` and ``nn`` only), schedules as ``lin_<x>``, ``train_freq`` as a list,
``noise_type``/``noise_std`` for off-policy algorithms, and everything else passed
to the algorithm's constructor.  Each env-id section may hold ``env_kwargs`` (the env keyword arguments:
control rate, training episode length, ...), where rl_zoo3's ExperimentManager
reads them too, so the same file trains the same task with ``python -m
rl_zoo3.train --algo ppo --env DoublePendulumBalance-v0 --gym-packages envs
--conf-file agents/hyperparams/ppo.yml`` (docs/sweeps.md, "rl-baselines3-zoo").  The older layout, one
top-level ``env_kwargs: {env_id: {...}}`` section (which rl_zoo3 ignores), is still
read; a file that defines an env's kwargs in both places is refused.
"""
from __future__ import annotations

import ast
import copy
import functools
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from agents.algos import ALGOS, OFF_POLICY, RECURRENT  # noqa: F401  (the one registry; re-exported)

HYPERPARAMS_DIR = Path(__file__).resolve().parent.parent / "agents" / "hyperparams"
# zoo keys consumed here, not by the algorithm's constructor
ZOO_KEYS = ("n_envs", "n_timesteps", "policy", "normalize", "env_wrapper", "noise_type", "noise_std", "vec_env")
#: values of a recipe's ``vec_env`` (and of ``python -m train --vec``): the training VecEnv (train.vec_env)
VEC_ENVS = ("batched", "single")
UNSUPPORTED_ZOO_KEYS = ("frame_stack", "callback", "vec_env_wrapper", "normalize_kwargs")


def load_hyperparams(algo: str, env_id: str, path: str | Path | None = None) -> tuple[dict, dict]:
    """The raw hyperparameters of ``algo`` for ``env_id`` and the default env kwargs.

    Returns
    -------
    (hyperparams, env_kwargs) : the env-id section (a copy) and ``env_kwargs[env_id]`` (or {}).
    """
    if algo not in ALGOS:
        raise ValueError(f"unknown algo {algo!r}; valid: {list(ALGOS)}")
    path = Path(path) if path is not None else HYPERPARAMS_DIR / f"{algo}.yml"
    if not path.is_file():
        raise FileNotFoundError(f"hyperparameter file {path} not found")
    doc = load_yaml(path)
    if env_id not in doc:
        envs_in = sorted(k for k in doc if k != "env_kwargs")
        raise ValueError(f"{path.name} has no hyperparameters for {env_id!r}; it has: {envs_in}")
    hp = dict(doc[env_id])
    top = (doc.get("env_kwargs") or {}).get(env_id)
    inner = hp.pop("env_kwargs", None)
    if top is not None and inner is not None:
        raise ValueError(f"{path.name}: env kwargs of {env_id!r} given twice (top-level env_kwargs and inside "
                         f"its section); keep the section's (rl_zoo3 reads only that one)")
    return hp, dict((inner if inner is not None else top) or {})


#: libyaml's parser under PyYAML's safe constructor (the same documents, parsed about ten times faster than the
#: pure-Python parser; tests/test_randomization.py compares the two on the shipped recipes); the pure-Python one where
#: PyYAML was built without libyaml
SAFE_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


@functools.lru_cache(maxsize=128)
def _parse_yaml(text: str) -> dict:
    """A hyperparameter file's document, parsed once per content (a sweep's trial configs read their base yml
    once each: 566 parses for the shipped sweep files, most of their validation's time).  Shared: read, never
    mutated (:func:`load_hyperparams` and :func:`load_yaml` return deep copies)."""
    return yaml.load(text, Loader=SAFE_LOADER) or {}


def load_yaml(path: str | Path) -> dict:
    """A yml file's whole document (a copy), parsed once per content (:func:`_parse_yaml`); a file that does not
    parse raises the parser's error naming the file."""
    text = Path(path).read_text()
    try:
        return copy.deepcopy(_parse_yaml(text))
    except yaml.YAMLError:   # parsed from the file again, so that the error names it
        with open(path) as f:
            yaml.safe_load(f)
        raise


def parse_value(text: str) -> Any:
    """A command-line value: YAML scalars/lists/dicts (``50``, ``true``, ``[1, 2]``, ``{phase: random}``)."""
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise ValueError(f"cannot parse value {text!r}: {e}") from None


def parse_key_values(items: list[str] | None, what: str) -> dict:
    """``["key:value", ...]`` (zoo's ``--env-kwargs`` syntax) -> dict."""
    out = {}
    for item in items or []:
        if ":" not in item:
            raise ValueError(f"{what}: expected key:value, got {item!r}")
        key, value = item.split(":", 1)
        out[key.strip()] = parse_value(value)
    return out


def _linear(initial: float):
    def schedule(progress_remaining: float) -> float:
        return progress_remaining * initial
    return schedule


def parse_policy_kwargs(text: str) -> dict:
    """Evaluate a zoo ``policy_kwargs`` string with only ``dict`` and ``nn`` in scope."""
    import torch.nn as nn
    tree = ast.parse(text, mode="eval")
    for node in ast.walk(tree):
        bad = isinstance(node, (ast.Lambda, ast.Import, ast.ImportFrom))
        bad |= isinstance(node, ast.Name) and node.id not in ("dict", "nn")
        bad |= isinstance(node, ast.Attribute) and (node.attr.startswith("_") or not (
            isinstance(node.value, ast.Name) and node.value.id == "nn"))
        if bad:
            raise ValueError(f"policy_kwargs {text!r}: only dict(...), lists, numbers and nn.<Activation> allowed")
    return eval(compile(tree, "<policy_kwargs>", "eval"), {"__builtins__": {}, "dict": dict, "nn": nn})


def resolve(algo: str, hyperparams: dict, n_actions: int) -> dict:
    """Split raw zoo hyperparameters into what the pipeline needs.

    Returns
    -------
    dict with ``n_envs``, ``n_timesteps``, ``policy``, ``normalize`` (dict of
    VecNormalize kwargs or None), ``env_wrapper`` (name or None), ``vec_env`` (``"batched"``,
    ``"single"`` or None: :data:`VEC_ENVS`, the training VecEnv; None lets :func:`train.run.make_config`
    choose) and
    ``algo_kwargs`` (for the algorithm's constructor, schedules and noise built).
    """
    hp = dict(hyperparams)
    bad = sorted(set(hp) & set(UNSUPPORTED_ZOO_KEYS))
    if bad:
        raise ValueError(f"hyperparameter(s) {bad} are not supported by python -m train")
    out = {
        "n_envs": int(hp.pop("n_envs", 1)),
        "n_timesteps": int(float(hp.pop("n_timesteps"))) if "n_timesteps" in hp else None,
        "policy": hp.pop("policy", "MlpPolicy"),
    }
    if out["n_timesteps"] is None:
        raise ValueError("hyperparameters need n_timesteps")
    norm = hp.pop("normalize", False)
    if isinstance(norm, str):
        norm = ast.literal_eval(norm)
    out["normalize"] = (dict(norm) if isinstance(norm, dict) else {}) if norm else None
    wrapper = hp.pop("env_wrapper", None)
    from agents.wrappers import normalize_spec, split_history
    normalize_spec(wrapper)  # validates names and form
    if algo in RECURRENT and split_history(wrapper)[1] is not None:
        raise ValueError(f"{algo} with agents.wrappers.ObsActionHistory is not supported: the recurrent policy's "
                         f"state is the LSTM's (agents.policy.Policy carries one state per agent)")
    out["env_wrapper"] = wrapper
    vec = hp.pop("vec_env", None)
    if vec is not None and vec not in VEC_ENVS:
        raise ValueError(f"vec_env {vec!r} is not one of {list(VEC_ENVS)}")
    out["vec_env"] = vec
    noise_type, noise_std = hp.pop("noise_type", None), hp.pop("noise_std", None)
    if noise_type is not None:
        from stable_baselines3.common.noise import NormalActionNoise
        if noise_type != "normal":
            raise ValueError(f"noise_type {noise_type!r} not supported; use 'normal'")
        hp["action_noise"] = NormalActionNoise(np.zeros(n_actions), float(noise_std) * np.ones(n_actions))
    for key in ("learning_rate", "clip_range"):
        v = hp.get(key)
        if isinstance(v, str):
            if not v.startswith("lin_"):
                raise ValueError(f"{key} {v!r}: only lin_<value> schedules are supported")
            hp[key] = _linear(float(v[4:]))
    if isinstance(hp.get("train_freq"), list):
        hp["train_freq"] = tuple(hp["train_freq"])
    if isinstance(hp.get("policy_kwargs"), str):
        hp["policy_kwargs"] = parse_policy_kwargs(hp["policy_kwargs"])
    if algo not in OFF_POLICY:
        for key in ("buffer_size", "learning_starts", "train_freq", "gradient_steps", "tau", "action_noise"):
            if key in hp:
                raise ValueError(f"{key} is an off-policy hyperparameter, not valid for {algo}")
    out["algo_kwargs"] = hp
    return out
