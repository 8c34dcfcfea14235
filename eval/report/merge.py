"""One leaderboard from several robustness runs: :func:`merge` joins the runs' leaderboard inputs.

A robustness run scores each controller on every condition with the suite's own evaluation seeds
(``eval/seeds.json``), and each job is self-contained (its own envs, seeds and controller), so a
controller's records do not depend on which other controllers ran beside it.  A new agent group can
therefore join a committed leaderboard by running the suite for that group alone and merging the two
results: the merged tables equal those of one run of all the controllers (``tests/test_merge.py``
checks this on real runs), at the cost of the new group's episodes only.

What must agree, or :class:`MergeError` names it: the suite (name and description), the arm's success
rule, the generalization split per task, and per task every condition (scenario, name, criteria, grid,
inside or held out, engine) with its evaluation seeds; the library versions (``versions``: another
numpy or torch could move the numbers, so runs made with different ones are not joined).  A controller
may appear in one run only, unless ``replace`` takes it from the later run (a group re-scored with more
training seeds).  The commits may differ: each run's commit, start time, timing and
controllers are kept in ``merged_from``, and the leaderboard's header names them all
(:func:`eval.report.leaderboard.provenance`).
"""
from __future__ import annotations

import copy
from typing import Iterable

from .leaderboard import LeaderboardError, inputs

__all__ = ["MergeError", "merge", "sources"]

#: top-level fields that must be equal in every run merged
SAME = ("suite", "description", "arm_success", "seeds_file", "versions")


class MergeError(LeaderboardError):
    """Runs that cannot be joined into one leaderboard (the field or controller that differs is named)."""


def sources(doc: dict) -> list[dict]:
    """The runs a leaderboard inputs doc comes from: its ``merged_from`` list, or the doc itself as one run."""
    if doc.get("merged_from"):
        return copy.deepcopy(doc["merged_from"])
    return [{"git": doc.get("git"), "timing": doc.get("timing"),
             "controllers": {t: [u["key"] for u in us] for t, us in (doc.get("controllers") or {}).items() if us}}]


def _conditions(doc: dict) -> dict[str, dict[tuple, dict]]:
    """Per task, per controller, its conditions: (scenario, name) -> what must agree across runs."""
    out: dict[str, dict[str, dict]] = {}
    for r in doc["records"]:
        c = r["condition"]
        key = (r["scenario"], c["name"])
        what = {"criteria": list(c.get("criteria") or []), "grid": c.get("grid"), "inside": c.get("inside"),
                "engine": (c.get("kwargs") or {}).get("engine"), "integrator": (c.get("kwargs") or {}).get("integrator"),
                "eval_seeds": list(r["eval_seeds"])}
        out.setdefault(r["task"], {}).setdefault(r["controller"], {})[key] = what
    return out


def _task_conditions(per_ctrl: dict[str, dict], label: str) -> dict[tuple, dict]:
    """The one condition set the controllers of a task share in a run (a run is one suite)."""
    first = None
    for ctrl, conds in per_ctrl.items():
        if first is None:
            first = (ctrl, conds)
        elif conds != first[1]:
            raise MergeError(f"{label}: controllers {first[0]!r} and {ctrl!r} were not scored on the same conditions")
    return first[1] if first else {}


def _drop(out: dict, merged_from: list[dict], task: str, ctrl: str) -> None:
    """Remove controller ``ctrl`` of ``task`` from a merge in progress: its records, its unit and its name in
    the source run that held it."""
    out["records"] = [r for r in out["records"] if not (r["task"] == task and r["controller"] == ctrl)]
    out["controllers"][task] = [u for u in out["controllers"].get(task, []) if u["key"] != ctrl]
    for src in merged_from:
        keys = (src.get("controllers") or {}).get(task)
        if keys and ctrl in keys:
            src["controllers"][task] = [k for k in keys if k != ctrl]


