"""The evaluation's job runner: one job (controller x seeded episodes) -> per-episode results.

The episode loop itself is :mod:`envs.episode` (the one loop of the testbed,
also used by ``agents.score``, ``baselines.pendulum``'s survey and the figure
scripts) and the per-episode metrics are :mod:`envs.scoring`; this module runs
the jobs that ``python -m eval`` plans (:func:`run_job`) in worker processes.

A job on the analytic engine (:data:`BATCHED_ENGINES`) is one vector env of all its episodes
(:func:`envs.episode.make_vector_env`, :func:`envs.episode.rollout_vector`), the controller's batch
form driving them; on PyBullet and MuJoCo each episode has its own single env.
"""
from __future__ import annotations

import sys
import time

import numpy as np

from baselines.base import Controller, OneEnv
import envs  # noqa: F401  (registers the env ids)
from envs.controller import ZeroController
from envs.engines import RUN_ENGINE
from envs.episode import (ARM_ID, PENDULUM_ID, disturbance_frequency, make_env, make_vector_env,  # noqa: F401
                          rollout, rollout_batch, rollout_vector)
from envs.scoring import episode_metrics

__all__ = ["ZeroController", "set_threads", "run_job", "forget_policies", "ARM_ID", "PENDULUM_ID", "make_env",
           "rollout", "rollout_batch", "disturbance_frequency", "BATCHED_ENGINES", "ENGINES", "DEFAULT_ENGINE"]

#: the engines a job can run on; those with a vector env (envs.vector) run a job as one batch
ENGINES = ("analytic", "pybullet", "mujoco")
BATCHED_ENGINES = ("analytic",)
DEFAULT_ENGINE = RUN_ENGINE     # the evaluation's physics when none is asked for (envs.engines.RUN_ENGINE)


# ------------------------------------------------------------------ jobs (run in worker processes)
_POLICIES: dict = {}   # agent name or run folder -> its loaded Policy, for the jobs of one worker process


def forget_policies() -> None:
    """Drop the agents the jobs of this process loaded (:func:`run_job` keeps them by name for the next job).

    A worker process ends with its evaluation; a run in the caller's own process (one local worker) calls
    this when its jobs are done, so that a later evaluation in the same process loads its agents afresh
    rather than reusing a same-named agent of another manifest or run folder.
    """
    _POLICIES.clear()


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

    On the analytic engine all the job's episodes are one vector env, stepped with
    the controller's batch form (:func:`envs.episode.rollout_vector`), unless the
    job says ``"vector": False`` (``eval.tools.vector_check`` compares the two).  On the other
    engines baselines run their episodes one after another on one env (their
    scalar form, :class:`baselines.base.OneEnv`); agents all the
    job's episodes in lockstep, one env each (:func:`envs.episode.rollout_batch`;
    its networks' padded inputs make an episode's numbers independent of the batch it
    ran in).  Measured side by side (docs/statistics.md, Speed): rounds of 5
    episodes on reused envs cost 6 % more CPU than one round of 10 fresh envs,
    so envs are not reused between rounds.
    """
    t0 = time.process_time()
    env_id = job["env_id"]
    kws = [ep["kwargs"] for ep in job["episodes"]]
    traces = None
    if kws[0].get("engine") in BATCHED_ENGINES and job.get("vector", True):
        vec = make_vector_env(env_id, kws)
        try:
            one = vec.unwrapped.proto   # env 0's single env: its rates and nominal model are the batch's
            if job["kind"] == "baseline":
                ctrl = _make_controller(job["controller"], one)
            else:
                ctrl = _policy(job["controller"], job["manifest"])
                ctrl.check_env(one)
            # a plug-in without a batch form runs on single envs below, built per condition like a baseline's
            if getattr(ctrl, "batched", False) or getattr(ctrl, "kind", None) == "agent":
                traces = rollout_vector(vec, ctrl, [ep["seed"] for ep in job["episodes"]])
        finally:
            vec.close()
    if traces is None and job["kind"] == "baseline":
        traces, env, made_for = [], None, None
        for ep in job["episodes"]:
            if ep["kwargs"] != made_for:     # one env per run of equal kwargs (a job's conditions may differ)
                if env is not None:
                    env.close()
                env, made_for = make_env(env_id, ep["kwargs"]), ep["kwargs"]
                ctrl = _make_controller(job["controller"], env)
                if isinstance(ctrl, Controller):  # a paper baseline: its scalar form, one env (baselines.base.OneEnv)
                    ctrl = OneEnv(ctrl)
            traces.append(rollout(env, ctrl, ep["seed"])[0])
        env.close()
    elif traces is None:
        pol = _policy(job["controller"], job["manifest"])
        envs_ = [make_env(env_id, ep["kwargs"]) for ep in job["episodes"]]
        for env in envs_:
            pol.check_env(env)
        traces, _ = rollout_batch(envs_, pol, [ep["seed"] for ep in job["episodes"]])
        for env in envs_:
            env.close()
    results = [_episode_result(ep, env_id, tr) for ep, tr in zip(job["episodes"], traces)]
    return job["id"], results, time.process_time() - t0
