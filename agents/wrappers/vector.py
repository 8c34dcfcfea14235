"""The agents' wrappers in batched form: Gymnasium vector wrappers over the vector envs of :mod:`envs.vector`.

Each class is the array form of one wrapper of this package (:data:`BATCHED` maps the single-env class to it),
built from the same parts: the observation wrappers' ``transform`` and the action wrappers' ``transform_action``
(already written for arrays ``(..., d)``) are called as they are; the reward shaping and the training-only episode
rules are the single wrappers' formulas over the batch, with the per-env state (the stop touches, the last
torque, a curriculum's generator) kept per row.  Env i of a batched stack gives the same observations, rewards
and ends as the single-env stack on ``gym.make(id, engine="analytic")`` with env i's seed and actions, to
round-off (``tests/test_train_vec.py``).

The stacks run on a vector env made with ``autoreset_mode="disabled"``: a wrapper may end an episode that the
env itself would go on with (:class:`VectorArmTrackingReward`'s ``terminate_deg``), so the caller resets the
envs that ended (``reset(options={"reset_mask": mask})``, Gymnasium's partial reset), which every wrapper here
passes through and honours per row.  :func:`apply_vector_wrappers` builds a stack from a hyperparameter file's
``env_wrapper`` spec; :func:`unbatchable` says why a spec cannot be batched (today: :class:`ArmPayloadMix`),
before anything is built.
"""
from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorActionWrapper, VectorEnv, VectorObservationWrapper, VectorWrapper
from gymnasium.vector.utils import batch_space

from .curricula import ArmPayloadMix, PendulumStartCurriculum, RandomizationCurriculum
from .identification import IdentifiedPlant
from .history import (HistoryError, ObsActionHistory, check_history_kwargs, check_history_spaces, fresh_history,
                      history_dim, history_fixed_dims, push, stack_history)
from .nominal import pendulum_lqr_cost_matrix
from .observations import ArmFineError, ArmTrackingError, PendulumFineObs
from .priors import ActionScale, ArmComputedTorque, BaselinePrior, PendulumStateFeedback
from .registry import get_wrapper, normalize_spec
from .rewards import (ArmTrackingReward, PendulumAliveBonus, check_terminate_deg, pendulum_bonus_sum,
                      pendulum_bonus_terms)

__all__ = ["BATCHED", "NOT_BATCHED", "VectorObsTransform", "VectorActionScale", "VectorPrior", "VectorBaselinePrior", "VectorIdentifiedPlant",
           "VectorArmTrackingReward", "VectorPendulumAliveBonus", "VectorPendulumStartCurriculum",
           "VectorRandomizationCurriculum", "VectorObsActionHistory",
           "unbatchable", "apply_vector_wrappers", "reset_rows"]

#: single-env wrappers that have no batched form, and why (the run falls back to single envs)
NOT_BATCHED = {
    ArmPayloadMix: "ArmPayloadMix switches each episode between two envs of different chains (the payload link "
                   "or none), and a vector env steps one chain shape",
}


def reset_rows(env: VectorEnv, options) -> np.ndarray:
    """The envs a ``reset`` call resets: ``options["reset_mask"]``, or every env."""
    if options and "reset_mask" in options:
        return np.asarray(options["reset_mask"], bool)
    return np.ones(env.num_envs, bool)


def _seed_rows(seed, n: int) -> list:
    """Per-env seeds of a vector ``reset(seed=...)``: None, an int (env i: seed + i) or one per env."""
    if seed is None:
        return [None] * n
    if isinstance(seed, (int, np.integer)):
        return [int(seed) + i for i in range(n)]
    return list(seed)


def _task(env: VectorEnv) -> str:
    base = env.unwrapped
    return getattr(getattr(base, "env_class", None), "env_id", None)


def _need_disabled(env: VectorEnv, name: str) -> None:
    if env.metadata.get("autoreset_mode") != AutoresetMode.DISABLED:
        raise ValueError(f"{name} (batched) needs a vector env made with autoreset_mode='disabled' (the stack may "
                         f"end episodes the env goes on with), got {env.metadata.get('autoreset_mode')!r}")


