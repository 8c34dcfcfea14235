"""``python -m eval.tools.plant_margins``: what the pendulum's plant errors ask of a controller.

For each plant-error condition of the robustness suite's pendulum scenario (masses, lengths,
inertias; :mod:`eval.run.suites`) it prints, from the same env kwargs the suite runs:

* ``paper gain``: the spectral abscissa (largest real part of the closed-loop eigenvalues, 1/s) of
  the paper's state feedback, designed on the nominal model (Nam & Yi eqs. 8-11, θ3 = 0), on the
  linearization of the plant the condition simulates (:func:`baselines.design.spectral_abscissa`).
  Above 0 the paper's gain cannot hold that plant near upright at all;
* ``plant gain``: the same for the gain designed on the simulated plant (an oracle that knows the
  plant: not the paper's controller, not a deployable one; its abscissa is −λ by construction);
* ``episodes``: ``dip-sfc`` built on the nominal model and on the simulated plant, balanced
  episodes of ``--episodes`` from near-upright starts (``--start-deg``, default Δθ1 ±1°, θ2 ±2°) and
  from the suite's random starts, on the suite's seeds (eval/seeds.json) with the disturbance on;
* ``stable within``: per criterion and link, the factors around 1 within which the paper's gain keeps
  the plant's linearized loop stable (:func:`stable_interval`);
* ``--results PATH`` (a ``python -m eval --suite robustness`` results.json, e.g. the leaderboard's
  docs/data/leaderboard-robustness.json): every controller's success on the same conditions;
* ``one static gain``: :func:`baselines.design.common_gain_search` over the nominal plant and, per
  criterion, both errors of each link (× 0.75, × 1.25), then all of the criterion's conditions, and where
  those are not held the largest subsets that are (dropping one, then two conditions); in a box of
  ± ``--bound`` times the paper's gain entry by entry: below 0 one static gain holds them all; above 0
  none was found (evidence, not a proof).  A memoryless policy's linearization at upright is such a gain (the
  policy's inputs θ3, θ̇3 enter as a fixed offset for a frozen θ3), so where no gain exists a policy
  without memory cannot stabilize all three plants near upright; it has to identify the plant.
* ``--range LOW HIGH`` (e.g. the shipped recipes' 0.7 1.1): the same search over one link's whole training
  range (:func:`range_search`): the plants with that link's factor at LOW, LOW + ``--range-step`` … HIGH and
  the nominal plant, per criterion and link.  It asks whether a memoryless policy could hold every plant a
  recipe trains on, not only the suite's two errors.

Continuous-time and unsaturated: the torque limit (2 N·m) and the control period are not in the
eigenvalues (they are in the episodes).  ``--json PATH`` also writes the table (atomically).
"""
from __future__ import annotations

import argparse
import itertools
import json
import math
import sys
import time

from baselines.design import common_gain_search, pendulum_linearization, pendulum_sfc_gain, spectral_abscissa
from baselines.pendulum import StateFeedback
from envs.episode import make_env, make_vector_env, rollout_vector
from envs.files import write_json_atomic
from envs.scoring import pendulum_metrics

from ..run.rollout import PENDULUM_ID
from ..run.suites import PENDULUM_PLANT_ERRORS, eval_seeds, pendulum_plant_error, scenario_conditions

__all__ = ["PlantMarginsError", "conditions", "margins", "stable_interval", "episodes", "group_search", "range_search",
           "results_table", "main"]

CRITERIA = tuple(PENDULUM_PLANT_ERRORS)      # masses, lengths, inertias


class PlantMarginsError(ValueError):
    """A bad argument of the tool (named in the message)."""


def conditions(criteria=CRITERIA) -> list[dict]:
    """The suite's pendulum conditions of ``criteria`` (the nominal one first), each ``{"name", "criterion",
    "kwargs"}`` with the scenario's base merged in (:func:`eval.run.suites.scenario_conditions`)."""
    bad = sorted(set(criteria) - set(CRITERIA))
    if bad:
        raise PlantMarginsError(f"criteria {bad}: not plant-error criteria of the pendulum; valid: {list(CRITERIA)}")
    return scenario_conditions("robustness", PENDULUM_ID, list(criteria))


def _params(kwargs):
    # the analytic engine's env (the suite's engine, eval's default) unless the kwargs name one: the parameters
    # come from the kwargs alone, and it is built in about 1.5 ms against PyBullet's 15
    env = make_env(PENDULUM_ID, {"engine": "analytic", **kwargs})
    try:
        u = env.unwrapped
        return u.plant_params, u.nominal_params, float(u.torque_limit[0])
    finally:
        env.close()


