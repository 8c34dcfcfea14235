"""A search trial over several tuning seeds: every seed trained, the mean over seeds reported.

A search sweep with ``seeds: [20, 21]`` runs each trial's configuration on every tuning seed.  The Tune trial
(:func:`train.sweeps.tune.run_trial`) starts one child process per seed, ``python -m train.sweeps.seeds
ARGS_JSON``, each an ordinary :func:`train.run.train` run in its own folder ``trials/<id>/seed-<s>`` (the same
run as the ``python -m train`` command in its ``command.txt``; the seeds train side by side, one core each).
Each child writes every periodic evaluation to its stdout as one marked JSON line; the trial gathers them
(:class:`SeedMeans`) and reports to Tune the **mean over the seeds** at an evaluation step once every seed has
reached it, so ASHA prunes on the mean.  The evaluation at the last step is reported once every seed's run is
saved (ASHA stops a trial as soon as it reports ``max_t``).

Resume: the seeds' evaluations and the last reported step are kept in ``trials/<id>/seeds.json`` (written
atomically after every evaluation); a restarted trial reads it, does not retrain a seed whose run finished, and
resumes every other seed from its newest checkpoint (``python -m train --resume``).  A stopped trial (ASHA,
Ctrl-C, an error) sends its children SIGTERM (each saves a checkpoint); a child also gets SIGTERM when the
trial's process dies (Linux ``PR_SET_PDEATHSIG``).  When one seed fails the trial stops the others, records the evaluations they
had written before they ended, and raises (Tune restarts it).
"""
from __future__ import annotations

import json
import os
import queue
import signal
import subprocess
import sys
import threading
from pathlib import Path
from typing import Callable

from .spec import PROJECT_ROOT, objective

__all__ = ["MARK", "STATE_FILE", "SeedMeans", "seed_dir", "mean_metrics", "trial_info", "run_seeds", "main"]

MARK = "@@train.sweeps.seeds "   # prefix of a child's report lines on its stdout
STATE_FILE = "seeds.json"        # trials/<id>/seeds.json: every seed's evaluations, the last reported step
STOP_TIMEOUT_S = 120.0           # a stopped child's time to save its checkpoint before it is killed


def seed_dir(run_dir: Path, seed: int) -> Path:
    """The run folder of one tuning seed of a trial: ``<trial folder>/seed-<seed>``."""
    return Path(run_dir) / f"seed-{int(seed)}"


def mean_metrics(env_id: str, per_seed: dict[int, dict]) -> dict:
    """The report of one evaluation step: every metric's mean over the seeds.

    ``score`` is the mean of the seeds' :func:`~train.sweeps.spec.objective` (for the default metrics the
    objective of the mean metrics, both being linear), ``score_min`` the worst seed's, ``score_s<seed>`` each
    seed's; ``episodes`` is the total over the seeds, ``seeds`` their number.
    """
    seeds = sorted(per_seed)
    ms = [per_seed[s] for s in seeds]
    steps = {int(m["timesteps"]) for m in ms}
    if len(steps) != 1:
        raise ValueError(f"mean over seeds {seeds} of evaluations at different steps {sorted(steps)}")
    keys = [k for k, v in ms[0].items() if isinstance(v, (int, float)) and not isinstance(v, bool)
            and all(isinstance(m.get(k), (int, float)) for m in ms)]
    out = {k: float(sum(float(m[k]) for m in ms) / len(ms)) for k in keys}
    out["timesteps"] = steps.pop()
    if "episodes" in keys:
        out["episodes"] = int(sum(int(m["episodes"]) for m in ms))
    scores = {s: objective(env_id, per_seed[s]) for s in seeds}
    out["score"] = float(sum(scores.values()) / len(scores))
    out["score_min"] = float(min(scores.values()))
    out.update({f"score_s{s}": v for s, v in scores.items()})
    out["seeds"] = len(seeds)
    return out


