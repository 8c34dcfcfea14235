"""A trained stable-baselines3 model as a controller with the baselines' ``predict`` interface.

:class:`Policy` wraps one model with everything needed to act on the *raw*
env observation exactly as during training: the observation wrapper (if any,
see :mod:`agents.wrappers`), then the frozen VecNormalize observation
statistics ``clip((x − μ) / √(σ² + ε), ±clip_obs)``, then the network's
deterministic action, clipped to [−1, 1], then the action wrappers' transforms
(e.g. :class:`agents.wrappers.ActionScale`).  So the evaluation loop treats agents
and baselines alike (SPEC section 4) and cannot lose the normalization
statistics (SPEC section 5).

A recurrent agent (:data:`agents.algos.RECURRENT`: ``ppo-lstm``, an LSTM policy) takes the LSTM state
``(h, c)``, each ``(n_layers, n, hidden)``, and one ``episode_start`` per row, and returns the new state:
the caller holds it (the one episode loop, :mod:`envs.episode`, passes it back each step and sets
``episode_start`` true at an episode's first step, which zeroes that row's state), so the :class:`Policy`
object itself holds no state and row i of a batch is the episode of row i alone.

An agent trained with :class:`agents.wrappers.ObsActionHistory` (its previous observations and last
actions in the observation) has its history carried the same way: ``state`` is ``(obs_prev, act_prev)``,
``(n, depth, d)`` and ``(n, action_steps, n_a)`` float32 (the buffers of
:mod:`agents.wrappers.history`, ``d`` the size of the observation the history wraps, ``depth`` its
``obs_steps`` or, with a long memory, ``long_steps × long_stride`` when that is more), made fresh for the
rows whose ``episode_start`` is true (the first observation repeated, zero actions, as the wrapper's
reset), and the action recorded is the one the wrapper saw in training (after the action transforms of
the wrappers outside it, clipped to [-1, 1]).  A recurrent agent with a history is refused (one ``state``
per agent).

An agent trained with :class:`agents.wrappers.BaselinePrior` (a classical baseline inside the agent, the
network adding a residual) has the baseline carried the same way: ``state`` is a :class:`PriorState`, the
baseline controller in its batch form (one row per row of the batch, started by ``episode_start``) and the
state of the rest (None, the LSTM's or the history's); ``state=None`` builds a fresh baseline.  The baseline
is the innermost wrapper (it sees the raw observation and gives the env action last).

Security: a stable-baselines3 zip and a VecNormalize pickle execute pickled
code when loaded.  :func:`agents.load` loads only files whose sha256 matches
``agents/trained/manifest.json``; :func:`load_run` (a fresh training run of
your own) does not check.
"""
from __future__ import annotations

import hashlib
import pickle
from pathlib import Path

import numpy as np
import yaml

from envs.episode import PAD_ROWS, pad_batch

from .algos import RECURRENT, algo_class
from .inference import InferenceOnlyError, deterministic_actor, load_model  # noqa: F401  (re-exported)
from .wrappers import action_transforms, get_wrapper, normalize_spec, obs_transforms, raw_obs_dim, split_history
from .wrappers.identification import IdentifiedPlant
from .wrappers.priors import BaselinePrior, PriorError
from .wrappers.history import check_history_kwargs, fresh_history, history_dim, push, stack_history

__all__ = ["INTERFACE_KEYS", "Policy", "PriorState", "baseline_prior", "carried_controller", "build_policy", "interface_kwargs",
           "load_run", "read_obs_stats", "sha256_of"]

#: env kwargs that change what an observation/action means or when it is taken:
#: an agent trained with them must be evaluated with the same values.  The other
#: training kwargs (reward shaping, episode length, start distribution,
#: termination) are training-time curricula only.
INTERFACE_KEYS = ("control_hz", "physics_hz", "torque_limit")