def merge(docs: Iterable[tuple[str, dict]], replace: bool = False) -> dict:
    """Leaderboard inputs (:func:`eval.report.leaderboard.inputs`) of several robustness runs joined into one.

    Parameters
    ----------
    docs : iterable of (label, doc)
        Each ``doc`` a ``python -m eval --suite robustness`` results doc, its leaderboard inputs, or an
        earlier merge; ``label`` names it in errors (its path).  The first is the base: its fields are
        kept, the others' records and controllers are added after its own.
    replace : bool
        A controller that an earlier run holds too is taken from the later run and the earlier one's records
        of it are dropped (a group re-scored with more training seeds; each dropped controller is named in
        its new run's ``merged_from`` entry, ``"replaced"``).  Without it such a controller is refused.

    Returns
    -------
    dict
        Leaderboard inputs holding every run's records, ``controllers`` joined per task, and
        ``merged_from``: each run's commit, timing and controllers (:func:`sources`).

    Raises
    ------
    MergeError
        Fewer than two runs, or runs that disagree on what :data:`SAME` lists, the generalization split,
        a task's conditions or their evaluation seeds, or that share a controller (without ``replace``).
    """
    docs = [(str(label), inputs(d)) for label, d in docs]
    if len(docs) < 2:
        raise MergeError(f"merging needs at least two runs, got {len(docs)}")
    (base_label, base), rest = docs[0], docs[1:]
    out = copy.deepcopy(base)
    merged_from = sources(base)
    conds = {t: _task_conditions(pc, base_label) for t, pc in _conditions(base).items()}
    owner = {(t, c): base_label for t, pc in _conditions(base).items() for c in pc}
    for label, d in rest:
        for k in SAME:
            if d.get(k) != base.get(k):
                diff = k
                if k == "versions":
                    a, b = base.get(k) or {}, d.get(k) or {}
                    diff = "versions (" + ", ".join(f"{p} {a.get(p)} against {b.get(p)}" for p in sorted(set(a) | set(b))
                                                    if a.get(p) != b.get(p)) + ")"
                raise MergeError(f"{label} and {base_label} differ in {diff}: only runs of one suite, made with the "
                                 "same libraries, are merged")
        for t, status in (d.get("generalization") or {}).items():
            if t in (base.get("generalization") or {}) and base["generalization"][t] != status:
                raise MergeError(f"{label} and {base_label} split {t} differently ({status!r} against "
                                 f"{base['generalization'][t]!r})")
        for t, pc in _conditions(d).items():
            mine = _task_conditions(pc, label)
            if t in conds and mine != conds[t]:
                ours, theirs = set(mine), set(conds[t])
                what = (f"conditions only in {label}: {sorted(n for _, n in ours - theirs)}" if ours - theirs else
                        f"conditions only in {base_label}: {sorted(n for _, n in theirs - ours)}" if theirs - ours else
                        "condition " + next(f"{n!r} ({', '.join(f for f in mine[(s, n)] if mine[(s, n)][f] != conds[t][(s, n)][f])})"
                                            for (s, n) in mine if mine[(s, n)] != conds[t][(s, n)]))
                raise MergeError(f"{label} and {base_label} ran {t} differently: {what} (episodes, seeds, criteria "
                                 "and the split must agree)")
            conds.setdefault(t, mine)
        replaced: dict[str, list[str]] = {}
        for t, pc in _conditions(d).items():
            for c in pc:
                if (t, c) in owner:
                    if not replace:
                        raise MergeError(f"controller {c!r} ({t}) is in both {owner[(t, c)]} and {label}: a "
                                         "controller joins a leaderboard from one run (--replace takes the later "
                                         "run's)")
                    _drop(out, merged_from, t, c)
                    replaced.setdefault(t, []).append(c)
                owner[(t, c)] = label
        out["records"] += d["records"]
        for t, us in (d.get("controllers") or {}).items():
            out.setdefault("controllers", {}).setdefault(t, []).extend(us)
        for t, status in (d.get("generalization") or {}).items():
            out.setdefault("generalization", {}).setdefault(t, status)
        new_sources = sources(d)
        if replaced:
            new_sources[-1]["replaced"] = replaced
        merged_from += new_sources
    merged_from = [m for m in merged_from if any((m.get("controllers") or {}).values())]   # runs left with none
    out["seeds"] = sorted({s for r in out["records"] for s in r["eval_seeds"]})
    out["merged_from"] = merged_from
    for k in ("git", "timing"):  # per run in merged_from; a single value would name one run only
        out.pop(k, None)
    out["note"] = ("the leaderboard's inputs of several python -m eval results (eval.report.merge.merge; "
                   "each run's commit and timing in merged_from)")
    return out
