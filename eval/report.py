"""Writing an evaluation run: results.json, results.csv, report.md, plots and GIFs (all atomic)."""
from __future__ import annotations

import csv
import io
import json
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from . import aggregates as A
from .rollout import ARM_ID, PENDULUM_ID

#: metrics shown in the report's tables, per task (all of them are in results.json/csv)
TABLE_METRICS = {
    ARM_ID: ["rms_error_deg", "max_error_deg", "rms_error_at_dist_freq_deg", "torque_rms", "energy_j",
             "smoothness", "saturation_frac"],
    PENDULUM_ID: ["success_rate", "time_to_upright_s", "settle_time_s", "frac_upright", "stop_contacts", "rms_theta1_deg",
                  "rms_theta_v_deg", "torque_rms", "energy_j"],
}
UNITS = {"rms_error_deg": "deg", "max_error_deg": "deg", "rms_error_at_dist_freq_deg": "deg", "torque_rms": "N·m",
         "energy_j": "J", "smoothness": "N·m", "time_to_upright_s": "s", "settle_time_s": "s", "rms_theta1_deg": "deg",
         "rms_theta_v_deg": "deg"}
TASK_TITLE = {ARM_ID: "two-link arm (Han & Hong)", PENDULUM_ID: "double inverted pendulum (Nam & Yi)"}


# ------------------------------------------------------------------ atomic writes

def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _publish(tmp: str, path) -> None:
    """chmod the temporary file to what a plain open() would have made (mkstemp makes 0600), then os.replace."""
    os.chmod(tmp, 0o666 & ~_umask())
    os.replace(tmp, path)

