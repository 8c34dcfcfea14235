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
the fit are short.

For ``dip-hybrid-adaptive`` it also prints how its identification does (:func:`identification`): the
condition's true candidate (the nearest grid point to the plant the condition simulates, :func:`true_candidates`;
defined for every condition: scales the candidates do not span, link 3's or the noise's, leave the nominal
candidate, × 1.25 is nearest the grid's edge 1.1, and × 0.75 lies halfway between 0.7 and 0.8, both of which
count), the fraction of the fitted control steps (link 1 off the stop: the samples the fit takes) on which the
chosen candidate is a true one, and the median over the episodes of the time the choice first reaches one (inf
when most episodes never do).  ``--factors`` runs the plant errors at other factors (e.g. 0.8 1.1: on the grid,
so that the true candidate is the plant).  ``--controllers`` runs some of the three (e.g. dip-hybrid-adaptive
alone, for its identification).  The seeds are the adaptive controller's tuning seeds (``--first-seed``, default 3000),
apart from eval/seeds.json: its defaults were chosen with this command, never on the suite's seeds.
``--control-hz HZ`` runs every episode at that control rate instead of the env's 200 Hz (the residuals train at
50 Hz).  ``--json PATH`` writes the table (atomically); bad arguments exit with status 2.
"""
from __future__ import annotations

import argparse
import collections
import json
import math
import re
import sys
import time

import numpy as np

import baselines
from baselines.adaptive import AdaptiveError
from baselines.pendulum import SwitchingController
from envs.episode import make_env, make_vector_env, rollout_vector
from envs.files import write_json_atomic
from envs.scoring import pendulum_metrics

from ..run.rollout import PENDULUM_ID
from ..run.suites import pendulum_plant_error, scenario_conditions, scenario_criteria

__all__ = ["AdaptiveFitError", "CONTROLLERS", "criteria", "conditions", "true_candidates", "identification",
           "fit_table", "main"]

#: the controllers of the table, in its columns' order
CONTROLLERS = ("dip-hybrid-predicted", "dip-hybrid-adaptive", "oracle")
#: the suite's plant_error key of each candidate scale's quantity (link i: m<i>, l<i>)
_PLANT_ERROR_KEY = {"mass": "m", "length": "l"}


class AdaptiveFitError(ValueError):
    """A bad argument of the tool (named in the message)."""


def criteria() -> list[str]:
    """The robustness suite's pendulum criteria."""
    return scenario_criteria("robustness", PENDULUM_ID)


def conditions(names, factors=None) -> list[dict]:
    """The suite's pendulum conditions of the criteria ``names`` (the nominal one first), each ``{"name",
    "criterion", "kwargs"}`` (:func:`eval.run.suites.scenario_conditions`).

    ``factors`` (e.g. ``(0.8, 1.1)``, on the candidates' grid where the suite's × 0.75 and × 1.25 are not): each
    link's plant-error conditions (masses, lengths, inertias) at these factors instead of the suite's, scaled as
    the suite scales them (:func:`eval.run.suites.pendulum_plant_error`), the suite's base kwargs kept.
    """
    try:
        conds = scenario_conditions("robustness", PENDULUM_ID, list(names))
    except ValueError as exc:
        raise AdaptiveFitError(str(exc)) from None
    if factors is None:
        return conds
    out, seen = [], set()
    for c in conds:
        m = re.fullmatch(r"(mass|length|inertia)(\d)-x.*", c["name"])
        if m is None:
            out.append(c)
        elif m.group(1, 2) not in seen:
            seen.add(m.group(1, 2))
            out += [{"name": f"{m[1]}{m[2]}-x{f:g}", "criterion": c["criterion"],
                     "kwargs": dict(c["kwargs"], plant_error=pendulum_plant_error(c["criterion"], int(m[2]), f))}
                    for f in factors]
    return out