def margins(cond: dict) -> dict:
    """Spectral abscissas (1/s) of the paper's gain and of the plant's own gain on the condition's plant."""
    plant, nominal, _ = _params(cond["kwargs"])
    A, B = pendulum_linearization(plant, 0.0)
    return {"paper_gain": spectral_abscissa(A, B, pendulum_sfc_gain(nominal, 0.0)),
            "plant_gain": spectral_abscissa(A, B, pendulum_sfc_gain(plant, 0.0))}


def stable_interval(criterion: str, link: int, step: float = 0.01, limit: float = 0.5) -> tuple[float, float]:
    """The factors (low, high) around 1 within which the paper's gain keeps the linearized loop of the plant
    stable, scaling link ``link`` as the suite's ``criterion`` does (:func:`eval.run.suites.pendulum_plant_error`):
    walked out from 1 in ``step`` until the first unstable factor or ``1 ± limit`` (then that bound)."""
    _, nominal, _ = _params({})
    K0 = pendulum_sfc_gain(nominal, 0.0)

    def stable(f):
        plant = _params({"plant_error": pendulum_plant_error(criterion, link, f)})[0]
        return spectral_abscissa(*pendulum_linearization(plant, 0.0), K0) < 0

    ends = []
    for sign in (-1, 1):
        k = 0
        while k * step < limit - 1e-12 and stable(1.0 + sign * (k + 1) * step):
            k += 1
        ends.append(round(1.0 + sign * k * step, 10))
    return ends[0], ends[1]


def episodes(cond: dict, n: int, start_deg=None) -> dict:
    """Balanced episodes of ``n`` (the first ``n`` evaluation seeds) for dip-sfc on the nominal model and on
    the simulated plant; from ``start_deg`` = (Δθ1, θ2) half-ranges in deg, or the suite's starts (None)."""
    if n == 0:
        return {"nominal_model": 0, "plant_model": 0}
    kw = dict(cond["kwargs"])
    if start_deg is not None:
        kw["start_range_deg"] = tuple(float(v) for v in start_deg)
    plant, nominal, limit = _params(kw)
    out = {}
    for label, model in (("nominal_model", nominal), ("plant_model", plant)):
        vec = make_vector_env(PENDULUM_ID, [kw] * n)     # the n episodes as one batch, as eval runs them
        try:
            traces = rollout_vector(vec, StateFeedback(model, limit), eval_seeds()[:n])
        finally:
            vec.close()
        out[label] = sum(bool(pendulum_metrics(tr)["success"]) for tr in traces)
    return out


def _linear(conds, bound):
    """(linearization per condition name, the paper's gain, the search box)."""
    nominal = next(c for c in conds if c["name"] == "nominal")
    _, nom, _ = _params(nominal["kwargs"])
    K0 = pendulum_sfc_gain(nom, 0.0).ravel()
    lin = {c["name"]: pendulum_linearization(_params(c["kwargs"])[0], 0.0) for c in conds}
    return lin, K0, [(-bound * abs(k), bound * abs(k)) for k in K0]


def _row(lin, K0, box, crit, label, names, seed, budget):
    K, worst = common_gain_search([lin["nominal"]] + [lin[n] for n in names], box, seed=seed, **budget)
    return {"criterion": crit, "set": label, "plants": ["nominal"] + list(names), "worst_abscissa": worst,
            "gain": K.tolist(), "gain_over_paper": (K / K0).tolist()}


def group_search(conds: list[dict], bound: float = 10.0, seed: int = 0, maxiter: int = 300,
                 popsize: int = 30) -> list[dict]:
    """:func:`baselines.design.common_gain_search` in ± ``bound`` × |paper gain| (entry by entry) over the
    nominal plant and: each link's two errors of a criterion; all of a criterion's conditions; and, where
    those are not held, the largest subsets of them that are (dropping one, then two conditions)."""
    lin, K0, box = _linear(conds, bound)
    budget = {"maxiter": maxiter, "popsize": popsize}
    by_crit: dict[str, dict[str, list[str]]] = {}
    for c in conds:
        if c["criterion"]:
            link = c["name"].split("-")[0]          # mass1, length2, inertia3, ...
            by_crit.setdefault(c["criterion"], {}).setdefault(link, []).append(c["name"])
    rows = []
    for crit, links in by_crit.items():
        for link, names in links.items():
            rows.append(_row(lin, K0, box, crit, f"{link}, both errors", names, seed, budget))
        every = [n for names in links.values() for n in names]
        rows.append(_row(lin, K0, box, crit, "all", every, seed, budget))
        if rows[-1]["worst_abscissa"] < 0:
            continue
        for drop in (1, 2):                             # the largest held subsets: drop one, then two
            held = []
            for d in itertools.combinations(every, drop):
                r = _row(lin, K0, box, crit, f"all but {', '.join(d)}", [n for n in every if n not in d], seed, budget)
                if r["worst_abscissa"] < 0:
                    held.append(r)
            rows += held
            if held:
                break
    return rows


