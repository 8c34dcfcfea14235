"""Inside and held-out scores of a robustness run: the generalization protocol applied to its results.

Usage::

    python -m eval.stats.generalization RUN_DIR [--out FILE]

``RUN_DIR`` is a ``python -m eval --suite robustness`` (or ``robustness-fresh``) output folder (its
``results.csv``; the suite is the one its ``results.json`` names).  Each
condition of a task is *inside* or *held out* by :func:`envs.randomization.covers` against the task's
shipped training ranges (the ``randomize`` block of ``agents/hyperparams/randomized/*.yml``, one per
task: docs/statistics.md, "Generalization: inside and held-out conditions").  Every controller of the
task is split the same way: a randomized agent's gap (inside − held out) is read against the baselines'
and the nominal-only agents', which had no training ranges.

Per controller and side: the success fraction over the side's episodes (each condition's success rate
weighted by its episodes), the mean over criteria of the per-criterion fractions (the suite's overall
score restricted to the side), and on the arm the median ratio of a condition's RMS error to the
controller's nominal RMS error (1 = held its nominal accuracy).  A markdown table per task is printed
(and written to ``--out``).
"""
from __future__ import annotations

import argparse
import csv
import json
import statistics
import sys
from pathlib import Path

import yaml

from envs.files import atomic_write
from envs.randomization import ONE_FACTOR_KEYS, covers

from ..run.suites import get_suite, robustness_suites

__all__ = ["RANGES_DIR", "shipped_ranges", "split", "summarize", "main"]

RANGES_DIR = Path(__file__).resolve().parents[2] / "agents" / "hyperparams" / "randomized"


def shipped_ranges(env_id: str, folder: Path = RANGES_DIR) -> tuple[dict, dict]:
    """(randomize spec, the recipe's other env kwargs) of a task's shipped randomized recipes.

    Raises ValueError when the task has none or two recipes disagree on the ranges.
    """
    found = []
    for path in sorted(Path(folder).glob("*.yml")):
        doc = yaml.safe_load(path.read_text()) or {}
        if env_id in doc and "randomize" in (doc[env_id].get("env_kwargs") or {}):
            found.append((path.name, doc[env_id]["env_kwargs"]))
    if not found:
        raise ValueError(f"no randomized recipe for {env_id!r} in {folder}")
    # the ranges, whether drawn all at once or one factor at a time (one_factor): the suite's conditions move
    # one quantity each (the disturbance's amplitude and frequency together), so both split them alike
    specs = {json.dumps(_ranges_only(kw["randomize"]), sort_keys=True) for _, kw in found}
    if len(specs) > 1:
        raise ValueError(f"{env_id}: the randomized recipes {[n for n, _ in found]} train on different ranges")
    return _ranges_only(found[0][1]["randomize"]), found[0][1]


def _ranges_only(spec: dict) -> dict:
    return {k: v for k, v in spec.items() if k not in ONE_FACTOR_KEYS}


def split(env_id: str, conditions: list[dict], base: dict, folder: Path = RANGES_DIR) -> dict[str, bool]:
    """{condition name: inside?} for a scenario's conditions (kwargs merged over ``base``)."""
    from ..run.suites import merge_kwargs
    ranges, train = shipped_ranges(env_id, folder)
    return {c["name"]: covers(ranges, merge_kwargs(base, c["kwargs"]), env_id, train_kwargs=train)
            for c in conditions}


