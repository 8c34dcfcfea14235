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
"""
from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

__all__ = ["ObsActionHistory", "HistoryError", "HISTORY_DEFAULTS", "check_history_kwargs", "check_history_spaces",
           "history_dim", "history_fixed_dims", "fresh_history", "push", "stack_history"]


class HistoryError(ValueError):
    """Bad kwargs of :class:`ObsActionHistory`, or an env or a state it cannot take."""


#: the kwargs of :class:`ObsActionHistory` and their defaults: 2 observations, 6 actions (the arm's largest
#: randomized delay, 25 ms, is 5 steps at 200 Hz; one more covers the lag's settling)
HISTORY_DEFAULTS = {"obs_steps": 2, "action_steps": 6}


def check_history_kwargs(**kwargs) -> tuple[int, int]:
    """``(obs_steps, action_steps)`` from :class:`ObsActionHistory`'s kwargs, checked.

    Raises
    ------
    HistoryError
        An unknown kwarg (named), a value that is not a whole number (bool and 2.5 refused; 2.0 taken),
        a negative one, or both 0 (the wrapper would add nothing).
    """
    bad = sorted(set(kwargs) - set(HISTORY_DEFAULTS))
    if bad:
        raise HistoryError(f"ObsActionHistory got unknown kwarg(s) {bad}; valid: {sorted(HISTORY_DEFAULTS)}")
    out = []
    for key, default in HISTORY_DEFAULTS.items():
        v = kwargs.get(key, default)
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer, float, np.floating)) \
                or not float(v).is_integer():
            raise HistoryError(f"ObsActionHistory {key} must be a whole number of control steps, got {v!r}")
        if v < 0:
            raise HistoryError(f"ObsActionHistory {key} must be >= 0, got {v!r}")
        out.append(int(v))
    if out == [0, 0]:
        raise HistoryError("ObsActionHistory with obs_steps 0 and action_steps 0 adds nothing: set one of them > 0")
    return out[0], out[1]


def history_dim(obs_dim: int, act_dim: int, obs_steps: int, action_steps: int) -> int:
    """The size of the observation with the history: ``(1 + obs_steps)·obs_dim + action_steps·act_dim``."""
    return (1 + obs_steps) * obs_dim + action_steps * act_dim


def history_fixed_dims(dims, obs_dim: int, obs_steps: int) -> tuple[int, ...]:
    """Where entries ``dims`` of the wrapped observation (``obs_dim`` values) are after the history: their copy in
    each of ``o_t, o_{t-1} … o_{t-k}`` (:func:`stack_history`), sorted."""
    dims = [int(d) for d in dims]
    bad = [d for d in dims if not 0 <= d < obs_dim]
    if bad:
        raise HistoryError(f"entries {bad} are not in a {obs_dim}-value observation")
    return tuple(sorted(d + j * obs_dim for j in range(1 + obs_steps) for d in dims))


def fresh_history(obs: np.ndarray, obs_steps: int, action_steps: int, act_dim: int):
    """The buffers of rows that start an episode with observations ``obs`` (n, d): the previous observations
    are the first one repeated, ``(n, obs_steps, d)``, the previous actions zeros, ``(n, action_steps, act_dim)``
    (float32 both)."""
    obs = np.asarray(obs, dtype=np.float32)
    prev = np.repeat(obs[:, None, :], obs_steps, axis=1)
    return prev, np.zeros((obs.shape[0], action_steps, act_dim), np.float32)


def push(buffer: np.ndarray, new: np.ndarray) -> np.ndarray:
    """``buffer`` (n, k, d), newest first, with ``new`` (n, d) in front and its oldest entry dropped (a new
    float32 array; k = 0 gives the empty buffer back)."""
    buffer = np.asarray(buffer, dtype=np.float32)
    if buffer.shape[1] == 0:
        return buffer.copy()
    return np.concatenate([np.asarray(new, dtype=np.float32)[:, None, :], buffer[:, :-1]], axis=1)


def stack_history(obs: np.ndarray, obs_prev: np.ndarray, act_prev: np.ndarray) -> np.ndarray:
    """The wrapped observation, ``(n, history_dim)`` float32: ``[o_t, o_{t-1} … o_{t-k}, a_{t-1} … a_{t-m}]``."""
    n = obs.shape[0]
    return np.concatenate([np.asarray(obs, dtype=np.float32), obs_prev.reshape(n, -1), act_prev.reshape(n, -1)],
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

    With ``k = obs_steps`` and ``m = action_steps``, the observation at control step t is

    .. math::

        x_t = [\\,o_t,\\; o_{t-1}, \\dots, o_{t-k},\\; a_{t-1}, \\dots, a_{t-m}\\,],
        \\qquad \\dim x_t = (1 + k)\\,d + m\\,n_a,

    ``o`` the wrapped env's observation (after the wrappers inside this one, :math:`d` values), ``a`` the
    action this wrapper passed to the env (the agent's, as this wrapper sees it: after the wrappers outside
    it, clipped to the action space [-1, 1] as the env clips it; :math:`n_a` values), newest first.  At a
    reset (t = 0) the entries before the episode are the first observation repeated, :math:`o_{-j} = o_0`
    (no fictitious motion from zeros, which in raw angles would read as a jump), and zero actions,
    :math:`a_{-j} = 0` (what the env's delay line and torque lag hold at a reset).

    Parameters
    ----------
    env : gym.Env
        A 1-D Box observation and the agent's 1-D Box action space [-1, 1].
    obs_steps : int, default 2
        ``k >= 0``, previous observations kept.
    action_steps : int, default 6
        ``m >= 0``, last actions kept (a delay of up to ``m`` control steps is then in the state).

    Raises
    ------
    HistoryError
        An unknown kwarg, a value that is not a whole number >= 0, both 0, or an env it cannot wrap.

    Notes
    -----
    Stateful: :class:`agents.policy.Policy` carries the same buffers per row through ``predict``'s
    ``state`` (a fresh history where ``episode_start`` is true), so an evaluation episode sees what
    training saw.  Not for recurrent agents (their ``state`` is the LSTM's).
    """

    stateful = True

    def __init__(self, env: gym.Env, **kwargs):
        super().__init__(env)
        self.obs_steps, self.action_steps = check_history_kwargs(**kwargs)
        self.n_obs, self.n_act = check_history_spaces(env.observation_space, env.action_space)
        n = history_dim(self.n_obs, self.n_act, self.obs_steps, self.action_steps)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(n,), dtype=np.float32)
        self._obs = self._obs_prev = self._act_prev = None

    def map_fixed_dims(self, dims) -> tuple[int, ...]:
        """Where the inner observation's entries ``dims`` are in this one (every copy, :func:`history_fixed_dims`)."""
        return history_fixed_dims(dims, self.n_obs, self.obs_steps)

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._obs = np.asarray(obs, dtype=np.float32).reshape(1, self.n_obs)
        self._obs_prev, self._act_prev = fresh_history(self._obs, self.obs_steps, self.action_steps, self.n_act)
        return stack_history(self._obs, self._obs_prev, self._act_prev)[0], info

    def step(self, action):
        if self._obs is None:
            raise HistoryError("ObsActionHistory: step() before reset()")
        a = np.clip(np.asarray(action, dtype=np.float32).reshape(1, self.n_act), -1.0, 1.0)
        self._act_prev = push(self._act_prev, a)
        obs, r, term, trunc, info = self.env.step(action)
        self._obs_prev = push(self._obs_prev, self._obs)
        self._obs = np.asarray(obs, dtype=np.float32).reshape(1, self.n_obs)
        return stack_history(self._obs, self._obs_prev, self._act_prev)[0], r, term, trunc, info