def range_factors(low: float, high: float, step: float) -> list[float]:
    """``low, low + step … high`` (``high`` included when the steps reach it within 1e-9), with 1 added
    when the range holds it and the grid misses it; rounded to 1e-9."""
    vals = {round(low + k * step, 9) for k in range(int(math.floor((high - low) / step + 1e-9)) + 1)}
    return sorted(vals | ({1.0} if low <= 1.0 <= high else set()))


def range_search(criteria=CRITERIA, low: float = 0.7, high: float = 1.1, step: float = 0.05, bound: float = 10.0,
                 seed: int = 0, maxiter: int = 300, popsize: int = 30, links=(1, 2, 3)) -> list[dict]:
    """:func:`baselines.design.common_gain_search` in ± ``bound`` × |paper gain| over the nominal plant and the
    plants with one link's factor at each of :func:`range_factors` (``low`` … ``high``), scaled as the suite
    scales that criterion (:func:`eval.run.suites.pendulum_plant_error`, which is how the randomized recipes'
    draws scale it too: :func:`envs.randomization.plant_factors`); a row per criterion and link of ``links``."""
    if not (0 < low < high and step > 0 and all(map(math.isfinite, (low, high, step)))):
        raise PlantMarginsError(f"--range {low:g} {high:g} with --range-step {step:g}: need 0 < LOW < HIGH and a "
                                f"step > 0")
    bad = sorted(set(criteria) - set(CRITERIA))
    if bad:
        raise PlantMarginsError(f"criteria {bad}: not plant-error criteria of the pendulum; valid: {list(CRITERIA)}")
    plant, nom, _ = _params({})
    K0 = pendulum_sfc_gain(nom, 0.0).ravel()
    box = [(-bound * abs(k), bound * abs(k)) for k in K0]
    nominal = pendulum_linearization(plant, 0.0)
    factors = range_factors(low, high, step)
    rows = []
    for crit in criteria:
        for link in links:
            plants = [nominal] + [
                pendulum_linearization(_params({"plant_error": pendulum_plant_error(crit, link, f)})[0], 0.0)
                for f in factors if f != 1.0]
            K, worst = common_gain_search(plants, box, seed=seed, maxiter=maxiter, popsize=popsize)
            rows.append({"criterion": crit, "link": link, "factors": factors, "worst_abscissa": worst,
                         "gain": K.tolist(), "gain_over_paper": (K / K0).tolist()})
    return rows


def results_table(path, names) -> dict[str, dict[str, float]]:
    """``{controller: {condition: success rate}}`` of the pendulum's conditions ``names`` in a results file."""
    try:
        with open(path) as f:
            doc = json.load(f)
        recs = [r for r in doc["records"] if r["task"] == PENDULUM_ID and r["condition"]["name"] in names]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise PlantMarginsError(f"--results {path}: not a readable results.json of python -m eval ({exc})") from None
    if not recs:
        raise PlantMarginsError(f"--results {path}: no pendulum record of the conditions {sorted(names)}")
    out: dict[str, dict[str, float]] = {}
    for r in recs:
        out.setdefault(r["controller"], {})[r["condition"]["name"]] = float(r["metrics"]["success_rate"]["mean"])
    return dict(sorted(out.items()))


def _parse(argv):
    p = argparse.ArgumentParser(prog="python -m eval.tools.plant_margins", description=__doc__.split("\n")[0])
    p.add_argument("--criteria", nargs="+", default=list(CRITERIA), help=f"of {list(CRITERIA)}")
    p.add_argument("--episodes", type=int, default=10, help="episodes per condition, model and start (0: none)")
    p.add_argument("--start-deg", type=float, nargs=2, default=(1.0, 2.0), metavar=("DTHETA1", "THETA2"),
                   help="near-upright start half-ranges, deg")
    p.add_argument("--bound", type=float, default=10.0, help="search box: ± bound × |paper gain|")
    p.add_argument("--seed", type=int, default=0, help="seed of the gain search")
    p.add_argument("--results", default=None, help="a robustness results.json: every controller's success too")
    p.add_argument("--range", type=float, nargs=2, default=None, metavar=("LOW", "HIGH"),
                   help="also search one gain over each link's whole factor range (e.g. the recipes' 0.7 1.1)")
    p.add_argument("--range-step", type=float, default=0.05, help="the range's grid step (default 0.05)")
    p.add_argument("--json", default=None, help="also write the table here")
    a = p.parse_args(argv)
    if a.range is not None and not (0 < a.range[0] < a.range[1] and math.isfinite(a.range[1])):
        p.error(f"--range must be LOW HIGH with 0 < LOW < HIGH, got {a.range}")
    if not (math.isfinite(a.range_step) and a.range_step > 0):
        p.error(f"--range-step must be a finite number > 0, got {a.range_step}")
    if a.episodes < 0 or a.episodes > len(eval_seeds()):
        p.error(f"--episodes must be in [0, {len(eval_seeds())}] (the committed evaluation seeds), got {a.episodes}")
    if not (math.isfinite(a.bound) and a.bound > 0):
        p.error(f"--bound must be a finite number > 0, got {a.bound}")
    if any(not (math.isfinite(v) and v >= 0) for v in a.start_deg):
        p.error(f"--start-deg must be two finite numbers >= 0, got {a.start_deg}")
    return a


