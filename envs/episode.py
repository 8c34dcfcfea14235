"""The one episode loop of the testbed: env + controller + seed -> per-step trace.

Every controller is driven through the shared interface
(:class:`envs.controller.Controller`)
``predict(obs, state=None, episode_start=None, deterministic=True) -> (action, state)``.

* :func:`rollout` runs one seeded episode of any controller;
* :func:`rollout_batch` runs several episodes of one *batch-capable*
  controller (``batched = True``: a trained agent, whose ``predict`` takes an
  ``(n, obs_dim)`` batch) in lockstep, one ``predict`` call per control step for
  all of them, which amortizes a network's per-call overhead.  Each episode
  still has its own env, reset with its own seed, and its own recorder;
* :func:`rollout_vector` runs a batch of episodes of one batch-capable controller
  on one vector env (:mod:`envs.vector`, the analytic engine; :func:`make_vector_env`
  builds it from each episode's kwargs): one ``env.step`` and one ``predict`` per
  control step for the whole batch, per-step arrays ``(T, N, ...)`` recorded and
  split into one trace per episode (an episode that ends stops being recorded; no
  autoreset inside the batch);
* :func:`run_episodes` picks one of the two single-env loops for a list of seeds.

Which episodes share a batch is the caller's decision (fixed by the suite, never
by the number of worker processes), so results do not depend on ``--workers``.
The trace format and every metric computed from it are in :mod:`envs.scoring`.
This module is at the bottom of the package graph (``envs``), so baselines,
agents, the evaluation and the figure scripts all use this loop.
"""
from __future__ import annotations

import math
from typing import Any, Callable, Mapping, Sequence

import gymnasium as gym
import numpy as np

from .arm import ARM_DISTURBANCE_DEFAULTS
from .pendulum import PENDULUM_DISTURBANCE_DEFAULTS
from .scoring import FALL_DEG

__all__ = ["ARM_ID", "PENDULUM_ID", "EpisodeError", "make_env", "make_vector_env", "disturbance_frequency",
           "Recorder", "PAD_ROWS", "pad_batch", "rollout", "rollout_batch", "rollout_vector", "run_episodes"]

ARM_ID = "TwoLinkArmTracking-v0"
PENDULUM_ID = "DoublePendulumBalance-v0"


class EpisodeError(ValueError):
    """Bad arguments to the episode loop (seeds and envs that do not match, no env)."""


def make_env(env_id: str, kwargs: Mapping[str, Any] | None = None, render: bool = False,
             render_size=(160, 120)) -> gym.Env:
    """``gym.make(env_id, **kwargs)`` without the passive checker (the env tests run the checkers)."""
    kw = dict(kwargs or {})
    if render:
        kw.update(render_mode="rgb_array", render_size=tuple(render_size))
    return gym.make(env_id, disable_env_checker=True, **kw)


def make_vector_env(env_id: str, kwargs_list: Sequence[Mapping[str, Any]]):
    """One vector env (:mod:`envs.vector`, ``autoreset_mode="disabled"``) whose env i has the kwargs
    ``kwargs_list[i]``: the keys of :data:`envs.vector.PER_ENV_KEYS` go per env, the others must be equal
    in every entry (the batch's common kwargs; :func:`envs.vector.batch_key` groups episodes so)."""
    from .vector import PER_ENV_KEYS, batch_key
    kwargs_list = [dict(k or {}) for k in kwargs_list]
    if not kwargs_list:
        raise EpisodeError("make_vector_env needs the kwargs of at least one episode")
    keys = {batch_key(env_id, k) for k in kwargs_list}
    if len(keys) > 1:
        raise EpisodeError(f"{env_id}: these episodes cannot share a vector env (their kwargs outside "
                           f"{list(PER_ENV_KEYS)} differ): {sorted(keys)}"[:600])
    common = {k: v for k, v in kwargs_list[0].items() if k not in PER_ENV_KEYS}
    common.pop("engine", None)
    per_env = [{k: v for k, v in kw.items() if k in PER_ENV_KEYS} for kw in kwargs_list]
    return gym.make_vec(env_id, num_envs=len(kwargs_list), vectorization_mode="vector_entry_point",
                        autoreset_mode="disabled", per_env_kwargs=per_env, **common)


