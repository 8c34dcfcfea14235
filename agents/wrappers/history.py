"""The observation/action history: the agent sees its last observations and the last actions it sent.

A memoryless policy cannot tell an actuation delay or a torque lag from none by one observation: the
effect of an action shows only steps later.  With the last ``action_steps`` actions in the state, a
delayed MDP whose delay is at most ``action_steps`` control steps is Markov again (the actions still in
the delay line are part of the state); the previous ``obs_steps`` observations let the network see a lag
in how the state answers.  :class:`ObsActionHistory` appends both to the observation.

Unlike the wrappers of :mod:`agents.wrappers.observations` this one holds state (the buffers), so there is
no static ``transform``: the functions below are the one definition of the layout and of the buffers'
updates, used by the single wrapper, its batched form (:class:`agents.wrappers.vector.VectorObsActionHistory`)
and :class:`agents.policy.Policy`, which carries the buffers of each row as the ``state`` of
``predict(obs, state, episode_start)`` (:func:`fresh_history`, :func:`push`).

A long memory at a low rate: ``long_steps`` observations more, every ``long_stride`` control steps back
(``o_{t-s}, o_{t-2s} … o_{t-Ls}``), so that a policy can read how the plant has answered over seconds
(at 50 Hz, 10 every 5 steps span 1 s) at a tenth of the inputs of a dense history that long.  Their buffer
is the dense one, deeper (:attr:`HistoryLayout.depth`); :attr:`HistoryLayout.obs_index` picks what is shown.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import gymnasium as gym
import numpy as np
from gymnasium import spaces

__all__ = ["ObsActionHistory", "HistoryError", "HistoryLayout", "HISTORY_DEFAULTS", "check_history_kwargs",
           "check_history_spaces", "history_dim", "history_fixed_dims", "fresh_history", "push", "stack_history"]


class HistoryError(ValueError):
    """Bad kwargs of :class:`ObsActionHistory`, or an env or a state it cannot take."""


#: the kwargs of :class:`ObsActionHistory` and their defaults: 2 observations, 6 actions (the arm's largest
#: randomized delay, 25 ms, is 5 steps at 200 Hz; one more covers the lag's settling), no long memory
HISTORY_DEFAULTS = {"obs_steps": 2, "action_steps": 6, "long_steps": 0, "long_stride": 1}


@dataclass(frozen=True)
class HistoryLayout:
    """What :class:`ObsActionHistory` shows and holds (its checked kwargs: :func:`check_history_kwargs`).

    ``x_t = [o_t, o_{t-1} … o_{t-k}, o_{t-s} … o_{t-Ls}, a_{t-1} … a_{t-m}]`` with ``k = obs_steps``,
    ``L = long_steps``, ``s = long_stride``, ``m = action_steps``.
    """

    obs_steps: int
    action_steps: int
    long_steps: int = 0
    long_stride: int = 1

    @property
    def depth(self) -> int:
        """Previous observations held per row: ``max(k, L·s)``."""
        return max(self.obs_steps, self.long_steps * self.long_stride)

    @cached_property
    def obs_index(self) -> np.ndarray | None:
        """Which held observations are shown, in order (entry i of the buffer is :math:`o_{t-1-i}`): the dense
        ``0 … k−1``, then ``s−1, 2s−1 … Ls−1``; None without a long memory, where the buffer is shown whole and
        :func:`stack_history` copies no index (built once per layout: every step reads it)."""
        if self.long_steps == 0:
            return None
        dense = list(range(self.obs_steps))
        return np.array(dense + [j * self.long_stride - 1 for j in range(1, self.long_steps + 1)], dtype=np.intp)

    @property
    def obs_copies(self) -> int:
        """Observations in ``x_t``: ``1 + k + L``."""
        return 1 + self.obs_steps + self.long_steps

    def kwargs(self) -> dict:
        """The kwargs that rebuild this layout: ``obs_steps`` and ``action_steps``, and the long memory's two
        when it has one (so a history without one is recorded as before it existed)."""
        out = {"obs_steps": self.obs_steps, "action_steps": self.action_steps}
        if self.long_steps:
            out.update(long_steps=self.long_steps, long_stride=self.long_stride)
        return out


def _whole(key, v) -> int:
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer, float, np.floating)) \
            or not float(v).is_integer():
        raise HistoryError(f"ObsActionHistory {key} must be a whole number of control steps, got {v!r}")
    return int(v)


def check_history_kwargs(**kwargs) -> HistoryLayout:
    """The :class:`HistoryLayout` of :class:`ObsActionHistory`'s kwargs, checked.

    Raises
    ------
    HistoryError
        An unknown kwarg (named), a value that is not a whole number (bool and 2.5 refused; 2.0 taken), a
        negative one, nothing added (``obs_steps``, ``action_steps`` and ``long_steps`` all 0), a
        ``long_stride`` below 1, a ``long_stride`` other than 1 without ``long_steps`` (it would do nothing),
        or a long memory whose first entry ``o_{t-s}`` would repeat a dense one (``long_stride <= obs_steps``).
    """
    bad = sorted(set(kwargs) - set(HISTORY_DEFAULTS))
    if bad:
        raise HistoryError(f"ObsActionHistory got unknown kwarg(s) {bad}; valid: {sorted(HISTORY_DEFAULTS)}")
    v = {key: _whole(key, kwargs.get(key, default)) for key, default in HISTORY_DEFAULTS.items()}
    for key in ("obs_steps", "action_steps", "long_steps"):
        if v[key] < 0:
            raise HistoryError(f"ObsActionHistory {key} must be >= 0, got {kwargs[key]!r}")
    if v["long_stride"] < 1:
        raise HistoryError(f"ObsActionHistory long_stride must be >= 1 control step, got {kwargs['long_stride']!r}")
    if v["obs_steps"] == v["action_steps"] == v["long_steps"] == 0:
        raise HistoryError("ObsActionHistory with obs_steps, action_steps and long_steps 0 adds nothing: set one of "
                           "them > 0")
    if v["long_steps"] == 0 and v["long_stride"] != 1:
        raise HistoryError(f"ObsActionHistory long_stride {v['long_stride']} without long_steps does nothing: "
                           "set long_steps > 0 or drop long_stride")
    if v["long_steps"] and v["long_stride"] <= v["obs_steps"]:
        raise HistoryError(f"ObsActionHistory long_stride {v['long_stride']} <= obs_steps {v['obs_steps']}: the "
                           f"long memory's first entry o_(t-{v['long_stride']}) would repeat a dense one; "
                           f"take long_stride > {v['obs_steps']}")
    return HistoryLayout(**v)


def history_dim(obs_dim: int, act_dim: int, obs_steps: int, action_steps: int, long_steps: int = 0,
                long_stride: int = 1) -> int:
    """The size of the observation with the history: ``(1 + obs_steps + long_steps)·obs_dim +
    action_steps·act_dim`` (``long_stride`` changes what is shown, not how much)."""
    return (1 + obs_steps + long_steps) * obs_dim + action_steps * act_dim


def history_fixed_dims(dims, obs_dim: int, obs_copies: int) -> tuple[int, ...]:
    """Where entries ``dims`` of the wrapped observation (``obs_dim`` values) are after the history: their copy in
    each of the ``obs_copies`` observations of ``x_t`` (:attr:`HistoryLayout.obs_copies`; :func:`stack_history`),
    sorted."""
    dims = [int(d) for d in dims]
    bad = [d for d in dims if not 0 <= d < obs_dim]
    if bad:
        raise HistoryError(f"entries {bad} are not in a {obs_dim}-value observation")
    return tuple(sorted(d + j * obs_dim for j in range(obs_copies) for d in dims))


def fresh_history(obs: np.ndarray, depth: int, action_steps: int, act_dim: int):
    """The buffers of rows that start an episode with observations ``obs`` (n, d): the previous observations
    are the first one repeated, ``(n, depth, d)`` (:attr:`HistoryLayout.depth`), the previous actions zeros,
    ``(n, action_steps, act_dim)`` (float32 both)."""
    obs = np.asarray(obs, dtype=np.float32)
    prev = np.repeat(obs[:, None, :], depth, axis=1)
    return prev, np.zeros((obs.shape[0], action_steps, act_dim), np.float32)


def push(buffer: np.ndarray, new: np.ndarray) -> np.ndarray:
    """``buffer`` (n, k, d), newest first, with ``new`` (n, d) in front and its oldest entry dropped (a new
    float32 array; k = 0 gives the empty buffer back)."""
    buffer = np.asarray(buffer, dtype=np.float32)
    if buffer.shape[1] == 0:
        return buffer.copy()
    return np.concatenate([np.asarray(new, dtype=np.float32)[:, None, :], buffer[:, :-1]], axis=1)


def stack_history(obs: np.ndarray, obs_prev: np.ndarray, act_prev: np.ndarray, obs_index=None) -> np.ndarray:
    """The wrapped observation, ``(n, history_dim)`` float32: ``[o_t, o_{t-1} … o_{t-k}, o_{t-s} … o_{t-Ls},
    a_{t-1} … a_{t-m}]``, the held observations ``obs_prev`` taken at ``obs_index``
    (:attr:`HistoryLayout.obs_index`; None: every one, in order)."""
    n = obs.shape[0]
    shown = obs_prev if obs_index is None else obs_prev[:, obs_index]
    return np.concatenate([np.asarray(obs, dtype=np.float32), shown.reshape(n, -1), act_prev.reshape(n, -1)],
                          axis=1).astype(np.float32, copy=False)


def check_history_spaces(observation_space, action_space) -> tuple[int, int]:
    """``(obs_dim, act_dim)`` of the env :class:`ObsActionHistory` wraps (single or batched: its single
    spaces); :class:`HistoryError` for what the history cannot hold."""
    if not isinstance(observation_space, spaces.Box) or len(observation_space.shape) != 1:
        raise HistoryError(f"ObsActionHistory needs a 1-D Box observation, got {observation_space}")
    if not isinstance(action_space, spaces.Box) or len(action_space.shape) != 1 \
            or not (np.all(action_space.low == -1.0) and np.all(action_space.high == 1.0)):
        raise HistoryError(f"ObsActionHistory needs the agent's 1-D Box action space [-1, 1], got {action_space}")
    return int(observation_space.shape[0]), int(action_space.shape[0])


class ObsActionHistory(gym.Wrapper):
    """Append the previous observations and the last actions to the observation.

    With ``k = obs_steps``, ``m = action_steps``, ``L = long_steps`` and ``s = long_stride``, the observation
    at control step t is

    .. math::

        x_t = [\\,o_t,\\; o_{t-1}, \\dots, o_{t-k},\\; o_{t-s}, o_{t-2s}, \\dots, o_{t-Ls},\\;
        a_{t-1}, \\dots, a_{t-m}\\,], \\qquad \\dim x_t = (1 + k + L)\\,d + m\\,n_a,

    ``o`` the wrapped env's observation (after the wrappers inside this one, :math:`d` values), ``a`` the
    action this wrapper passed to the env (the agent's, as this wrapper sees it: after the wrappers outside
    it, clipped to the action space [-1, 1] as the env clips it; :math:`n_a` values), newest first.  At a
    reset (t = 0) the entries before the episode are the first observation repeated, :math:`o_{-j} = o_0`
    (no fictitious motion from zeros, which in raw angles would read as a jump), and zero actions,
    :math:`a_{-j} = 0` (what the env's delay line and torque lag hold at a reset).  Without a long memory
    (``L = 0``, the default) the observation is the dense history alone, as before the long memory existed.

    Parameters
    ----------
    env : gym.Env
        A 1-D Box observation and the agent's 1-D Box action space [-1, 1].
    obs_steps : int, default 2
        ``k >= 0``, previous observations kept.
    action_steps : int, default 6
        ``m >= 0``, last actions kept (a delay of up to ``m`` control steps is then in the state).
    long_steps : int, default 0
        ``L >= 0``, observations of the long memory.
    long_stride : int, default 1
        ``s``, control steps between them; with ``L > 0`` it must exceed ``k`` (the first, ``o_{t-s}``, is then
        older than every dense one).

    Raises
    ------
    HistoryError
        An unknown kwarg, a value that is not a whole number >= 0, nothing added, a stride that repeats a
        dense entry or does nothing (:func:`check_history_kwargs`), or an env it cannot wrap.

    Notes
    -----
    Stateful: :class:`agents.policy.Policy` carries the same buffers per row through ``predict``'s
    ``state`` (a fresh history where ``episode_start`` is true), so an evaluation episode sees what
    training saw.  Not for recurrent agents (their ``state`` is the LSTM's).
    """

    stateful = True

    def __init__(self, env: gym.Env, **kwargs):
        super().__init__(env)
        self.layout = check_history_kwargs(**kwargs)
        self.n_obs, self.n_act = check_history_spaces(env.observation_space, env.action_space)
        n = history_dim(self.n_obs, self.n_act, **self.layout.kwargs())
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(n,), dtype=np.float32)
        self._obs = self._obs_prev = self._act_prev = None

    def map_fixed_dims(self, dims) -> tuple[int, ...]:
        """Where the inner observation's entries ``dims`` are in this one (every copy, :func:`history_fixed_dims`)."""
        return history_fixed_dims(dims, self.n_obs, self.layout.obs_copies)

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._obs = np.asarray(obs, dtype=np.float32).reshape(1, self.n_obs)
        self._obs_prev, self._act_prev = fresh_history(self._obs, self.layout.depth, self.layout.action_steps,
                                                       self.n_act)
        return stack_history(self._obs, self._obs_prev, self._act_prev, self.layout.obs_index)[0], info

    def step(self, action):
        if self._obs is None:
            raise HistoryError("ObsActionHistory: step() before reset()")
        a = np.clip(np.asarray(action, dtype=np.float32).reshape(1, self.n_act), -1.0, 1.0)
        self._act_prev = push(self._act_prev, a)
        obs, r, term, trunc, info = self.env.step(action)
        self._obs_prev = push(self._obs_prev, self._obs)
        self._obs = np.asarray(obs, dtype=np.float32).reshape(1, self.n_obs)
        return stack_history(self._obs, self._obs_prev, self._act_prev, self.layout.obs_index)[0], r, term, trunc, info