def summarize(run_dir: str | Path) -> dict[str, list[dict]]:
    """{task: [one row per controller]} of a robustness run's inside / held-out scores."""
    path = Path(run_dir) / "results.csv"
    if not path.is_file():
        raise ValueError(f"{run_dir}: no results.csv (not a python -m eval output folder)")
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    suite = _suite_of(Path(run_dir))
    out: dict[str, list[dict]] = {}
    for sc in get_suite(suite)["scenarios"]:
        inside = split(sc["env_id"], sc["conditions"], sc["base"])
        crit = {c["name"]: c["criteria"] for c in sc["conditions"]}
        mine = [r for r in rows if r["scenario"] == sc["name"]]
        if mine and any(r["condition"] not in inside for r in mine):
            raise ValueError(f"{path}: conditions other than the {suite} suite's (a --condition run?)")
        for ctrl in dict.fromkeys(r["controller"] for r in mine):
            rs = {r["condition"]: r for r in mine if r["controller"] == ctrl}
            row = {"controller": ctrl, "kind": next(iter(rs.values()))["kind"]}
            nominal = float(rs["nominal"]["rms_error_deg_mean"]) if "nominal" in rs and sc["env_id"].startswith(
                "TwoLink") else None
            for side, want in (("inside", True), ("held_out", False)):
                conds = [c for c in rs if inside[c] == want]
                n = sum(int(rs[c]["episodes"]) for c in conds)
                row[f"{side}_conditions"] = len(conds)
                row[f"{side}_success"] = (sum(float(rs[c]["success_rate_mean"]) * int(rs[c]["episodes"])
                                              for c in conds) / n) if n else None
                per = {}
                for c in conds:
                    for k in crit[c]:
                        per.setdefault(k, []).append(float(rs[c]["success_rate_mean"]))
                row[f"{side}_criteria"] = {k: statistics.mean(v) for k, v in per.items()}
                row[f"{side}_overall"] = statistics.mean(row[f"{side}_criteria"].values()) if per else None
                if nominal:
                    row[f"{side}_error_ratio_median"] = statistics.median(
                        float(rs[c]["rms_error_deg_mean"]) / nominal for c in conds) if conds else None
            if row["inside_overall"] is not None and row["held_out_overall"] is not None:
                row["gap"] = row["inside_overall"] - row["held_out_overall"]
            out.setdefault(sc["env_id"], []).append(row)
    return out


def _suite_of(run_dir: Path) -> str:
    """The suite a run folder's results.json names (``robustness`` for a folder without one); ValueError for a
    suite with no robustness criteria."""
    path = run_dir / "results.json"
    suite = json.loads(path.read_text()).get("suite", "robustness") if path.is_file() else "robustness"
    if suite not in robustness_suites():
        raise ValueError(f"{run_dir}: a {suite!r} run; the inside / held-out split is of the "
                         f"{list(robustness_suites())} suites' runs")
    return suite


def _fmt(v) -> str:
    return "" if v is None else f"{v:.3g}" if isinstance(v, float) else str(v)


def markdown(summary: dict[str, list[dict]]) -> str:
    lines = []
    for env_id, rows in summary.items():
        arm = env_id.startswith("TwoLink")
        head = ["controller", "kind", "inside overall", "held-out overall", "gap", "inside success",
                "held-out success"] + (["inside error ratio (median)", "held-out error ratio (median)"] if arm else [])
        lines += [f"### {env_id} ({rows[0]['inside_conditions']} inside, {rows[0]['held_out_conditions']} held out)",
                  "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for r in rows:
            vals = [r["controller"], r["kind"], r["inside_overall"], r["held_out_overall"], r.get("gap"),
                    r["inside_success"], r["held_out_success"]]
            if arm:
                vals += [r.get("inside_error_ratio_median"), r.get("held_out_error_ratio_median")]
            lines.append("| " + " | ".join(_fmt(v) for v in vals) + " |")
        lines.append("")
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m eval.stats.generalization", description=__doc__.split("\n\n")[0])
    p.add_argument("run_dir", help="a python -m eval --suite robustness (or robustness-fresh) output folder")
    p.add_argument("--out", default=None, help="also write the markdown here")
    a = p.parse_args(argv)
    try:
        text = markdown(summarize(a.run_dir))
    except ValueError as e:
        raise SystemExit(f"python -m eval.stats.generalization: {e}") from None
    print(text)
    if a.out:
        atomic_write(a.out, text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