def main(argv=None) -> int:
    a = _parse(argv)
    t0, c0 = time.time(), time.process_time()
    try:
        conds = conditions(a.criteria)
        table = results_table(a.results, [c["name"] for c in conds]) if a.results else None
    except PlantMarginsError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    n = a.episodes
    print(f"| condition | paper gain: max Re λ (1/s) | plant gain | dip-sfc nominal model, "
          f"start ±({a.start_deg[0]:g}°, {a.start_deg[1]:g}°) | plant model | nominal model, suite starts "
          f"| plant model |\n|---|---|---|---|---|---|---|")
    rows = []
    for c in conds:
        r = {"condition": c["name"], "criterion": c["criterion"], **margins(c)}
        if n:
            near, suite = episodes(c, n, a.start_deg), episodes(c, n)
            r.update(near=near, suite_starts=suite)
            ep = (f"{near['nominal_model']}/{n} | {near['plant_model']}/{n} | {suite['nominal_model']}/{n} | "
                  f"{suite['plant_model']}/{n}")
        else:
            ep = "– | – | – | –"
        rows.append(r)
        print(f"| {c['name']} | {r['paper_gain']:+.2f} | {r['plant_gain']:+.2f} | {ep} |", flush=True)
    print("\nWhere the paper's gain keeps each plant stable (the factor of one link, scaled as the suite does; "
          "walked out from 1 in steps of 0.01):\n\n| criterion | link 1 | link 2 | link 3 |\n|---|---|---|---|")
    intervals = {}
    for crit in a.criteria:
        intervals[crit] = [stable_interval(crit, i) for i in (1, 2, 3)]
        print(f"| {crit} | " + " | ".join(f"× {lo:.2f}-{hi:.2f}" for lo, hi in intervals[crit]) + " |")
    groups = group_search(conds, a.bound, a.seed)
    print(f"\nOne static gain for the nominal plant and a set of plant errors (box ± {a.bound:g} × |paper gain|; "
          "below 0: a gain that holds them all):\n\n"
          "| criterion | plants besides the nominal one | worst max Re λ (1/s) | gain found / paper gain |\n"
          "|---|---|---|---|")
    for g in groups:
        print(f"| {g['criterion']} | {g['set']} | {g['worst_abscissa']:+.2f} | "
              f"{', '.join(f'{v:+.1f}' for v in g['gain_over_paper'])} |")
    ranged = []
    if a.range is not None:
        ranged = range_search(a.criteria, a.range[0], a.range[1], a.range_step, a.bound, a.seed)
        print(f"\nOne static gain for the nominal plant and one link's whole range, factors "
              f"{', '.join(f'{f:g}' for f in ranged[0]['factors'])} (box ± {a.bound:g} × |paper gain|; below 0: a "
              "gain that holds them all):\n\n| criterion | link | worst max Re λ (1/s) | gain found / paper gain |\n"
              "|---|---|---|---|")
        for g in ranged:
            print(f"| {g['criterion']} | {g['link']} | {g['worst_abscissa']:+.2f} | "
                  f"{', '.join(f'{v:+.1f}' for v in g['gain_over_paper'])} |", flush=True)
    if table:
        names = [c["name"] for c in conds]
        print(f"\nSuccess per condition in {a.results}:\n\n| controller | " + " | ".join(names) + " |\n|---|"
              + "---|" * len(names))
        for ctrl, row in table.items():
            print(f"| {ctrl} | " + " | ".join(f"{row[k]:.2f}" if k in row else "–" for k in names) + " |")
    wall, cpu = time.time() - t0, time.process_time() - c0
    print(f"\n{wall:.0f} s wall, {cpu:.0f} CPU s")
    if a.json:
        write_json_atomic(a.json, {"args": vars(a), "conditions": rows, "intervals": intervals, "groups": groups,
                                    "range_groups": ranged, "results": table})
    return 0


if __name__ == "__main__":
    sys.exit(main())
