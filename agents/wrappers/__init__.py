"""Wrappers of the agents: observation transforms and priors (applied identically at training time and
inside :class:`agents.policy.Policy`), and training-only reward shaping and start curricula.

Each wrapper's transform is a pure function of one observation (no state), so
the :class:`~agents.policy.Policy` can apply it to the raw env observation that
the evaluation feeds it, exactly as the training env did; the one stateful
observation wrapper, :class:`~agents.wrappers.history.ObsActionHistory` (the
last observations and actions), has its buffers carried per row by the Policy's
``state``, and so have the one stateful prior, :class:`~agents.wrappers.priors.BaselinePrior` (a baseline
controller with its state: :class:`agents.policy.PriorState`), and :class:`~agents.wrappers.identification.IdentifiedPlant`
(a baseline's identified plant appended to the observation).  rl-baselines3-zoo can use them too (``env_wrapper: agents.wrappers.ArmTrackingError``): every
wrapper is named ``agents.wrappers.<Class>`` in the hyperparameter files, the
sweeps and the agent manifests, whichever module below holds it.

Modules: :mod:`~agents.wrappers.observations`, :mod:`~agents.wrappers.history` (the observation/action
history), :mod:`~agents.wrappers.rewards` (reward shaping), :mod:`~agents.wrappers.priors` (action scale and model
priors), :mod:`~agents.wrappers.curricula` (start curriculum, payload mix, randomization curriculum),
:mod:`~agents.wrappers.identification` (the identified plant as an input),
:mod:`~agents.wrappers.nominal` (the nominal models they use),
:mod:`~agents.wrappers.registry` (names -> classes, specs -> transforms).
"""
from __future__ import annotations

from .curricula import ArmPayloadMix, PendulumStartCurriculum, RandomizationCurriculum
from .history import HistoryError, ObsActionHistory
from .identification import IdentifiedPlant
from .nominal import nominal_arm, pendulum_lqr_cost_matrix
from .observations import ArmFineError, ArmTrackingError, PendulumFineObs
from .priors import ActionScale, ArmComputedTorque, BaselinePrior, PendulumStateFeedback, PriorError, PriorWrapper
from .registry import (WRAPPERS, action_transforms, apply_wrappers, get_wrapper, has_prior, is_prior, normalize_spec,
                       obs_transforms,
                       raw_obs_dim, split_history)
from .rewards import ArmTrackingReward, PendulumAliveBonus

__all__ = ["ArmTrackingError", "PendulumFineObs", "ArmFineError", "PendulumAliveBonus", "ArmTrackingReward",
           "ActionScale", "PriorWrapper", "BaselinePrior", "IdentifiedPlant", "PriorError", "ArmComputedTorque", "PendulumStateFeedback", "PendulumStartCurriculum",
           "ArmPayloadMix", "RandomizationCurriculum", "ObsActionHistory", "HistoryError", "pendulum_lqr_cost_matrix",
           "nominal_arm", "WRAPPERS", "get_wrapper", "is_prior", "has_prior", "normalize_spec", "apply_wrappers", "obs_transforms",
           "action_transforms", "raw_obs_dim", "split_history"]
