"""The robustness leaderboard: per task, controllers × criteria, from a robustness run's results.

One table per task (:func:`tables`, drawn by :func:`markdown`):

* one row per controller unit, its **family** (:func:`family`): ``classical`` (the papers'
  controllers), ``pure`` (an agent acting alone), ``pure randomized`` (trained under the
  ``randomize`` ranges of its manifest entry), ``residual`` (its action added to a model-based
  prior, :class:`agents.wrappers.ArmComputedTorque` / :class:`agents.wrappers.PendulumStateFeedback`, or a
  baseline with its state, :class:`agents.wrappers.BaselinePrior`),
  ``other`` (plug-ins, run folders not in a manifest);
* per criterion the success fraction with its 95 % interval (Wilson, or for an agent group the
  hull with the two-stage bootstrap: :func:`eval.stats.metrics.criterion_intervals`); on the arm,
  beside it, the **error ratio**: the mean RMS error over the criterion's episodes divided by the
  controller's mean RMS error in the nominal condition (1 = held its nominal accuracy; success there
  is RMS ≤ T_c, which most controllers meet, so the ratio tells them apart);
* the overall score (mean over criteria) with its interval, the IQM of the normalized score
  (:func:`eval.stats.aggregates.compute`) and the probability of improvement over the best classical
  controller (:func:`eval.stats.aggregates.improvement`: its interval resamples the tasks when both
  sides are a single run);
* where the task has shipped training ranges (the randomized recipes:
  :func:`eval.stats.generalization.split`, conditions inside the ranges or held out), the overall
  score inside, held out, and the gap (inside − held out) of every controller.

Rows are sorted by overall score (then IQM).  Every number is recomputed from the records'
per-episode values with the functions that wrote results.json, so a table and the run agree by
construction; :func:`inputs` keeps only what the leaderboard reads (a results file small enough to
commit).  :func:`sentences` says in words who wins where.
"""
from __future__ import annotations

import copy
import re
from typing import Any

import numpy as np

from ..run.controllers import agents_module
from ..stats import aggregates as AGG
from ..stats.generalization import split as generalization_split
from ..stats.records import robustness_summary

__all__ = ["FAMILIES", "LeaderboardError", "family", "mark_split", "inputs", "tables", "markdown", "sentences",
           "generalization_sentence", "BEGIN", "END", "provenance", "readme_block", "blocks", "replace_block", "check_block"]

