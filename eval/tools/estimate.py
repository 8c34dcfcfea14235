"""``python -m eval.tools.estimate --estimate SUITE``: the CPU seconds a suite's jobs need, measured on a sample.

A benchmark, not a timing test: it plans the suite as ``python -m eval`` does
(:func:`eval.run.prepare.prepare`, so on the same engine, ``--engine``) and, for every
(scenario, controller member), runs two jobs of its own episodes with
:func:`eval.run.rollout.run_job`: ``sample`` and ``2 × sample`` episodes.  A job on the
analytic engine is one vector env, so its cost is a fixed part per control step (the
controller's ``predict`` call, the step's Python) plus a part per episode (the physics,
the recording, the metrics): the two runs give both, ``cost(n) = a + b·n`` (CPU s,
a >= 0), and every planned job of that (scenario, controller) costs ``a + b·n`` with its
own ``n``.  On PyBullet and MuJoCo a job's cost is about ``b·n``.  Not counted: each worker
process's start-up (imports, the compiled kernels, a policy's load: a few seconds per
worker), the preparation and the report.
"""
from __future__ import annotations

import argparse
import json

from ..run.prepare import EvalArgs, prepare
from ..run.rollout import run_job

__all__ = ["estimate", "main"]


def estimate(suite_name: str, sample: int = 8, controllers=None, engine: str | None = None) -> dict:
    """CPU seconds a suite's jobs need, from two sample jobs per (scenario, controller member) (see the
    module docstring); a benchmark, not a timing test.  Idle wall time on W workers is about the sum / W."""
    args = EvalArgs(suite=suite_name, out="/nonexistent", quiet=True, engine=engine,
                    controllers=list(controllers) if controllers else None)
    notes: list[str] = []
    _, _, jobs, _ = prepare(args, notes)
    sizes: dict[tuple, list[int]] = {}
    first: dict[tuple, dict] = {}
    for j in jobs:
        ep = j["episodes"][0]
        key = (ep["scenario"], j["kind"], ep["member"])
        sizes.setdefault(key, []).append(len(j["episodes"]))
        first.setdefault(key, j)
    rows, total = [], 0.0
    for key, ns in sizes.items():
        j = first[key]
        eps = [dict(ep, showcase=False) for ep in j["episodes"]]
        while len(eps) < 2 * sample:   # more episodes of the same conditions, on further seeds
            eps += [dict(ep, seed=ep["seed"] + 1000 * (len(eps) // len(j["episodes"]) + 1))
                    for ep in j["episodes"]]
        run_job(dict(j, episodes=eps[:1]))          # warm-up: loads the policy, imports, compiles
        cpu = [run_job(dict(j, episodes=eps[:n]))[2] for n in (sample, 2 * sample)]
        b = max(cpu[1] - cpu[0], 0.0) / sample
        a = max(cpu[0] - b * sample, 0.0)
        cost = sum(a + b * n for n in ns)
        rows.append({"scenario": key[0], "kind": key[1], "controller": key[2], "episodes": sum(ns), "jobs": len(ns),
                     "cpu_s_per_job": round(a, 4), "cpu_s_per_episode": round(b, 4), "cpu_s": round(cost, 1)})
        total += cost
    return {"suite": suite_name, "engine": sorted({ep["kwargs"].get("engine") for j in jobs for ep in j["episodes"]}),
            "episodes": sum(sum(ns) for ns in sizes.values()), "jobs": len(jobs), "cpu_s": round(total, 1),
            "idle_wall_s_2_workers": round(total / 2, 1), "rows": rows, "notes": notes}


def main(argv=None) -> int:
    """``python -m eval.tools.estimate --estimate SUITE``: the CPU seconds a suite needs (see :func:`estimate`)."""
    p = argparse.ArgumentParser(prog="python -m eval.tools.estimate", description=main.__doc__)
    p.add_argument("--estimate", required=True, metavar="SUITE")
    p.add_argument("--sample", type=int, default=8, help="episodes of the smaller sample job (the other: twice)")
    p.add_argument("--controllers", nargs="+", default=None)
    p.add_argument("--engine", default=None, help="as python -m eval --engine (default: its default)")
    a = p.parse_args(argv)
    if a.sample < 1:
        p.error("--sample must be >= 1")
    out = estimate(a.estimate, a.sample, a.controllers, a.engine)
    for r in out["rows"]:
        print(f"{r['scenario']:<24} {r['controller']:<22} {r['episodes']:>5} episodes in {r['jobs']:>3} job(s): "
              f"{r['cpu_s_per_job']:.3f} CPU s per job + {r['cpu_s_per_episode']:.4f} per episode = {r['cpu_s']:.1f} s")
    print(json.dumps({k: v for k, v in out.items() if k != "rows"}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