def disturbance_frequency(env) -> float:
    """The env's disturbance frequency (Hz), or the robot's default when the disturbance is off."""
    u = env.unwrapped
    if u.disturbance is not None:
        return float(u.disturbance.frequency_hz)
    defaults = ARM_DISTURBANCE_DEFAULTS if u.env_id == ARM_ID else PENDULUM_DISTURBANCE_DEFAULTS
    return float(defaults["frequency_hz"])


class Recorder:
    """Preallocated per-step arrays of one episode (see :mod:`envs.scoring` for the trace).

    ``attrs`` names controller attributes read after every ``predict`` (e.g.
    the switching controller's ``mode``); they are recorded as lists under
    their own names (one entry per control step).
    """

    def __init__(self, env, info0: Mapping, attrs: Sequence[str] = ()):
        u = env.unwrapped
        self.env_id = u.env_id
        n = u.max_steps
        self.k = 0
        nq = len(info0["qpos"])
        self.time = np.zeros(n + 1)
        self.qpos = np.zeros((n + 1, nq))
        self.qvel = np.zeros((n + 1, nq))
        act_dim = int(np.prod(env.action_space.shape))
        self.action = np.zeros((n, act_dim))
        self.torque = np.zeros((n, act_dim))
        self.reward = np.zeros(n)
        self.arm = self.env_id == ARM_ID
        if self.arm:
            self.error = np.zeros((n + 1, 2))
            self.reference = np.zeros((n + 1, 2))
            self.reference_rate = np.zeros((n + 1, 2))
        else:
            self.theta_v = np.zeros(n + 1)
            self.on_stop = np.zeros(n + 1, dtype=bool)
        self.dist_q = np.zeros(n + 1)
        self.attrs = {a: [] for a in attrs}
        self.meta = {"dt": float(u.dt), "episode_s": float(u.episode_s), "dist_freq_hz": disturbance_frequency(env)}
        if not self.arm:
            self.meta["stop_dev_deg"] = math.degrees(float(u.stop_dev))
            tf = getattr(u, "terminate_fall", None)
            self.meta["fall_deg"] = FALL_DEG if tf is None else math.degrees(float(tf))
        self.diverged = False
        self.terminated = False
        self._state(0, info0)

    def _state(self, i, info):
        self.time[i] = info["time"]
        self.qpos[i] = info["qpos"]
        self.qvel[i] = info["qvel"]
        self.dist_q[i] = info["disturbance_qpos"]
        if self.arm:
            self.error[i] = info["error"]
            self.reference[i] = info["reference"][0]
            self.reference_rate[i] = info["reference"][1]
        else:
            self.theta_v[i] = info["theta_v"]
            self.on_stop[i] = info["on_stop"]

    def step(self, action, reward, terminated, info, controller=None):
        """Record one control step; ``action`` as sent to the env (the trace holds it clipped to [−1, 1])."""
        k = self.k
        self.action[k] = action
        self.torque[k] = info["torque"]
        self.reward[k] = reward
        self._state(k + 1, info)
        self.diverged = self.diverged or bool(info["diverged"])
        self.terminated = self.terminated or bool(terminated)
        for a, v in self.attrs.items():
            v.append(getattr(controller, a, None))
        self.k = k + 1

    def trace(self) -> dict[str, Any]:
        n = self.k
        out = {"time": self.time[:n + 1], "qpos": self.qpos[:n + 1], "qvel": self.qvel[:n + 1],
               "action": np.clip(self.action[:n], -1.0, 1.0), "torque": self.torque[:n], "reward": self.reward[:n],
               "disturbance_qpos": self.dist_q[:n + 1], "diverged": self.diverged, "terminated": self.terminated,
               **self.meta}
        if self.arm:
            out.update(error=self.error[:n + 1], reference=self.reference[:n + 1],
                       reference_rate=self.reference_rate[:n + 1])
        else:
            out.update(theta_v=self.theta_v[:n + 1], on_stop=self.on_stop[:n + 1])
        out.update(self.attrs)
        return out


