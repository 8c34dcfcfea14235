"""``python -m eval.tools.vector_check [--suite paper] [--controllers ...] [--episode-s S]``: the vector env against the single env.

Plans the suite on the analytic engine as ``python -m eval --engine analytic``
does (:func:`eval.run.prepare.prepare`), runs every job twice -- as planned (one
vector env per job, the controllers' batch form: :func:`envs.episode.rollout_vector`)
and on single analytic envs, one per episode (baselines in their scalar form,
``baselines.base.OneEnv``; agents through :func:`envs.episode.rollout_batch`) --
and compares every episode's metrics (:func:`envs.scoring.episode_metrics`): the
largest relative difference per controller and whether every verdict
(``balanced``/``success``-type flags, i.e. every boolean metric) is the same.
Prints a table and, with ``--json``, the numbers.  Exit status 1 when a relative
difference exceeds ``--tol`` (1e-6) or a verdict differs.
"""
from __future__ import annotations

import argparse
import json
import math
import sys

from ..run.prepare import EvalArgs, prepare
from ..run.rollout import run_job

__all__ = ["compare", "main", "TOL"]

TOL = 1e-6     # relative: |vector - single| <= TOL * max(|single|, 1e-12), the bound


def _rel(a: float, b: float) -> float:
    if isinstance(a, bool) or isinstance(b, bool):
        return 0.0 if a == b else math.inf
    if a == b or (math.isnan(a) and math.isnan(b)):
        return 0.0
    return abs(a - b) / max(abs(b), 1e-12)


def compare(suite: str = "paper", controllers=None, episodes: int | None = None,
            scenarios=None, episode_s: float | None = None) -> dict:
    """Per controller: episodes compared, the largest relative metric difference (and which metric),
    verdicts that differ.  ``scenarios``: only these scenario names; ``episodes``: per condition;
    ``episode_s``: every episode this long (s) instead of its scenario's length, its conditions kept."""
    if episode_s is not None and not (math.isfinite(float(episode_s)) and float(episode_s) > 0):
        raise ValueError(f"episode_s must be a finite number of seconds > 0, got {episode_s!r}")
    args = EvalArgs(suite=suite, out="/nonexistent", quiet=True, engine="analytic", episodes=episodes,
                    controllers=list(controllers) if controllers else None)
    _, _, jobs, _ = prepare(args, [])
    rows: dict[str, dict] = {}
    for j in jobs:
        if scenarios:
            j = dict(j, episodes=[ep for ep in j["episodes"] if ep["scenario"] in scenarios])
            if not j["episodes"]:
                continue
        j = dict(j, episodes=[dict(ep, showcase=False, kwargs=dict(ep["kwargs"], **(
            {} if episode_s is None else {"episode_s": float(episode_s)}))) for ep in j["episodes"]])
        _, vec, _ = run_job(j)
        _, one, _ = run_job(dict(j, vector=False))
        for a, b in zip(vec, one):
            row = rows.setdefault(a["member"], {"controller": a["member"], "episodes": 0, "max_rel": 0.0,
                                                "worst": None, "verdicts_differ": 0})
            row["episodes"] += 1
            flips = False
            for k, x in a["metrics"].items():
                y = b["metrics"][k]
                r = _rel(x, y)
                if isinstance(x, bool) or isinstance(y, bool):
                    flips = flips or x != y
                elif r > row["max_rel"]:
                    row["max_rel"], row["worst"] = r, f"{a['scenario']}#{a['condition_index']} seed {a['seed']}: {k}"
            row["verdicts_differ"] += int(flips)
    out = sorted(rows.values(), key=lambda r: r["controller"])
    ok = all(r["max_rel"] <= TOL and not r["verdicts_differ"] for r in out)
    return {"suite": suite, "tol": TOL, "ok": ok, "rows": out}


def main(argv=None) -> int:
    """``python -m eval.tools.vector_check``: see the module docstring."""
    p = argparse.ArgumentParser(prog="python -m eval.tools.vector_check", description=__doc__.splitlines()[0])
    p.add_argument("--suite", default="paper")
    p.add_argument("--controllers", nargs="+", default=None)
    p.add_argument("--episodes", type=int, default=None, help="episodes per condition (default: the suite's)")
    p.add_argument("--episode-s", type=float, default=None,
                   help="every episode this long, in seconds (default: each scenario's own length)")
    p.add_argument("--json", action="store_true", help="print the numbers as JSON")
    a = p.parse_args(argv)
    try:
        res = compare(a.suite, a.controllers, a.episodes, episode_s=a.episode_s)
    except ValueError as e:
        p.error(str(e))
    if a.json:
        print(json.dumps(res, indent=1))
    else:
        print(f"suite {res['suite']}: vector env vs single env on the analytic engine, tolerance {res['tol']:g}")
        for r in res["rows"]:
            print(f"  {r['controller']:<24} {r['episodes']:>4} episodes  max rel {r['max_rel']:.2e}  "
                  f"verdicts differ {r['verdicts_differ']}" + (f"  (worst: {r['worst']})" if r["worst"] else ""))
        print("ok" if res["ok"] else "DIFFERENT")
    return 0 if res["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
