"""Agents built to act: a model zip loaded without its optimizers (:func:`load_model`), and the deterministic
action of PPO, SAC and TD3 read straight from the actor's layers (:func:`deterministic_actor`).

Both give stable-baselines3's own numbers bit for bit (tests/test_inference_load.py, tests/test_agents.py);
what they skip is work an agent that only acts does not need: the torch optimizers (the first one built in a
process imports ``torch._dynamo``, about 2 CPU s) and the torch distribution ``model.predict`` builds per call.
:class:`agents.policy.Policy` uses both.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .algos import algo_class

__all__ = ["InferenceOnlyError", "deterministic_actor", "load_model"]


def deterministic_actor(model):
    """The deterministic action of ``model``'s policy as one function ``obs (n, obs_dim) float32 -> (n, act_dim)``,
    bit for bit what ``model.predict(obs, deterministic=True)`` returns, or None where no such shortcut is known
    (then :class:`Policy` calls ``model.predict``).

    Known: stable-baselines3's PPO (a diagonal Gaussian without gSDE: the action is its mean ``action_net(latent)``,
    clipped to the action space), SAC (without gSDE: ``tanh(mu(latent))``, rescaled by ``unscale_action``) and
    TD3 (``mu(features)``, rescaled), each class matched exactly (a subclass may change the forward pass).  The
    networks' layers are the same modules run in the same order; what is skipped is the per-call bookkeeping of
    SB3's ``predict`` (a torch distribution object built only to read its mean, the observation's checks and
    reshapes): about half of a PPO arm agent's :meth:`Policy.predict` time (a padded 32-row call, one thread:
    256 against 489 µs; docs/testing.md).
    """
    import torch as th
    from gymnasium import spaces
    from stable_baselines3 import PPO, SAC, TD3
    from stable_baselines3.common.distributions import DiagGaussianDistribution, SquashedDiagGaussianDistribution
    from stable_baselines3.common.policies import ActorCriticPolicy, BaseModel
    from stable_baselines3.sac.policies import SACPolicy
    from stable_baselines3.td3.policies import TD3Policy

    policy = getattr(model, "policy", None)
    space = getattr(model, "action_space", None)
    if not isinstance(space, spaces.Box) or getattr(policy, "device", None) != th.device("cpu"):
        return None
    shape = (-1, *space.shape)
    if type(model) is PPO and type(policy) is ActorCriticPolicy \
            and type(policy.action_dist) is DiagGaussianDistribution and not policy.squash_output:
        low, high = space.low, space.high

        def act(obs):
            with th.no_grad():
                x = BaseModel.extract_features(policy, th.as_tensor(obs), policy.pi_features_extractor)
                mean = policy.action_net(policy.mlp_extractor.forward_actor(x))
            return np.clip(mean.numpy().reshape(shape), low, high)
        return act
    if type(model) is SAC and type(policy) is SACPolicy and not policy.actor.use_sde \
            and type(policy.actor.action_dist) is SquashedDiagGaussianDistribution and policy.squash_output:
        actor = policy.actor

        def act(obs):
            with th.no_grad():
                x = actor.extract_features(th.as_tensor(obs), actor.features_extractor)
                a = th.tanh(actor.mu(actor.latent_pi(x)))
            return policy.unscale_action(a.numpy().reshape(shape))
        return act
    if type(model) is TD3 and type(policy) is TD3Policy and policy.squash_output:
        actor = policy.actor

        def act(obs):
            with th.no_grad():
                a = actor.mu(actor.extract_features(th.as_tensor(obs), actor.features_extractor))
            return policy.unscale_action(a.numpy().reshape(shape))
        return act
    return None


def _custom_objects():
    # schedules are not needed to act; not unpickling them avoids version clashes (as rl_zoo3 does)
    return {"learning_rate": 0.0, "lr_schedule": lambda _: 0.0, "clip_range": lambda _: 0.0,
            "exploration_schedule": lambda _: 0.0}


class InferenceOnlyError(AttributeError):
    """A model loaded for inference only (:func:`load_model`) was asked for its optimizer (to train or save it).

    An ``AttributeError``, so ``getattr(optimizer, name, default)`` (``copy``, ``pickle``) still works."""


class _NoOptimizer:
    """The policy's ``optimizer_class`` on an inference-only load: takes the optimizer's arguments and holds
    nothing, so building the policy builds no ``torch.optim`` optimizer (the first one built in a process
    imports ``torch._dynamo``: about 2 CPU s).  Any use of it (training, saving) raises
    :class:`InferenceOnlyError`."""

    def __init__(self, params, **kwargs):
        del params, kwargs

    def __getattr__(self, name):
        raise InferenceOnlyError(f"this model was loaded for inference only (agents.inference.load_model): its policy "
                                 f"has no optimizer (asked for {name!r}); load it with full=True to train or save it")


def _inference_classes() -> dict:
    """The algorithm classes :func:`load_model` builds for inference -> whether their ``_setup_model`` passes
    ``use_sde`` to the policy (on-policy) or leaves it in ``policy_kwargs`` (off-policy); each class matched
    exactly (a subclass may set its model up differently)."""
    from sb3_contrib import RecurrentPPO
    from stable_baselines3 import PPO, SAC, TD3
    return {PPO: True, RecurrentPPO: True, SAC: False, TD3: False}


def load_model(model_path: str | Path, algo: str, *, full: bool = False):
    """A stable-baselines3 / sb3-contrib model zip as the algorithm object, built to act (or, ``full``, to train).

    ``full=False`` (the default) for PPO, RecurrentPPO (``ppo-lstm``), SAC and TD3: the steps of SB3's
    ``BaseAlgorithm.load`` and of the class's ``_setup_model`` that make the policy (the zip's data, the
    learning-rate schedule, ``set_random_seed(seed)``, then ``policy_class(observation_space, action_space,
    lr_schedule, **policy_kwargs)`` on the CPU, ``use_sde`` passed as the class passes it), with the policy's
    ``optimizer_class`` replaced by an inert stand-in, then the zip's ``policy`` state dict loaded strictly (every
    key, every shape) and its other torch variables (SAC's entropy coefficient) set.  The networks are the same
    modules with the same weights, built after the same seeding, so the actions are bit for bit those of
    ``cls.load`` (tests/test_inference_load.py) and the global random generators end in the same state; what is
    skipped is every ``torch.optim`` optimizer and its saved state (SAC's entropy-coefficient Adam included),
    the rollout or replay buffer and, with them, the import of ``torch._dynamo`` that the first optimizer of a
    process costs (about 2 CPU s).  Such a model acts (``predict``, the policy's layers, an LSTM's state) but
    cannot train or be saved: its optimizers raise :class:`InferenceOnlyError`.

    ``full=True``, and every other algorithm (TQC, CrossQ, the JAX ones of SBX), is ``cls.load`` itself.
    Either way the schedules are not unpickled (:func:`_custom_objects`).  Loading executes pickled code:
    check the file first (:func:`agents.verify`).
    """
    cls = algo_class(algo)
    on_policy = _inference_classes().get(cls)
    if full or on_policy is None:
        return cls.load(str(model_path), device="cpu", custom_objects=_custom_objects())
    from stable_baselines3.common.save_util import load_from_zip_file
    from stable_baselines3.common.vec_env.patch_gym import _convert_space

    data, params, variables = load_from_zip_file(str(model_path), device="cpu", custom_objects=_custom_objects())
    if not data or not params:
        raise ValueError(f"{model_path}: no {'data' if not data else 'parameters'} in the zip")
    modules = sorted(k for k in params if not k.endswith("optimizer"))
    if modules != ["policy"]:
        raise ValueError(f"{model_path}: the zip's networks are {modules}, a {cls.__name__} model saves ['policy']")
    for key in ("observation_space", "action_space", "policy_class"):
        if key not in data:
            raise ValueError(f"{model_path}: the zip's data has no {key!r}")
        if key != "policy_class":
            data[key] = _convert_space(data[key])
    policy_kwargs = dict(data.get("policy_kwargs") or {})
    policy_kwargs.pop("device", None)   # as BaseAlgorithm.load: the stored device is replaced by ours, and
    arch = policy_kwargs.get("net_arch")   # an old zip's [dict(pi=..., vf=...)] read as the dict
    if arch and isinstance(arch, list) and isinstance(arch[0], dict):
        policy_kwargs["net_arch"] = arch[0]
    data["policy_kwargs"] = policy_kwargs
    model = cls(policy=data["policy_class"], env=None, device="cpu", _init_setup_model=False)
    model.__dict__.update(data)
    model._setup_lr_schedule()
    model.set_random_seed(model.seed)    # as _setup_model, before the networks' initial weights are drawn
    kwargs = {**policy_kwargs, "optimizer_class": _NoOptimizer}
    if on_policy:
        kwargs["use_sde"] = model.use_sde
    model.policy = model.policy_class(model.observation_space, model.action_space, model.lr_schedule,
                                      **kwargs).to(model.device)
    model.policy.load_state_dict(params["policy"], strict=True)
    for name, value in (variables or {}).items():   # SAC's entropy coefficient: log_ent_coef or ent_coef_tensor
        if value is not None:
            setattr(model, name, value)
    if getattr(model, "log_ent_coef", None) is not None:   # learned: its optimizer (Adam) inert as well
        model.ent_coef_optimizer = _NoOptimizer([model.log_ent_coef])
    if hasattr(model, "_create_aliases"):   # SAC, TD3: model.actor, model.critic, ...
        model._create_aliases()
    if model.use_sde:
        model.policy.reset_noise()
    return model
