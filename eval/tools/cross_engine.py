"""``python -m eval.tools.cross_engine PYBULLET_DIR OTHER_DIR --out DIR``: does a result survive a change of simulator?

Reads the ``results.json`` of two evaluation runs of the same suite, one on PyBullet and one on
another engine (MuJoCo or the analytic engine; the tables name it, "MuJoCo" below stands for it)::

    python -m eval --suite paper --engine pybullet --out runs/paper-pybullet
    python -m eval --suite paper --engine mujoco   --out runs/paper-mujoco     # or --engine analytic
    python -m eval.tools.cross_engine runs/paper-pybullet runs/paper-mujoco --out runs/cross-engine

and writes ``cross_engine.md`` and ``cross_engine.csv`` (atomically) to DIR: every
controller's metrics in both engines side by side (agents trained in PyBullet
included: that column is their sim-to-sim transfer), the difference MuJoCo − PyBullet
with a 95 % interval, and the controllers whose **verdict flips** between engines.

Records are paired on (task, scenario, controller, condition kwargs without
``engine``/``integrator``); unpaired ones are listed, not guessed at.

Difference interval
-------------------
Two methods; the table says which one each row used (its ``Δ from`` column, the
CSV's ``diff_method``):

``paired`` (both records carry ``per_episode``, the matrices *training seeds ×
eval_seeds* that ``python -m eval`` writes, on the same training seeds and
evaluation seeds)
    Δ = MuJoCo − PyBullet per (training seed, evaluation seed) pair: the same
    agent from the same start and disturbance phase in both engines.  Its mean
    and a 95 % percentile bootstrap of the paired differences with
    :func:`eval.stats.metrics.bootstrap_ci` (the two-stage bootstrap: training seeds,
    then episodes within each; seeded, ``eval.stats.metrics.BOOT``).  The pairing
    removes the spread the two runs share (which start is hard, which training
    run is weak), so the interval is usually much narrower than the fallback's
    (about as wide where outcomes swap between engines, e.g. a chaotic
    recovery that succeeds from different starts in each).  A constant
    shift c on every pair gives [c, c]; so does a success rate whose outcomes
    agree on every pair (Δ = 0 exactly, the bootstrap sees no disagreement: it
    says the engines agree on these episodes, not that the success rates are
    known to ±0).
``intervals`` (fallback, results.json from before ``per_episode``, or records
whose seeds differ)
    Built from the two records' intervals: lower = d − √((m_mj − lo_mj)² +
    (hi_pb − m_pb)²), upper = d + √((hi_mj − m_mj)² + (m_pb − lo_pb)²) with
    d = m_mj − m_pb (independent errors).  The episodes are paired in fact, so
    this interval is conservative.

With one episode and one training seed (a deterministic scenario and a baseline)
either interval is the point [d, d]: no uncertainty is measured, the Δ is exact.

Verdicts
--------
* success (where the record has ``success_rate``: the pendulum's "balanced", the arm's
  when its suite scores it): succeeds = success rate ≥ 0.5;
* rank against the best baseline, on the task's primary metric (pendulum: success rate,
  higher is better; arm: RMS tracking error, lower is better): an agent or ``zero``
  "beats the best baseline" when strictly better; a baseline "is the best baseline" when
  none is better.  The table's place column orders all controllers (pendulum ties by
  lower RMS(θ1 − 90°)).

A controller's verdict flips when either differs between the engines.
"""
from __future__ import annotations

import argparse
import csv
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from envs.progress import progress_bar

from ..stats.metrics import BOOT, bootstrap_ci
from ..report.files import write_text

__all__ = ["CrossEngineError", "Args", "OTHER_ENGINES", "other_engine", "load", "pair", "diff_interval", "paired_diff", "compare", "markdown", "csv_text", "main"]

ENGINE_KEYS = ("engine", "integrator")
OTHER_ENGINES = {"mujoco": "MuJoCo", "analytic": "analytic"}   # engines the PyBullet run is compared with, as shown
SHOWN = {  # the metrics of the markdown table, per task (the CSV has all)
    "DoublePendulumBalance-v0": ("success_rate", "rms_theta1_deg", "stop_contacts", "torque_rms"),
    "TwoLinkArmTracking-v0": ("rms_error_deg", "max_error_deg", "torque_rms"),
}