class VectorObsTransform(VectorObservationWrapper):
    """An observation wrapper's ``transform`` over the batch (:class:`ArmTrackingError`, :class:`ArmFineError`,
    :class:`PendulumFineObs`)."""

    def __init__(self, env: VectorEnv, single_cls):
        super().__init__(env)
        self.single_cls = single_cls
        n_in = single_cls.n_in
        if env.single_observation_space.shape != (n_in,):
            raise ValueError(f"{single_cls.__name__} needs a {n_in}-dim observation, got "
                             f"{env.single_observation_space.shape}")
        n_out = single_cls.transform(np.zeros(n_in, np.float32)).shape[-1]
        self.single_observation_space = spaces.Box(-np.inf, np.inf, shape=(n_out,), dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, env.num_envs)

    def observations(self, observations):
        return self.single_cls.transform(observations)


class VectorActionScale(VectorActionWrapper):
    """:class:`ActionScale` over the batch."""

    single_cls = ActionScale

    def __init__(self, env: VectorEnv, scale: float = 0.5):
        super().__init__(env)
        if not 0 < float(scale) <= 1:
            raise ValueError(f"ActionScale scale must be in (0, 1], got {scale!r}")
        self.scale = float(scale)

    def actions(self, actions):
        return ActionScale.transform_action(actions, self.scale)


class VectorPrior(VectorWrapper):
    """A model prior (:class:`ArmComputedTorque`, :class:`PendulumStateFeedback`) over the batch: the env gets
    ``transform_action(action, obs)`` with each env's last observation."""

    def __init__(self, env: VectorEnv, single_cls, **kw):
        super().__init__(env)
        self.single_cls = single_cls
        self.kw = single_cls.check_kwargs(**kw)
        task = {ArmComputedTorque: "TwoLinkArmTracking-v0", PendulumStateFeedback: "DoublePendulumBalance-v0"}
        if _task(env) != task[single_cls]:
            raise ValueError(f"{single_cls.__name__} wraps {task[single_cls]}, not {_task(env)!r}")
        lim = np.asarray(env.unwrapped.proto.torque_limit, float)
        if single_cls is ArmComputedTorque:
            from .nominal import nominal_arm
            nominal = nominal_arm().torque_limit
        else:
            from envs.params import PendulumParams
            nominal = PendulumParams().torque_limit
        if not np.allclose(lim, nominal):
            raise ValueError(f"{single_cls.__name__} assumes the nominal torque limits {nominal}, the env has "
                             f"{tuple(lim)}")
        self._obs = None

    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        self._obs = obs   # a partial reset returns every env's observation (the others unchanged)
        return obs, info

    def step(self, actions):
        if self._obs is None:
            raise RuntimeError(f"{self.single_cls.__name__} (batched): step() before reset()")
        obs, r, term, trunc, info = self.env.step(self.single_cls.transform_action(actions, self._obs, **self.kw))
        self._obs = obs
        return obs, r, term, trunc, info


class VectorBaselinePrior(VectorWrapper):
    """:class:`BaselinePrior` over the batch: one baseline in its batch form, one row per env, each row started at
    the first step after that env's reset (a partial reset starts only its rows)."""

    def __init__(self, env: VectorEnv, controller: str = "dip-hybrid-adaptive", scale: float = 0.5,
                 controller_kwargs: dict | None = None, gate: float | None = None, blend: bool = False,
                 floor: float = 0.0, feedforward=None):
        super().__init__(env)
        self.single_cls = BaselinePrior
        self.kw = BaselinePrior.check_kwargs(controller=controller, scale=scale, controller_kwargs=controller_kwargs,
                                             gate=gate, blend=blend, floor=floor, feedforward=feedforward)
        self.controller = BaselinePrior.make_controller(self.kw, env.unwrapped.proto)
        self._obs = None
        self._start = np.ones(env.num_envs, bool)

    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        self._start = self._start | reset_rows(self.env, options)
        self._obs = obs   # a partial reset returns every env's observation (the others unchanged)
        return obs, info

    def step(self, actions):
        if self._obs is None:
            raise RuntimeError("BaselinePrior (batched): step() before reset()")
        prior, _ = self.controller.predict(np.asarray(self._obs, np.float32), episode_start=self._start.copy())
        self._start[:] = False
        kw = self.kw
        obs, r, term, trunc, info = self.env.step(
            BaselinePrior.combine(prior, actions, kw["scale"], self._obs, kw["gate"], kw["blend"], kw["floor"],
                                  kw["feedforward"]))
        self._obs = obs
        return obs, r, term, trunc, info


