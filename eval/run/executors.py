"""The one executor interface of the evaluation: ``map(jobs) -> results in job order``.

An executor runs :func:`eval.run.rollout.run_job` on every job of a plan and returns
``[(episode results, seconds), ...]`` in the order of ``jobs``, with a progress
bar over episodes.  A job is self-contained (its own envs, seeds and
controller, which a worker builds from the job's strings), so the numbers do
not depend on the executor, the worker count or the machines.

* :class:`LocalExecutor`: in-process for one worker, else a pool of ``workers``
  processes ('spawn' context).
* :class:`RayExecutor`: one Ray task per job (``num_cpus=1``); attaches to the
  cluster at ``address`` (or ``RAY_ADDRESS``), else starts a local Ray with
  ``workers`` CPUs.  See docs/cluster.md.

A worker that dies (killed process, lost node) costs only the jobs it was
running: they are run again, up to ``max_retries`` times (Ray: the tasks'
``max_retries``; local: each job of the broken pool again in a process of its own).  Jobs that
still fail raise :class:`JobsFailed`, which names each (scenario, controller,
seeds); the caller then writes no results (python -m eval keeps the jobs that finished,
:mod:`eval.run.journal`, so that the same command resumes).  An exception raised inside a job (a
bug, not a lost worker) is not retried.

Test hook: ``EVAL_TEST_KILL_JOB="<job id>:<once|always>:<marker folder>"`` makes
the worker running that job exit hard (``os._exit(1)``) before running it: on
its first attempt only (``once``, remembered by a marker file) or on every
attempt (``always``).  Only the tests set it.
"""
from __future__ import annotations

import os
import socket
import sys
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Sequence
from urllib.parse import urlparse

from envs.progress import progress_bar

from .controllers import EvalError
from .plan import describe_job
from .threads import THREAD_VARS
from .rollout import ARM_ID, PENDULUM_ID, forget_policies, run_job, set_threads

__all__ = ["Executor", "LocalExecutor", "RayExecutor", "JobsFailed", "make_executor", "EXECUTORS",
           "KILL_ENV"]

EXECUTORS = ("local", "ray")
KILL_ENV = "EVAL_TEST_KILL_JOB"
ROOT = Path(__file__).resolve().parents[2]      # the checkout
PACKAGES = ("envs", "baselines", "agents", "eval")       # what a Ray worker on another node needs


class JobsFailed(EvalError):
    """Jobs that failed even after their retries; ``failed`` lists ``(job, message)``."""

    def __init__(self, failed: list[tuple[dict, str]], executor: str):
        self.failed = failed
        lines = [f"  {describe_job(j)}: {msg}" for j, msg in failed]
        super().__init__(f"{len(failed)} job(s) failed on the {executor} executor; results.json was not "
                         "written:\n"
                         + "\n".join(lines))


# ------------------------------------------------------------------ what a worker runs
def _worker_run(job: dict):
    """``run_job`` in a worker process: one torch thread, then the test hook, then the job."""
    set_threads()
    kill = job.get("_test_kill")
    if kill:
        marker = Path(kill["marker"]) / f"job{job['id']}.killed"
        if kill["mode"] == "always" or not marker.exists():
            marker.parent.mkdir(parents=True, exist_ok=True)
            marker.touch()
            os._exit(1)
    return run_job(job)


def _with_test_hook(jobs: Sequence[dict]) -> list[dict]:
    spec = os.environ.get(KILL_ENV)
    if not spec:
        return list(jobs)
    try:
        jid, mode, marker = spec.split(":", 2)
        jid = int(jid)
        assert mode in ("once", "always")
    except (ValueError, AssertionError):
        raise EvalError(f"{KILL_ENV}={spec!r}: expected '<job id>:<once|always>:<marker folder>'") from None
    return [dict(j, _test_kill={"mode": mode, "marker": marker}) if j["id"] == jid else j for j in jobs]