class SeedMeans:
    """The evaluations of a trial's seeds, and the means ready to report (:meth:`ready`).

    Parameters
    ----------
    env_id : the task (the objective).
    seeds : the tuning seeds.
    timesteps : the trial's steps (ASHA's ``max_t``): an evaluation at or past it is reported only once every
        seed has finished (:meth:`finish`).
    state : a saved :meth:`state` to continue from (a restarted trial).
    """

    def __init__(self, env_id: str, seeds: list[int], timesteps: int, state: dict | None = None):
        self.env_id, self.seeds, self.timesteps = env_id, [int(s) for s in seeds], int(timesteps)
        self.history: dict[int, dict[int, dict]] = {s: {} for s in self.seeds}
        self.reported = 0
        self.done: set[int] = set()
        if state is not None:
            if sorted(int(s) for s in state.get("history", {})) != sorted(self.seeds):
                raise ValueError(f"saved seeds {sorted(state.get('history', {}))} are not this trial's {self.seeds}")
            for s, h in state["history"].items():
                self.history[int(s)] = {int(t): m for t, m in h.items()}
            self.reported = int(state.get("reported", 0))

    def add(self, seed: int, metrics: dict) -> None:
        """Record one evaluation of ``seed`` (a later one at the same step replaces it: a resumed seed)."""
        self.history[int(seed)][int(metrics["timesteps"])] = dict(metrics)

    def finish(self, seed: int) -> None:
        """``seed``'s run is finished and saved."""
        self.done.add(int(seed))

    def ready(self) -> list[dict]:
        """The means not yet reported, in step order (marked reported): steps every seed has reached, past the
        last reported one; the final steps (>= ``timesteps``) only when every seed has finished."""
        common = set.intersection(*(set(h) for h in self.history.values()))
        out = []
        for t in sorted(common):
            if t <= self.reported:
                continue
            if t >= self.timesteps and len(self.done) < len(self.seeds):
                break
            out.append(mean_metrics(self.env_id, {s: self.history[s][t] for s in self.seeds}))
            self.reported = t
        return out

    def state(self) -> dict:
        """JSON-able state (:data:`STATE_FILE`)."""
        return {"seeds": self.seeds, "reported": self.reported,
                "history": {str(s): {str(t): m for t, m in sorted(h.items())} for s, h in self.history.items()}}


def _finished(run: Path, timesteps: int) -> dict | None:
    """run.json of a finished run folder of at least ``timesteps`` steps, else None."""
    p = Path(run) / "run.json"
    if not p.is_file():
        return None
    info = json.loads(p.read_text())
    return info if info.get("status") == "finished" and info.get("num_timesteps", 0) >= timesteps else None


def trial_info(run_dir: Path, seeds: list[int], timesteps: int) -> dict:
    """A trial's run.json-like summary over its seed folders (results tables): ``status`` finished when every
    seed finished, ``num_timesteps`` the fewest steps of a seed (None when a seed has no run.json),
    ``wall_time_s`` the sum of the seeds'."""
    infos = []
    for s in seeds:
        p = seed_dir(run_dir, s) / "run.json"
        infos.append(json.loads(p.read_text()) if p.is_file() else {})
    if not any(infos):
        return {}
    fin = all(_finished(seed_dir(run_dir, s), timesteps) for s in seeds)
    # a seed stopped before it wrote run.json has no count: then none for the trial (the tables show the steps
    # it reported instead)
    steps = [int(i["num_timesteps"]) for i in infos if i.get("num_timesteps") is not None]
    return {"status": "finished" if fin else "unfinished",
            "num_timesteps": min(steps) if len(steps) == len(infos) else None,
            "wall_time_s": round(sum(float(i.get("wall_time_s") or 0.0) for i in infos), 2)}


def _reader(seed: int, stream, q: queue.Queue) -> None:
    """Forward a child's stdout: marked lines to ``q`` as ("msg", seed, doc), the others to our stdout."""
    for line in stream:
        if line.startswith(MARK):
            q.put(("msg", seed, json.loads(line[len(MARK):])))
        else:
            sys.stdout.write(f"[seed {seed}] {line}")
            sys.stdout.flush()
    q.put(("eof", seed, None))


def _stop(procs: dict[int, subprocess.Popen]) -> None:
    """SIGTERM every running child (each saves a checkpoint), then wait; SIGKILL after :data:`STOP_TIMEOUT_S`."""
    for p in procs.values():
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
    for p in procs.values():
        try:
            p.wait(timeout=STOP_TIMEOUT_S)
        except subprocess.TimeoutExpired:  # pragma: no cover - a child stuck in its checkpoint
            p.kill()
            p.wait()