class VectorIdentifiedPlant(VectorWrapper):
    """:class:`IdentifiedPlant` over the batch: one baseline per env, each stepped on its env's rows as the single
    wrapper steps its own (a batch of one row), so a partial reset starts only the reset envs' baselines and the
    others are not stepped twice.  The identification is a matrix product per row over the candidates, cheap
    beside the env; the baselines' batch form is row for row their scalar form (tests/test_baselines_batched.py),
    so the agent's :class:`agents.policy.Policy`, which carries one baseline over a batch of episodes, sees the
    same values."""

    def __init__(self, env: VectorEnv, controller: str = "dip-hybrid-adaptive", controller_kwargs: dict | None = None,
                 encoding_std: float | None = None):
        super().__init__(env)
        self.single_cls = IdentifiedPlant
        self.kw = IdentifiedPlant.check_kwargs(controller=controller, controller_kwargs=controller_kwargs,
                                               encoding_std=encoding_std)
        proto = env.unwrapped.proto
        self.controllers = [IdentifiedPlant.make_controller(self.kw, proto) for _ in range(env.num_envs)]
        self._table = IdentifiedPlant.scale_table(self.controllers[0], self.kw["encoding_std"])
        self._n_in = int(env.single_observation_space.shape[0])
        self.single_observation_space = IdentifiedPlant.observation_box(env.single_observation_space,
                                                                        self._table.shape[1], self.kw["encoding_std"])
        self.observation_space = batch_space(self.single_observation_space, env.num_envs)
        self._out = None

    def own_fixed_dims(self) -> tuple[int, ...]:
        """As :meth:`IdentifiedPlant.own_fixed_dims`."""
        return IdentifiedPlant.appended_dims(self._n_in, self._table.shape[1], self.kw["encoding_std"])

    def _observe(self, obs, rows, start: bool) -> np.ndarray:
        obs = np.asarray(obs, np.float32).reshape(self.num_envs, -1)
        out = np.empty((self.num_envs, self.single_observation_space.shape[0]), np.float32) if self._out is None \
            else self._out.copy()
        for i in np.flatnonzero(rows):
            out[i] = IdentifiedPlant.observe(self.controllers[i], self._table, obs[i:i + 1], [start])[0]
        return out

    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        rows = reset_rows(self.env, options)
        if self._out is None and not rows.all():
            raise ValueError("IdentifiedPlant (batched): a partial reset before the first reset of every env")
        self._out = self._observe(obs, rows, True)
        return self._out.copy(), info

    def step(self, actions):
        if self._out is None:
            raise RuntimeError("IdentifiedPlant (batched): step() before reset()")
        obs, r, term, trunc, info = self.env.step(actions)
        self._out = self._observe(obs, np.ones(self.num_envs, bool), False)
        return self._out.copy(), r, term, trunc, info


class VectorArmTrackingReward(VectorWrapper):
    """:class:`ArmTrackingReward` over the batch: the same two Laplace kernels and torque cost per env, and the
    training-only end of an episode past ``terminate_deg``."""

    single_cls = ArmTrackingReward
    EVAL_OFF = ArmTrackingReward.EVAL_OFF

    def __init__(self, env: VectorEnv, sigma_fine_deg: float = 0.5, sigma_coarse_deg: float = 10.0,
                 torque_cost: float = 0.001, terminate_deg: float | None = None):
        super().__init__(env)
        self.sf, self.sc, self.tc = float(sigma_fine_deg), float(sigma_coarse_deg), float(torque_cost)
        self.terminate_deg = check_terminate_deg(terminate_deg)
        if self.terminate_deg is not None:
            _need_disabled(env, "ArmTrackingReward with terminate_deg")

    def step(self, actions):
        obs, r, term, trunc, info = self.env.step(actions)
        err = np.asarray(info["error"], dtype=np.float64)
        e = np.degrees(np.sqrt(err[:, 0] * err[:, 0] + err[:, 1] * err[:, 1]))   # deg, ‖θd − θ‖ per env
        a = np.clip(np.asarray(actions, dtype=np.float64).reshape(self.num_envs, -1), -1, 1)
        r = 0.5 * np.exp(-e / self.sf) + 0.5 * np.exp(-e / self.sc) - self.tc * np.einsum("ij,ij->i", a, a)
        if self.terminate_deg is not None:
            out = e > self.terminate_deg
            if out.any():
                term, trunc = term | out, trunc & ~out
        return obs, r, term, trunc, info


