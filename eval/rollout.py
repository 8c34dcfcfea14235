"""The one rollout loop for every controller: env + controller + seed -> per-step trace.

Every controller is driven through the shared interface
``predict(obs, state=None, episode_start=None, deterministic=True) -> (action, state)``
(SPEC section 4).  :func:`rollout` runs one seeded episode; :func:`rollout_batch`
runs several episodes of one *stateless, batch-capable* controller (a trained
agent: its ``predict`` takes an ``(n, obs_dim)`` batch) in lockstep, one
``predict`` call per control step for all of them, which amortizes the network's
per-call overhead (measured: SB3 ``predict`` costs about 0.4 ms for one
observation and about the same for a batch of 8).  Each episode still has its
own env, reset with its own seed; which episodes share a batch is fixed by the
suite (never by the number of worker processes), so results do not depend on
``--workers``.

The trace format is documented in :mod:`eval.metrics`.
"""
from __future__ import annotations

import sys
import time
from typing import Any, Callable, Mapping, Sequence

import gymnasium as gym
import numpy as np

import envs  # noqa: F401  (registers the env ids)
from envs.arm import ARM_DISTURBANCE_DEFAULTS
from envs.pendulum import PENDULUM_DISTURBANCE_DEFAULTS

from .metrics import episode_metrics

ARM_ID = "TwoLinkArmTracking-v0"
PENDULUM_ID = "DoublePendulumBalance-v0"


class ZeroController:
    """An eval-local reference controller: all-zero actions (zero torque) on any env.

    It must fail the pendulum (the pendulum falls onto the ankle stop) and shows
    on the arm what gravity alone does.
    """

    kind = "baseline"
    name = "zero"
    batched = True     # acts on a batch of observations too (envs.controller.Controller)

    def __init__(self, env):
        self.act_dim = int(np.prod(env.action_space.shape))

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(obs)
        a = np.zeros(self.act_dim, dtype=np.float32)
        return (a[None, :].repeat(obs.shape[0], 0) if obs.ndim == 2 else a), state


def make_env(env_id: str, kwargs: Mapping[str, Any] | None = None, render: bool = False,
             render_size=(160, 120)) -> gym.Env:
    """``gym.make(env_id, **kwargs)`` without the passive checker (checked in the env tests)."""
    kw = dict(kwargs or {})
    if render:
        kw.update(render_mode="rgb_array", render_size=tuple(render_size))
    return gym.make(env_id, disable_env_checker=True, **kw)


def disturbance_frequency(env) -> float:
    """The env's disturbance frequency (Hz), or the robot's default when the disturbance is off."""
    u = env.unwrapped
    if u.disturbance is not None:
        return float(u.disturbance.frequency_hz)
    defaults = ARM_DISTURBANCE_DEFAULTS if u.env_id == ARM_ID else PENDULUM_DISTURBANCE_DEFAULTS
    return float(defaults["frequency_hz"])


class _Recorder:
    """Preallocated per-step arrays of one episode."""

    def __init__(self, env, info0: Mapping):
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
        self.arm = self.env_id == ARM_ID
        if self.arm:
            self.error = np.zeros((n + 1, 2))
            self.reference = np.zeros((n + 1, 2))
        else:
            self.theta_v = np.zeros(n + 1)
            self.on_stop = np.zeros(n + 1, dtype=bool)
            self.balanced_now = np.zeros(n + 1, dtype=bool)
        self.dist_q = np.zeros(n + 1)
        self.meta = {"dt": float(u.dt), "episode_s": float(u.episode_s),
                     "dist_freq_hz": disturbance_frequency(env)}
        self.diverged = False
        self._state(0, info0)

    def _state(self, i, info):
        self.time[i] = info["time"]
        self.qpos[i] = info["qpos"]
        self.qvel[i] = info["qvel"]
        self.dist_q[i] = info["disturbance_qpos"]
        if self.arm:
            self.error[i] = info["error"]
            self.reference[i] = np.asarray(info["reference"])[0]
        else:
            self.theta_v[i] = info["theta_v"]
            self.on_stop[i] = info["on_stop"]
            self.balanced_now[i] = info["balanced_now"]

    def step(self, action, info):
        k = self.k
        self.action[k] = action
        self.torque[k] = info["torque"]
        self._state(k + 1, info)
        self.diverged = self.diverged or bool(info["diverged"])
        self.k = k + 1

    def trace(self) -> dict[str, Any]:
        n = self.k
        out = {"time": self.time[:n + 1], "qpos": self.qpos[:n + 1], "qvel": self.qvel[:n + 1],
               "action": self.action[:n], "torque": self.torque[:n], "disturbance_qpos": self.dist_q[:n + 1],
               "diverged": self.diverged, **self.meta}
        if self.arm:
            out.update(error=self.error[:n + 1], reference=self.reference[:n + 1])
        else:
            out.update(theta_v=self.theta_v[:n + 1], on_stop=self.on_stop[:n + 1],
                       balanced_now=self.balanced_now[:n + 1])
        return out


def _lockstep(envs_: Sequence[gym.Env], seeds: Sequence[int], act: Callable, render_index: int | None,
              render_every: int) -> tuple[list[dict], list[np.ndarray]]:
    """Run ``envs_`` (each reset with its seed) until all end; ``act(obs (n,d), start) -> (n, a)``."""
    n = len(envs_)
    obs, recs = [], []
    for env, s in zip(envs_, seeds):
        o, info = env.reset(seed=int(s))
        obs.append(o)
        recs.append(_Recorder(env, info))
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
            o, _, term, trunc, info = envs_[i].step(a[i])
            obs[i] = o
            recs[i].step(np.clip(a[i], -1.0, 1.0), info)
            if term or trunc:
                alive[i] = False
            if i == render_index and (steps % render_every == 0 or not alive[i]):
                frames.append(envs_[i].render())
    return [r.trace() for r in recs], frames


