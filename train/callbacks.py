"""Callbacks of a training run (:func:`train.run.train`).

* :class:`TaskEval` -- the periodic seeded evaluation: stable-baselines3's
  ``EvalCallback`` (mean reward, best model) that reseeds its env before every
  evaluation (the same episodes each time) and also computes the task's metric
  from the episodes' ``info`` (pendulum: balanced fraction and RMS θ1 − 90° over
  the last 10 s, :func:`envs.scoring.balanced`; arm: RMS tracking error over
  both joints, deg).  ``on_eval(metrics)`` is called after each evaluation (the
  sweep reports to Ray Tune there); ``log_file`` receives each evaluation's metrics as one JSON line,
  with the training process's CPU seconds (``cpu_s``, ``time.process_time``: imports and set-up
  included; ``cpu_start_s``: the same when training started), the wall seconds since training started
  (``wall_s``) and the CPU seconds spent in the evaluations so far (``eval_cpu_s``) -- what
  ``python -m train.bench_offpolicy`` reads.  Its two files are written whole or not at all
  (:func:`envs.files.atomic_path`): the best model (``best_model.zip`` in ``best_model_save_path``) and
  SB3's ``evaluations.npz`` (in ``log_path``), which ``EvalCallback`` itself writes in place, so that a kill
  during a save kept the previous file neither.
* :class:`SaveBestStats` -- saves the VecNormalize statistics beside a new best model.
* :class:`StopOnFlag` -- a clean stop at the next env step once a flag is set (Ctrl-C / SIGTERM).
* :class:`Progress` -- a one-line tqdm bar of env steps with the time left, on a terminal only.
"""
from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Callable

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

from envs.files import atomic_path
from envs.progress import on_terminal, progress_bar  # noqa: F401  (on_terminal: re-exported)

__all__ = ["TaskEval", "SaveBestStats", "StopOnFlag", "Progress", "on_terminal",
           "task_metrics", "read_eval_log"]

PEN, ARM = "DoublePendulumBalance-v0", "TwoLinkArmTracking-v0"


def read_eval_log(path: Path) -> list[dict]:
    """The periodic evaluations a :class:`TaskEval` wrote to its log (a run's ``task_evals.jsonl``), in order; []
    without the file.  A cut last line (a killed run) is dropped; any other line that is not JSON is a ValueError
    naming it."""
    path = Path(path)
    if not path.is_file():
        return []
    lines = path.read_text().splitlines()
    out = []
    for i, line in enumerate(lines):
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            if i == len(lines) - 1:
                break
            raise ValueError(f"{path}:{i + 1}: not a JSON line: {line[:80]!r}") from None
    return out


def task_metrics(env_id: str, episodes: list[dict], dt: float, max_steps: int) -> dict:
    """The task metric of evaluation episodes (traces as :func:`agents.score.rollout` returns them).

    Returns
    -------
    pendulum: ``balanced_fraction`` (SPEC's balanced, :func:`envs.scoring.balanced`),
    ``rms_theta1_deg`` (mean over episodes of RMS θ1 − 90° over the last 10 s);
    arm: ``rms_deg`` (mean over episodes of the RMS error over both joints, deg).
    Every env: ``episodes``.
    """
    out = {"episodes": len(episodes)}
    if not episodes:
        return out
    if env_id == PEN:
        from envs.scoring import WINDOW_S, balanced, rms
        n = int(round(min(WINDOW_S, max_steps * dt) / dt))      # the judged window (envs.scoring)
        bal, rms1 = [], []
        for t in episodes:
            d1 = np.degrees(np.array([q[0] for q in t["qpos"]]) - math.pi / 2)[-n:]
            tv = np.degrees(np.array(t["theta_v"]))[-n:]
            full = t["steps"] == max_steps and not t.get("terminated", False)
            bal.append(bool(full and balanced(d1, tv)))
            rms1.append(rms(d1))
        out.update(balanced_fraction=float(np.mean(bal)), rms_theta1_deg=float(np.mean(rms1)))
    elif env_id == ARM:
        per = []
        for t in episodes:
            e = np.degrees(np.array(t["error"]))
            per.append(math.sqrt(float(np.mean(e ** 2))))
        out.update(rms_deg=float(np.mean(per)))
    return out