class VectorPendulumAliveBonus(VectorWrapper):
    """:class:`PendulumAliveBonus` over the batch (every term; the touch rule and the torque-change term keep
    their state per env; the step count of ``touch_from_step`` is the batch's, which is each env's)."""

    single_cls = PendulumAliveBonus
    EVAL_OFF = PendulumAliveBonus.EVAL_OFF

    def __init__(self, env: VectorEnv, **kw):
        super().__init__(env)
        p = PendulumAliveBonus.__new__(PendulumAliveBonus)   # the single wrapper's own checks and defaults
        PendulumAliveBonus.__init__(p, _KwargsOnly(), **kw)
        self.p = p
        if p.terminate_on_touch:
            _need_disabled(env, "PendulumAliveBonus with terminate_on_touch")
        n = env.num_envs
        self._left_stop = np.zeros(n, bool)
        self._tau_prev = np.zeros(n)
        self._total_steps = 0
        self.last_terms: dict = {}   # the last step's terms, one array row per env (pendulum_bonus_terms)

    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        rows = reset_rows(self, options)
        self._left_stop[rows] = ~np.asarray(info["on_stop"], bool)[rows]
        self._tau_prev[rows] = 0.0
        return obs, info

    def step(self, actions):
        p = self.p
        obs, r, term, trunc, info = self.env.step(actions)
        self._total_steps += 1
        r = np.asarray(r, dtype=np.float64)
        on = np.asarray(info["on_stop"], bool)
        if p.terminate_on_touch and self._total_steps > p.touch_from_step:
            live = np.asarray(info["time"]) > p.touch_grace_s
            touch = live & on & self._left_stop
            term, trunc = term | touch, trunc & ~touch
            self._left_stop |= live & ~on
        qpos, qvel = np.asarray(info["qpos"]), np.asarray(info["qvel"])
        xpx = tau = lim = None
        if p.w_lqr:
            from baselines.pendulum import virtual_state
            P, nominal = pendulum_lqr_cost_matrix(), self.env.unwrapped.proto.nominal_params
            xpx = np.empty(self.num_envs)
            for i in range(self.num_envs):   # the scalar virtual link per env (numpy's arctan2 rounds otherwise)
                x = virtual_state(nominal, np.concatenate([qpos[i], qvel[i]]))
                xpx[i] = float(x @ P @ x)
        if p.w_dtau:
            tau = np.asarray(info["torque"], dtype=np.float64).reshape(self.num_envs, -1)[:, 0]
            lim = self.env.unwrapped.torque_limit[:, 0]
        self.last_terms = pendulum_bonus_terms(
            p, r, np.asarray(actions, dtype=np.float64).reshape(self.num_envs, -1), qpos[:, 0] - np.pi / 2,
            np.asarray(info["theta_v"], dtype=np.float64), qvel[:, 0], xpx, tau, self._tau_prev, lim,
            np.asarray(term, bool))
        if p.w_dtau:
            self._tau_prev = tau.copy()
        r = np.asarray(pendulum_bonus_sum(self.last_terms), dtype=np.float64)
        return obs, r, term, trunc, info


class _KwargsOnly(gym.Env):
    """Stands in for the env while a single wrapper's ``__init__`` checks its kwargs and sets its constants (the
    ones used here read nothing from the env)."""