#: rows of every batched ``predict`` call: a batch is padded to a multiple of this (with copies of its last
#: observation) and the padding's actions dropped, unless its controller declares ``rows_independent``
#: (:func:`_pad_rows`).  A network's float32 matrix products round differently
#: for different batch sizes (measured: a 2-row and a 4-row batch of the same observations differ by 1e-7,
#: which the chaotic pendulum grows to 0.5 rad within an episode), so without it an episode's numbers would
#: depend on how many episodes shared its batch.
PAD_ROWS = 32


def _is_batched(controller) -> bool:
    return bool(getattr(controller, "batched", False) or getattr(controller, "kind", None) == "agent")


def _pad_rows(controller) -> int:
    """The multiple a batch of ``controller``'s is padded to: 1 (no padding) for a controller that declares
    ``rows_independent = True`` (each row's action the same bit for bit at any batch size:
    :mod:`envs.controller`), else :data:`PAD_ROWS`."""
    return 1 if getattr(controller, "rows_independent", False) is True else PAD_ROWS


def pad_batch(x: np.ndarray, multiple: int = PAD_ROWS) -> np.ndarray:
    """``x`` (n, ...) padded to a multiple of ``multiple`` rows with copies of its last row (``x`` itself when
    n already is one); the caller drops the padding's outputs (``[:n]``)."""
    n = len(x)
    rows = -(-n // multiple) * multiple
    return x if rows == n else np.concatenate([x, np.repeat(x[-1:], rows - n, axis=0)])


def _padded_predict(policy, obs, state, start: bool):
    n = len(obs)
    x = pad_batch(obs, _pad_rows(policy))
    a, state = policy.predict(x, state=state, episode_start=np.full(len(x), start), deterministic=True)
    return np.asarray(a)[:n], state


def _lockstep(envs_: Sequence[gym.Env], seeds: Sequence[int], act: Callable, render_index: int | None,
              render_every: int, options, attrs, controller) -> tuple[list[dict], list[np.ndarray]]:
    """Run ``envs_`` (each reset with its seed) until all end; ``act(obs (n,d), start) -> (n, a)``."""
    n = len(envs_)
    obs, recs = [], []
    for env, s in zip(envs_, seeds):
        o, info = env.reset(seed=None if s is None else int(s), options=options)
        obs.append(o)
        recs.append(Recorder(env, info, attrs))
    frames = []
    if render_index is not None:
        frames.append(envs_[render_index].render())
    obs = np.stack(obs)
    alive = np.ones(n, dtype=bool)
    start = True
    steps = 0
    while alive.any():
        a = np.asarray(act(obs, start), dtype=np.float32).reshape(n, -1)
        start = False
        steps += 1
        for i in np.flatnonzero(alive):
            o, r, term, trunc, info = envs_[i].step(a[i])
            obs[i] = o
            recs[i].step(a[i], r, term, info, controller)   # clipped once per episode in Recorder.trace
            if term or trunc:
                alive[i] = False
            if i == render_index and (steps % render_every == 0 or not alive[i]):
                frames.append(envs_[i].render())
    return [r.trace() for r in recs], frames


def rollout(env: gym.Env, controller, seed: int | None, render: bool = False, render_every: int = 10,
            options: Mapping | None = None, attrs: Sequence[str] = ()):
    """One seeded episode of ``controller`` on ``env``.

    Parameters
    ----------
    env : gymnasium env (made with ``render_mode="rgb_array"`` if ``render``)
    controller : anything with the shared ``predict`` interface
    seed : int
        ``env.reset(seed=seed, options=options)``.
    render, render_every : bool, int
        Also return RGB frames, one every ``render_every`` control steps.
    options : dict, optional
        Reset options (e.g. ``{"qpos": [...], "qvel": [...]}``).
    attrs : names of controller attributes to record after every ``predict``.

    Returns
    -------
    trace : dict of numpy arrays (see :mod:`envs.scoring`)
    frames : list of (H, W, 3) uint8 arrays (empty unless ``render``)
    """
    state = [None]

    def act(obs, start):
        if _is_batched(controller):  # the same batch (padded or not) as in rollout_batch: the same numbers
            a, state[0] = _padded_predict(controller, obs, state[0], start)
            return a
        a, state[0] = controller.predict(obs[0], state=state[0], episode_start=np.array([start]),
                                         deterministic=True)
        return np.asarray(a)[None]

    traces, frames = _lockstep([env], [seed], act, 0 if render else None, render_every, options, attrs, controller)
    return traces[0], frames


def rollout_batch(envs_: Sequence[gym.Env], policy, seeds: Sequence[int], render_index: int | None = None,
                  render_every: int = 10, options: Mapping | None = None):
    """Episodes of one batch-capable controller on ``envs_`` in lockstep (see the module docstring).

    Returns a list of traces (one per env, in order) and the frames of env
    ``render_index`` (if given).
    """
    if len(envs_) != len(seeds) or not envs_:
        raise EpisodeError(f"rollout_batch needs one seed per env and at least one env, got {len(envs_)} env(s) "
                           f"and {len(seeds)} seed(s)")
    state = [None]

    def act(obs, start):
        a, state[0] = _padded_predict(policy, obs, state[0], start)
        return a

    return _lockstep(envs_, seeds, act, render_index, render_every, options, (), None)


def rollout_vector(vec_env, controller, seeds: Sequence[int], options: Mapping | None = None,
                   attrs: Sequence[str] = ()) -> list[dict]:
    """A batch of seeded episodes of one batch-capable controller on one vector env.

    Parameters
    ----------
    vec_env : an :mod:`envs.vector` env made with ``autoreset_mode="disabled"`` and ``num_envs ==
        len(seeds)`` (:func:`make_vector_env`); env i runs the episode of ``seeds[i]``
    controller : ``batched = True`` (a paper baseline, a trained agent): one ``predict`` per control
        step for the batch, padded to :data:`PAD_ROWS` rows unless ``rows_independent`` (as :func:`rollout`), with one
        ``episode_start`` per row (all true at the first step)
    seeds : one per env
    options : reset options, for every env or one row per env (``qpos``/``qvel``)
    attrs : controller attributes read after every ``predict`` (e.g. the switching ``mode``), one
        entry per row (an array) or one for the batch; recorded per episode as :class:`Recorder` does

    Returns
    -------
    traces : one dict per episode, in the order of ``seeds``, the same keys and values as
        :func:`rollout` gives on the single env of that episode's kwargs (:mod:`envs.scoring`)
    """
    from gymnasium.vector import AutoresetMode
    u = vec_env.unwrapped
    N = u.num_envs
    if len(seeds) != N:
        raise EpisodeError(f"rollout_vector needs one seed per env: {N} env(s), {len(seeds)} seed(s)")
    if u.autoreset_mode != AutoresetMode.DISABLED:
        raise EpisodeError(f"rollout_vector needs a vector env made with autoreset_mode='disabled' (one episode "
                           f"per env), got {u.autoreset_mode.value!r}")
    if not _is_batched(controller):
        raise EpisodeError(f"rollout_vector needs a batch-capable controller (batched = True); "
                           f"{getattr(controller, 'name', controller)!r} is not: run it with rollout()")
    obs, info = vec_env.reset(seed=[None if s is None else int(s) for s in seeds], options=options)
    T, arm = u.max_steps, u.env_class.env_id == ARM_ID
    nq = info["qpos"].shape[1]
    act_dim = u.act_dim
    time_ = np.zeros((T + 1, N))
    qpos, qvel = np.zeros((T + 1, N, nq)), np.zeros((T + 1, N, nq))
    action, torque, reward = np.zeros((T, N, act_dim)), np.zeros((T, N, act_dim)), np.zeros((T, N))
    dist_q = np.zeros((T + 1, N))
    if arm:
        error, ref, ref_rate = np.zeros((T + 1, N, 2)), np.zeros((T + 1, N, 2)), np.zeros((T + 1, N, 2))
    else:
        theta_v, on_stop = np.zeros((T + 1, N)), np.zeros((T + 1, N), bool)

    def record(k, info):
        time_[k], qpos[k], qvel[k], dist_q[k] = info["time"], info["qpos"], info["qvel"], info["disturbance_qpos"]
        if arm:
            error[k], ref[k], ref_rate[k] = info["error"], info["reference"][:, 0], info["reference"][:, 1]
        else:
            theta_v[k], on_stop[k] = info["theta_v"], info["on_stop"]

    record(0, info)
    length = np.full(N, T)                  # control steps of each episode
    alive = np.ones(N, bool)
    diverged, terminated = np.zeros(N, bool), np.zeros(N, bool)
    seen = {a: [] for a in attrs}
    state, k = None, 0
    while alive.any() and k < T:
        a, state = _padded_predict(controller, obs, state, k == 0)
        a = np.asarray(a, dtype=np.float32).reshape(N, act_dim)
        for name, v in seen.items():
            x = getattr(controller, name, None)
            v.append(np.asarray(x)[:N].copy() if isinstance(x, np.ndarray) and x.ndim >= 1 else x)
        obs, r, te, tr, info = vec_env.step(a)
        action[k], reward[k] = a, r
        torque[k] = info["torque"]
        record(k + 1, info)
        diverged |= info["diverged"] & alive
        terminated |= te
        ended = alive & (te | tr)
        length[ended] = k + 1
        alive &= ~ended
        k += 1
    meta_common = {"dt": float(u.dt), "episode_s": float(u.proto.episode_s)}
    np.clip(action, -1.0, 1.0, out=action)
    traces = []
    for i in range(N):
        n = int(length[i])
        p = u.protos[i]
        tr = {"time": time_[:n + 1, i], "qpos": qpos[:n + 1, i], "qvel": qvel[:n + 1, i], "action": action[:n, i],
              "torque": torque[:n, i], "reward": reward[:n, i], "disturbance_qpos": dist_q[:n + 1, i],
              "diverged": bool(diverged[i]), "terminated": bool(terminated[i]),
              **meta_common, "dist_freq_hz": disturbance_frequency(p)}
        if arm:
            tr.update(error=error[:n + 1, i], reference=ref[:n + 1, i], reference_rate=ref_rate[:n + 1, i])
        else:
            tf = p.terminate_fall
            tr.update(theta_v=theta_v[:n + 1, i], on_stop=on_stop[:n + 1, i],
                      stop_dev_deg=math.degrees(float(u.stop_dev[i])),
                      fall_deg=FALL_DEG if tf is None else math.degrees(float(tf)))
        for name, v in seen.items():
            tr[name] = [x[i] if isinstance(x, np.ndarray) and x.ndim >= 1 else x for x in v[:n]]
        traces.append(tr)
    return traces


def run_episodes(make: Callable[[], gym.Env], controller, seeds: Sequence[int], options: Mapping | None = None,
                 batch: int = 24) -> list[dict]:
    """Traces of ``controller`` on the episodes ``seeds`` (envs from ``make()``).

    A batch-capable controller (``batched = True``, or ``kind == "agent"``: a
    trained agent's predict takes a batch and holds no state) runs ``batch`` episodes at a
    time in lockstep, one env each; any other runs them one after another on
    one env.  Either way each episode is ``reset(seed=s)`` and gives the same
    trace (the controller is reset by ``episode_start``).
    """
    seeds = [int(s) for s in seeds]
    out: list[dict] = []
    if _is_batched(controller):
        for c0 in range(0, len(seeds), batch):
            ss = seeds[c0:c0 + batch]
            envs_ = [make() for _ in ss]
            try:
                out += rollout_batch(envs_, controller, ss, options=options)[0]
            finally:
                for e in envs_:
                    e.close()
        return out
    env = make()
    try:
        for s in seeds:
            out.append(rollout(env, controller, s, options=options)[0])
    finally:
        env.close()
    return out