class CrossEngineError(Exception):
    """Bad input: a missing or unreadable results.json, or two runs that cannot be compared."""


@dataclass(frozen=True)
class Args:
    pybullet_dir: Path
    mujoco_dir: Path
    out: Path
    quiet: bool = False


def load(folder: Path) -> dict:
    path = Path(folder) / "results.json"
    if not path.is_file():
        raise CrossEngineError(f"{path}: not found (give the --out folder of a `python -m eval` run)")
    try:
        doc = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise CrossEngineError(f"{path}: not readable JSON: {e}") from e
    if not isinstance(doc, dict) or not isinstance(doc.get("records"), list):
        raise CrossEngineError(f"{path}: no 'records' list: not a results.json of `python -m eval`")
    return doc


def _engine_of(rec: dict) -> str:
    return rec.get("engine") or rec["condition"]["kwargs"].get("engine") or "pybullet"


def other_engine(doc: dict) -> str:
    """The one engine of the second run's records (one of :data:`OTHER_ENGINES`), or CrossEngineError."""
    engines = sorted({_engine_of(r) for r in doc["records"]})
    if len(engines) != 1 or engines[0] not in OTHER_ENGINES:
        raise CrossEngineError(f"expected only engine {' or '.join(map(repr, OTHER_ENGINES))} in the second run, "
                               f"found {engines} (run `python -m eval ... --engine mujoco` or `--engine analytic`)")
    return engines[0]


def _key(rec: dict) -> tuple:
    kw = {k: v for k, v in rec["condition"]["kwargs"].items() if k not in ENGINE_KEYS}
    return rec["task"], rec["scenario"], rec["controller"], json.dumps(kw, sort_keys=True, default=str)


def pair(pb: dict, mj: dict) -> tuple[list[tuple[dict, dict]], list[str]]:
    """Records paired across the runs, and notes on what could not be paired."""
    if pb.get("suite") != mj.get("suite"):
        raise CrossEngineError(f"the runs are of different suites: {pb.get('suite')!r} and {mj.get('suite')!r}")
    engines = {_engine_of(r) for r in pb["records"]}
    if engines != {"pybullet"}:
        raise CrossEngineError(f"expected only engine 'pybullet' in the first run, found {sorted(engines)} "
                               f"(run `python -m eval ... --engine pybullet`)")
    eng = OTHER_ENGINES[other_engine(mj)]
    a = {_key(r): r for r in pb["records"]}
    b = {_key(r): r for r in mj["records"]}
    pairs = [(a[k], b[k]) for k in a if k in b]
    notes = [f"only in the PyBullet run: {k[:3]} {k[3]}" for k in a if k not in b]
    notes += [f"only in the {eng} run: {k[:3]} {k[3]}" for k in b if k not in a]
    if not pairs:
        raise CrossEngineError("no record of one run matches one of the other (same task, scenario, controller "
                               "and condition kwargs apart from engine): were they run with the same conditions?")
    return pairs, notes


def diff_interval(p: dict, m: dict) -> tuple[float, float, float]:
    """MuJoCo − PyBullet and its interval from the two bootstrap intervals (fallback, module docstring)."""
    d = m["mean"] - p["mean"]
    lo = d - math.hypot(m["mean"] - m["ci_low"], p["ci_high"] - p["mean"])
    hi = d + math.hypot(m["ci_high"] - m["mean"], p["mean"] - p["ci_low"])
    return d, lo, hi


def _per_episode_key(metric: str) -> str:
    return "success" if metric == "success_rate" else metric


