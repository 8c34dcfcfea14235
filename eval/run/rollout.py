"""The evaluation's job runner: one job (controller x seeded episodes) -> per-episode results.

The episode loop itself is :mod:`envs.episode` (the one loop of the testbed,
also used by ``agents.score``, ``baselines.pendulum``'s survey and the figure
scripts) and the per-episode metrics are :mod:`envs.scoring`; this module runs
the jobs that ``python -m eval`` plans (:func:`run_job`) in worker processes.
"""
from __future__ import annotations

import sys
import time

import numpy as np

from baselines.base import Controller, OneEnv
import envs  # noqa: F401  (registers the env ids)
from envs.episode import ARM_ID, PENDULUM_ID, disturbance_frequency, make_env, rollout, rollout_batch  # noqa: F401
from envs.scoring import episode_metrics

__all__ = ["ZeroController", "set_threads", "run_job", "ARM_ID", "PENDULUM_ID", "make_env", "rollout", "rollout_batch",
           "disturbance_frequency"]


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


# ------------------------------------------------------------------ jobs (run in worker processes)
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
        # an absolute path is a training run folder (eval.run.controllers), anything else a manifest entry
        _POLICIES[name] = agents.load_run(name) if name.startswith("/") else agents.load(name, manifest=manifest)
    return _POLICIES[name]


def _make_controller(name, env):
    if name == "zero":
        return ZeroController(env)
    if ":" in name:  # a plug-in spec 'module:function' / '/abs/file.py:function' (eval.run.controllers)
        from .controllers import build_plugin
        return build_plugin(name, env)
    import baselines
    return baselines.make(name, env)


def _episode_result(ep, env_id, trace):
    out = {"scenario": ep["scenario"], "condition_index": ep["condition_index"], "member": ep["member"],
           "seed": ep["seed"], "metrics": episode_metrics(env_id, trace),
           "diverged": bool(trace.get("diverged"))}  # the simulation blew up (info["diverged"]): counted, reported
    if ep["showcase"]:  # the report's animations are drawn from this trace (eval.report.animate), not rendered
        keep = ("time", "qpos", "qvel", "torque", "action", "error", "reference", "theta_v", "disturbance_qpos")
        out["trace"] = {k: v for k, v in trace.items() if k in keep}
    return out


def run_job(job: dict) -> tuple[int, list[dict], float]:
    """Run one job; return (job id, per-episode results in the job's order, CPU seconds of the worker).

    Baselines run their episodes one after another on one env; agents all the
    job's episodes in lockstep, one env each (:func:`envs.episode.rollout_batch`;
    its padded batches make an episode's numbers independent of the batch it ran
    in).  Measured side by side (docs/statistics.md, Speed): rounds of 5
    episodes on reused envs cost 6 % more CPU than one round of 10 fresh envs,
    so envs are not reused between rounds.
    """
    t0 = time.process_time()
    env_id = job["env_id"]
    results = []
    if job["kind"] == "baseline":
        env = make_env(env_id, job["episodes"][0]["kwargs"])
        ctrl = _make_controller(job["controller"], env)
        if isinstance(ctrl, Controller):      # a paper baseline: its scalar form, one env (baselines.base.OneEnv)
            ctrl = OneEnv(ctrl)
        for ep in job["episodes"]:
            trace, _ = rollout(env, ctrl, ep["seed"])
            results.append(_episode_result(ep, env_id, trace))
        env.close()
    else:
        pol = _policy(job["controller"], job["manifest"])
        envs_ = [make_env(env_id, ep["kwargs"]) for ep in job["episodes"]]
        for env in envs_:
            pol.check_env(env)
        traces, _ = rollout_batch(envs_, pol, [ep["seed"] for ep in job["episodes"]])
        for ep, tr in zip(job["episodes"], traces):
            results.append(_episode_result(ep, env_id, tr))
        for env in envs_:
            env.close()
    return job["id"], results, time.process_time() - t0