def true_candidates(candidates, kwargs: dict) -> list[int]:
    """The indices of the candidates nearest the plant the env kwargs ``kwargs`` simulate.

    Parameters
    ----------
    candidates : list of dict
        The adaptive controller's candidates' plant scales (``mass<i>``, ``length<i>``).
    kwargs : dict
        A condition's env kwargs; its ``plant_error`` ``m<i>``, ``l<i>`` are the true scales of ``mass<i>``,
        ``length<i>`` (the suite scales a link's mass or length as the candidates are scaled), 1 where it names none.

    Returns
    -------
    list of int
        Every candidate at the least Euclidean distance over the candidates' scales (to 1e-9: ties all count).
        Scales off the candidates' axes (link 3, inertias, noise) do not enter, so there the nominal candidate.
    """
    keys = list(candidates[0])
    parts = [re.fullmatch(r"(mass|length)(\d)", k) for k in keys]
    if not all(parts):
        raise AdaptiveFitError(f"the identification's truth is defined for mass and length scales, not "
                               f"{[k for k, m in zip(keys, parts) if not m]}")
    pe = kwargs.get("plant_error") or {}
    truth = np.array([float(pe.get(_PLANT_ERROR_KEY[m[1]] + m[2], 1.0)) for m in parts])
    d = np.linalg.norm(np.array([[c[k] for k in keys] for c in candidates]) - truth, axis=1)
    return [int(i) for i in np.flatnonzero(d <= d.min() + 1e-9)]


def identification(traces, truth) -> dict:
    """How the identification did on episodes whose true candidates are ``truth`` (:func:`true_candidates`).

    Parameters
    ----------
    traces : list of dict
        Episodes of :class:`baselines.adaptive.AdaptiveController` recorded with the attributes ``model`` (the
        chosen candidate after each step) and ``fitted`` (the samples fitted so far).
    truth : sequence of int
        The true candidates' indices.

    Returns
    -------
    dict
        ``on_truth``: the fraction of the fitted steps (those that added a sample) on which the chosen candidate
        is a true one, over every episode's (nan when none was fitted); ``reach_s``: the median over the episodes
        of the time (s, the observation's) of the first step on a true candidate, inf for an episode that never
        reaches one; ``reached``: the episodes that do.
    """
    on = fitted = 0
    times = []
    for t in traces:
        hit = np.isin(np.asarray(t["model"], dtype=np.int64).ravel(), list(truth))
        fit = np.diff(np.asarray(t["fitted"], dtype=np.int64).ravel(), prepend=0) > 0
        on, fitted = on + int((hit & fit).sum()), fitted + int(fit.sum())
        first = np.flatnonzero(hit)
        times.append(float(t["time"][first[0]]) if first.size else math.inf)
    return {"on_truth": on / fitted if fitted else math.nan, "reach_s": float(np.median(times)),
            "reached": sum(math.isfinite(x) for x in times)}


def _balanced(kwargs: dict, controller, seeds, attrs=()) -> tuple[int, list[dict]]:
    vec = make_vector_env(PENDULUM_ID, [kwargs] * len(seeds))    # one batch, as eval runs the suite
    try:
        traces = rollout_vector(vec, controller, seeds, attrs=attrs)
    finally:
        vec.close()
    return sum(bool(pendulum_metrics(t)["success"]) for t in traces), traces


def fit_table(criteria=("masses", "lengths"), episodes: int = 20, first_seed: int = 3000,
              adaptive_kwargs: dict | None = None, progress=None, env_kwargs: dict | None = None,
              controllers=CONTROLLERS, factors=None) -> list[dict]:
    """One row per condition: balanced episodes of the ``controllers`` (some of :data:`CONTROLLERS`), the CPU
    seconds of each one's batch and, for the adaptive one, its usual final candidate, the condition's true
    candidates (``true_candidates``, their scales) and :func:`identification`'s figures; ``env_kwargs`` (e.g.
    ``control_hz``) on top of every condition's; ``factors`` as :func:`conditions`'."""
    unknown = [c for c in controllers if c not in CONTROLLERS]
    if unknown or not controllers:
        raise AdaptiveFitError(f"controllers: some of {list(CONTROLLERS)}, got {list(controllers)}")
    seeds = list(range(first_seed, first_seed + episodes))
    rows = []
    for c in conditions(criteria, factors):
        c = dict(c, kwargs={**c["kwargs"], **(env_kwargs or {})})
        env = make_env(PENDULUM_ID, c["kwargs"])
        try:
            u = env.unwrapped
            row = {"condition": c["name"], "criterion": c["criterion"], "episodes": episodes, "cpu_s": {}}
            make = {"dip-hybrid-predicted": lambda: baselines.make("dip-hybrid-predicted", env),
                    "dip-hybrid-adaptive": lambda: baselines.make("dip-hybrid-adaptive", env,
                                                                  **(adaptive_kwargs or {})),
                    "oracle": lambda: SwitchingController(u.plant_params, u.torque_limit[0], entry="predicted")}
            ctrls = {name: make[name]() for name in CONTROLLERS if name in controllers}
        finally:
            env.close()
        ada = ctrls.get("dip-hybrid-adaptive")
        truth = None if ada is None else true_candidates(ada.candidates, c["kwargs"])   # refused before any episode
        for name, ctrl in ctrls.items():
            t = time.process_time()
            attrs = ("model", "fitted") if name == "dip-hybrid-adaptive" else ()
            row[name], traces = _balanced(c["kwargs"], ctrl, seeds, attrs)
            row["cpu_s"][name] = round(time.process_time() - t, 1)
            if attrs:
                final = collections.Counter(int(t["model"][-1]) for t in traces).most_common(1)[0][0]
                row["final_candidate"] = ctrl.candidates[final]
                row["true_candidates"] = [ctrl.candidates[i] for i in truth]
                row.update(identification(traces, truth))
        rows.append(row)
        if progress:
            progress(row)
    return rows