def _longest_first(jobs: Sequence[dict]) -> list[dict]:
    """Submission order for load balance (pendulum agent chunks first); it does not affect results."""
    cost = {ARM_ID: 1.0, PENDULUM_ID: 2.5}
    return sorted(jobs, key=lambda j: -cost.get(j["env_id"], 1.0) * len(j["episodes"])
                  * (1.0 if j["kind"] == "agent" else 2.0))


def _bar(jobs, progress):
    total = sum(len(j["episodes"]) for j in jobs)
    return progress_bar(total, "eval", unit="episode", quiet=not progress)


# ------------------------------------------------------------------ the interface
class Executor:
    """Runs jobs; ``map(jobs)`` returns ``[(results, seconds)]`` in job order (see the module docstring)."""

    name = "executor"

    def __init__(self, workers: int, max_retries: int = 3):
        if workers < 1:
            raise EvalError(f"--workers must be >= 1, got {workers}")
        if max_retries < 0:
            raise EvalError(f"--retries must be >= 0, got {max_retries}")
        self.workers, self.max_retries = int(workers), int(max_retries)

    def start(self) -> "Executor":
        """Acquire the workers (may raise EvalError: e.g. an unreachable cluster)."""
        return self

    def map(self, jobs: Sequence[dict], progress: bool = True, on_done=None) -> list[tuple[list[dict], float]]:
        """``[(results, seconds)]`` in the order of ``jobs``; ``on_done(job, results, seconds)``, if given, is
        called in this process as each job ends (:class:`eval.run.journal.Journal` keeps it on disk)."""
        raise NotImplementedError

    def close(self) -> None:
        """Release the workers."""

    def describe(self) -> dict:
        """What results.json records about the executor (not part of the numbers)."""
        return {"name": self.name, "workers": self.workers, "max_retries": self.max_retries}

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.close()


class LocalExecutor(Executor):
    """In-process for one worker; else ``workers`` processes ('spawn'), a new pool after a lost worker."""

    name = "local"

    def map(self, jobs, progress=True, on_done=None):
        jobs = _with_test_hook(jobs)
        out: dict[int, tuple] = {}
        by_id = {j["id"]: j for j in jobs}
        finished = (lambda jid, res, secs: on_done(by_id[jid], res, secs)) if on_done else (lambda *a: None)
        bar = _bar(jobs, progress)
        try:
            if self.workers <= 1:
                set_threads()
                try:
                    for j in _longest_first(jobs):
                        jid, res, secs = run_job(j)
                        out[jid] = (res, secs)
                        finished(jid, res, secs)
                        bar.update(len(res))
                finally:
                    forget_policies()   # the agents loaded in the caller's process: not kept past this run
            else:
                self._pool_map(jobs, out, bar, finished)
        finally:
            bar.close()
        return [out[j["id"]] for j in jobs]

    def _pool_map(self, jobs, out, bar, finished):
        import multiprocessing as mp
        ctx = mp.get_context("spawn")
        lost = self._run_pool(ctx, self.workers, _longest_first(jobs), out, bar, finished)
        if lost:
            # a dead worker breaks the whole pool: which of its jobs killed it is unknown, so each
            # unfinished job runs again alone (one process each), up to max_retries times
            print(f"note: a worker process died; running {len(lost)} unfinished job(s) again, one process "
                  "each", file=sys.stderr)
        failed = []
        for j in lost:
            for _ in range(self.max_retries):
                if not self._run_pool(ctx, 1, [j], out, bar, finished):
                    break
            else:
                failed.append((j, f"its worker died on each of {self.max_retries + 1} attempt(s)"))
        if failed:
            raise JobsFailed(failed, self.name)

    def _run_pool(self, ctx, n, jobs, out, bar, finished) -> list[dict]:
        """Run ``jobs`` on a pool of ``n`` processes; return those lost to a dead worker."""
        lost = []
        with ProcessPoolExecutor(n, mp_context=ctx, initializer=set_threads) as pool:
            futs = {pool.submit(_worker_run, j): j for j in jobs}
            todo = set(futs)
            while todo:
                done, todo = wait(todo, return_when=FIRST_COMPLETED)
                for f in done:
                    j = futs[f]
                    try:
                        jid, res, secs = f.result()
                    except BrokenProcessPool:
                        lost.append(j)
                        continue
                    except Exception as e:  # raised inside the job: a bug, not retried
                        raise JobsFailed([(j, f"{type(e).__name__}: {e}")], self.name) from e
                    out[jid] = (res, secs)
                    finished(jid, res, secs)
                    bar.update(len(res))
        return sorted(lost, key=lambda j: j["id"])