class VectorPendulumStartCurriculum(VectorWrapper):
    """:class:`PendulumStartCurriculum` over the batch: each env's start drawn from its own generator (seeded by
    its first seeded reset, as the single wrapper's), the ranges grown with the batch's step count."""

    single_cls = PendulumStartCurriculum

    def __init__(self, env: VectorEnv, start_deg=(2.0, 5.0), full_deg=(10.0, 30.0), ramp_steps: int = 100_000):
        super().__init__(env)
        self.c = PendulumStartCurriculum.__new__(PendulumStartCurriculum)
        PendulumStartCurriculum.__init__(self.c, _KwargsOnly(), start_deg, full_deg, ramp_steps)
        self._rngs = [np.random.default_rng(0) for _ in range(env.num_envs)]

    def reset(self, *, seed=None, options=None):
        options = dict(options or {})
        if "qpos" in options or "qvel" in options:
            return self.env.reset(seed=seed, options=options)
        rows = reset_rows(self, options)
        seeds = _seed_rows(seed, self.num_envs)
        r1, r2 = np.radians(self.c.current_range_deg())
        lim = self.env.unwrapped.proto.plant_params.ankle_limit
        m1 = min(r1, lim)
        q = np.zeros((self.num_envs, 2))
        for i in np.flatnonzero(rows):
            if seeds[i] is not None:
                self._rngs[i] = np.random.default_rng(seeds[i])
            g = self._rngs[i]
            q[i] = (np.pi / 2 + g.uniform(-m1, m1), g.uniform(-r2, r2))
        options.update(qpos=q, qvel=np.zeros((self.num_envs, 2)))
        return self.env.reset(seed=seed, options=options)

    def step(self, actions):
        self.c._steps += 1
        return self.env.step(actions)