def run_seeds(env_id: str, seed_args: dict[int, dict], timesteps: int, state_path: Path,
              report: Callable[[dict], None], python: str | None = None) -> None:
    """Train every seed of a trial (one child process each) and ``report`` the means as they become ready.

    Parameters
    ----------
    env_id : the task.
    seed_args : {seed: keyword arguments of :class:`train.run.TrainArgs`} (JSON-able; ``resume`` is decided
        here from the seed's folder).
    timesteps : the trial's steps.
    state_path : ``trials/<id>/seeds.json`` (read when present: a restarted trial).
    report : called with each mean (:func:`mean_metrics`), in step order.
    python : the children's interpreter (default ``sys.executable``).

    Raises
    ------
    RuntimeError : a seed's run failed or ended without finishing (its output names it).
    """
    from envs.files import write_json_atomic
    state_path = Path(state_path)
    state = json.loads(state_path.read_text()) if state_path.is_file() else None
    means = SeedMeans(env_id, sorted(seed_args), timesteps, state)
    procs: dict[int, subprocess.Popen] = {}
    q: queue.Queue = queue.Queue()
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(PROJECT_ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))

    def save() -> None:
        state_path.parent.mkdir(parents=True, exist_ok=True)
        write_json_atomic(state_path, means.state(), indent=1)

    def flush() -> None:
        for m in means.ready():
            save()  # the step is marked reported before Tune may stop the trial inside report()
            report(m)

    try:
        for seed, kw in sorted(seed_args.items()):
            run = Path(kw["out"])
            info = _finished(run, timesteps)
            if info is not None:  # finished before the trial was interrupted: never retrained
                if info.get("last_eval"):
                    means.add(seed, info["last_eval"])
                means.finish(seed)
                continue
            kw = dict(kw, resume=(run / "config.yml").is_file())
            p = subprocess.Popen([python or sys.executable, "-m", "train.sweeps.seeds", json.dumps(kw)],
                                 stdout=subprocess.PIPE, text=True, bufsize=1, env=env, cwd=str(PROJECT_ROOT))
            procs[seed] = p
            threading.Thread(target=_reader, args=(seed, p.stdout, q), daemon=True).start()
        save()
        flush()
        open_streams = set(procs)
        failure, stopping = None, False
        while open_streams:
            kind, seed, doc = q.get()
            if kind == "eof":
                open_streams.discard(seed)
                rc = procs[seed].wait()
                if seed not in means.done and failure is None:
                    failure = (f"tuning seed {seed} ({seed_args[seed]['out']}) ended without finishing "
                               f"(exit code {rc})")
            elif doc["kind"] == "eval":
                means.add(seed, doc["metrics"])
                save()
                flush()
            elif doc["kind"] == "done":
                if doc["status"] != "finished" and failure is None:
                    failure = f"tuning seed {seed} ({seed_args[seed]['out']}): run {doc['status']}"
                if doc["status"] == "finished":
                    if doc.get("last_eval"):
                        means.add(seed, doc["last_eval"])
                    means.finish(seed)
            elif doc["kind"] == "error" and failure is None:
                failure = f"tuning seed {seed} ({seed_args[seed]['out']}): {doc['error']}"
            if failure is not None and not stopping:
                # a seed failed: stop the others (each saves a checkpoint), take in what they wrote before
                # they ended (the restarted trial resumes from it), then raise
                stopping = True
                _stop(procs)
        if failure is not None:
            raise RuntimeError(failure)
        save()
        flush()
    finally:
        _stop(procs)


def _die_with_parent() -> None:
    """SIGTERM this process when the process that started it exits (Linux; elsewhere nothing)."""
    try:
        import ctypes
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, int(signal.SIGTERM))  # PR_SET_PDEATHSIG = 1
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        pass


def _emit(doc: dict) -> None:
    sys.stdout.write(MARK + json.dumps(doc, default=_plain) + "\n")
    sys.stdout.flush()


def _plain(o):
    try:
        return o.item()
    except AttributeError:
        return str(o)


def main(argv=None) -> int:
    """Child entry point: ``python -m train.sweeps.seeds ARGS_JSON`` trains one seed, its evaluations on stdout."""
    import traceback
    from ..run import TrainArgs, TrainError, train
    argv = sys.argv[1:] if argv is None else argv
    parent = os.getppid()
    _die_with_parent()
    if os.getppid() != parent:  # pragma: no cover - the parent died before prctl took effect
        return 1
    kw = json.loads(argv[0])
    try:
        res = train(TrainArgs(**kw, progress_bar=False, handle_signals=True,
                              on_eval=lambda m: _emit({"kind": "eval", "metrics": m})))
    except TrainError as e:
        _emit({"kind": "error", "error": str(e)})
        return 2
    except Exception:  # noqa: BLE001 - reported to the trial, which raises it
        _emit({"kind": "error", "error": traceback.format_exc()})
        return 1
    last = res.last_eval if res.last_eval is not None else res.info.get("last_eval")
    _emit({"kind": "done", "status": res.status, "num_timesteps": res.num_timesteps, "last_eval": last})
    return res.exit_code


if __name__ == "__main__":
    sys.exit(main())
