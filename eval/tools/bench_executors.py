"""``python -m eval.tools.bench_executors``: the robustness suite's wall time on each executor, side by side.

Usage::

    python -m eval.tools.bench_executors [--episodes N] [--controllers NAME ...] [--workers 1 2]

Plans the robustness suite once (as ``python -m eval --suite robustness`` would:
same jobs), then runs it, in this one process and one after the other, on
``local`` and ``ray`` at each worker count, and prints each configuration's
wall time (executor start included), its ratio to ``local`` at 1 worker, and the
Ray start-up cost (``ray.init`` of a local Ray to the first task done).  Every
configuration must give the same per-episode metrics (checked).  Default
controllers: ``baselines``; ``--episodes`` shortens the suite (episodes per
condition).  On a shared machine the figures say more about the load than
about the executors: report the load average printed with them.
"""
from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time

from ..run.controllers import EvalError
from ..run.executors import RayExecutor, make_executor
from ..run.prepare import EvalArgs, prepare

__all__ = ["BenchArgs", "main"]


@dataclasses.dataclass
class BenchArgs:
    """The arguments of ``python -m eval.tools.bench_executors``."""

    episodes: int | None = None
    controllers: list[str] = dataclasses.field(default_factory=lambda: ["baselines"])
    workers: list[int] = dataclasses.field(default_factory=lambda: [1, 2])
    quiet: bool = False


def _numbers(done):
    return [[(r["scenario"], r["condition_index"], r["member"], r["seed"], r["metrics"]) for r in res]
            for res, _ in done]


def ray_startup_s(workers: int) -> tuple[float, float]:
    """(``ray.init`` of a local Ray, init to the first trivial task done), seconds."""
    import ray
    ex = RayExecutor(workers)
    t0 = time.perf_counter()
    ex.start()
    t_init = time.perf_counter() - t0
    ray.get(ray.remote(num_cpus=1)(_noop).remote())
    t_first = time.perf_counter() - t0
    ex.close()
    return t_init, t_first


def _noop():
    return 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m eval.tools.bench_executors", description=__doc__.split("\n\n")[0])
    p.add_argument("--episodes", type=int, default=None, help="episodes per condition (default: the suite's)")
    p.add_argument("--controllers", nargs="+", default=["baselines"], help="as for python -m eval (default: baselines)")
    p.add_argument("--workers", nargs="+", type=int, default=[1, 2], help="worker counts (default: 1 2)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    a = BenchArgs(**vars(p.parse_args(argv)))
    notes: list[str] = []
    try:
        suite, units, jobs, slots = prepare(EvalArgs(suite="robustness", out="-", controllers=a.controllers,
                                                     episodes=a.episodes, quiet=True), notes)
    except EvalError as e:
        print(f"python -m eval.tools.bench_executors: error: {e}", file=sys.stderr)
        return 2
    n_ep = sum(len(j["episodes"]) for j in jobs)
    load0 = os.getloadavg()
    print(f"robustness suite: {n_ep} episodes in {len(jobs)} jobs; controllers "
          f"{ {e: [u['key'] for u in us] for e, us in units.items()} }; {os.cpu_count()} CPUs, "
          f"load average {load0[0]:.1f}")
    t_init, t_first = ray_startup_s(max(a.workers))
    rows, ref = [], None
    for name in ("local", "ray"):
        for w in a.workers:
            ex = make_executor(name, w)
            t0 = time.perf_counter()
            ex.start()
            done = ex.map(jobs, progress=not a.quiet)  # the bar of python -m eval (a terminal only)
            ex.close()
            wall = time.perf_counter() - t0
            nums = _numbers(done)
            if ref is None:
                ref = nums
            elif nums != ref:
                print(f"error: {name} at {w} worker(s) gave other numbers than local at {a.workers[0]}",
                      file=sys.stderr)
                return 1
            rows.append((name, w, wall, sum(s for _, s in done)))
            print(f"  {name:<5} {w} worker(s): {wall:7.1f} s", flush=True)
    base = rows[0][2]
    print()
    print("| executor | workers | wall s | CPU s in jobs | wall / local@%d |" % rows[0][1])
    print("|---|---|---|---|---|")
    for name, w, wall, cpu in rows:
        print(f"| {name} | {w} | {wall:.1f} | {cpu:.1f} | {wall / base:.2f} |")
    print()
    print(f"Ray start-up (local Ray, {max(a.workers)} CPUs): ray.init {t_init:.1f} s, init to first task done "
          f"{t_first:.1f} s")
    print(f"same numbers on every executor: yes; load average before/after: {load0[0]:.1f} / "
          f"{os.getloadavg()[0]:.1f} (shared machine: other jobs ran meanwhile)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
