"""``python -m eval.tools.envelope``: the ceiling of everything measured, condition by condition.

Usage::

    python -m eval.tools.envelope [RESULTS ...] [--task TASK] [--families FAMILY ...] [--below FRACTION]
                                  [--replace] [--json OUT]

``RESULTS`` are robustness results as :mod:`eval.tools.leaderboard` reads them (:func:`eval.tools.leaderboard.load`:
a ``python -m eval --suite robustness`` (or ``robustness-fresh``) output folder, its ``results.json``, or a
leaderboard inputs file); default :data:`DEFAULT_INPUTS`, the two committed leaderboards' inputs.  The inputs of one
suite are joined as the leaderboard joins them (:func:`eval.report.merge.merge`, ``--replace`` as there); the
inputs of different suites are not joinable (their conditions differ) and are reported one suite after the other.

Per suite and task (``--task``: ``DoublePendulumBalance-v0`` / ``pendulum``, ``TwoLinkArmTracking-v0`` / ``arm``;
default both) over the controllers of the leaderboard's ``--families`` (the names it prints,
:data:`eval.report.leaderboard.FAMILIES`, from :func:`eval.report.leaderboard.family`; default every family):

* **the envelope**: per condition (scenario × condition name, the grid's cells without criteria included) the
  best success fraction any of the controllers reached there, which controllers reached it (every one at that
  fraction: ties), and how many of them ran it.  A condition's success fraction is the mean of its record's
  ``per_episode.success`` (every training seed and episode).
* **the envelope's scores**: its overall score, inside and held out, and per criterion, computed by the
  leaderboard's one definition, :func:`eval.stats.metrics.criterion_intervals` (a criterion's success fraction
  pools its conditions; the overall score is the mean over criteria; the leaderboard's inside / held-out score is
  the same on each side's conditions alone, the side marked by :func:`eval.report.leaderboard.mark_split`; a
  condition belongs to any number of criteria, a grid cell with ``criteria: []`` to none and to neither side).  Each
  condition enters as its envelope fraction written as a row of 0/1 outcomes of one common length, so that every
  condition weighs the same in its criteria, as every condition of one controller does (one controller's records
  all hold the same training seeds × episodes).  Beside them the **best single controller**'s: the top row of the
  leaderboard (:func:`eval.report.leaderboard.tables`, sorted by overall score, then IQM) among those families, its
  numbers the leaderboard's own; the difference is what the best single controller leaves on the table.  The
  envelope's scores are point values: the best of many controllers per condition is biased upwards (every
  controller's noise is maximized over), so no interval is given and the envelope is a ceiling, not a controller.
* **what was reached at all**: the same scores with every condition that some controller balanced in at least one
  episode counted as held in every episode, and the others (balanced by nobody) as lost: the most a controller
  could score without holding anything no controller has held.
* **the conditions no controller holds**: envelope below ``--below`` (default 0.5), with their criteria and side.

Markdown to stdout; ``--json OUT`` also writes everything (atomically, :func:`envs.files.write_json_atomic`).  The
CPU and wall seconds come last.  Bad input (a missing file, a file without records, an unknown family or task)
prints ``error: ...`` and exits with status 2.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from fractions import Fraction

import numpy as np

from envs.files import write_json_atomic

from ..report.leaderboard import FAMILIES, TASK_SHORT, TASK_TITLE, LeaderboardError, inputs, tables
from ..report.merge import merge
from ..stats.metrics import criterion_intervals
from . import leaderboard as LB

__all__ = ["EnvelopeError", "DEFAULT_INPUTS", "read", "condition_fraction", "scores", "task_envelope", "report",
           "markdown", "main"]

#: the committed leaderboards' inputs (the README's two blocks: suites ``robustness`` and ``robustness-fresh``)
DEFAULT_INPUTS = ("docs/data/leaderboard-robustness.json", "docs/data/leaderboard-robustness-fresh.json")
#: names listed in a markdown cell before "+ N more" (the JSON lists every holder)
_NAMES_SHOWN = 5


class EnvelopeError(ValueError):
    """Input the envelope cannot be made from (the file, family, task or argument is named)."""


# ------------------------------------------------------------------ input
def read(paths, replace: bool = False) -> list[dict]:
    """The leaderboard inputs of ``paths``, one doc per suite (in the order the suites first appear).

    Parameters
    ----------
    paths : sequence of str or Path
        Run folders, results files or leaderboard inputs files (:func:`eval.tools.leaderboard.load`; a relative
        path from the cwd, else from the repository root).
    replace : bool
        In a merge of one suite's inputs, a controller of a later file replaces the earlier file's
        (:func:`eval.report.merge.merge`).

    Returns
    -------
    list of dict
        Per suite its leaderboard inputs (:func:`eval.report.leaderboard.inputs`), several files of one suite
        merged; each with ``"sources"``, the paths it was read from.

    Raises
    ------
    EnvelopeError
        A path that does not exist or holds no results, a file that is not a robustness results doc (no records,
        no criteria, no per-episode success), runs of one suite that do not merge.
    """
    if not paths:
        raise EnvelopeError("no results given")
    by_suite: dict = {}
    for path in paths:
        try:
            doc = LB.load(path)
            if not isinstance(doc, dict):
                raise LeaderboardError(f"a JSON {type(doc).__name__}, not a results doc")
            doc = inputs(doc)
        except LeaderboardError as e:
            raise EnvelopeError(f"{path}: {e}") from None
        by_suite.setdefault(doc.get("suite"), []).append((str(path), doc))
    out = []
    for suite, docs in by_suite.items():
        if len(docs) > 1:
            try:
                doc = merge(docs, replace=replace)
            except LeaderboardError as e:
                raise EnvelopeError(str(e)) from None
        else:
            if replace:
                raise EnvelopeError(f"--replace takes effect in a merge of one suite's results; suite {suite!r} "
                                    f"has one file ({docs[0][0]})")
            doc = docs[0][1]
        out.append(dict(doc, sources=[p for p, _ in docs]))
    return out


# ------------------------------------------------------------------ the envelope
def condition_fraction(record: dict) -> Fraction:
    """A record's success fraction, exact: the successes of its ``per_episode.success`` over its values (every
    training seed and episode).  EnvelopeError for values other than 0 and 1."""
    x = np.asarray(record["per_episode"]["success"], dtype=np.float64)
    if x.size == 0 or not np.all((x == 0) | (x == 1)):
        raise EnvelopeError(f"{record['controller']} on {record['condition']['name']}: per_episode success values "
                            "must be 0 or 1")
    return Fraction(int(x.sum()), int(x.size))


def scores(conditions: list[dict], criteria=None) -> dict | None:
    """The leaderboard's scores of conditions given by their success fractions.

    Parameters
    ----------
    conditions : list of ``{"criteria": [names], "fraction": Fraction}``
        The conditions (those without criteria count in none).
    criteria : list of str, optional
        The criteria to report, in order (default: every one named).

    Returns
    -------
    dict or None
        ``{"overall": float, "criteria": {name: float}}``, the point values of
        :func:`eval.stats.metrics.criterion_intervals` (the leaderboard's definition) on the conditions, each a
        row of 0/1 outcomes of one common length (the least common multiple of the fractions' denominators) holding
        its fraction exactly, so that every condition weighs the same, as one controller's conditions do; None when
        no condition has a criterion.  Its intervals are not kept: a maximum over controllers has none of its own.
    """
    conds = [c for c in conditions if c["criteria"]]
    if not conds:
        return None
    width = math.lcm(*(Fraction(c["fraction"]).denominator for c in conds))
    rows = []
    for c in conds:
        k = Fraction(c["fraction"]) * width
        rows.append({"criteria": c["criteria"], "success": [[1.0] * int(k) + [0.0] * (width - int(k))]})
    ci = criterion_intervals(rows, criteria, n_boot=1)    # one resample: only the point values are read
    if ci["overall"] is None:
        return None
    return {"overall": ci["overall"]["mean"], "criteria": {c: v["mean"] for c, v in ci["criteria"].items()}}


def _side(cond: dict) -> str | None:
    """"inside" / "held out" / None (no criteria, or a task without a split)."""
    if not cond["criteria"] or cond.get("inside") is None:
        return None
    return "inside" if cond["inside"] else "held out"


def task_envelope(records: list[dict], table: dict, families=None, controllers=None) -> dict | None:
    """The envelope of one task (see the module docstring).

    Parameters
    ----------
    records : list of dict
        The leaderboard inputs' records (any task: those of ``table["task"]`` are read).
    table : dict
        The leaderboard's table of the task (one entry of :func:`eval.report.leaderboard.tables`).
    families : collection of str, optional
        Only the controllers of these families (default every one).
    controllers : collection of str, optional
        Only these controllers (default every one of ``families``).

    Returns
    -------
    dict or None
        ``task``, ``families``, ``controllers`` (considered, in leaderboard order), ``criteria``, ``split``,
        ``envelope`` (``overall``, ``inside``, ``held_out``, ``gap``, ``criteria``, ``reached``: the overall,
        inside and held-out scores of every condition anyone balanced once counted as held), ``best`` (the same of the top
        considered leaderboard row, with ``controller`` and ``family``), ``conditions`` (per condition
        ``scenario``, ``name``, ``criteria``, ``grid`` (a cell of the disturbance grid), ``inside`` (True, False,
        None without criteria or split), ``side``, ``best`` (the envelope), ``held_by`` (every controller at that
        fraction, in leaderboard order; empty where it is 0: nobody holds anything), ``controllers`` (how many of
        them ran it), ``fractions`` (each one's)); None when no controller is considered.
    """
    task = table["task"]
    rows = [x for x in table["rows"] if (families is None or x["family"] in families)
            and (controllers is None or x["controller"] in controllers)]
    if not rows:
        return None
    order = {x["controller"]: i for i, x in enumerate(rows)}
    conds: dict = {}
    for r in records:
        if r["task"] != task or r["controller"] not in order:
            continue
        c = r["condition"]
        e = conds.setdefault((r["scenario"], c["name"]), {
            "scenario": r["scenario"], "name": c["name"], "criteria": [k for k in c["criteria"] if k != "custom"],
            "inside": c.get("inside") if c["criteria"] else None, "grid": bool(c.get("grid")), "fractions": {}})
        e["fractions"][r["controller"]] = condition_fraction(r)
    out_conds = []
    for e in conds.values():
        best = max(e["fractions"].values())
        held = sorted((k for k, v in e["fractions"].items() if v == best), key=order.get) if best > 0 else []
        out_conds.append({"scenario": e["scenario"], "name": e["name"], "criteria": e["criteria"], "grid": e["grid"],
                          "inside": e["inside"], "side": _side(e), "fraction": best, "best": float(best),
                          "held_by": held, "controllers": len(e["fractions"]),
                          "fractions": {k: float(e["fractions"][k]) for k in sorted(e["fractions"], key=order.get)}})
    crit = table["criteria"]
    env = scores(out_conds, crit) or {"overall": None, "criteria": {}}
    split = table["split"]
    for key, want in (("inside", True), ("held_out", False)):
        side = scores([c for c in out_conds if c["inside"] is want]) if split else None
        env[key] = side["overall"] if side else None
    env["gap"] = None if None in (env["inside"], env["held_out"]) else env["inside"] - env["held_out"]
    # every condition some controller balanced in at least one episode, held in all: the ceiling of what was reached
    reached = [dict(c, fraction=Fraction(int(c["fraction"] > 0))) for c in out_conds]
    env["reached"] = {"overall": (scores(reached, crit) or {}).get("overall")}
    for key, want in (("inside", True), ("held_out", False)):
        side = scores([c for c in reached if c["inside"] is want]) if split else None
        env["reached"][key] = side["overall"] if side else None
    top = rows[0]
    sp = top["split"] or {}
    best = {"controller": top["controller"], "family": top["family"], "runs": top["runs"],
            "overall": top["overall"]["mean"], "inside": sp.get("inside"), "held_out": sp.get("held_out"),
            "gap": sp.get("gap"), "criteria": {c: v["mean"] for c, v in top["criteria"].items()}}
    for c in out_conds:
        del c["fraction"]
    return {"task": task, "families": sorted({x["family"] for x in rows}, key=FAMILIES.index),
            "controllers": [x["controller"] for x in rows], "criteria": crit, "split": split,
            "envelope": env, "best": best, "conditions": out_conds}


def _task_id(name: str, tasks) -> str:
    short = {v: k for k, v in TASK_SHORT.items()}
    t = short.get(name, name)
    if t not in tasks:
        held = f"{sorted(tasks)} (or {sorted(TASK_SHORT[k] for k in tasks if k in TASK_SHORT)})"
        if t in TASK_SHORT:
            raise EnvelopeError(f"no records of task {t} in the results: they hold {held}")
        raise EnvelopeError(f"unknown task {name!r}: the results hold {held}")
    return t


def report(docs: list[dict], task: str | None = None, families=None, below: float = 0.5) -> dict:
    """The envelope of every suite's tasks of :func:`read`'s ``docs``; JSON-ready.

    Parameters
    ----------
    docs : list of dict
        Leaderboard inputs, one per suite (:func:`read`).
    task : str, optional
        One task (its id or its short name, ``pendulum`` / ``arm``); default every task.
    families : sequence of str, optional
        The leaderboard families considered (default all).
    below : float
        A condition is unheld when its envelope is below this fraction.

    Returns
    -------
    dict
        ``{"families", "below", "suites": [{"suite", "sources", "tasks": [task_envelope + "unheld"]}]}``.

    Raises
    ------
    EnvelopeError
        An unknown family or task, a threshold outside [0, 1], no considered controller on any task.
    """
    if families is not None:
        families = list(dict.fromkeys(families))
        bad = [f for f in families if f not in FAMILIES]
        if bad or not families:
            raise EnvelopeError(f"unknown family {bad[0] if bad else ''!r}: the leaderboard's families are "
                                f"{', '.join(repr(f) for f in FAMILIES)}")
    if not 0 <= below <= 1:
        raise EnvelopeError(f"--below is a success fraction in [0, 1], got {below}")
    all_tasks = {r["task"] for d in docs for r in d["records"]}
    want = _task_id(task, all_tasks) if task is not None else None
    out = {"families": families, "below": below, "suites": []}
    found = 0
    for d in docs:
        tasks = []
        for t in tables(d):
            if want is not None and t["task"] != want:
                continue
            e = task_envelope(d["records"], t, families)
            if e is None:
                tasks.append({"task": t["task"], "controllers": [], "note": "no controller of the families"})
                continue
            found += 1
            e["unheld"] = [c["name"] for c in e["conditions"] if c["best"] < below]
            tasks.append(e)
        out["suites"].append({"suite": d.get("suite"), "sources": d.get("sources", []), "tasks": tasks})
    if not found:
        raise EnvelopeError(f"no controller of the families {families} on "
                            + (f"{want}" if want else "any task") + " of the results")
    return out


# ------------------------------------------------------------------ markdown
def _f(v) -> str:
    return "–" if v is None else f"{v:.2f}"


def _criteria(c: dict) -> str:
    return ", ".join(c["criteria"]) or ("none (a grid cell)" if c["grid"] else "none")


def _names(names: list[str]) -> str:
    if not names:
        return "nobody (0 everywhere)"
    if len(names) <= _NAMES_SHOWN:
        return ", ".join(names)
    return ", ".join(names[:_NAMES_SHOWN]) + f" + {len(names) - _NAMES_SHOWN} more"


def _label(c: dict, several: bool) -> str:
    return f"{c['scenario']}/{c['name']}" if several else c["name"]


def markdown(rep: dict) -> str:
    """:func:`report` as markdown: per suite and task the scores, the criteria, the unheld conditions, the
    envelope condition by condition."""
    fams = (("the family " if len(rep["families"]) == 1 else "the families ") + ", ".join(
        f"`{f}`" for f in rep["families"])) if rep["families"] else "every family"
    L = []
    for s in rep["suites"]:
        for e in s["tasks"]:
            title = f"## {TASK_TITLE.get(e['task'], e['task'])}: `{e['task']}`, suite `{s['suite']}`"
            if not e["controllers"]:
                L += [title, "", f"No controller of {fams} ran this task.", ""]
                continue
            env, b = e["envelope"], e["best"]
            several = len({c["scenario"] for c in e["conditions"]}) > 1
            L += [title, "",
                  f"From {', '.join(f'`{p}`' for p in s['sources'])}; {len(e['controllers'])} controller"
                  f"{'s' if len(e['controllers']) != 1 else ''} of {fams}. "
                  "The envelope takes per condition the best success fraction any of them reached; its scores are the "
                  "leaderboard's (overall = mean over criteria; inside / held out = the same on each side's "
                  "conditions), point values of a ceiling (no interval: a maximum over controllers). The best single "
                  "controller is the top of the leaderboard among them.", "",
                  "| | overall | inside | held out | gap |", "|---|---|---|---|---|",
                  f"| envelope (best of {len(e['controllers'])} per condition) | **{_f(env['overall'])}** | "
                  f"{_f(env['inside'])} | {_f(env['held_out'])} | {_f(env['gap'])} |",
                  f"| best single controller: {b['controller']} ({b['family']}"
                  + (f", {b['runs']} seeds" if b["runs"] > 1 else "") + f") | **{_f(b['overall'])}** | "
                  f"{_f(b['inside'])} | {_f(b['held_out'])} | {_f(b['gap'])} |"]
            diff = [None if None in (env[k], b[k]) else env[k] - b[k] for k in ("overall", "inside", "held_out")]
            r = env["reached"]
            L += ["| left on the table (envelope − best) | " + " | ".join(_f(v) for v in diff) + " | |",
                  f"| every condition anyone balanced once, held in every episode | {_f(r['overall'])} | "
                  f"{_f(r['inside'])} | {_f(r['held_out'])} | |", ""]
            L += ["| criterion | conditions | envelope | " + b["controller"] + " | difference |",
                  "|---|---|---|---|---|"]
            for c in e["criteria"]:
                n = sum(c in x["criteria"] for x in e["conditions"])
                ev, bv = env["criteria"].get(c), b["criteria"].get(c)
                L.append(f"| {c} | {n} | {_f(ev)} | {_f(bv)} | {_f(None if None in (ev, bv) else ev - bv)} |")
            L.append("")
            unheld = [c for c in e["conditions"] if c["best"] < rep["below"]]
            L += [f"Conditions no controller holds (envelope < {rep['below']:.2f}): {len(unheld)} of "
                  f"{len(e['conditions'])}" + ("." if not unheld else ":"), ""]
            if unheld:
                L += ["| condition | criteria | side | envelope | held by | controllers run |",
                      "|---|---|---|---|---|---|"]
                L += [f"| {_label(c, several)} | {_criteria(c)} | {c['side'] or '–'} | "
                      f"{_f(c['best'])} | {_names(c['held_by'])} | "
                      f"{c['controllers']} |" for c in unheld]
                L.append("")
            L += ["The envelope, condition by condition (held by: every controller at the best fraction):", "",
                  "| condition | criteria | side | envelope | held by | controllers run |", "|---|---|---|---|---|---|"]
            L += [f"| {_label(c, several)} | {_criteria(c)} | {c['side'] or '–'} | "
                  f"{_f(c['best'])} | {_names(c['held_by'])} | {c['controllers']} |" for c in e["conditions"]]
            L.append("")
    return "\n".join(L)


# ------------------------------------------------------------------ command
def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m eval.tools.envelope", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("results", nargs="*", default=list(DEFAULT_INPUTS),
                   help="robustness run folders, results or leaderboard inputs files (default: "
                        + " ".join(DEFAULT_INPUTS) + "); one suite's are merged")
    p.add_argument("--task", default=None, help="one task: its id or pendulum / arm (default both)")
    p.add_argument("--families", nargs="+", default=None, metavar="FAMILY",
                   help="only controllers of these leaderboard families (" + ", ".join(FAMILIES) + "; default all)")
    p.add_argument("--below", type=float, default=0.5, help="list the conditions whose envelope is below this "
                                                            "success fraction (default 0.5)")
    p.add_argument("--replace", action="store_true", help="in a merge, a controller of a later file replaces the "
                                                          "earlier file's (as the leaderboard's --replace)")
    p.add_argument("--json", default=None, metavar="OUT", help="also write the envelope here (JSON)")
    a = p.parse_args(argv)
    t0, c0 = time.time(), time.process_time()
    try:
        rep = report(read(a.results or list(DEFAULT_INPUTS), replace=a.replace), a.task, a.families, a.below)
    except EnvelopeError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(markdown(rep))
    if a.json:
        write_json_atomic(a.json, {"args": vars(a), **rep}, indent=1)
        print(f"wrote {a.json}")
    print(f"{time.time() - t0:.1f} s wall, {time.process_time() - c0:.1f} CPU s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