def sha256_of(path: str | Path) -> str:
    """Hex sha256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def interface_kwargs(env_kwargs: dict | None) -> dict:
    """The subset of training env kwargs the evaluation must reuse (:data:`INTERFACE_KEYS`)."""
    return {k: v for k, v in dict(env_kwargs or {}).items() if k in INTERFACE_KEYS}


def _eval_mode_once(model) -> None:
    """Put the SB3 policy in evaluation mode now, and make its ``set_training_mode`` (which SB3's
    ``predict`` calls on every call, walking every torch module) act only when the mode changes: the
    same actions, without a quarter of an arm agent's per-step cost (measured, cProfile)."""
    policy = getattr(model, "policy", None)
    if policy is None or not hasattr(policy, "set_training_mode"):
        return
    original = policy.set_training_mode
    original(False)
    current = [False]

    def set_training_mode(mode: bool) -> None:
        if bool(mode) != current[0]:
            original(mode)
            current[0] = bool(mode)
    policy.set_training_mode = set_training_mode


class PriorState:
    """The ``state`` of an agent with a :class:`~agents.wrappers.BaselinePrior`: ``controller``, the baseline
    holding one row per row of the batch, and ``inner``, the state of the rest of the agent (None, an LSTM's
    ``(h, c)``, a history's ``(obs_prev, act_prev)``)."""

    __slots__ = ("controller", "inner")

    def __init__(self, controller, inner=None):
        self.controller, self.inner = controller, inner

    def __repr__(self):
        return f"PriorState({getattr(self.controller, 'name', self.controller)!r}, rows={getattr(self.controller, 'rows', None)})"


def carried_controller(spec) -> tuple | None:
    """``(class, checked kwargs)`` of the spec's wrapper that holds a baseline with its state
    (:class:`~agents.wrappers.BaselinePrior`, :class:`~agents.wrappers.IdentifiedPlant`: ``carries_controller``), or
    None.

    Raises
    ------
    PriorError
        More than one, or a wrapper inside it (before it in the list) that transforms observations or actions
        or holds a history: the baseline must see the raw observation (and a prior give the env its action last).
    """
    items = normalize_spec(spec)
    at = [i for i, (n, _) in enumerate(items) if getattr(get_wrapper(n), "carries_controller", False)]
    if not at:
        return None
    if len(at) > 1:
        raise PriorError(f"an env_wrapper spec takes one wrapper that carries a baseline (BaselinePrior or "
                         f"IdentifiedPlant), this one has {len(at)}")
    name = items[at[0]][0]
    cls = get_wrapper(name)
    for inner, _ in items[:at[0]]:
        c = get_wrapper(inner)
        if hasattr(c, "transform") or hasattr(c, "transform_action") or getattr(c, "stateful", False):
            raise PriorError(f"{cls.__name__} must be the innermost wrapper that touches observations or actions; "
                             f"{inner} is inside it (list it after {cls.__name__})")
    return cls, cls.check_kwargs(**items[at[0]][1])


def baseline_prior(spec) -> dict | None:
    """The checked kwargs (:meth:`BaselinePrior.check_kwargs`) of the spec's :class:`~agents.wrappers.BaselinePrior`,
    or None (also for a spec whose baseline is an :class:`~agents.wrappers.IdentifiedPlant`'s); errors as
    :func:`carried_controller`'s."""
    carried = carried_controller(spec)
    return carried[1] if carried is not None and carried[0] is BaselinePrior else None


