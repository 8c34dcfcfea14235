"""Speed benchmark: one BLAS thread per process (what ``python -m eval`` sets, :mod:`eval.run.threads`) against
numpy's default of a thread per core.

``python -m eval.tools.bench_threads [--controller NAME] [--rows N] [--episode-s S] [--repeats R]``

One batch of the robustness suite's pendulum mass and length conditions (``--rows`` episodes in one vector
env, as an evaluation job runs them; the tuning seeds 3000+), run by ``--controller`` (default
``dip-hybrid-adaptive``, the suite's one controller with large matrix products) in a fresh process per
setting, alternately, ``--repeats`` times each (the best kept).  The thread variables must be set before
numpy is imported, hence the processes.  Prints CPU and wall seconds of each setting, the ratios
default / one thread, and whether the two settings' torques are equal bit for bit (they must be: the
numbers may not depend on the thread count); a final JSON line.  The machine may be shared: only the
ratios measured side by side mean anything.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

__all__ = ["main", "run_once"]

_CHILD = r"""
import hashlib, json, sys, time
import numpy as np
import baselines
from envs.episode import make_env, make_vector_env, rollout_vector
from eval.run.rollout import PENDULUM_ID
from eval.run.suites import scenario_conditions
name, rows, episode_s = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
conds = scenario_conditions("robustness", PENDULUM_ID, ["masses", "lengths"])
kw = [dict(conds[i % len(conds)]["kwargs"], episode_s=episode_s) for i in range(rows)]
env = make_env(PENDULUM_ID, kw[0])
ctrl = baselines.make(name, env)
env.close()
vec = make_vector_env(PENDULUM_ID, kw)
cpu, wall = time.process_time(), time.perf_counter()
traces = rollout_vector(vec, ctrl, list(range(3000, 3000 + rows)))
cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
digest = hashlib.sha256(b"".join(np.ascontiguousarray(t["torque"]).tobytes() for t in traces)).hexdigest()
print(json.dumps({"cpu_s": cpu, "wall_s": wall, "torques_sha256": digest}))
"""

_VARS = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")


def run_once(one_thread: bool, controller: str, rows: int, episode_s: float) -> dict:
    """One fresh process: CPU and wall seconds of the batch and the sha256 of its torques."""
    env = {k: v for k, v in os.environ.items() if k not in _VARS}
    if one_thread:
        env.update({k: "1" for k in _VARS})
    out = subprocess.run([sys.executable, "-c", _CHILD, controller, str(rows), str(episode_s)], env=env,
                         capture_output=True, text=True, check=False)
    if out.returncode != 0:
        raise RuntimeError(f"the benchmark's process failed:\n{out.stderr[-2000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m eval.tools.bench_threads", description=__doc__.split("\n")[0])
    p.add_argument("--controller", default="dip-hybrid-adaptive")
    p.add_argument("--rows", type=int, default=130, help="episodes in the batch (default 130)")
    p.add_argument("--episode-s", type=float, default=5.0, help="seconds per episode (default 5)")
    p.add_argument("--repeats", type=int, default=2)
    a = p.parse_args(argv)
    if a.rows < 1 or a.repeats < 1 or not a.episode_s > 0:
        p.error("--rows and --repeats must be >= 1 and --episode-s > 0")
    import baselines
    if a.controller not in baselines.names():
        p.error(f"--controller: unknown baseline {a.controller!r}; valid: {baselines.names()}")
    best = {}
    for _ in range(a.repeats):
        for key, one in (("one_thread", True), ("default_threads", False)):
            r = run_once(one, a.controller, a.rows, a.episode_s)
            if key not in best or r["cpu_s"] < best[key]["cpu_s"]:
                best[key] = r
    o, d = best["one_thread"], best["default_threads"]
    for key, r in best.items():
        print(f"{key:16s} {r['cpu_s']:8.1f} CPU s {r['wall_s']:8.1f} s wall")
    same = o["torques_sha256"] == d["torques_sha256"]
    print(f"default / one thread: CPU {d['cpu_s'] / o['cpu_s']:.2f}, wall {d['wall_s'] / o['wall_s']:.2f}; "
          f"torques equal bit for bit: {same}")
    print(json.dumps({"controller": a.controller, "rows": a.rows, "episode_s": a.episode_s, **best,
                      "cpu_ratio": d["cpu_s"] / o["cpu_s"], "wall_ratio": d["wall_s"] / o["wall_s"],
                      "torques_equal": same, "cpus": os.cpu_count()}))
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