class VectorRandomizationCurriculum(VectorWrapper):
    """:class:`RandomizationCurriculum` over the batch: the fraction grown with the batch's step count (each
    env's), set before the resets the caller asks (``autoreset_mode="disabled"``: every reset of the batched
    training VecEnv) and, under an autoreset mode, before each step (whose autoresets draw with it).  Env i
    then draws as the single wrapper over env i does -- under an autoreset mode only once the ramp is over
    (or with ``start_fraction`` 1, as the shipped recipes): during a ramp the batch's step count is not each
    env's there (next_step counts the step that resets an env, same_step resets before the step is counted),
    so a ramped fraction can be a step or more behind or ahead of the single wrapper's.

    The nominal share: each env has its own generator for the decisions (seeded with env i's seed, seed + i,
    by a seeded reset, as :class:`VectorPendulumStartCurriculum`'s), and each env being reset
    (:func:`reset_rows`) makes one decision, so env i decides exactly as the single wrapper over env i with
    seed + i; the vector env's fraction is then set per row (``set_randomize_fraction(f, rows)``: 0 with
    ``centre="task"``, the task's own values, for the nominal rows).  :attr:`last_nominal` is each env's (N,) bool.  With ``nominal_share == 0`` no number is
    drawn and one fraction is set for the whole batch, as before the share.

    Under an autoreset mode (``"next_step"``, ``"same_step"``) the env resets rows inside ``step``, so the
    decision of an env's next episode is drawn ahead, when it is first needed before a step, and its
    fraction set for that row then; after the step, the rows that autoreset (next_step: those that ended at
    the step before; same_step: those that ended in it) take it as their :attr:`last_nominal`.  Each env's
    generator still makes one decision per episode, in order, so the decisions are the single wrapper's
    too (an explicit reset of that env takes the decision drawn ahead, or, seeded, reseeds and draws anew,
    as the single wrapper does).  The stack's wrappers inside this one must not end episodes the env
    goes on with (they need ``"disabled"`` for that anyway).  Training runs the disabled mode.
    """

    single_cls = RandomizationCurriculum
    EVAL_OFF = RandomizationCurriculum.EVAL_OFF

    def __init__(self, env: VectorEnv, start_fraction: float = 0.0, ramp_steps: int = 200_000,
                 nominal_share: float = 0.0):
        super().__init__(env)
        self.start_fraction, self.ramp_steps, self.nominal_share = RandomizationCurriculum.check_kwargs(
            start_fraction, ramp_steps, nominal_share)
        u = env.unwrapped
        if not hasattr(u, "set_randomize_fraction"):
            raise ValueError(f"RandomizationCurriculum (batched) wraps a vector env of envs.vector, not {u!r}")
        self.active = u.randomize_spec is not None
        self._auto = env.metadata.get("autoreset_mode") != AutoresetMode.DISABLED
        self._same_step = env.metadata.get("autoreset_mode") == AutoresetMode.SAME_STEP
        self._steps = 0
        self._set = None   # the fraction last set for the whole batch (nominal_share 0)
        n = env.num_envs
        self._rngs = [np.random.default_rng(0) for _ in range(n)]   # env i's decisions (its seeded reset)
        self._ahead = [None] * n             # env i's next decision, drawn ahead (autoreset modes), or None
        self._ended = np.zeros(n, bool)      # next_step: the envs that ended at the last step (reset by the next)
        self.last_nominal = np.zeros(n, bool)

    def current_fraction(self) -> float:
        """The fraction the next resets draw with (unless the nominal share draws them at 0)."""
        return RandomizationCurriculum.fraction_at(self._steps, self.start_fraction, self.ramp_steps)

    def _update(self) -> None:
        f = self.current_fraction()
        if self.active and f != self._set:
            self.env.unwrapped.set_randomize_fraction(f)
            self._set = f

    def _decide(self, i: int) -> bool:
        """Env i's decision for its next episode (the one drawn ahead, else one ``random()`` now)."""
        if self._ahead[i] is None:
            self._ahead[i] = bool(self._rngs[i].random() < self.nominal_share)
        return self._ahead[i]

    def _set_rows(self, rows: np.ndarray, nominal: np.ndarray) -> None:
        """The fractions of the envs of ``rows``: 0 for the nominal ones, the curriculum's for the others."""
        u, f = self.env.unwrapped, self.current_fraction()
        if (rows & nominal).any():
            u.set_randomize_fraction(0.0, rows & nominal, centre="task")
        if (rows & ~nominal).any():
            u.set_randomize_fraction(f, rows & ~nominal)

    def reset(self, *, seed=None, options=None):
        if not self.active:
            return self.env.reset(seed=seed, options=options)
        if self.nominal_share == 0.0:
            self._update()
            return self.env.reset(seed=seed, options=options)
        rows = reset_rows(self, options)
        seeds = _seed_rows(seed, self.num_envs)
        nominal = np.zeros(self.num_envs, bool)
        for i in np.flatnonzero(rows):
            if seeds[i] is not None:
                self._rngs[i] = np.random.default_rng(seeds[i])
                self._ahead[i] = None
            nominal[i] = self._decide(i)
            self._ahead[i] = None
        self._set_rows(rows, nominal)
        self.last_nominal[rows] = nominal[rows]
        self._ended[rows] = False
        return self.env.reset(seed=seed, options=options)

    def step(self, actions):
        if not self._auto:
            self._steps += 1
            return self.env.step(actions)
        if not self.active or self.nominal_share == 0.0:
            self._update()
            self._steps += 1
            return self.env.step(actions)
        nominal = np.array([self._decide(i) for i in range(self.num_envs)], bool)
        self._set_rows(np.ones(self.num_envs, bool), nominal)
        self._steps += 1
        obs, r, term, trunc, info = self.env.step(actions)
        ended = np.asarray(term, bool) | np.asarray(trunc, bool)
        reset = ended if self._same_step else self._ended
        for i in np.flatnonzero(reset):
            self.last_nominal[i] = nominal[i]
            self._ahead[i] = None
        self._ended = np.zeros(self.num_envs, bool) if self._same_step else ended
        return obs, r, term, trunc, info