def _scales(c: dict) -> str:
    return ", ".join(f"{k} {v:g}" for k, v in c.items() if v != 1.0) or "nominal"


def _header(controllers) -> str:
    cols = ["condition"] + [{"oracle": "oracle (design on the plant)"}.get(n, n)
                            for n in CONTROLLERS if n in controllers]
    if "dip-hybrid-adaptive" in controllers:
        cols[cols.index("dip-hybrid-adaptive") + 1:cols.index("dip-hybrid-adaptive") + 1] = [
            "its usual final candidate", "true candidate", "on it (fitted steps)", "median time to reach it"]
    return f"| {' | '.join(cols)} |\n|{'---|' * len(cols)}"


def _line(r: dict) -> str:
    n = r["episodes"]
    cells = [r["condition"]]
    for name in CONTROLLERS:
        if name in r:
            cells.append(f"{r[name]}/{n}")
        if name == "dip-hybrid-adaptive" and name in r:
            cells += [_scales(r["final_candidate"]), " or ".join(_scales(c) for c in r["true_candidates"]),
                      f"{r['on_truth']:.3f}", f"{r['reach_s']:.2f} s ({r['reached']}/{n} reach it)"]
    return f"| {' | '.join(cells)} |"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m eval.tools.adaptive_fit", description=__doc__.split("\n")[0])
    p.add_argument("--criteria", nargs="+", default=["masses", "lengths"],
                   help="criteria of the robustness suite's pendulum (default masses lengths)")
    p.add_argument("--episodes", type=int, default=20, help="episodes per condition and controller (1-1000)")
    p.add_argument("--first-seed", type=int, default=3000, help="seeds FIRST.. (default 3000, the tuning seeds)")
    p.add_argument("--kwargs", default="{}", help="JSON keyword arguments of dip-hybrid-adaptive")
    p.add_argument("--control-hz", type=float, default=None, help="control rate of every episode, Hz (default the env's)")
    p.add_argument("--controllers", nargs="+", default=list(CONTROLLERS), choices=CONTROLLERS,
                   help="the controllers to run (default all three)")
    p.add_argument("--factors", type=float, nargs="+", default=None,
                   help="the plant errors at these factors instead of the suite's (e.g. 0.8 1.1, on the grid)")
    p.add_argument("--json", default=None, help="also write the rows here")
    a = p.parse_args(argv)
    if a.control_hz is not None and not 0 < a.control_hz <= 1000:
        p.error(f"--control-hz must be in (0, 1000] Hz, got {a.control_hz}")
    if a.factors is not None and not all(0 < f < 100 for f in a.factors):
        p.error(f"--factors must be in (0, 100), got {a.factors}")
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
    print(_header(a.controllers), flush=True)
    try:
        rows = fit_table(a.criteria, a.episodes, a.first_seed, kw, progress=lambda r: print(_line(r), flush=True),
                         env_kwargs=None if a.control_hz is None else {"control_hz": a.control_hz},
                         controllers=a.controllers, factors=a.factors)
    except (AdaptiveFitError, AdaptiveError, TypeError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    n = sum(r["episodes"] for r in rows)
    cells = ["all"]
    for name in CONTROLLERS:
        if name in a.controllers:
            cells.append(f"{sum(r[name] for r in rows)}/{n}")
        if name == "dip-hybrid-adaptive" and name in a.controllers:
            cells += [""] * 4
    print(f"| {' | '.join(cells)} |")
    print(f"\n{time.time() - t0:.0f} s wall, {time.process_time() - c0:.0f} CPU s")
    if a.json:
        write_json_atomic(a.json, {"args": vars(a), "rows": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
