"""The wrappers by the names the hyperparameter files, sweeps and agent manifests write (``agents.wrappers.<Class>``),
and what a wrapper spec amounts to: the wrapped env (:func:`apply_wrappers`), the observation and action transforms a
:class:`agents.policy.Policy` applies (:func:`obs_transforms`, :func:`action_transforms`)."""
from __future__ import annotations

import gymnasium as gym

from .curricula import ArmPayloadMix, PendulumStartCurriculum, RandomizationCurriculum
from .observations import ArmFineError, ArmTrackingError, PendulumFineObs
from .priors import ActionScale, ArmComputedTorque, PendulumStateFeedback
from .rewards import ArmTrackingReward, PendulumAliveBonus

__all__ = ["WRAPPERS", "get_wrapper", "normalize_spec", "apply_wrappers", "obs_transforms", "action_transforms",
           "raw_obs_dim"]


#: wrapper name (as written in the hyperparameter files) -> class
WRAPPERS = {
    "agents.wrappers.ArmTrackingError": ArmTrackingError,
    "agents.wrappers.PendulumAliveBonus": PendulumAliveBonus,
    "agents.wrappers.ArmTrackingReward": ArmTrackingReward,
    "agents.wrappers.ActionScale": ActionScale,
    "agents.wrappers.ArmComputedTorque": ArmComputedTorque,
    "agents.wrappers.PendulumStateFeedback": PendulumStateFeedback,
    "agents.wrappers.PendulumStartCurriculum": PendulumStartCurriculum,
    "agents.wrappers.ArmPayloadMix": ArmPayloadMix,
    "agents.wrappers.RandomizationCurriculum": RandomizationCurriculum,
    "agents.wrappers.PendulumFineObs": PendulumFineObs,
    "agents.wrappers.ArmFineError": ArmFineError,
}


def get_wrapper(name: str | None):
    """The wrapper class for a name from a hyperparameter file (None: no wrapper)."""
    if name is None:
        return None
    if name not in WRAPPERS:
        raise ValueError(f"unknown env_wrapper {name!r}; valid: {sorted(WRAPPERS)}")
    return WRAPPERS[name]


def normalize_spec(spec) -> list[tuple[str, dict]]:
    """A zoo ``env_wrapper`` value (str, {name: kwargs}, or a list of those) -> [(name, kwargs)]."""
    if spec is None:
        return []
    items = spec if isinstance(spec, list) else [spec]
    out = []
    for item in items:
        if isinstance(item, str):
            out.append((item, {}))
        elif isinstance(item, dict) and len(item) == 1:
            (name, kw), = item.items()
            out.append((name, dict(kw or {})))
        else:
            raise ValueError(f"env_wrapper entries must be a class path or {{path: kwargs}}, got {item!r}")
    for name, _ in out:
        get_wrapper(name)
    return out


def apply_wrappers(env: gym.Env, spec, evaluation: bool = False) -> gym.Env:
    """Wrap ``env`` as the hyperparameter file's ``env_wrapper`` says (in order).

    With ``evaluation=True`` (the periodic evaluation env of a training run), each
    wrapper's training-only episode rules are switched off (its ``EVAL_OFF`` kwargs:
    no termination on a touch of the stop or on a tracking error, no payload-off
    episodes), so the evaluation scores whole episodes of the task itself, as
    :mod:`agents.score` and the evaluation suites do; the reward shaping stays (it
    only feeds the logged mean reward).
    """
    for name, kw in normalize_spec(spec):
        cls = get_wrapper(name)
        if evaluation:
            kw = {**kw, **getattr(cls, "EVAL_OFF", {})}
        env = cls(env, **kw)
    return env


def obs_transforms(spec) -> list:
    """The observation transforms of a wrapper spec, in order (what a Policy applies to raw observations)."""
    return [get_wrapper(n).transform for n, _ in normalize_spec(spec) if hasattr(get_wrapper(n), "transform")]


def action_transforms(spec) -> list:
    """The action transforms of a wrapper spec, outermost wrapper first (what a Policy applies to actions).

    Each is ``f(action, obs)``, ``obs`` being the observation the agent acted on
    after the spec's observation transforms and before normalization; wrappers
    with ``needs_obs`` (:class:`ArmComputedTorque`) use it, the others ignore it.
    """
    out = []
    for n, kw in normalize_spec(spec):
        cls = get_wrapper(n)
        if hasattr(cls, "transform_action"):
            if getattr(cls, "needs_obs", False):
                out.append(lambda a, x, cls=cls, kw=kw: cls.transform_action(a, x, **kw))
            else:
                out.append(lambda a, x, cls=cls, kw=kw: cls.transform_action(a, **kw))
    return out[::-1]  # the outermost wrapper sees the agent's action first


def raw_obs_dim(spec, model_obs_dim: int) -> int:
    """The env's observation size before the spec's observation wrappers."""
    obs_wrappers = [get_wrapper(n) for n, _ in normalize_spec(spec) if hasattr(get_wrapper(n), "transform")]
    return obs_wrappers[0].n_in if obs_wrappers else model_obs_dim
