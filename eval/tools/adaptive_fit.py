"""``python -m eval.tools.adaptive_fit``: what identifying the pendulum's plant buys, condition by condition.

For the robustness suite's pendulum conditions of ``--criteria`` (default masses and lengths; any of the
suite's pendulum criteria; the nominal condition first; the suite's env kwargs and random starts) it
prints the balanced episodes of

* ``dip-hybrid-predicted``: the nominal design (the best classical controller of the suite);
* ``dip-hybrid-adaptive``: the same design on the candidate model it identifies online
  (:mod:`baselines.adaptive`), with ``--kwargs`` (JSON: scales, step, forget_s, ...), and the candidate
  most episodes end on;
* ``oracle``: dip-hybrid-predicted built on the plant the condition simulates: what a perfect
  identification would give (not a deployable controller).

Where the oracle fails too, the design itself (poles, compensator, switch) does not hold that plant, and no
identification can help; where the oracle balances and the adaptive controller does not, the candidates or
the fit are short.  The seeds are the adaptive controller's tuning seeds (``--first-seed``, default 3000),
apart from eval/seeds.json: its defaults were chosen with this command, never on the suite's seeds.
``--control-hz HZ`` runs every episode at that control rate instead of the env's 200 Hz (the residuals train at
50 Hz).  ``--json PATH`` writes the table (atomically); bad arguments exit with status 2.
"""
from __future__ import annotations

import argparse
import collections
import json
import sys
import time

import baselines
from baselines.adaptive import AdaptiveError
from baselines.pendulum import SwitchingController
from envs.episode import make_env, make_vector_env, rollout_vector
from envs.files import write_json_atomic
from envs.scoring import pendulum_metrics

from ..run.rollout import PENDULUM_ID
from ..run.suites import scenario_conditions, scenario_criteria

__all__ = ["AdaptiveFitError", "criteria", "conditions", "fit_table", "main"]


class AdaptiveFitError(ValueError):
    """A bad argument of the tool (named in the message)."""


def criteria() -> list[str]:
    """The robustness suite's pendulum criteria."""
    return scenario_criteria("robustness", PENDULUM_ID)


def conditions(names) -> list[dict]:
    """The suite's pendulum conditions of the criteria ``names`` (the nominal one first), each ``{"name",
    "criterion", "kwargs"}`` (:func:`eval.run.suites.scenario_conditions`)."""
    try:
        return scenario_conditions("robustness", PENDULUM_ID, list(names))
    except ValueError as exc:
        raise AdaptiveFitError(str(exc)) from None


def _balanced(kwargs: dict, controller, seeds, attrs=()) -> tuple[int, list[dict]]:
    vec = make_vector_env(PENDULUM_ID, [kwargs] * len(seeds))    # one batch, as eval runs the suite
    try:
        traces = rollout_vector(vec, controller, seeds, attrs=attrs)
    finally:
        vec.close()
    return sum(bool(pendulum_metrics(t)["success"]) for t in traces), traces


def fit_table(criteria=("masses", "lengths"), episodes: int = 20, first_seed: int = 3000,
              adaptive_kwargs: dict | None = None, progress=None, env_kwargs: dict | None = None) -> list[dict]:
    """One row per condition: balanced episodes of the three controllers, the adaptive one's usual final
    candidate and the CPU seconds of each controller's batch; ``env_kwargs`` (e.g. ``control_hz``) on top of every
    condition's."""
    seeds = list(range(first_seed, first_seed + episodes))
    rows = []
    for c in conditions(criteria):
        c = dict(c, kwargs={**c["kwargs"], **(env_kwargs or {})})
        env = make_env(PENDULUM_ID, c["kwargs"])
        try:
            u = env.unwrapped
            row = {"condition": c["name"], "criterion": c["criterion"], "episodes": episodes, "cpu_s": {}}
            ctrls = {"dip-hybrid-predicted": baselines.make("dip-hybrid-predicted", env),
                     "dip-hybrid-adaptive": baselines.make("dip-hybrid-adaptive", env, **(adaptive_kwargs or {})),
                     "oracle": SwitchingController(u.plant_params, u.torque_limit[0], entry="predicted")}
        finally:
            env.close()
        for name, ctrl in ctrls.items():
            t = time.process_time()
            attrs = ("model",) if name == "dip-hybrid-adaptive" else ()
            row[name], traces = _balanced(c["kwargs"], ctrl, seeds, attrs)
            row["cpu_s"][name] = round(time.process_time() - t, 1)
            if attrs:
                final = collections.Counter(int(t["model"][-1]) for t in traces).most_common(1)[0][0]
                row["final_candidate"] = ctrl.candidates[final]
        rows.append(row)
        if progress:
            progress(row)
    return rows