def _paired_matrix(p: dict, m: dict, metric: str):
    """MuJoCo − PyBullet per (training seed, eval seed), or None with the reason when they cannot be paired."""
    k = _per_episode_key(metric)
    if "per_episode" not in p or "per_episode" not in m:
        return None, "no per_episode values (results.json from an older eval)"
    if k not in p["per_episode"] or k not in m["per_episode"]:
        return None, f"no per_episode values of {k!r}"
    idx = []
    for rec in (p, m):
        mem, seeds = list(rec.get("members") or []), list(rec.get("eval_seeds") or [])
        x = np.asarray(rec["per_episode"][k], dtype=np.float64)
        if x.shape != (len(mem), len(seeds)):
            raise CrossEngineError(f"{rec['task']} {rec['scenario']} {rec['controller']}: per_episode[{k!r}] has "
                                   f"shape {x.shape}, not members × eval_seeds = ({len(mem)}, {len(seeds)})")
        idx.append((x, mem, seeds))
    (xp, mp, sp), (xm, mm, sm) = idx
    if sorted(map(str, mp)) != sorted(map(str, mm)) or sorted(sp) != sorted(sm):
        return None, "different training seeds or eval seeds in the two runs"
    # align the MuJoCo matrix on the PyBullet record's row and column order
    rows = [list(map(str, mm)).index(str(x)) for x in mp]
    cols = [sm.index(x) for x in sp]
    d = xm[np.ix_(rows, cols)] - xp
    if not np.all(np.isfinite(d)):
        raise CrossEngineError(f"{p['task']} {p['scenario']} {p['controller']}: per_episode[{k!r}] is not finite")
    return d, None


def paired_diff(p: dict, m: dict, metric: str):
    """Δ = MuJoCo − PyBullet of ``metric`` from the paired episodes.

    Returns ``((d, lo, hi, n_pairs), None)``, or ``(None, reason)`` when the
    records cannot be paired (no ``per_episode``, different seeds): then
    :func:`compare` falls back to :func:`diff_interval`.  Raises
    :class:`CrossEngineError` on malformed ``per_episode`` values.
    """
    d, why = _paired_matrix(p, m, metric)
    if d is None:
        return None, why
    ci = bootstrap_ci(d, **BOOT)
    return (ci["mean"], ci["ci_low"], ci["ci_high"], int(d.size)), None


def _primary(rec: dict) -> float:
    """The task's primary metric, smaller is better (pendulum: −success rate; arm: RMS error)."""
    m = rec["metrics"]
    if rec["task"].startswith("DoublePendulum"):
        return -m["success_rate"]["mean"]
    return m["rms_error_deg"]["mean"]


def _place_key(rec: dict) -> tuple[float, ...]:
    """Ordering for the place column: the primary metric, pendulum ties by lower RMS(θ1 − 90°)."""
    tie = rec["metrics"].get("rms_theta1_deg", {"mean": 0.0})["mean"] if rec["task"].startswith("Double") else 0.0
    return (_primary(rec), tie)


def _verdicts(records: list[dict]) -> dict[tuple, dict]:
    """Per record key: succeeds (or None) and the rank verdict within its task/scenario/condition."""
    groups: dict[tuple, list[dict]] = {}
    for r in records:
        k = _key(r)
        groups.setdefault((k[0], k[1], k[3]), []).append(r)
    out = {}
    for recs in groups.values():
        base = [r for r in recs if r["kind"] == "baseline"]
        best = min(base, key=_primary) if base else None
        ranked = sorted(recs, key=_place_key)
        for r in recs:
            sr = r["metrics"].get("success_rate")
            if best is None:
                rank_v = None
            elif r["kind"] == "baseline":
                rank_v = "best baseline" if _primary(r) <= _primary(best) else "not best baseline"
            else:
                rank_v = "beats best baseline" if _primary(r) < _primary(best) else "does not beat best baseline"
            out[_key(r)] = {"succeeds": None if sr is None else sr["mean"] >= 0.5, "rank": rank_v,
                            "place": ranked.index(r) + 1, "of": len(recs)}
    return out