class VectorObsActionHistory(VectorWrapper):
    """:class:`ObsActionHistory` over the batch: each row's buffers (its previous observations and last
    actions), updated by the single wrapper's functions (:func:`~agents.wrappers.history.push`,
    :func:`~agents.wrappers.history.stack_history`) and made fresh for the rows a reset resets
    (:func:`reset_rows`: every row, or ``options["reset_mask"]``).  Needs ``autoreset_mode="disabled"``
    (the batched training VecEnv's): under an autoreset mode the env would reset rows inside ``step``,
    unseen by the buffers."""

    single_cls = ObsActionHistory

    def __init__(self, env: VectorEnv, **kwargs):
        super().__init__(env)
        self.layout = check_history_kwargs(**kwargs)
        _need_disabled(env, "ObsActionHistory")
        self.n_obs, self.n_act = check_history_spaces(env.single_observation_space, env.single_action_space)
        n = history_dim(self.n_obs, self.n_act, **self.layout.kwargs())
        self.single_observation_space = spaces.Box(-np.inf, np.inf, shape=(n,), dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, env.num_envs)
        self._obs = None
        self._obs_prev = np.zeros((env.num_envs, self.layout.depth, self.n_obs), np.float32)
        self._act_prev = np.zeros((env.num_envs, self.layout.action_steps, self.n_act), np.float32)

    def map_fixed_dims(self, dims) -> tuple[int, ...]:
        """As :meth:`ObsActionHistory.map_fixed_dims`."""
        return history_fixed_dims(dims, self.n_obs, self.layout.obs_copies)

    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        rows = reset_rows(self, options)
        obs = np.asarray(obs, dtype=np.float32).reshape(self.num_envs, self.n_obs)
        if self._obs is None and not rows.all():
            raise HistoryError("ObsActionHistory (batched): a partial reset before the first reset of every env")
        self._obs = obs.copy()   # a partial reset returns every env's observation (the others unchanged)
        fresh = fresh_history(obs[rows], self.layout.depth, self.layout.action_steps, self.n_act)
        self._obs_prev[rows], self._act_prev[rows] = fresh
        return stack_history(self._obs, self._obs_prev, self._act_prev, self.layout.obs_index), info

    def step(self, actions):
        if self._obs is None:
            raise HistoryError("ObsActionHistory (batched): step() before reset()")
        a = np.clip(np.asarray(actions, dtype=np.float32).reshape(self.num_envs, self.n_act), -1.0, 1.0)
        self._act_prev = push(self._act_prev, a)
        obs, r, term, trunc, info = self.env.step(actions)
        self._obs_prev = push(self._obs_prev, self._obs)
        self._obs = np.asarray(obs, dtype=np.float32).reshape(self.num_envs, self.n_obs).copy()
        return stack_history(self._obs, self._obs_prev, self._act_prev, self.layout.obs_index), r, term, trunc, info


#: single-env wrapper class -> a function (vector env, **kwargs) -> its batched form
BATCHED = {
    ArmTrackingError: lambda env: VectorObsTransform(env, ArmTrackingError),
    ArmFineError: lambda env: VectorObsTransform(env, ArmFineError),
    PendulumFineObs: lambda env: VectorObsTransform(env, PendulumFineObs),
    ActionScale: VectorActionScale,
    ArmComputedTorque: lambda env, **kw: VectorPrior(env, ArmComputedTorque, **kw),
    PendulumStateFeedback: lambda env, **kw: VectorPrior(env, PendulumStateFeedback, **kw),
    ArmTrackingReward: VectorArmTrackingReward,
    PendulumAliveBonus: VectorPendulumAliveBonus,
    PendulumStartCurriculum: VectorPendulumStartCurriculum,
    RandomizationCurriculum: VectorRandomizationCurriculum,
    ObsActionHistory: VectorObsActionHistory,
    BaselinePrior: VectorBaselinePrior,
    IdentifiedPlant: VectorIdentifiedPlant,
}


def unbatchable(spec) -> str | None:
    """Why the ``env_wrapper`` spec cannot run on a vector env (a sentence), or None when every wrapper can."""
    for name, _ in normalize_spec(spec):
        cls = get_wrapper(name)
        if cls in NOT_BATCHED:
            return NOT_BATCHED[cls]
        if cls not in BATCHED:  # pragma: no cover  (a new wrapper registered without a batched form)
            return f"{name} has no batched form in agents.wrappers.vector"
    return None


def apply_vector_wrappers(env: VectorEnv, spec, evaluation: bool = False) -> VectorEnv:
    """Wrap the vector env as :func:`agents.wrappers.apply_wrappers` wraps a single env (same order, same
    ``EVAL_OFF`` rules with ``evaluation=True``).

    Raises
    ------
    ValueError
        A wrapper of the spec has no batched form (:func:`unbatchable` says which and why).
    """
    why = unbatchable(spec)
    if why is not None:
        raise ValueError(f"this env_wrapper spec cannot be batched: {why}")
    for name, kw in normalize_spec(spec):
        cls = get_wrapper(name)
        if evaluation:
            kw = {**kw, **getattr(cls, "EVAL_OFF", {})}
        env = BATCHED[cls](env, **kw)
    return env