FAMILIES = ("classical", "pure", "pure randomized", "residual", "residual randomized", "other")
TASK_SHORT = {AGG.ARM_ID: "arm", AGG.PENDULUM_ID: "pendulum"}
TASK_TITLE = {AGG.ARM_ID: "two-link arm (Han & Hong)", AGG.PENDULUM_ID: "double inverted pendulum (Nam & Yi)"}
BEGIN = "<!-- leaderboard:begin"
END = "<!-- leaderboard:end -->"
_BEGIN_RE = re.compile(r"<!-- leaderboard:begin results=(\S+) -->")
_NUM_RE = re.compile(r"(?<![\w.])-?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


class LeaderboardError(ValueError):
    """A results doc the leaderboard cannot read (not a robustness run, no per-episode values)."""


# ------------------------------------------------------------------ families
def family(unit: dict, manifest=None) -> str:
    """The family of a controller unit (``{"key", "kind", "members"}`` as in results.json's ``controllers``).

    An agent's family comes from the manifest entry of its first member: ``randomize`` in its
    ``train_env_kwargs`` / ``env_kwargs`` (or a top-level ``randomize`` block) makes it randomized, a
    prior among its wrappers (:func:`agents.wrappers.has_prior`, the wrappers' own ``is_prior``) residual.  An agent the manifest does not know is ``other``.
    """
    if unit["kind"] == "baseline":
        return "classical"
    if unit["kind"] != "agent":
        return "other"
    agents = agents_module()
    try:
        e = agents.entry(unit["members"][0], manifest=manifest) if agents is not None else None
    except ValueError:
        e = None
    if e is None:
        return "other"
    randomized = any("randomize" in (e.get(k) or {}) for k in ("train_env_kwargs", "env_kwargs")) or "randomize" in e
    residual = agents.wrappers.has_prior(e.get("env_wrapper"))
    return ("residual" if residual else "pure") + (" randomized" if randomized else "")


# ------------------------------------------------------------------ inputs
def mark_split(doc: dict) -> dict[str, str]:
    """Mark every robustness record of a full results doc (in place) ``condition["inside"]``: inside the task's
    shipped training ranges or held out (:func:`eval.stats.generalization.split`, on the record's merged env
    kwargs).  Returns per task "split" or why there is none (no randomized recipe for it)."""
    status = {}
    for task in dict.fromkeys(r["task"] for r in doc["records"]):
        recs = [r for r in doc["records"] if r["task"] == task and r["condition"]["criteria"]]
        conds = list({r["condition"]["name"]: {"name": r["condition"]["name"], "kwargs": r["condition"]["kwargs"]}
                      for r in recs}.values())
        try:
            inside = generalization_split(task, conds, base={})
        except ValueError as e:
            status[task] = f"no split: {e}"
            continue
        for r in recs:
            r["condition"]["inside"] = bool(inside[r["condition"]["name"]])
        status[task] = "split"
    return status


def inputs(doc: dict) -> dict:
    """The part of a results doc the leaderboard reads (per-episode success and RMS error, conditions, provenance,
    the generalization split marked while the full env kwargs are at hand)."""
    _require(doc)
    doc = copy.deepcopy(doc)
    split_status = mark_split(doc) if "generalization" not in doc else doc["generalization"]
    keep_metrics = ("success_rate",)
    recs = []
    for r in doc["records"]:
        c = r["condition"]
        recs.append({
            "task": r["task"], "scenario": r["scenario"], "controller": r["controller"], "kind": r["kind"],
            "condition": {"name": c["name"], "criteria": c["criteria"], "grid": c.get("grid"),
                          "kwargs": {k: v for k, v in c["kwargs"].items() if k in ("engine", "integrator")},
                          **({"inside": c["inside"]} if "inside" in c else {})},
            "episodes": r["episodes"], "members": r["members"], "eval_seeds": r["eval_seeds"],
            **({"diverged_episodes": r["diverged_episodes"]} if "diverged_episodes" in r else {}),
            "metrics": {k: r["metrics"][k] for k in keep_metrics if k in r["metrics"]},
            "per_episode": {k: _round(r["per_episode"][k]) for k in ("success", "rms_error_deg")
                            if k in r["per_episode"]},
        })
    keep = ("suite", "description", "arm_success", "controllers", "seeds", "seeds_file", "versions", "git", "timing",
            "merged_from")
    return dict({k: doc[k] for k in keep if k in doc}, records=recs, generalization=split_status,
                note="the leaderboard's inputs of a python -m eval results.json (eval.report.leaderboard.inputs)")


def _round(m):
    """Per-episode values to 6 significant digits (the inputs file stays small; 0/1 outcomes are exact)."""
    return [[float(f"{v:.6g}") for v in row] for row in m]


def _require(doc: dict) -> None:
    recs = doc.get("records")
    if not recs:
        raise LeaderboardError("the results hold no records")
    if not any(r["condition"].get("criteria") for r in recs):
        raise LeaderboardError(f"suite {doc.get('suite')!r} has no robustness criteria: the leaderboard reads a "
                               "python -m eval --suite robustness run")
    if any("success" not in (r.get("per_episode") or {}) for r in recs if r["condition"].get("criteria")):
        raise LeaderboardError("records lack per_episode success values (results.json from an older eval?)")


# ------------------------------------------------------------------ the tables
def _engine(recs: list[dict]) -> str:
    engines = sorted({r["condition"]["kwargs"].get("engine", "pybullet") for r in recs})
    return ", ".join(engines)


def _arm_ratios(recs: list[dict], controller: str, nominal: str) -> dict[str, float]:
    """Per criterion: mean RMS error over the criterion's episodes / the mean RMS error of the nominal condition."""
    mine = [r for r in recs if r["controller"] == controller and "rms_error_deg" in r.get("per_episode", {})]
    nom = next((r for r in mine if r["condition"]["name"] == nominal), None)
    if nom is None:
        return {}
    ref = float(np.mean(nom["per_episode"]["rms_error_deg"]))
    out: dict[str, list] = {}
    for r in mine:
        for c in r["condition"]["criteria"]:
            out.setdefault(c, []).append(np.ravel(r["per_episode"]["rms_error_deg"]))
    return {c: float(np.mean(np.concatenate(v)) / max(ref, 1e-12)) for c, v in out.items() if c != "custom"}


def _diverged(recs: list[dict], controller: str) -> dict[str, int] | None:
    """Episodes of the controller's robustness conditions whose simulation diverged, of all its episodes
    (None for results written before eval counted them)."""
    mine = [r for r in recs if r["controller"] == controller and r["condition"]["criteria"]]
    if not mine or any("diverged_episodes" not in r for r in mine):
        return None
    return {"episodes": sum(r["diverged_episodes"] for r in mine), "of": sum(r["episodes"] for r in mine),
            "conditions": [r["condition"]["name"] for r in mine if r["diverged_episodes"]]}


def _split_scores(recs: list[dict], controller: str) -> dict[str, float] | None:
    """Overall score (mean over criteria of pooled success) inside the training ranges and held out, and the gap."""
    if not any("inside" in r["condition"] for r in recs if r["controller"] == controller):
        return None
    out = {}
    for side, want in (("inside", True), ("held_out", False)):
        per: dict[str, list] = {}
        for r in _side(recs, controller, want):
            for c in r["condition"]["criteria"]:
                per.setdefault(c, []).append(np.ravel(r["per_episode"]["success"]))
        out[side] = float(np.mean([np.mean(np.concatenate(v)) for v in per.values()])) if per else None
    out["gap"] = None if None in (out["inside"], out["held_out"]) else out["inside"] - out["held_out"]
    return out


def _side(recs: list[dict], controller: str, want: bool) -> list[dict]:
    """The controller's robustness records on one side of the split (inside: ``want`` True), in suite order."""
    return [r for r in recs if r["controller"] == controller and r["condition"].get("criteria")
            and "inside" in r["condition"] and bool(r["condition"]["inside"]) == want]


def _split_intervals(recs: list[dict], controller: str) -> dict[str, dict | None] | None:
    """The inside and held-out overall scores with their 95 % intervals: :func:`eval.stats.metrics.criterion_intervals`
    (the overall score's own two-stage bootstrap) on each side's conditions alone."""
    from ..stats.metrics import criterion_intervals
    if not any("inside" in r["condition"] for r in recs if r["controller"] == controller):
        return None
    out = {}
    for side, want in (("inside", True), ("held_out", False)):
        mine = _side(recs, controller, want)
        out[side] = (criterion_intervals([{"criteria": r["condition"]["criteria"], "success": r["per_episode"]["success"]}
                                          for r in mine])["overall"] if mine else None)
    return out


def _success_columns(recs: list[dict], controller: str, want: bool) -> tuple[list, np.ndarray | None]:
    """(condition labels, runs × conditions matrix of success fractions) of one side of the split."""
    mine = _side(recs, controller, want)
    if not mine:
        return [], None
    cols = [(r["scenario"], r["condition"]["name"]) for r in mine]
    m = np.stack([np.atleast_2d(np.asarray(r["per_episode"]["success"], float)).mean(axis=1) for r in mine], axis=1)
    return cols, m


def _split_improvement(recs: list[dict], controller: str, reference: str) -> dict[str, dict | None]:
    """P(controller > reference) on each side of the split, on the robustness criterion itself (a condition's
    success fraction per training seed: the pendulum balanced, the arm's RMS error under its threshold), with
    :func:`eval.stats.aggregates.improvement`'s interval; None for a side either controller lacks."""
    out = {}
    for side, want in (("inside", True), ("held_out", False)):
        cx, x = _success_columns(recs, controller, want)
        cy, y = _success_columns(recs, reference, want)
        out[side] = AGG.improvement(x, y) if x is not None and y is not None and cx == cy else None
    return out


def tables(doc: dict, manifest=None) -> list[dict[str, Any]]:
    """One table per task of a robustness results doc (see the module docstring); JSON-ready.

    A full results doc gets its generalization split here (:func:`mark_split`, on a copy); an inputs
    file (:func:`inputs`) carries it already (its env kwargs are trimmed: never split again).
    """
    _require(doc)
    if "generalization" not in doc:
        doc = copy.deepcopy(doc)
        mark_split(doc)
    d = {"records": doc["records"], "robustness": robustness_summary(doc["records"])}
    AGG.robustness_intervals(d)
    agg = AGG.compute(d)["tasks"]
    units = {(e, u["key"]): u for e, us in (doc.get("controllers") or {}).items() for u in us}
    nominal = (doc.get("arm_success") or {}).get("nominal", "nominal")
    out = []
    for task in (AGG.PENDULUM_ID, AGG.ARM_ID):
        rows_in = [r for r in d["robustness"] if r["task"] == task and "criteria_ci" in r]
        if not rows_in:
            continue
        recs = [r for r in doc["records"] if r["task"] == task]
        criteria = list(dict.fromkeys(c for r in rows_in for c in r["criteria_ci"]))
        res = agg.get(task, {})
        scores = {u: np.asarray(m) for u, m in res.get("scores", {}).items()}
        rows = []
        shape = {}
        for r in recs:
            if r["condition"]["criteria"]:
                m = np.shape(r["per_episode"]["success"])
                shape[r["controller"]] = max(shape.get(r["controller"], (0, 0)), (m[0], m[-1]))
        for r in rows_in:
            u = units.get((task, r["controller"])) or {"key": r["controller"], "kind": r["kind"],
                                                        "members": [r["controller"]]}
            rows.append({"controller": r["controller"], "kind": r["kind"], "family": family(u, manifest),
                         "runs": len(u.get("members") or [1]), "criteria": r["criteria_ci"],
                         "overall": r["overall_ci"], "iqm": res.get("iqm", {}).get(r["controller"]),
                         "overall_note": _degenerate(r["overall_ci"], *shape.get(r["controller"], (1, 1))),
                         "error_ratio": _arm_ratios(recs, r["controller"], nominal) if task == AGG.ARM_ID else None,
                         "split": _split_scores(recs, r["controller"]),
                         "split_ci": _split_intervals(recs, r["controller"]),
                         "diverged": _diverged(recs, r["controller"])})
        classical = [x for x in rows if x["family"] == "classical" and x["controller"] != "zero"]
        best = max(classical, key=lambda x: (x["overall"]["mean"], (x["iqm"] or {}).get("mean", 0.0)),
                   default=None) if classical else None
        for x in rows:
            x["improvement"] = None
            if best is not None and x is not best and x["controller"] in scores and best["controller"] in scores:
                x["improvement"] = AGG.improvement(scores[x["controller"]], scores[best["controller"]])
            x["split_improvement"] = (_split_improvement(recs, x["controller"], best["controller"])
                                      if best is not None and x is not best and x["split"] else None)
        rows.sort(key=lambda x: (-x["overall"]["mean"], -(x["iqm"] or {}).get("mean", 0.0)))
        out.append({"task": task, "engine": _engine(recs), "criteria": criteria,
                    "best_classical": best["controller"] if best else None, "rows": rows,
                    "normalization": res.get("normalization"), "n_tasks": len(res.get("task_labels", [])),
                    "episodes": sorted({int(np.shape(r["per_episode"]["success"])[-1]) for r in recs
                                        if r["condition"]["criteria"]}),
                    "split": any(x["split"] for x in rows)})
    return out


def _degenerate(ci: dict, runs: int, episodes: int) -> str | None:
    """Why an overall interval has zero width, or None when it has width.

    The overall score's bootstrap (:func:`eval.stats.metrics.criterion_intervals`) resamples training
    seeds and the episodes within each condition.  With one run and one episode per condition there is
    nothing to resample ("one episode per condition": the interval is not estimated, not known to be
    tight); with more units it collapses only when every condition's outcomes agree across them
    ("every resample equal").
    """
    if ci["ci_high"] > ci["ci_low"]:
        return None
    return "one episode per condition" if runs == 1 and episodes == 1 else "every resample equal"


# ------------------------------------------------------------------ markdown
def _ci(v: dict | None, digits: int = 2) -> str:
    if v is None:
        return "–"
    return f"{v['mean']:.{digits}f} [{v['ci_low']:.{digits}f}, {v['ci_high']:.{digits}f}]"


def _overall(x: dict) -> str:
    """The overall cell: "n/a" for an interval that could not be estimated, ‡ for one every resample gave."""
    note = x.get("overall_note")
    if note == "one episode per condition":
        return f"**{x['overall']['mean']:.2f}** (interval n/a: one episode per condition)"
    return f"**{_ci(x['overall'])}**" + (" ‡" if note else "")


def _said(x: dict) -> str:
    """The overall score in a sentence: "0.64 [0.56, 0.71]", or "0.30, no interval" where none was estimated."""
    if x.get("overall_note") == "one episode per condition":
        return f"{x['overall']['mean']:.2f}, no interval"
    return _ci(x["overall"])


def _ratio(r: float) -> str:
    return f"×{r:.2f}" if r < 100 else f"×{r:.0f}"


def _poi(v: dict | None) -> str:
    if v is None:
        return "(reference)"
    if v["ci_low"] is None:
        return f"{v['mean']:.2f} (n/a: one run each, one task)"
    mark = " †" if v["resampled"] == "tasks" else " ‡" if v["ci_low"] == v["ci_high"] else ""
    return f"{v['mean']:.2f} [{v['ci_low']:.2f}, {v['ci_high']:.2f}]" + mark


def _opt(v) -> str:
    return "–" if v is None else f"{v:.2f}"


def _overlap(a: dict, b: dict) -> bool:
    return a["ci_low"] <= b["ci_high"] and b["ci_low"] <= a["ci_high"]


def sentences(tabs: list[dict]) -> list[str]:
    """Per task, in words: the best classical, the best learned, and where their intervals separate them."""
    out = []
    for t in tabs:
        name = TASK_SHORT[t["task"]]
        rows = {x["controller"]: x for x in t["rows"]}
        best_c = rows.get(t["best_classical"])
        learned = [x for x in t["rows"] if x["family"] not in ("classical",)]
        best_l = max(learned, key=lambda x: (x["overall"]["mean"], (x["iqm"] or {}).get("mean", 0.0)), default=None)
        if best_c is None or best_l is None:
            who = best_c or best_l
            out.append(f"On the {name} only {'classical controllers' if best_l is None else 'learned controllers'} ran; "
                       f"the best is {who['controller']} (overall {_said(who)}).")
            continue
        oc, ol = best_c["overall"], best_l["overall"]
        if "one episode per condition" in (best_c["overall_note"], best_l["overall_note"]):
            verdict = ("one episode per condition gives no interval of the overall score, so this run cannot say "
                       "whether they are separated")
        elif _overlap(oc, ol):
            verdict = "their overall intervals overlap, so this run does not separate them"
        else:
            verdict = (f"{best_c['controller'] if oc['mean'] > ol['mean'] else best_l['controller']} is ahead "
                       "overall with non-overlapping intervals")
        sep = [c for c in t["criteria"] if c in best_c["criteria"] and c in best_l["criteria"]
               and not _overlap(best_c["criteria"][c], best_l["criteria"][c])]
        s = (f"On the {name} ({t['engine']}), the best classical controller is {best_c['controller']} "
             f"(overall {_said(best_c)}) and the best learned one is {best_l['controller']} ({best_l['family']}, "
             f"{_said(best_l)}): {verdict}.")
        if sep:
            parts = [f"{c} ({best_c['controller']} {best_c['criteria'][c]['mean']:.2f}, "
                     f"{best_l['controller']} {best_l['criteria'][c]['mean']:.2f})" for c in sep]
            s += " Separated on " + "; ".join(parts) + "; not separated on the other " \
                 f"{len(t['criteria']) - len(sep)} criteria."
        else:
            s += f" No criterion separates them (all {len(t['criteria'])} intervals overlap)."
        out.append(s)
    return out


def markdown(tabs: list[dict], source: str | None = None, heading: str = "###", words: bool = True) -> str:
    """The leaderboard tables as markdown (one per task), with the sentences first (``words``)."""
    L = [" ".join(sentences(tabs)), ""] if words else []
    for t in tabs:
        arm = t["task"] == AGG.ARM_ID
        eps = "/".join(map(str, t["episodes"]))
        norm = t["normalization"] or "not computed: its reference controller is not in the run"
        L += [f"{heading} {TASK_TITLE[t['task']]}: `{t['task']}`, engine {t['engine']}", "",
              f"{len(t['criteria'])} criteria, {eps} episode(s) per condition and training seed. Success fraction "
              "[95 % interval] per criterion" + (" and, after ×, the error ratio (the criterion's mean RMS error / "
                                                 "the nominal one)" if arm else "")
              + f"; overall = mean over criteria; IQM of the normalized score ({norm}); "
              + (f"P(> {t['best_classical']}) = probability of improvement over the best classical controller"
                 if t["best_classical"] else "P(>): not computed, no classical controller in the run")
              + ("; inside / held out = the overall score over the conditions inside the randomized recipes' "
                 "training ranges / outside them (eval.stats.generalization), gap = inside − held out"
                 if t["split"] else "") + ".", ""]
        head = ["family", "controller", "overall", "IQM", f"P(> {t['best_classical'] or 'best classical'})"] \
            + (["inside", "held out", "gap"] if t["split"] else []) + t["criteria"]
        L += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for x in t["rows"]:
            iqm = _ci(x["iqm"], 3)
            if arm and x["controller"] == AGG.ARM_REFERENCE:
                iqm += " (the normalization's reference)"
            elif x["iqm"] is not None and x["iqm"]["ci_low"] == x["iqm"]["ci_high"]:
                iqm += " ‡"
            cells = [x["family"], x["controller"] + (f" ({x['runs']} seeds)" if x["runs"] > 1 else ""),
                     _overall(x), iqm, _poi(x["improvement"]) if t["best_classical"] else "–"]
            if t["split"]:
                sp = x["split"] or {}
                cells += [_opt(sp.get("inside")), _opt(sp.get("held_out")), _opt(sp.get("gap"))]
            for c in t["criteria"]:
                v = x["criteria"].get(c)
                cell = _ci(v)
                if arm and v is not None and c in (x["error_ratio"] or {}):
                    cell += " " + _ratio(x["error_ratio"][c])
                cells.append(cell)
            L.append("| " + " | ".join(cells) + " |")
        L.append("")
        div = [x for x in t["rows"] if x["diverged"] and x["diverged"]["episodes"]]
        if div:
            L += ["Diverged episodes (the simulation blew up, `info[\"diverged\"]`; terminated there, scored as "
                  "they ended): " + "; ".join(f"{x['controller']} {x['diverged']['episodes']} of "
                                              f"{x['diverged']['of']} ({', '.join(x['diverged']['conditions'][:6])}"
                                              + (" …" if len(x["diverged"]["conditions"]) > 6 else "") + ")"
                                              for x in div) + ".", ""]
        elif any(x["diverged"] for x in t["rows"]):
            L += ["No episode diverged.", ""]
        if t["split"]:
            L += _generalization_table(t)
    if any(x["improvement"] and x["improvement"]["resampled"] == "tasks" for t in tabs for x in t["rows"]):
        L += ["†: one run on each side (a baseline, a single agent): the runs cannot be resampled, so the "
              "interval resamples the tasks (scenario × condition) instead.", ""]
    if any(v is not None and v["ci_low"] == v["ci_high"] for t in tabs for x in t["rows"]
           for v in (x.get("split_ci") or {}).values()) or any(
           x.get("overall_note") == "every resample equal" or (x["improvement"] and x["improvement"]["ci_low"]
           is not None and x["improvement"]["ci_low"] == x["improvement"]["ci_high"])
           or (x["iqm"] is not None and x["iqm"]["ci_low"] == x["iqm"]["ci_high"]) for t in tabs for x in t["rows"]):
        L += ["‡: a zero-width interval: every resample gave the same value (the outcomes agree across the "
              "resampled training seeds and episodes); more episodes per condition would widen it.", ""]
    if source:
        L += [f"Source: `{source}`.", ""]
    return "\n".join(L)


def _both_sides(x: dict, best: dict) -> bool:
    """Whether a row's inside and held-out overall scores are both above the best classical controller's."""
    a, b = x.get("split") or {}, best.get("split") or {}
    return all(a.get(k) is not None and b.get(k) is not None and a[k] > b[k] for k in ("inside", "held_out"))


def generalization_sentence(t: dict) -> str | None:
    """In words: which learned controllers score above the best classical one both inside the training ranges and
    held out, and whether the held-out intervals separate them (None without a split)."""
    if not t["split"] or t["best_classical"] is None:
        return None
    rows = {x["controller"]: x for x in t["rows"]}
    best = rows[t["best_classical"]]
    won = [x for x in t["rows"] if x["family"] != "classical" and _both_sides(x, best)]
    name = TASK_SHORT[t["task"]]
    if not won:
        return (f"On the {name} no learned controller scores above {best['controller']} both inside the training "
                f"ranges and held out.")
    parts = []
    for x in won:
        ci, ref = (x.get("split_ci") or {}).get("held_out"), (best.get("split_ci") or {}).get("held_out")
        sep = ci is not None and ref is not None and not _overlap(ci, ref)
        parts.append(f"{x['controller']} ({x['family']}; inside {x['split']['inside']:.2f}, held out "
                     f"{x['split']['held_out']:.2f}, {'separated' if sep else 'not separated'} held out)")
    return (f"On the {name}, above {best['controller']} (inside {best['split']['inside']:.2f}, held out "
            f"{best['split']['held_out']:.2f}) on both sides: " + "; ".join(parts) + ".")


def _generalization_table(t: dict) -> list[str]:
    """The inside / held-out table of one task: each side's overall score with its interval and P(> best classical)
    on the success criterion itself, and the gap."""
    b = t["best_classical"]
    name = b or "best classical, none in the run"
    L = [f"Inside the training ranges and held out ({TASK_SHORT[t['task']]}): each side's overall score [95 % "
         f"interval], P(> {name}) on that side's conditions (success per condition and training seed), gap = inside "
         f"− held out. " + (generalization_sentence(t) or ""), "",
         f"| family | controller | inside | P(> {b or '–'}) inside | held out | P(> {b or '–'}) held out | gap |",
         "|---|---|---|---|---|---|---|"]
    for x in sorted(t["rows"], key=lambda x: -((x.get("split") or {}).get("held_out") or 0.0)):
        sp, ci, pi = x.get("split") or {}, x.get("split_ci") or {}, x.get("split_improvement") or {}
        cells = [x["family"], x["controller"] + (f" ({x['runs']} seeds)" if x["runs"] > 1 else "")]
        for side in ("inside", "held_out"):
            v = ci.get(side)
            cells.append(_ci(v) + (" ‡" if v["ci_low"] == v["ci_high"] else "") if v else _opt(sp.get(side)))
            cells.append("(reference)" if x["controller"] == b else _poi(pi[side]) if pi.get(side) else "–")
        cells.append(_opt(sp.get("gap")))
        L.append("| " + " | ".join(cells) + " |")
    return L + [""]


# ------------------------------------------------------------------ the README block
def readme_block(doc: dict, results_path: str, command: str, manifest=None) -> str:
    """The README's leaderboard block, markers included; the begin marker names the results it came from."""
    head = f"Generated by `{command}` from `{results_path}` (suite `{doc.get('suite')}`, {provenance(doc)})."
    body = markdown(tables(doc, manifest), heading="####")
    return f"{BEGIN} results={results_path} -->\n{head}\n\n{body}\n{END}"


def provenance(doc: dict) -> str:
    """Where a leaderboard's numbers come from, in words: the run's start and commit, or each merged run's
    (``merged_from``, :func:`eval.report.merge.merge`) with the controllers it scored."""
    def one(src: dict) -> str:
        t, git = src.get("timing") or {}, (src.get("git") or {}).get("commit")
        return f"started {t.get('started_utc', 'at an unrecorded time')}" + (f", commit `{git[:12]}`" if git else "")
    runs = doc.get("merged_from")
    if not runs:
        return "run " + one(doc)
    parts = []
    for src in runs:
        ctrls = [c for cs in (src.get("controllers") or {}).values() for c in cs]
        parts.append(one(src) + " (" + (", ".join(ctrls) if len(ctrls) <= 4 else f"{len(ctrls)} controller units") + ")")
    return f"merged from {len(runs)} runs: " + "; ".join(parts)


_SUITE_RE = re.compile(r"\(suite `([^`]+)`")


def blocks(text: str) -> list[dict]:
    """The leaderboard blocks of ``text``, in order: each ``{"start", "end"}`` (offsets, markers included),
    ``"results"`` (the path its begin marker names, or None) and ``"suite"`` (the suite its head line names,
    or None for a placeholder block).  LeaderboardError for a begin marker without its end marker."""
    out, pos = [], 0
    while (i := text.find(BEGIN, pos)) >= 0:
        j = text.find(END, i)
        if j < 0:
            raise LeaderboardError(f"the leaderboard block at line {text[:i].count(chr(10)) + 1} has no end marker "
                                   f"{END}")
        m, s = _BEGIN_RE.match(text, i), _SUITE_RE.search(text, i, j)
        out.append({"start": i, "end": j + len(END), "results": m.group(1) if m else None,
                    "suite": s.group(1) if s else None})
        pos = j + len(END)
    return out


def replace_block(text: str, block: str, suite: str | None = None) -> str:
    """``text`` with one leaderboard block (begin marker to end marker) replaced by ``block``: the block of
    ``suite`` (the suite its head line names), else the first placeholder block (markers with nothing between
    them that names a suite); with ``suite=None``, the first block.  A README holds one block per suite."""
    found = blocks(text)
    if not found:
        raise LeaderboardError(f"no leaderboard block ({BEGIN} ... {END}) in the file")
    if suite is None:
        b = found[0]
    else:
        b = next((b for b in found if b["suite"] == suite), None) or next((b for b in found if b["suite"] is None),
                                                                            None)
        if b is None:
            raise LeaderboardError(f"no leaderboard block of suite {suite!r} in the file (its blocks: "
                                   f"{[b['suite'] for b in found]}); add the two markers `{BEGIN} results=none -->` "
                                   f"and `{END}` where it should go")
    return text[:b["start"]] + block + text[b["end"]:]


def check_block(text: str, load, start: int = 0) -> tuple[str, str | None]:
    """Check every number of ``text``'s leaderboard block (the first at or after offset ``start``) against the
    results its begin marker names.

    ``load(path) -> doc`` reads a results file.  Returns ``(results path, None)`` when every number
    matches, else ``(results path, message)`` naming the first mismatch (line, the number printed, the
    number the results give).
    """
    m = _BEGIN_RE.search(text, start)
    j = text.find(END, m.start()) if m else -1
    if m is None or j < m.start():
        raise LeaderboardError(f"no leaderboard block ({BEGIN} results=PATH --> ... {END}) in the file")
    path = m.group(1)
    have = text[m.start():j]
    first_line = text[:m.start()].count("\n") + 1
    doc = load(path)
    want = markdown(tables(doc), heading="####")
    got_rows = [(first_line + k, ln) for k, ln in enumerate(have.splitlines()) if ln.startswith("|")]
    want_rows = [ln for ln in want.splitlines() if ln.startswith("|")]
    if len(got_rows) != len(want_rows):
        return path, f"the block has {len(got_rows)} table lines, the results give {len(want_rows)}"
    for (line_no, got), exp in zip(got_rows, want_rows):
        g, w = _NUM_RE.findall(got), _NUM_RE.findall(exp)
        for k in range(max(len(g), len(w))):
            a = g[k] if k < len(g) else "(nothing)"
            b = w[k] if k < len(w) else "(nothing)"
            if a != b:
                row = got.split("|")[2].strip() if got.count("|") > 2 else got
                return path, f"line {line_no} (row {row!r}): {a} where {path} gives {b}"
        if got.strip() != exp.strip():
            return path, f"line {line_no}: the text differs from what {path} gives: {exp.strip()!r}"
    return path, None

