"""``python -m eval.tools.estimate --estimate SUITE``: the CPU seconds a suite's jobs need, measured on a sample.

A benchmark, not a timing test: it plans the suite as ``python -m eval`` does
(:func:`eval.run.prepare.prepare`) and runs a few episodes of every (scenario,
controller) with :func:`eval.run.rollout.run_job`.
"""
from __future__ import annotations

import argparse
import json

from ..run.prepare import EvalArgs, prepare
from ..run.rollout import run_job

__all__ = ["estimate", "main"]


def estimate(suite_name: str, sample: int = 8, controllers=None) -> dict:
    """CPU seconds a suite's jobs need, from a sample of its own episodes (a benchmark, not a timing test).

    Plans the suite as ``python -m eval`` does, runs, for every (scenario,
    controller member), ``sample`` episodes of the scenario's first condition as
    one job (agents in lockstep, as in the suite), and multiplies the CPU
    seconds per episode by the planned episode count.  Idle wall time on W
    workers is about the sum / W (the jobs are many and short).
    """
    args = EvalArgs(suite=suite_name, out="/nonexistent", quiet=True,
                    controllers=list(controllers) if controllers else None)
    notes: list[str] = []
    _, _, jobs, _ = prepare(args, notes)
    count: dict[tuple, int] = {}
    first: dict[tuple, dict] = {}
    for j in jobs:
        for ep in j["episodes"]:
            key = (ep["scenario"], j["kind"], j["controller"])
            count[key] = count.get(key, 0) + 1
            first.setdefault(key, dict(j, episodes=[dict(ep, showcase=False)]))
    rows, total = [], 0.0
    for key, n in count.items():
        j = first[key]
        ep = j["episodes"][0]
        eps = [dict(ep, seed=s) for s in range(ep["seed"], ep["seed"] + sample)]
        run_job(dict(j, episodes=eps[:1]))          # warm-up: loads the policy, imports
        _, _, cpu = run_job(dict(j, episodes=eps))
        per = cpu / sample
        rows.append({"scenario": key[0], "kind": key[1], "controller": key[2], "episodes": n,
                     "cpu_s_per_episode": round(per, 4), "cpu_s": round(per * n, 1)})
        total += per * n
    return {"suite": suite_name, "episodes": sum(count.values()), "cpu_s": round(total, 1),
            "idle_wall_s_2_workers": round(total / 2, 1), "rows": rows, "notes": notes}


def main(argv=None) -> int:
    """``python -m eval.tools.estimate --estimate SUITE``: the CPU seconds a suite needs (see :func:`estimate`)."""
    p = argparse.ArgumentParser(prog="python -m eval.tools.estimate", description=main.__doc__)
    p.add_argument("--estimate", required=True, metavar="SUITE")
    p.add_argument("--sample", type=int, default=8, help="episodes measured per scenario and controller")
    p.add_argument("--controllers", nargs="+", default=None)
    a = p.parse_args(argv)
    if a.sample < 1:
        p.error("--sample must be >= 1")
    out = estimate(a.estimate, a.sample, a.controllers)
    for r in out["rows"]:
        print(f"{r['scenario']:<24} {r['controller']:<22} {r['episodes']:>5} episodes x "
              f"{r['cpu_s_per_episode']:.3f} CPU s = {r['cpu_s']:.0f} s")
    print(json.dumps({k: v for k, v in out.items() if k != "rows"}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