def write_text(path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (temporary file in the same folder, then os.replace)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix="." + path.name, suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as f:
            f.write(text)
        _publish(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    return path


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, tuple):
        return list(o)
    raise TypeError(f"not JSON serializable: {type(o).__name__}")


def write_json(path, doc: Any) -> Path:
    return write_text(path, json.dumps(doc, indent=1, default=_json_default, allow_nan=False) + "\n")


# ------------------------------------------------------------------ CSV
def csv_text(records: list[dict]) -> str:
    """One row per record; per metric three columns (mean, ci_low, ci_high)."""
    metric_names: list[str] = []
    for r in records:
        for k in r["metrics"]:
            if k not in metric_names:
                metric_names.append(k)
    head = ["task", "scenario", "controller", "kind", "condition", "condition_kwargs", "episodes", "members"]
    cols = head + [f"{m}_{s}" for m in metric_names for s in ("mean", "ci_low", "ci_high")]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in records:
        row = [r["task"], r["scenario"], r["controller"], r["kind"], r["condition"]["name"],
               json.dumps(r["condition"]["kwargs"], sort_keys=True, default=_json_default), r["episodes"],
               " ".join(r["members"])]
        for m in metric_names:
            v = r["metrics"].get(m)
            row += ["" if v is None else repr(float(v[s])) for s in ("mean", "ci_low", "ci_high")]
        w.writerow(row)
    return buf.getvalue()


# ------------------------------------------------------------------ report
def _fmt(v: dict | None, metric: str) -> str:
    if v is None:
        return "–"
    m, lo, hi = v["mean"], v["ci_low"], v["ci_high"]
    digits = 2 if metric in ("success_rate", "frac_upright", "saturation_frac") else 3
    f = (lambda x: f"{x:.{digits}f}") if abs(m) < 1000 else (lambda x: f"{x:.4g}")
    return f(m) if lo == hi else f"{f(m)} [{f(lo)}, {f(hi)}]"


def _table(rows: list[list[str]], header: list[str]) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(out)


def _controller_order(records):
    order = []
    for r in records:
        if r["controller"] not in order:
            order.append(r["controller"])
    return order


def _label(r):
    if r["kind"] == "agent" and len(r["members"]) > 1:
        return f"{r['controller']} (agent, {len(r['members'])} seeds)"
    return f"{r['controller']} ({r['kind']})"


def write_all(out: Path, doc: dict, showcase: dict, plots: bool = True) -> None:
    """results.csv, report.md, plots/*.png, gifs/*.gif (results.json is written by the caller)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    records = doc["records"]
    write_text(out / "results.csv", csv_text(records))
    figs: dict[str, list[str]] = {}
    gifs: dict[str, list[tuple[str, str]]] = {}
    scen_order = []
    for r in records:
        if r["scenario"] not in scen_order:
            scen_order.append(r["scenario"])
    if plots:
        from . import plots as P
        for scen in scen_order:
            recs = [r for r in records if r["scenario"] == scen]
            env_id = recs[0]["task"]
            figs[scen] = []
            traces = {c: showcase[(scen, c)]["trace"] for c in _controller_order(recs) if (scen, c) in showcase}
            if traces:
                first = showcase[(scen, next(iter(traces)))]
                p = P.trajectories(out / "plots" / f"{scen}_trajectories.png", env_id,
                                   f"{scen}, {first['condition']}, seed {first['seed']} "
                                   "(agents: first training seed)", traces)
                figs[scen].append(str(p.relative_to(out)))
            conds = []
            for r in recs:
                if r["condition"]["name"] not in conds:
                    conds.append(r["condition"]["name"])
            ctrls = _controller_order(recs)
            main = "success_rate" if env_id == PENDULUM_ID else "rms_error_deg"
            if len(conds) <= 8:
                panels = [(f"{m} ({UNITS[m]})" if m in UNITS else m,
                           {(r["condition"]["name"], r["controller"]): r["metrics"][m] for r in recs if m in r["metrics"]})
                          for m in ([main, "rms_theta1_deg", "torque_rms"] if env_id == PENDULUM_ID
                                    else [main, "rms_error_at_dist_freq_deg", "torque_rms"])]
                p = P.bars(out / "plots" / f"{scen}_bars.png", f"{scen}: mean and 95 % bootstrap interval",
                           conds, ctrls, panels)
                figs[scen].append(str(p.relative_to(out)))
            grid = _grid(recs)
            if grid is not None:
                amps, freqs, grids = grid
                p = P.heatmaps(out / "plots" / f"{scen}_heatmap.png",
                               f"{scen}: success rate over disturbance amplitude × frequency", amps, freqs, grids)
                figs[scen].append(str(p.relative_to(out)))
            gifs[scen] = []
            for c in ctrls:
                if (scen, c) in showcase and showcase[(scen, c)]["frames"]:
                    p = P.gif(out / "gifs" / f"{scen}_{c}.gif", showcase[(scen, c)]["frames"],
                              fps=showcase[(scen, c)]["gif_fps"])
                    gifs[scen].append((c, str(p.relative_to(out))))
        robust = doc.get("robustness") or []
        if robust:
            figs["_robustness"] = [str(p.relative_to(out)) for p in _robust_bars(out, robust, P)]
        if (doc.get("aggregates") or {}).get("tasks"):  # eval.aggregates (rliable)
            figs["_aggregates"] = [str(A.write_figure(out / "plots" / "aggregates.png", doc["aggregates"]).relative_to(out))]
    doc["figures"] = A.figure_sources(doc, figs, showcase)  # provenance: seeds and records of every figure
    write_text(out / "report.md", report_text(doc, scen_order, figs, gifs))


def _grid(recs):
    cells = {}
    for r in recs:
        for a, f in r["condition"].get("grid") or []:
            cells[(r["controller"], float(a), float(f))] = r["metrics"]["success_rate"]["mean"] \
                if "success_rate" in r["metrics"] else np.nan
    if not cells or recs[0]["task"] != PENDULUM_ID:
        return None
    amps = sorted({k[1] for k in cells})
    freqs = sorted({k[2] for k in cells})
    if len(amps) < 2 or len(freqs) < 2:
        return None
    grids = {}
    for c in _controller_order(recs):
        g = np.full((len(amps), len(freqs)), np.nan)
        for i, a in enumerate(amps):
            for j, f in enumerate(freqs):
                g[i, j] = cells.get((c, a, f), np.nan)
        grids[c] = g
    return amps, freqs, grids


def _robust_bars(out, robust, P):
    """One bar chart per task: success fraction per criterion and overall, per controller."""
    paths = []
    for task in (ARM_ID, PENDULUM_ID):
        rows = [r for r in robust if r["task"] == task]
        if not rows:
            continue
        crits = []
        for row in rows:
            crits += [c for c in row["criteria"] if c not in crits]
        crits.append("overall")
        ctrls = [row["controller"] for row in rows]
        vals = {}
        for row in rows:
            for c in crits:
                v = row["overall"] if c == "overall" else row["criteria"].get(c)
                if v is not None:
                    vals[(c, row["controller"])] = {"mean": v, "ci_low": v, "ci_high": v}
        short = "arm" if task == ARM_ID else "pendulum"
        paths.append(P.bars(out / "plots" / f"robustness_criteria_{short}.png",
                            f"{TASK_TITLE[task]}: success fraction per robustness criterion", crits, ctrls,
                            [("success fraction", vals)]))
    return paths


def _summary(recs, scen_order) -> list[str]:
    """Who wins where: the main metric of every controller per scenario and condition, the best in bold."""
    L = ["## Summary", "",
         "Pendulum: success rate (balanced over the last 10 s); arm: RMS joint error (deg). Mean [95 % interval]; "
         "the best mean of each row in bold.", ""]
    for task in (ARM_ID, PENDULUM_ID):
        trec = [r for r in recs if r["task"] == task]
        if trec:
            L += _summary_task(trec, [s for s in scen_order if any(r["scenario"] == s for r in trec)])
    return L


def _summary_task(recs, scen_order) -> list[str]:
    ctrls = _controller_order(recs)
    rows = []
    for scen in scen_order:
        srec = [r for r in recs if r["scenario"] == scen]
        env_id = srec[0]["task"]
        main = "success_rate" if env_id == PENDULUM_ID else "rms_error_deg"
        conds = []
        for r in srec:
            if r["condition"]["name"] not in conds:
                conds.append(r["condition"]["name"])
        for c in conds:
            cell = {r["controller"]: r["metrics"][main] for r in srec if r["condition"]["name"] == c}
            if not cell:
                continue
            best = (max if main == "success_rate" else min)(v["mean"] for v in cell.values())
            row = [scen, c, main]
            for k in ctrls:
                v = cell.get(k)
                txt = _fmt(v, main) if v is not None else ""
                row.append(f"**{txt}**" if v is not None and v["mean"] == best else txt)
            rows.append(row)
    return [_table(rows, ["scenario", "condition", "metric"] + ctrls), ""]


def report_text(doc: dict, scen_order: list[str], figs: dict, gifs: dict) -> str:
    recs = doc["records"]
    L = [f"# Evaluation report: suite `{doc['suite']}`", "",
         f"{doc['description']}.", ""]
    git = doc.get("git") or {}
    t = doc.get("timing") or {}
    L += [f"- git commit: `{git.get('commit')}`" + (" (working tree modified)" if git.get("dirty") else ""),
          f"- started {t.get('started_utc')}, {t.get('episodes')} episodes in {t.get('jobs')} jobs on "
          f"{t.get('workers')} worker(s), run time {t.get('run_s')} s",
          f"- evaluation seeds: {len(doc['seeds'])} from `{doc['seeds_file']}` "
          f"({doc['seeds'][0]}…{doc['seeds'][-1]}); every episode `env.reset(seed=s)`; the same seeds for every "
          "controller" if doc["seeds"] else "- no seeds",
          f"- intervals: mean and 95 % bootstrap interval, {doc['bootstrap']['n_boot']} resamples, seeded; "
          f"{doc['bootstrap']['method']}",
          "- versions: " + ", ".join(f"{k} {v}" for k, v in doc["versions"].items())]
    if doc.get("condition_override"):
        L.append(f"- conditions replaced by `--condition {' '.join(doc['condition_override'])}`")
    for n in doc.get("notes") or []:
        L.append(f"- note: {n}")
    L.append("")
    if doc.get("arm_success"):
        s = doc["arm_success"]
        L += [f"Arm success: RMS joint error ≤ T_c = min(max({s['factor']:g} × R_c, {s['floor_deg']:g}°), "
              f"{s['cap_deg']:g}°), R_c = the controller's own mean RMS error in the `{s['nominal']}` condition. "
              "Pendulum success: balanced over the last 10 s (SPEC section 2: |θ1 − 90°| < 9.5°, "
              "|θv| < 45°; the 12° region is the separate metric region12_frac).", ""]
    robust = doc.get("robustness") or []
    if not robust and recs:
        L += _summary(recs, scen_order)
    if robust:
        crits = []
        for row in robust:
            crits += [c for c in row["criteria"] if c not in crits]
        L += ["## Robustness: success fraction per criterion", "",
              "Each criterion is a sweep through the nominal point; its success fraction is the mean success "
              "over its conditions and episodes; overall is the mean over criteria (in the spirit of the "
              "double-pendulum robustness benchmark).", ""]
        rows = [[row["controller"], "arm" if row["task"] == ARM_ID else "pendulum"]
                + [f"{row['criteria'][c]:.2f}" if c in row["criteria"] else "–" for c in crits]
                + [f"**{row['overall']:.2f}**"] for row in robust]
        L += [_table(rows, ["controller", "task"] + crits + ["overall"]), ""]
        for f in figs.get("_robustness", []):
            L += [f"![robustness criteria]({f})", ""]
    L += A.report_lines(doc, (figs.get("_aggregates") or [None])[0])
    for scen in scen_order:
        srec = [r for r in recs if r["scenario"] == scen]
        env_id = srec[0]["task"]
        L += [f"## {scen}: {TASK_TITLE.get(env_id, env_id)}", ""]
        base = srec[0]["condition"]["kwargs"]
        L += [f"`{env_id}`; {srec[0]['episodes'] // max(len(srec[0]['members']), 1)} episode(s) per condition "
              "and training seed.", ""]
        conds = []
        for r in srec:
            if r["condition"]["name"] not in conds:
                conds.append(r["condition"]["name"])
        metrics = list(TABLE_METRICS[env_id])
        if any("success_rate" in r["metrics"] for r in srec) and "success_rate" not in metrics:
            metrics.insert(0, "success_rate")
        if len(conds) <= 8:
            rows = []
            for r in srec:
                rows.append([r["condition"]["name"], _label(r)] + [_fmt(r["metrics"].get(m), m) for m in metrics])
            hdr = ["condition", "controller"] + [f"{m} ({UNITS[m]})" if m in UNITS else m for m in metrics]
            L += [_table(rows, hdr), ""]
        else:  # the robustness sweeps: condition × controller, main metrics only
            ctrls = _controller_order(srec)
            main = ["success_rate"] + (["rms_error_deg"] if env_id == ARM_ID else ["rms_theta1_deg"])
            for m in main:
                if not any(m in r["metrics"] for r in srec):
                    continue
                L += [f"**{m}** (mean [95 % interval])", ""]
                rows = []
                for c in conds:
                    row = [c]
                    for k in ctrls:
                        r = next((x for x in srec if x["condition"]["name"] == c and x["controller"] == k), None)
                        row.append(_fmt(r["metrics"].get(m) if r else None, m))
                    rows.append(row)
                L += [_table(rows, ["condition"] + ctrls), ""]
        L.append("Condition kwargs (on top of the env defaults): " + "; ".join(
            f"`{c}`: `{json.dumps(next(r for r in srec if r['condition']['name'] == c)['condition']['kwargs'], default=_json_default)}`"
            for c in conds[:12]) + (" …" if len(conds) > 12 else ""))
        L.append("")
        for f in figs.get(scen, []):
            L += [f"![{scen}]({f})", ""]
        if gifs.get(scen):
            L += ["One episode per controller (first seed, showcase condition):", ""]
            L += [" ".join(f"![{c}]({g})" for c, g in gifs[scen]), ""]
            L += [", ".join(f"[{c}]({g})" for c, g in gifs[scen]), ""]
        _ = base
    return "\n".join(L) + "\n"