def _line(r: dict) -> str:
    n = r["episodes"]
    cand = ", ".join(f"{k} {v:g}" for k, v in r["final_candidate"].items() if v != 1.0) or "nominal"
    return (f"| {r['condition']} | {r['dip-hybrid-predicted']}/{n} | {r['dip-hybrid-adaptive']}/{n} | {cand} | "
            f"{r['oracle']}/{n} |")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m eval.tools.adaptive_fit", description=__doc__.split("\n")[0])
    p.add_argument("--criteria", nargs="+", default=["masses", "lengths"],
                   help="criteria of the robustness suite's pendulum (default masses lengths)")
    p.add_argument("--episodes", type=int, default=20, help="episodes per condition and controller (1-1000)")
    p.add_argument("--first-seed", type=int, default=3000, help="seeds FIRST.. (default 3000, the tuning seeds)")
    p.add_argument("--kwargs", default="{}", help="JSON keyword arguments of dip-hybrid-adaptive")
    p.add_argument("--control-hz", type=float, default=None, help="control rate of every episode, Hz (default the env's)")
    p.add_argument("--json", default=None, help="also write the rows here")
    a = p.parse_args(argv)
    if a.control_hz is not None and not 0 < a.control_hz <= 1000:
        p.error(f"--control-hz must be in (0, 1000] Hz, got {a.control_hz}")
    if not 1 <= a.episodes <= 1000:
        p.error(f"--episodes must be in [1, 1000], got {a.episodes}")
    if 1000 <= a.first_seed + a.episodes and a.first_seed < 1100:
        p.error("--first-seed: seeds 1000-1099 are the evaluation seeds (eval/seeds.json); tune elsewhere")
    try:
        kw = json.loads(a.kwargs)
        if not isinstance(kw, dict):
            raise ValueError("not an object")
    except ValueError as exc:
        p.error(f"--kwargs must be a JSON object, got {a.kwargs!r} ({exc})")
    t0, c0 = time.time(), time.process_time()
    print(f"| condition | dip-hybrid-predicted | dip-hybrid-adaptive | its usual final candidate | oracle "
          f"(design on the plant) |\n|---|---|---|---|---|", flush=True)
    try:
        rows = fit_table(a.criteria, a.episodes, a.first_seed, kw, progress=lambda r: print(_line(r), flush=True),
                         env_kwargs=None if a.control_hz is None else {"control_hz": a.control_hz})
    except (AdaptiveFitError, AdaptiveError, TypeError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    tot = {k: sum(r[k] for r in rows) for k in ("dip-hybrid-predicted", "dip-hybrid-adaptive", "oracle")}
    n = sum(r["episodes"] for r in rows)
    print(f"| all | {tot['dip-hybrid-predicted']}/{n} | {tot['dip-hybrid-adaptive']}/{n} | | {tot['oracle']}/{n} |")
    print(f"\n{time.time() - t0:.0f} s wall, {time.process_time() - c0:.0f} CPU s")
    if a.json:
        write_json_atomic(a.json, {"args": vars(a), "rows": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