class RayExecutor(Executor):
    """One Ray task per job; see the module docstring and docs/cluster.md.

    Parameters
    ----------
    workers : CPUs of a local Ray started here (ignored when attaching to a cluster).
    address : a cluster's address (``host:port``, ``auto``, ``ray://host:port``); default ``RAY_ADDRESS``.
    max_retries : re-runs of a task whose worker died.
    connect_timeout_s : how long to try to reach ``address`` before giving up (s).
    """

    name = "ray"

    def __init__(self, workers: int, address: str | None = None, max_retries: int = 3,
                 connect_timeout_s: float = 5.0, extra_modules: Sequence[str] = ()):
        super().__init__(workers, max_retries)
        self.address = address or os.environ.get("RAY_ADDRESS") or None
        self.connect_timeout_s = float(connect_timeout_s)
        self.extra_modules = list(extra_modules)
        self.startup_s = None
        self._ray = None

    # -- connection
    def _check_reachable(self):
        addr = self.address
        if addr in ("auto", "local"):
            return
        if "://" in addr:
            parsed = urlparse(addr)
            host, port = parsed.hostname, parsed.port
        else:
            host, _, port = addr.rpartition(":")
            port = int(port) if port.isdigit() else None
        if not host or port is None:
            raise EvalError(f"--ray-address {addr!r}: expected host:port (e.g. 192.0.2.5:6379), auto, or "
                            "ray://host:port")
        try:
            socket.create_connection((host, port), timeout=self.connect_timeout_s).close()
        except OSError as e:
            raise EvalError(f"Ray cluster at {addr!r} is unreachable ({type(e).__name__}: {e}; tried "
                            f"{self.connect_timeout_s:g} s): start it with `ray start --head` "
                            "(docs/cluster.md) or drop --ray-address / RAY_ADDRESS") from e

    @staticmethod
    def _check_token():
        """With token authentication on (Ray 2.61's default), a driver needs the cluster's token."""
        try:
            from ray._raylet import AuthenticationMode, get_authentication_mode
            on = get_authentication_mode() == AuthenticationMode.TOKEN
        except Exception:  # pragma: no cover - another Ray version
            on = os.environ.get("RAY_AUTH_MODE", "token") != "disabled"
        if not on:
            return
        if os.environ.get("RAY_AUTH_TOKEN"):
            return
        path = os.environ.get("RAY_AUTH_TOKEN_PATH")
        p = Path(path).expanduser() if path else Path.home() / ".ray" / "auth_token"
        if not (p.is_file() and p.read_text().strip()):
            raise EvalError(f"Ray token authentication is on but this machine has no token ({p} "
                            f"{'is empty' if p.is_file() else 'does not exist'}; RAY_AUTH_TOKEN is not set): "
                            "run `ray get-auth-token` on the head node and put its output in "
                            "~/.ray/auth_token here, or in RAY_AUTH_TOKEN (docs/cluster.md)")

    def _runtime_env(self, attach: bool) -> dict:
        env = {"env_vars": dict(THREAD_VARS)}
        if attach:  # ship the project (and plug-ins) to workers on other nodes
            mods = [str(ROOT / p) for p in PACKAGES] + self.extra_modules
            env["py_modules"] = mods
            env["excludes"] = ["__pycache__", "*.pyc"]
        return env

    def start(self):
        t0 = time.perf_counter()
        try:
            import ray
        except ImportError as e:  # pragma: no cover
            raise EvalError(f"--executor ray needs the ray package ({e})") from e
        self._ray = ray
        kw = dict(include_dashboard=False, log_to_driver=False, configure_logging=True, logging_level="WARNING")
        if self.address:
            self._check_reachable()
            self._check_token()
            try:
                ray.init(address=self.address, runtime_env=self._runtime_env(True), **kw)
            except Exception as e:
                raise EvalError(f"cannot attach to the Ray cluster at {self.address!r}: {type(e).__name__}: {e}"
                                " (docs/cluster.md)") from e
        else:
            try:
                ray.init(address="local", num_cpus=self.workers, runtime_env=self._runtime_env(False), **kw)
            except Exception as e:
                raise EvalError(f"cannot start a local Ray: {type(e).__name__}: {e}") from e
        self.startup_s = time.perf_counter() - t0
        return self

    def close(self):
        if self._ray is not None and self._ray.is_initialized():
            self._ray.shutdown()

    def describe(self):
        d = super().describe()
        d["address"] = self.address
        if self._ray is not None and self._ray.is_initialized():
            d["cluster_cpus"] = float(self._ray.cluster_resources().get("CPU", 0))
            d["nodes"] = sum(1 for n in self._ray.nodes() if n.get("Alive"))
        return d

    def map(self, jobs, progress=True, on_done=None):
        ray = self._ray
        from ray import exceptions as rex
        jobs = _with_test_hook(jobs)
        task = ray.remote(_worker_run).options(num_cpus=1, max_retries=self.max_retries, retry_exceptions=False)
        refs = {task.remote(j): j for j in _longest_first(jobs)}
        out, failed = {}, []
        bar = _bar(jobs, progress)
        todo = list(refs)
        try:
            while todo:
                done, todo = ray.wait(todo, num_returns=1, timeout=None)
                for ref in done:
                    j = refs[ref]
                    try:
                        jid, res, secs = ray.get(ref)
                    except (rex.WorkerCrashedError, rex.NodeDiedError, rex.LocalRayletDiedError) as e:
                        failed.append((j, f"its worker died on each of {self.max_retries + 1} attempt(s) "
                                          f"({type(e).__name__})"))
                        continue
                    except rex.RayTaskError as e:  # raised inside the job
                        failed.append((j, f"{type(e.cause).__name__ if e.cause else 'error'}: "
                                          f"{e.cause if e.cause else e}"))
                        continue
                    except rex.RayError as e:
                        failed.append((j, f"{type(e).__name__}: {e}"))
                        continue
                    out[jid] = (res, secs)
                    if on_done:
                        on_done(j, res, secs)
                    bar.update(len(res))
        finally:
            bar.close()
        if failed:
            failed.sort(key=lambda x: x[0]["id"])
            raise JobsFailed(failed, self.name)
        return [out[j["id"]] for j in jobs]