class Policy:
    """A trained agent: ``predict(obs, state=None, episode_start=None, deterministic=True) -> (action, state)``.

    Parameters
    ----------
    model : stable_baselines3 BaseAlgorithm
    obs_stats : dict or None
        ``{"mean", "var", "clip_obs", "epsilon"}`` of the VecNormalize observation
        statistics (frozen), or None when the agent was trained without them.
    name, algo, seed, env_id : identification.
    env_kwargs : dict
        Env kwargs the evaluation must also use (e.g. ``control_hz``); the
        evaluation merges its condition on top.
    train_env_kwargs : dict
        All env kwargs of training (for the record).
    wrapper : str, dict, list or None
        The training ``env_wrapper`` spec (:mod:`agents.wrappers`); its observation
        transforms are applied to raw observations, reward-only wrappers ignored.

    Notes
    -----
    :func:`agents.load`, :func:`load_run` and :func:`build_policy` give a Policy whose model is built to act
    (:func:`agents.inference.load_model`): the weights, actions and random state of stable-baselines3's ``load`` bit for bit,
    without its torch optimizers, the first of which imports ``torch._dynamo`` in every process; ``full=True``
    gives the whole model (to train or save it).  Measured on the 2-core machine, two trainings running at
    niceness 5, before and after, interleaved (docs/testing.md): ``agents.load('ppo-tuned-arm-s0')`` itself
    2.1-3.4 CPU s before, 0.06-0.36 after (``sac-arm-s0``, ``td3-dip-s0`` too); ``python -c "import agents;
    agents.load('ppo-tuned-arm-s0')"`` 8.8 CPU s (median of 5) against 5.4; ``python -m agents.score
    ppo-tuned-arm-s0`` 56.6 CPU s (median of 3) against 53.5, the same output.
    """

    kind = "agent"
    batched = True     # predict takes (n, obs_dim) batches (envs.controller.Controller)

    def __init__(self, model, obs_stats, *, name: str, algo: str, seed: int, env_id: str,
                 env_kwargs: dict | None = None, train_env_kwargs: dict | None = None,
                 wrapper: str | None = None, meta: dict | None = None):
        self.model = model
        _eval_mode_once(model)
        self.name, self.algo, self.seed, self.env_id = name, algo, int(seed), env_id
        self.env_kwargs = dict(env_kwargs or {})
        self.train_env_kwargs = dict(train_env_kwargs or {})
        self.wrapper_name = wrapper
        inside, self.history, outside = split_history(wrapper)   # history: None or its kwargs
        #: None, or the history's :class:`~agents.wrappers.history.HistoryLayout` (what its state holds and shows)
        self.history_layout = None if self.history is None else check_history_kwargs(**self.history)
        self._transforms = obs_transforms(inside)           # the whole spec's when it has no history
        self._outer_transforms = obs_transforms(outside)
        self._action_transforms = action_transforms(inside)
        self._outer_action_transforms = action_transforms(outside)
        self.meta = dict(meta or {})
        carried = carried_controller(wrapper)
        self.prior = baseline_prior(wrapper)   # None, or the BaselinePrior's kwargs
        #: None, or the IdentifiedPlant's kwargs: a baseline's identified plant appended to the observation
        self.observer = carried[1] if carried is not None and carried[0] is IdentifiedPlant else None
        self._prior_env = None
        self._scale_table = None
        self.recurrent = algo in RECURRENT
        # a feed-forward agent pads its network's input itself (_feedforward), so its rows do not depend on the
        # batch size; a recurrent one is padded by the episode loop (its LSTM state is per row)
        self.rows_independent = not self.recurrent
        self._act = None if self.recurrent else deterministic_actor(model)
        if self.recurrent != hasattr(getattr(model, "policy", None), "lstm_hidden_state_shape"):
            raise ValueError(f"{name}: algo {algo!r} {'is' if self.recurrent else 'is not'} recurrent but its model "
                             f"{type(getattr(model, 'policy', model)).__name__} {'has no' if self.recurrent else 'has an'}"
                             f" LSTM state")
        if self.recurrent and self.history is not None:
            raise ValueError(f"{name}: a recurrent agent ({algo!r}) with agents.wrappers.ObsActionHistory is not "
                             f"supported: predict's state is the LSTM's (h, c), and the LSTM keeps its own memory")
        n_model = int(model.observation_space.shape[0])
        self.act_dim = int(model.action_space.shape[0])
        self.obs_dim = raw_obs_dim(wrapper, n_model, self.act_dim)
        self._net_obs_dim = self.obs_dim   # what predict_network takes: the observer's scales appended
        if self.observer is not None:
            self.obs_dim -= IdentifiedPlant.n_features(self.observer)
        self._hist_dim = None   # the size of the observation the history wraps
        if self.history is not None:
            seen = np.zeros((1, self._net_obs_dim), np.float32)
            for transform in self._transforms:
                seen = transform(seen)
            self._hist_dim = int(seen.shape[-1])
            x = np.zeros((1, history_dim(self._hist_dim, self.act_dim, **self.history)), np.float32)
            for transform in self._outer_transforms:
                x = transform(x)
            if x.shape[-1] != n_model:
                raise ValueError(f"{name}: its env_wrapper spec gives observations of {x.shape[-1]} values, the "
                                 f"model expects {n_model}")
        if obs_stats is not None:
            self._mean = np.asarray(obs_stats["mean"], dtype=np.float64)
            self._std = np.sqrt(np.asarray(obs_stats["var"], dtype=np.float64) + float(obs_stats["epsilon"]))
            self._clip = float(obs_stats["clip_obs"])
            if self._mean.shape != (n_model,):
                raise ValueError(f"{name}: normalization statistics have shape {self._mean.shape}, "
                                 f"the model expects ({n_model},)")
        else:
            self._mean = None

    @property
    def training_engine(self) -> str:
        """The physics engine the agent was trained on: its training env kwargs' ``engine`` (an agent
        recorded without one was trained on ``gym.make``'s default, PyBullet)."""
        return str(self.train_env_kwargs.get("engine") or "pybullet")

    def __repr__(self):
        return f"Policy({self.name!r}, algo={self.algo!r}, env_id={self.env_id!r}, env_kwargs={self.env_kwargs})"

    def reset(self) -> None:
        """Nothing to reset: MLP agents are stateless, and a recurrent agent's state and a history are held by
        the caller (passed to and returned by :meth:`predict`, made fresh per row by ``episode_start``)."""

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        """Raw env observation(s) -> the network's input (wrapper, then frozen normalization); not for an
        agent with a history (its input needs the state: :meth:`predict`)."""
        if self.history is not None:
            raise ValueError(f"{self.name}: the network's input of an agent with ObsActionHistory depends on the "
                             f"history: only predict(obs, state, episode_start) gives it")
        if self.observer is not None:
            raise ValueError(f"{self.name}: the network's input of an agent with IdentifiedPlant holds the identified "
                             f"plant, which depends on the episode so far: only predict(obs, state, episode_start) gives it")
        x = np.asarray(obs, dtype=np.float32)
        for transform in self._transforms:
            x = transform(x)
        return self._normalize_seen(x)

    def _normalize_seen(self, x: np.ndarray) -> np.ndarray:
        """The frozen VecNormalize statistics applied to a wrapped observation."""
        x = np.asarray(x, dtype=np.float32)
        if self._mean is not None:
            x = np.clip((x - self._mean) / self._std, -self._clip, self._clip)
        return x.astype(np.float32)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        """Action(s) in [−1, 1] and the state (:meth:`predict_network`); an agent with a
        :class:`~agents.wrappers.BaselinePrior` adds its baseline's action, and one with an
        :class:`~agents.wrappers.IdentifiedPlant` appends its baseline's identified plant to the observation before
        the network acts; the baseline is carried in a :class:`PriorState` (None: a fresh one, every row started)."""
        carried = self.prior if self.prior is not None else self.observer
        if carried is None:
            return self.predict_network(obs, state, episode_start, deterministic)
        if state is not None and not isinstance(state, PriorState):
            raise ValueError(f"{self.name}: the state of an agent with {'BaselinePrior' if self.prior else 'IdentifiedPlant'}"
                             f" is the PriorState predict returned (or None at an episode's start), got "
                             f"{type(state).__name__}")
        raw = np.asarray(obs, dtype=np.float32)
        if raw.ndim not in (1, 2) or raw.shape[-1] != self.obs_dim:
            raise ValueError(f"{self.name}: observation must have shape ({self.obs_dim},) or (n, {self.obs_dim}), "
                             f"got {raw.shape}")
        single = raw.ndim == 1
        raw = raw[None] if single else raw
        n = raw.shape[0]
        controller = None if state is None else state.controller
        if controller is None or getattr(controller, "rows", None) != n:
            if controller is not None and not np.all(self._episode_start(episode_start, n)):
                raise ValueError(f"{self.name}: the baseline prior holds {controller.rows} rows, got {n}; a batch "
                                 f"of another size must start every row")
            controller = (BaselinePrior if self.prior is not None else IdentifiedPlant).make_controller(
                carried, self._make_prior_env())
            start = np.ones(n, bool)
        else:
            start = self._episode_start(episode_start, n).astype(bool)
        inner = None if state is None else state.inner
        if self.observer is not None:   # the network acts on the observation with the identified plant appended
            if self._scale_table is None:
                self._scale_table = IdentifiedPlant.scale_table(controller, self.observer["encoding_std"])
            seen = IdentifiedPlant.observe(controller, self._scale_table, raw, start)
            action, inner = self.predict_network(seen, inner, start, deterministic)
            action = np.asarray(action, np.float32).reshape(n, self.act_dim)
            return (action[0] if single else action), PriorState(controller, inner)
        action, inner = self.predict_network(raw, inner, start, deterministic)
        prior, _ = controller.predict(raw, episode_start=start)
        kw = self.prior
        a = BaselinePrior.combine(prior, np.asarray(action, np.float32).reshape(n, self.act_dim), kw["scale"], raw,
                                  kw["gate"], kw["blend"], kw["floor"], kw["feedforward"])
        return (a[0] if single else a), PriorState(controller, inner)

    def _make_prior_env(self):
        """The env the baseline prior is built for (its nominal model and control period): the task with this
        agent's interface kwargs, made once."""
        if self._prior_env is None:
            from envs.episode import make_env
            self._prior_env = make_env(self.env_id, {**self.env_kwargs, "engine": "analytic"})
        return self._prior_env

    def predict_network(self, obs, state=None, episode_start=None, deterministic=True):
        """Action(s) in [−1, 1] for observation(s) of shape ``(obs_dim,)`` or ``(n, obs_dim)``, and the state.

        An MLP agent ignores ``episode_start`` and returns ``state`` as given.  A recurrent agent
        (``self.recurrent``) reads ``state`` (None: zeros, a fresh episode; else the ``(h, c)`` that the
        previous call returned, for the same number of rows) and ``episode_start`` (a bool, or one per row;
        None: False), zeroes the state of the rows that start an episode, and returns the new ``(h, c)``.
        An agent with a history (``self.history``) reads ``state`` the same way (None: every row fresh; else
        the ``(obs_prev, act_prev)`` the previous call returned), makes the rows that start an episode fresh,
        and returns the buffers with this step's observation and action pushed in.
        """
        obs = np.asarray(obs, dtype=np.float32)
        d = self._net_obs_dim
        if obs.ndim not in (1, 2) or obs.shape[-1] != d:
            raise ValueError(f"{self.name}: observation must have shape ({d},) or (n, {d}), got {obs.shape}")
        if not np.all(np.isfinite(obs)):
            raise ValueError(f"{self.name}: observation contains NaN or infinity")
        single = obs.ndim == 1
        seen = obs[None] if single else obs
        for transform in self._transforms:
            seen = transform(seen)
        if self.history is not None:
            return self._predict_history(seen, state, episode_start, deterministic, single)
        x = self._normalize_seen(seen)
        if self.recurrent:
            start = self._episode_start(episode_start, x.shape[0])
            self._check_state(state, x.shape[0])
            action, state = self.model.predict(x, state=state, episode_start=start, deterministic=deterministic)
        else:
            action = self._feedforward(x, deterministic)
        action = np.clip(np.asarray(action, dtype=np.float32).reshape(x.shape[0], self.act_dim), -1.0, 1.0)
        for transform in self._action_transforms:
            action = transform(action, seen)
        return (action[0] if single else action), state

    def _feedforward(self, x: np.ndarray, deterministic: bool) -> np.ndarray:
        """A feed-forward agent's action(s) for network input ``x``: model.predict's deterministic action, bit for
        bit, from the actor's layers where :func:`agents.inference.deterministic_actor` has them, else ``model.predict``.

        The network sees ``x`` padded to a multiple of :data:`envs.episode.PAD_ROWS` rows (copies of its last row;
        their actions dropped): its float32 products round differently at other batch sizes, and padded here the
        agent's rows are the same at any batch size, so the episode loop gives them unpadded
        (``rows_independent``) and what is computed per row outside the network (a baseline prior, the history)
        runs on the real rows only."""
        n = x.shape[0]
        x = pad_batch(x, PAD_ROWS)
        if deterministic and self._act is not None:
            return np.asarray(self._act(x))[:n]
        action, _ = self.model.predict(x, deterministic=deterministic)
        return np.asarray(action)[:n]

    def _predict_history(self, inner, state, episode_start, deterministic, single):
        """:meth:`predict` of an agent with :class:`~agents.wrappers.ObsActionHistory`; ``inner`` (n, d) is the
        observation the history wraps (after the transforms of the wrappers inside it)."""
        n = inner.shape[0]
        layout = self.history_layout
        fresh = fresh_history(inner, layout.depth, layout.action_steps, self.act_dim)
        if state is None:
            obs_prev, act_prev = fresh
        else:
            self._check_history_state(state, n)
            start = self._episode_start(episode_start, n).astype(bool)
            obs_prev, act_prev = (np.where(start[:, None, None], f, np.asarray(s, np.float32))
                                  for f, s in zip(fresh, state))
        seen = stack_history(inner, obs_prev, act_prev, layout.obs_index)
        for transform in self._outer_transforms:
            seen = transform(seen)
        action = self._feedforward(self._normalize_seen(seen), deterministic)
        action = np.clip(np.asarray(action, dtype=np.float32).reshape(n, self.act_dim), -1.0, 1.0)
        for transform in self._outer_action_transforms:   # the wrappers outside the history act first
            action = transform(action, seen)
        state = (push(obs_prev, inner), push(act_prev, np.clip(action, -1.0, 1.0)))   # the wrapper clips so
        for transform in self._action_transforms:
            action = transform(action, inner)
        return (action[0] if single else action), state

    def _check_history_state(self, state, n: int) -> None:
        """Refuse a history state that is not ``(obs_prev, act_prev)`` of this agent's shapes for ``n`` rows."""
        layout = self.history_layout
        want = ((n, layout.depth, self._hist_dim), (n, layout.action_steps, self.act_dim))
        if not (isinstance(state, (tuple, list)) and len(state) == 2 and
                all(np.shape(s) == w for s, w in zip(state, want))):
            shapes = [np.shape(s) for s in state] if isinstance(state, (tuple, list)) else type(state).__name__
            raise ValueError(f"{self.name}: the history state must be (obs_prev, act_prev) of shapes {want}, got "
                             f"{shapes}: pass the state predict returned for a batch of the same rows, or None at "
                             f"an episode's start")

    def _episode_start(self, episode_start, n: int) -> np.ndarray:
        """``episode_start`` as one float per row (a bool or None broadcast; a wrong length refused)."""
        if episode_start is None:
            return np.zeros(n, dtype=np.float32)
        start = np.asarray(episode_start, dtype=bool).reshape(-1)
        if start.size == 1:
            start = np.repeat(start, n)
        if start.shape != (n,):
            raise ValueError(f"{self.name}: episode_start must be a bool or one per observation row ({n}), "
                             f"got shape {np.shape(episode_start)}")
        return start.astype(np.float32)

    def _check_state(self, state, n: int) -> None:
        """Refuse a recurrent state that is not ``(h, c)`` of shape ``(n_layers, n, hidden)`` each."""
        if state is None:
            return
        layers, _, hidden = self.model.policy.lstm_hidden_state_shape
        want = (layers, n, hidden)
        if not (isinstance(state, (tuple, list)) and len(state) == 2 and
                all(np.shape(s) == want for s in state)):
            shapes = [np.shape(s) for s in state] if isinstance(state, (tuple, list)) else type(state).__name__
            raise ValueError(f"{self.name}: the recurrent state must be (h, c), each of shape {want} "
                             f"(n_layers, rows, hidden), got {shapes}: pass the state predict returned for a batch "
                             f"of the same rows, or None at an episode's start")

    def check_env(self, env) -> None:
        """Raise ValueError if ``env`` is not the task (id, control period) this agent was trained on."""
        u = getattr(env, "unwrapped", env)
        if getattr(u, "env_id", None) != self.env_id:
            raise ValueError(f"agent {self.name!r} was trained on {self.env_id}, not on {getattr(u, 'env_id', env)!r}")
        hz = self.env_kwargs.get("control_hz")
        if hz is not None and abs(u.dt - 1.0 / float(hz)) > 1e-12:
            raise ValueError(f"agent {self.name!r} acts at control_hz={hz} but the env steps at {1 / u.dt:g} Hz: "
                             f"make the env with env_kwargs {self.env_kwargs}")
        shape = getattr(env, "observation_space", u.observation_space).shape
        if shape != (self.obs_dim,):
            raise ValueError(f"agent {self.name!r} expects observations of shape ({self.obs_dim},), env gives {shape}")