def rollout(env: gym.Env, controller, seed: int, render: bool = False, render_every: int = 10):
    """One seeded episode of ``controller`` on ``env``.

    Parameters
    ----------
    env : gymnasium env (made with ``render_mode="rgb_array"`` if ``render``)
    controller : anything with the shared ``predict`` interface
    seed : int
        ``env.reset(seed=seed)``.
    render, render_every : bool, int
        Also return RGB frames, one every ``render_every`` control steps.

    Returns
    -------
    trace : dict of numpy arrays (see :mod:`eval.metrics`)
    frames : list of (H, W, 3) uint8 arrays (empty unless ``render``)
    """
    state = [None]

    def act(obs, start):
        a, state[0] = controller.predict(obs[0], state=state[0], episode_start=np.array([start]),
                                         deterministic=True)
        return np.asarray(a)[None]

    traces, frames = _lockstep([env], [seed], act, 0 if render else None, render_every)
    return traces[0], frames


def rollout_batch(envs_: Sequence[gym.Env], policy, seeds: Sequence[int], render_index: int | None = None,
                  render_every: int = 10):
    """Episodes of one batch-capable controller on ``envs_`` in lockstep (see the module docstring).

    Returns a list of traces (one per env, in order) and the frames of env
    ``render_index`` (if given).
    """
    if len(envs_) != len(seeds) or not envs_:
        raise ValueError("rollout_batch needs one seed per env and at least one env")
    state = [None]

    def act(obs, start):
        a, state[0] = policy.predict(obs, state=state[0], episode_start=np.full(len(obs), start),
                                     deterministic=True)
        return a

    return _lockstep(envs_, seeds, act, render_index, render_every)


# ------------------------------------------------------------------ jobs (run in worker processes)
GIF_FRAME_S = {ARM_ID: 0.05, PENDULUM_ID: 0.1}   # s of simulated time per GIF frame (played in real time)


def gif_every(env) -> int:
    """Control steps per GIF frame for this env's control period."""
    return max(1, int(round(GIF_FRAME_S[env.unwrapped.env_id] / env.unwrapped.dt)))

_POLICIES: dict = {}


def set_threads(force: bool = False) -> None:
    """One torch thread per process (2 workers on 2 cores; also keeps reductions in a fixed order).

    Imports torch only if ``force`` or if it is already imported (baseline-only
    workers do not pay torch's import time).
    """
    if not force and "torch" not in sys.modules:
        return
    import torch
    torch.set_num_threads(1)


def _policy(name, manifest):
    if name not in _POLICIES:
        set_threads(force=True)
        import agents
        # an absolute path is a training run folder (eval.controllers), anything else a manifest entry
        _POLICIES[name] = agents.load_run(name) if name.startswith("/") else agents.load(name, manifest=manifest)
    return _POLICIES[name]


def _make_controller(name, env):
    if name == "zero":
        return ZeroController(env)
    if ":" in name:  # a plug-in spec 'module:function' / '/abs/file.py:function' (eval.controllers)
        from .controllers import build_plugin
        return build_plugin(name, env)
    import baselines
    return baselines.make(name, env)


def _episode_result(ep, env_id, trace, frames, every=1):
    out = {"scenario": ep["scenario"], "condition_index": ep["condition_index"], "member": ep["member"],
           "seed": ep["seed"], "metrics": episode_metrics(env_id, trace)}
    if ep["showcase"]:
        keep = ("time", "qpos", "qvel", "torque", "action", "error", "reference", "theta_v", "disturbance_qpos")
        out["trace"] = {k: v for k, v in trace.items() if k in keep}
        out["frames"] = frames
        out["gif_fps"] = 1.0 / (every * float(trace["dt"]))
    return out


def run_job(job: dict) -> tuple[int, list[dict], float]:
    """Run one job; return (job id, per-episode results in the job's order, seconds)."""
    t0 = time.perf_counter()
    env_id = job["env_id"]
    results = []
    if job["kind"] == "baseline":
        ep0 = job["episodes"][0]
        render = any(ep["showcase"] for ep in job["episodes"])
        env = make_env(env_id, ep0["kwargs"], render=render)
        ctrl = _make_controller(job["controller"], env)
        every = gif_every(env)
        for ep in job["episodes"]:
            trace, frames = rollout(env, ctrl, ep["seed"], render=ep["showcase"], render_every=every)
            results.append(_episode_result(ep, env_id, trace, frames, every))
        env.close()
    else:
        pol = _policy(job["controller"], job["manifest"])
        envs_ = [make_env(env_id, ep["kwargs"], render=ep["showcase"]) for ep in job["episodes"]]
        for env in envs_:
            pol.check_env(env)
        show = [i for i, ep in enumerate(job["episodes"]) if ep["showcase"]]
        every = gif_every(envs_[0])
        traces, frames = rollout_batch(envs_, pol, [ep["seed"] for ep in job["episodes"]],
                                       render_index=show[0] if show else None, render_every=every)
        for i, (ep, tr) in enumerate(zip(job["episodes"], traces)):
            results.append(_episode_result(ep, env_id, tr, frames if i in show else [], every))
        for env in envs_:
            env.close()
    return job["id"], results, time.perf_counter() - t0