class TaskEval(EvalCallback):
    """EvalCallback, reseeded before every evaluation, that also computes the task metric.

    Parameters
    ----------
    eval_env : the evaluation VecEnv (one env).
    seed : its seed, set before every evaluation.
    env_id : the task (chooses the metric, :func:`task_metrics`).
    on_eval : optional ``f(metrics: dict)`` called after every evaluation with
        ``timesteps``, ``mean_reward``, the task metric and ``eval_time_s``.
    log_file : optional path; each evaluation appends its metrics there as one JSON line, with
        ``cpu_s`` (the process's CPU seconds), ``cpu_start_s`` (the same at the start of training),
        ``wall_s`` (since training started) and ``eval_cpu_s`` (CPU seconds of the evaluations so far).
    **kwargs : EvalCallback's.
    """

    def __init__(self, eval_env, *, seed: int, env_id: str, on_eval: Callable[[dict], None] | None = None,
                 log_file: str | Path | None = None, **kwargs):
        best_dir = kwargs.pop("best_model_save_path", None)
        # the best model is saved here, atomically, not by EvalCallback (which writes the zip in place)
        self.best_model_file = None if best_dir is None else Path(best_dir) / "best_model.zip"
        super().__init__(eval_env, **kwargs)
        # EvalCallback np.savez-es to self.log_path + ".npz" in place: point it at a temporary name, renamed
        # over evaluations.npz after each evaluation
        self.npz_file = None
        if self.log_path is not None:
            self.npz_file = Path(self.log_path + ".npz")
            self.log_path = str(self.npz_file.with_name("." + self.npz_file.stem + ".partial"))
        self.seed, self.env_id, self.on_eval = int(seed), env_id, on_eval
        self.log_file = None if log_file is None else Path(log_file)
        self.eval_time_s = 0.0
        self.eval_cpu_s = 0.0
        self._wall0 = time.perf_counter()
        self.last_metrics: dict | None = None
        self._traces: dict[int, dict] = {}
        self._episodes: list[dict] = []

    def _log_success_callback(self, locals_, globals_) -> None:
        super()._log_success_callback(locals_, globals_)
        i, info, done = locals_["i"], locals_["info"], locals_["done"]
        tr = self._traces.setdefault(i, {"qpos": [], "theta_v": [], "on_stop": [], "error": [], "steps": 0})
        tr["steps"] += 1
        if "qpos" in info:
            tr["qpos"].append(np.asarray(info["qpos"]))
        if "theta_v" in info:
            tr["theta_v"].append(info["theta_v"])
            tr["on_stop"].append(info["on_stop"])
        if "error" in info:
            tr["error"].append(np.asarray(info["error"]))
        if done:
            tr["terminated"] = not info.get("TimeLimit.truncated", False)
            self._episodes.append(self._traces.pop(i))

    def _on_training_start(self) -> None:
        super()._on_training_start()
        self._wall0, self._cpu0 = time.perf_counter(), time.process_time()

    def _on_step(self) -> bool:
        if not (self.eval_freq > 0 and self.n_calls % self.eval_freq == 0):
            return super()._on_step()
        self.eval_env.seed(self.seed)
        self._traces, self._episodes = {}, []
        t0, c0 = time.perf_counter(), time.process_time()
        best0 = self.best_mean_reward
        ok = super()._on_step()
        if self.npz_file is not None and Path(self.log_path + ".npz").is_file():
            Path(self.log_path + ".npz").replace(self.npz_file)
        if self.best_model_file is not None and self.best_mean_reward > best0:
            self.best_model_file.parent.mkdir(parents=True, exist_ok=True)
            with atomic_path(self.best_model_file) as tmp:   # tmp ends in ".zip": SB3 adds no suffix
                self.model.save(tmp)
        dt_eval = time.perf_counter() - t0
        self.eval_time_s += dt_eval
        self.eval_cpu_s += time.process_time() - c0
        dt, max_steps = self.eval_env.get_attr("dt")[0], self.eval_env.get_attr("max_steps")[0]
        m = task_metrics(self.env_id, self._episodes, float(dt), int(max_steps))
        m.update(timesteps=int(self.num_timesteps), mean_reward=float(self.last_mean_reward),
                 eval_time_s=round(dt_eval, 3))
        for k, v in m.items():
            if k not in ("timesteps", "episodes"):
                self.logger.record(f"eval/{k}", v)
        self.last_metrics = m
        if self.log_file is not None:
            line = dict(m, cpu_s=round(time.process_time(), 3), cpu_start_s=round(self._cpu0, 3),
                        wall_s=round(time.perf_counter() - self._wall0, 3), eval_cpu_s=round(self.eval_cpu_s, 3))
            with open(self.log_file, "a") as f:
                f.write(json.dumps(line) + "\n")
        if self.on_eval is not None:
            self.on_eval(m)
        return ok


class SaveBestStats(BaseCallback):
    """Called on a new best model: saves the VecNormalize statistics as ``best_vecnormalize.pkl``."""

    def __init__(self, run_dir: Path):
        super().__init__()
        self.run_dir = Path(run_dir)

    def _on_step(self) -> bool:
        vn = self.model.get_vec_normalize_env()
        if vn is not None:
            with atomic_path(self.run_dir / "best_vecnormalize.pkl") as tmp:
                vn.save(str(tmp))
        return True


class StopOnFlag(BaseCallback):
    """Stops training at the next env step once ``flag["signal"]`` is set."""

    def __init__(self, flag: dict):
        super().__init__()
        self.flag = flag

    def _on_step(self) -> bool:
        return self.flag.get("signal") is None


class Progress(BaseCallback):
    """A tqdm bar of env steps up to ``total`` (one line on stderr: rate and time left).

    Shown only on a terminal (:func:`on_terminal`); a resumed run starts the bar at its
    step count.  The periodic evaluation's time counts in the estimate.
    """

    def __init__(self, total: int):
        super().__init__()
        self.total = int(total)
        self.bar = None

    def _on_training_start(self) -> None:
        self.bar = progress_bar(self.total, "train", unit="step", initial=int(self.num_timesteps), unit_scale=True,
                                smoothing=0.05, leave=False)

    def _on_step(self) -> bool:
        self.bar.update(int(self.num_timesteps) - self.bar.n)
        return True

    def _on_training_end(self) -> None:
        if self.bar is not None:
            self.bar.close()