def read_obs_stats(path: str | Path) -> dict:
    """Observation statistics from a VecNormalize pickle (executes pickled code: check the file first)."""
    with open(path, "rb") as f:
        vn = pickle.load(f)
    rms = vn.obs_rms
    return {"mean": np.array(rms.mean), "var": np.array(rms.var), "clip_obs": float(vn.clip_obs),
            "epsilon": float(vn.epsilon)}


def build_policy(model_path: Path, stats_path: Path | None, *, name: str, algo: str, seed: int, env_id: str,
                 env_kwargs: dict, train_env_kwargs: dict, wrapper: str | None, meta: dict | None = None,
                 full: bool = False) -> Policy:
    """Load the model zip (:func:`agents.inference.load_model`: built to act unless ``full``) and the stats pickle and wrap them;
    errors become ValueError naming the file (an unknown algo name: :class:`agents.algos.AlgoError`)."""
    algo_class(algo)   # an unknown name or a missing optional package, said as such
    try:
        model = load_model(model_path, algo, full=full)
    except Exception as e:  # a zip that passed its check but still fails: say which
        raise ValueError(f"agent {name!r}: cannot load model {model_path}: {type(e).__name__}: {e}") from e
    stats = None
    if stats_path is not None:
        try:
            stats = read_obs_stats(stats_path)
        except Exception as e:
            raise ValueError(f"agent {name!r}: cannot load normalization stats {stats_path}: "
                             f"{type(e).__name__}: {e}") from e
    return Policy(model, stats, name=name, algo=algo, seed=seed, env_id=env_id, env_kwargs=env_kwargs,
                  train_env_kwargs=train_env_kwargs, wrapper=wrapper, meta=meta)