def compare(pb: dict, mj: dict, quiet: bool = True) -> dict:
    """The side-by-side rows (one per paired record and metric), the flips and the notes.

    ``quiet=False``: a progress bar over the paired records on a terminal (:func:`envs.progress.progress_bar`).
    """
    pairs, notes = pair(pb, mj)
    oe = other_engine(mj)
    vp, vm = _verdicts([p for p, _ in pairs]), _verdicts([m for _, m in pairs])
    rows, flips, fallback = [], [], {}
    bar = progress_bar(len(pairs), "cross-engine", unit="record", quiet=quiet)
    for p, m in pairs:
        bar.update()
        k = _key(p)
        for metric in p["metrics"]:
            if metric not in m["metrics"]:
                continue
            pd_, why = paired_diff(p, m, metric)
            if pd_ is not None:
                d, lo, hi, n = pd_
                method = "paired"
            else:
                d, lo, hi = diff_interval(p["metrics"][metric], m["metrics"][metric])
                n, method = None, "intervals"
                fallback.setdefault(why, []).append(f"{k[:3]}")
            # None: a point interval from one episode of one member (or two point intervals): no uncertainty measured
            point = (n == 1) if method == "paired" else all(
                x["metrics"][metric]["ci_low"] == x["metrics"][metric]["ci_high"] for x in (p, m))
            rows.append({"task": p["task"], "scenario": p["scenario"], "condition": k[3], "controller": p["controller"],
                         "kind": p["kind"], "metric": metric, "episodes": p["episodes"],
                         "pybullet": p["metrics"][metric]["mean"], "pybullet_ci_low": p["metrics"][metric]["ci_low"],
                         "pybullet_ci_high": p["metrics"][metric]["ci_high"],
                         oe: m["metrics"][metric]["mean"], f"{oe}_ci_low": m["metrics"][metric]["ci_low"],
                         f"{oe}_ci_high": m["metrics"][metric]["ci_high"],
                         "diff": d, "diff_ci_low": lo, "diff_ci_high": hi, "diff_method": method, "pairs": n,
                         "interval_excludes_zero": None if point else bool(lo > 0 or hi < 0)})
        a, b = vp[k], vm[k]
        what = [f"success {_yn(a['succeeds'])} → {_yn(b['succeeds'])}"] if a["succeeds"] != b["succeeds"] else []
        if a["rank"] != b["rank"]:
            what.append(f"{a['rank']} → {b['rank']}")
        if what:
            flips.append({"task": p["task"], "scenario": p["scenario"], "condition": k[3],
                          "controller": p["controller"], "kind": p["kind"], "flip": "; ".join(what)})
    for why, where in fallback.items():
        where = list(dict.fromkeys(where))
        notes.append(f"Δ from the two intervals (not paired) for {len(where)} record(s): {why}: "
                     + ", ".join(where[:5]) + (" …" if len(where) > 5 else ""))
    bar.close()
    return {"suite": pb.get("suite"), "rows": rows, "flips": flips, "notes": notes,
            "verdicts": {"pybullet": vp, oe: vm}, "pairs": len(pairs), "other_engine": oe,
            "mujoco_integrator": _integrator(mj) if oe == "mujoco" else None}


def _integrator(mj: dict) -> str:
    vals = {r["condition"]["kwargs"].get("integrator") or "RK4 (default)" for r in mj["records"]}
    return ", ".join(sorted(vals))


def _yn(v):
    return "n/a" if v is None else ("yes" if v else "no")


def _num(x: float) -> str:
    return f"{x:.3g}" if abs(x) >= 1e-3 or x == 0 else f"{x:.2e}"


