"""The wrappers by the names the hyperparameter files, sweeps and agent manifests write (``agents.wrappers.<Class>``),
and what a wrapper spec amounts to: the wrapped env (:func:`apply_wrappers`), the observation and action transforms a
:class:`agents.policy.Policy` applies (:func:`obs_transforms`, :func:`action_transforms`)."""
from __future__ import annotations

import gymnasium as gym

from .curricula import ArmPayloadMix, PendulumStartCurriculum, RandomizationCurriculum
from .history import HistoryError, ObsActionHistory, check_history_kwargs, history_dim
from .identification import IdentifiedPlant
from .observations import ArmFineError, ArmTrackingError, PendulumFineObs
from .priors import ActionScale, ArmComputedTorque, BaselinePrior, PendulumStateFeedback
from .rewards import ArmTrackingReward, PendulumAliveBonus

__all__ = ["WRAPPERS", "get_wrapper", "is_prior", "has_prior", "normalize_spec", "apply_wrappers", "obs_transforms", "action_transforms",
           "raw_obs_dim", "split_history"]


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
    "agents.wrappers.ObsActionHistory": ObsActionHistory,
    "agents.wrappers.BaselinePrior": BaselinePrior,
    "agents.wrappers.IdentifiedPlant": IdentifiedPlant,
}


def get_wrapper(name: str | None):
    """The wrapper class for a name from a hyperparameter file (None: no wrapper)."""
    if name is None:
        return None
    if name not in WRAPPERS:
        raise ValueError(f"unknown env_wrapper {name!r}; valid: {sorted(WRAPPERS)}")
    return WRAPPERS[name]


def is_prior(name: str) -> bool:
    """Whether the wrapper named ``name`` is a prior: a controller inside the agent, the network adding a
    residual (the class attribute ``is_prior``: :class:`~agents.wrappers.priors.PriorWrapper`'s model priors and
    :class:`~agents.wrappers.priors.BaselinePrior`).  Raises ValueError for a name the registry does not know."""
    return bool(getattr(get_wrapper(name), "is_prior", False))


def has_prior(spec) -> bool:
    """Whether a wrapper spec (a zoo ``env_wrapper`` value) holds a prior (:func:`is_prior`): the agent is residual."""
    return any(is_prior(n) for n, _ in normalize_spec(spec))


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


def split_history(spec) -> tuple[list, dict | None, list]:
    """``(inside, kwargs, outside)``: a spec split at its :class:`ObsActionHistory`: the specs (lists of
    ``{name: kwargs}``) of the wrappers before it in the list and after it, and its checked kwargs
    ``{"obs_steps", "action_steps"}`` (and ``"long_steps", "long_stride"`` when it has a long memory:
    :meth:`~agents.wrappers.history.HistoryLayout.kwargs`); ``(the whole spec, None, [])`` when it has none.

    Raises
    ------
    HistoryError
        The spec has more than one :class:`ObsActionHistory` (one history holds everything two would), or
        its kwargs are bad.
    """
    items = normalize_spec(spec)
    at = [i for i, (n, _) in enumerate(items) if getattr(get_wrapper(n), "stateful", False)]
    if not at:
        return [{n: kw} for n, kw in items], None, []
    if len(at) > 1:
        raise HistoryError(f"an env_wrapper spec takes one ObsActionHistory, this one has {len(at)}")
    i = at[0]
    layout = check_history_kwargs(**items[i][1])
    return ([{n: kw} for n, kw in items[:i]], layout.kwargs(), [{n: kw} for n, kw in items[i + 1:]])


def obs_transforms(spec) -> list:
    """The observation transforms of a wrapper spec, in order (what a Policy applies to raw observations).

    Raises
    ------
    HistoryError
        The spec holds an :class:`ObsActionHistory`, which is no pure transform: split the spec at it
        (:func:`split_history`) and take the transforms of each side.
    """
    if split_history(spec)[1] is not None:
        raise HistoryError("this env_wrapper spec holds ObsActionHistory, whose observation has a state: take "
                           "obs_transforms of each side of split_history(spec)")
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


def raw_obs_dim(spec, model_obs_dim: int, act_dim: int | None = None) -> int:
    """The env's observation size before the spec's observation wrappers.

    When an :class:`ObsActionHistory` is the first of them, the size is that of its input, ``(n − m·n_a) /
    (1 + k + L)`` with ``n`` its output size (the next observation wrapper's input, or ``model_obs_dim``),
    which needs ``act_dim`` (:math:`n_a`).
    """
    obs_wrappers = [(get_wrapper(n), kw) for n, kw in normalize_spec(spec)
                    if hasattr(get_wrapper(n), "transform") or getattr(get_wrapper(n), "stateful", False)]
    if not obs_wrappers:
        return model_obs_dim
    cls, kw = obs_wrappers[0]
    if not getattr(cls, "stateful", False):
        return cls.n_in
    if act_dim is None:
        raise HistoryError("raw_obs_dim of a spec that starts with ObsActionHistory needs act_dim")
    layout = check_history_kwargs(**kw)
    n_out = obs_wrappers[1][0].n_in if len(obs_wrappers) > 1 else int(model_obs_dim)
    d, rest = divmod(n_out - layout.action_steps * int(act_dim), layout.obs_copies)
    if rest or d < 1 or history_dim(d, int(act_dim), **layout.kwargs()) != n_out:
        args = ", ".join(f"{k}={v}" for k, v in layout.kwargs().items())
        raise HistoryError(f"an observation of {n_out} values is no ObsActionHistory({args}) of a "
                           f"{act_dim}-dim action")
    return d