def load_run(run_dir: str | Path, which: str = "final", *, full: bool = False) -> Policy:
    """A Policy from a training run folder of ``python -m train`` (no sha256 check: your own files).

    Parameters
    ----------
    run_dir : the run folder (holds ``config.yml``, ``model.zip``, ``vecnormalize.pkl``).
    which : ``"final"`` (model.zip) or ``"best"`` (best_model.zip of the in-training evaluation).
    full : build the whole model (optimizers too, to train on) rather than only what acts (:func:`agents.inference.load_model`).
    """
    run_dir = Path(run_dir)
    cfg_path = run_dir / "config.yml"
    if not cfg_path.is_file():
        raise ValueError(f"{run_dir} is not a training run folder: no config.yml")
    with open(cfg_path) as f:
        cfg = yaml.safe_load(f)
    if which not in ("final", "best"):
        raise ValueError(f"which must be 'final' or 'best', got {which!r}")
    model_path = run_dir / ("model.zip" if which == "final" else "best_model.zip")
    stats_path = run_dir / ("vecnormalize.pkl" if which == "final" else "best_vecnormalize.pkl")
    if not model_path.is_file():
        raise ValueError(f"{run_dir}: no {model_path.name} (run unfinished? try --resume)")
    if cfg.get("normalize") is not None and not stats_path.is_file():
        raise ValueError(f"{run_dir}: the model was trained with VecNormalize but {stats_path.name} is missing")
    return build_policy(model_path, stats_path if cfg.get("normalize") is not None else None,
                        name=cfg.get("name", run_dir.name), algo=cfg["algo"], seed=cfg["seed"],
                        env_id=cfg["env_id"], env_kwargs=interface_kwargs(cfg["env_kwargs"]),
                        train_env_kwargs=cfg["env_kwargs"], wrapper=cfg.get("env_wrapper"), meta=cfg, full=full)