def plugin_modules(jobs: Sequence[dict]) -> list[str]:
    """Local files/packages of plug-in specs to ship to Ray workers on other nodes (py_modules)."""
    out = []
    for j in jobs:
        c = j["controller"]
        if j["kind"] != "baseline" or ":" not in c:
            continue
        target = c.rpartition(":")[0]
        if target.endswith(".py") or "/" in target:
            path = target
        else:
            mod = sys.modules.get(target.split(".")[0])
            f = getattr(mod, "__file__", None)
            if not f:
                continue
            path = str(Path(f).parent) if Path(f).name == "__init__.py" else f
            if "site-packages" in path or Path(path).resolve().parent == ROOT:
                continue
        if path not in out:
            out.append(path)
    return out


def make_executor(name: str, workers: int, address: str | None = None, max_retries: int = 3,
                  jobs: Sequence[dict] = ()) -> Executor:
    """The executor called ``name`` (one of :data:`EXECUTORS`)."""
    if name == "local":
        if address:
            raise EvalError("--ray-address needs --executor ray")
        return LocalExecutor(workers, max_retries)
    if name == "ray":
        return RayExecutor(workers, address, max_retries, extra_modules=plugin_modules(jobs))
    raise EvalError(f"unknown executor {name!r}; valid: {list(EXECUTORS)}")