def markdown(res: dict, pb_dir: Path, mj_dir: Path) -> str:
    oe = res.get("other_engine", "mujoco")
    E = OTHER_ENGINES[oe]
    title = E + (f" ({res['mujoco_integrator']})" if res.get("mujoco_integrator") else "")
    out = [f"# Cross-engine comparison: suite `{res['suite']}`, PyBullet vs {title}", "",
           f"Runs: `{pb_dir}` (PyBullet) and `{mj_dir}` ({E}); {res['pairs']} paired records.  "
           f"Cells: mean [95 % interval]; Δ = {E} − PyBullet.  Column *Δ from*: `paired` = mean and 95 % "
           "two-stage percentile bootstrap (eval.stats.metrics.bootstrap_ci, seeded) of the per-episode differences "
           "on the same (training seed, eval seed) pairs; `intervals` = built from the two runs' bootstrap "
           "intervals (results.json without per_episode values; conservative).  Agents were trained in "
           f"PyBullet: their {E} column is sim-to-sim transfer.  **bold** Δ: the interval excludes 0.  A cell "
           "without an interval is one deterministic episode (no uncertainty measured: its Δ is exact, not a "
           "sampling difference), or a paired Δ that is the same on every pair.", ""]
    out += ["## Verdicts that flip between engines", ""]
    if res["flips"]:
        out += [f"| task | scenario | controller | kind | flip (PyBullet → {E}) |", "|---|---|---|---|---|"]
        out += [f"| {f['task']} | {f['scenario']} | {f['controller']} | {f['kind']} | {f['flip']} |" for f in res["flips"]]
    else:
        out.append("None: every controller's success and rank verdict is the same in both engines.")
    out.append("")
    groups: dict[tuple, list[dict]] = {}
    for r in res["rows"]:
        groups.setdefault((r["task"], r["scenario"], r["condition"]), []).append(r)
    for (task, scen, cond), rows in groups.items():
        shown = [m for m in SHOWN.get(task, ()) if any(r["metric"] == m for r in rows)]
        out += [f"## {task} / {scen}", "", f"condition (engine aside): `{cond}`", ""]
        head = (["controller", "kind"] + [f"{m} {e}" for m in shown for e in ("PyBullet", E, "Δ")]
                + ["Δ from", f"verdict PyBullet → {E}"])
        out += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        ctrls = list(dict.fromkeys(r["controller"] for r in rows))
        for c in ctrls:
            cells = [c, next(r["kind"] for r in rows if r["controller"] == c)]
            for m in shown:
                r = next((x for x in rows if x["controller"] == c and x["metric"] == m), None)
                if r is None:
                    cells += ["", "", ""]
                    continue
                def ci(v, lo, hi):
                    return _num(v) if lo == hi else f"{_num(v)} [{_num(lo)}, {_num(hi)}]"
                d = ci(r["diff"], r["diff_ci_low"], r["diff_ci_high"])
                cells += [ci(r["pybullet"], r["pybullet_ci_low"], r["pybullet_ci_high"]),
                          ci(r[oe], r[f"{oe}_ci_low"], r[f"{oe}_ci_high"]),
                          f"**{d}**" if r["interval_excludes_zero"] else d]
            methods = sorted({x["diff_method"] for x in rows if x["controller"] == c and x["metric"] in shown})
            cells.append(", ".join(methods))
            key = (task, scen, c, cond)
            a, b = res["verdicts"]["pybullet"][key], res["verdicts"][oe][key]
            va = f"{a['place']}/{a['of']}" + (f", success {_yn(a['succeeds'])}" if a["succeeds"] is not None else "")
            vb = f"{b['place']}/{b['of']}" + (f", success {_yn(b['succeeds'])}" if b["succeeds"] is not None else "")
            cells.append(f"{va} → {vb}")
            out.append("| " + " | ".join(cells) + " |")
        out.append("")
    if res["notes"]:
        out += ["## Not paired", ""] + [f"- {n}" for n in res["notes"]] + [""]
    return "\n".join(out)


def csv_text(res: dict) -> str:
    buf = io.StringIO()
    if res["rows"]:
        w = csv.DictWriter(buf, fieldnames=list(res["rows"][0]))
        w.writeheader()
        w.writerows(res["rows"])
    return buf.getvalue()


def parse_args(argv=None) -> Args:
    ap = argparse.ArgumentParser(prog="python -m eval.tools.cross_engine", description=__doc__.splitlines()[0])
    ap.add_argument("pybullet_dir", type=Path, help="--out folder of the PyBullet run")
    ap.add_argument("mujoco_dir", type=Path, help="--out folder of the other engine's run (MuJoCo or analytic)")
    ap.add_argument("--out", type=Path, required=True, help="folder for cross_engine.md and cross_engine.csv")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    a = ap.parse_args(argv)
    return Args(a.pybullet_dir, a.mujoco_dir, a.out, a.quiet)


def main(argv=None) -> dict:
    args = parse_args(argv)
    try:
        res = compare(load(args.pybullet_dir), load(args.mujoco_dir), quiet=args.quiet)
    except CrossEngineError as e:
        raise SystemExit(f"error: {e}")
    args.out.mkdir(parents=True, exist_ok=True)
    write_text(args.out / "cross_engine.md", markdown(res, args.pybullet_dir, args.mujoco_dir))
    write_text(args.out / "cross_engine.csv", csv_text(res))
    print(f"wrote {args.out / 'cross_engine.md'} and cross_engine.csv: {res['pairs']} paired records, "
          f"{len(res['flips'])} verdict flip(s)" + "".join(f"\n  {f['task']} {f['scenario']} {f['controller']}: "
                                                           f"{f['flip']}" for f in res["flips"]))
    return res


if __name__ == "__main__":
    main()
