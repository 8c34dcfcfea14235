"""An evaluation run's report: results.csv, report.md, plots and GIFs (all atomic, :mod:`eval.report.files`)."""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..run.rollout import ARM_ID, PENDULUM_ID
from . import aggregates_section as AG
from . import leaderboard as LB
from .files import csv_text, json_default, write_text
from .report_html import write_html

__all__ = ["TABLE_METRICS", "UNITS", "REFERENCE_CONTROLLERS", "TASK_TITLE", "write_all", "best_of", "winners", "engine_lines",
           "verdict", "report_text"]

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
#: reference controllers that are never marked best (envs.controller.ZeroController: all-zero torque)
REFERENCE_CONTROLLERS = ("zero",)
TASK_TITLE = {ARM_ID: "two-link arm (Han & Hong)", PENDULUM_ID: "double inverted pendulum (Nam & Yi)"}


# ------------------------------------------------------------------ report
def _number_format(m: float, metric: str):
    digits = 2 if metric in ("success_rate", "frac_upright", "saturation_frac") else 3
    return (lambda x: f"{x:.{digits}f}") if abs(m) < 1000 else (lambda x: f"{x:.4g}")


def _fmt_mean(m: float, metric: str) -> str:
    """A mean as the report prints it (the precision ties are judged at)."""
    return _number_format(m, metric)(m)


def _fmt(v: dict | None, metric: str) -> str:
    if v is None:
        return "–"
    m, lo, hi = v["mean"], v["ci_low"], v["ci_high"]
    f = _number_format(m, metric)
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


def write_all(out: Path, doc: dict, showcase: dict, plots: bool = True, workers: int = 1) -> None:
    """results.csv, report.md, plots/*.png, gifs/*.gif (results.json is written by the caller); the GIFs in
    up to ``workers`` processes (:func:`eval.report.animate.render_gifs`: the same files whatever the count)."""
    out = Path(out)
    gif_tasks: list = []
    out.mkdir(parents=True, exist_ok=True)
    records = doc["records"]
    write_text(out / "results.csv", csv_text(records))
    figs: dict[str, list[str]] = {}
    gifs: dict[str, list[tuple[str, str]]] = {}
    compare: dict[str, tuple[str, str] | None] = {}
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
                main = _main_metric(env_id)
                outcomes = {}
                for c in traces:
                    r = _record(recs, showcase[(scen, c)]["condition"], c)
                    if r is not None and main in r["metrics"]:
                        outcomes[c] = f"{main} {_fmt(r['metrics'][main], main)}"
                p = P.trajectories(out / "plots" / f"{scen}_trajectories.png", env_id,
                                   f"{scen}, {first['condition']}, seed {first['seed']} "
                                   "(agents: first training seed); panel titles: the condition's mean", traces,
                                   outcomes=outcomes)
                figs[scen].append(str(p.relative_to(out)))
            conds = []
            for r in recs:
                if r["condition"]["name"] not in conds:
                    conds.append(r["condition"]["name"])
            ctrls = _controller_order(recs)
            main = _main_metric(env_id)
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
            gifs[scen], compare[scen] = _animations(out, scen, env_id, recs, ctrls, showcase, gif_tasks)
        robust = doc.get("robustness") or []
        if robust:
            figs["_robustness"] = [str(p.relative_to(out)) for p in _criteria_heatmaps(out, doc, P)
                                   + _robust_bars(out, robust, P)]
        if (doc.get("aggregates") or {}).get("tasks"):  # eval.stats.aggregates (rliable)
            figs["_aggregates"] = [str(AG.write_figure(out / "plots" / "aggregates.png",
                                                       doc["aggregates"]).relative_to(out))]
        if gif_tasks:
            from . import animate as A
            A.render_gifs(gif_tasks, workers)
    doc["figures"] = AG.figure_sources(doc, figs, showcase)  # provenance: seeds and records of every figure
    text = report_text(doc, scen_order, figs, gifs, compare)
    write_text(out / "report.md", text)
    write_html(out, text, f"Evaluation report: suite {doc['suite']}")


def _record(recs, condition: str, controller: str):
    return next((r for r in recs if r["condition"]["name"] == condition and r["controller"] == controller), None)


def _main_metric(env_id: str) -> str:
    """The metric a scenario is judged by: success rate (pendulum), RMS joint error (arm)."""
    return "success_rate" if env_id == PENDULUM_ID else "rms_error_deg"


def best_of(recs, kind: str, condition: str, env_id: str):
    """The best controller of ``kind`` ("baseline" | "agent") in ``condition`` by the main metric.

    The all-zero reference never counts.  Ties on the main metric go to the
    lower RMS of θ1 − 90° (pendulum), then to the first in the suite's order.
    Returns None when there is no candidate.
    """
    main = _main_metric(env_id)
    cand = [r for r in recs if r["kind"] == kind and r["condition"]["name"] == condition
            and r["controller"] not in REFERENCE_CONTROLLERS and main in r["metrics"]]
    if not cand:
        return None
    sign = -1.0 if main == "success_rate" else 1.0
    second = "rms_theta1_deg" if env_id == PENDULUM_ID else main

    def key(r):
        return (sign * r["metrics"][main]["mean"], r["metrics"].get(second, {"mean": 0.0})["mean"])
    return min(cand, key=key)["controller"]


def _animations(out, scen, env_id, recs, ctrls, showcase, tasks):
    """One GIF per controller with a showcase trace, and best baseline vs best agent side by side: their
    paths, and their drawing appended to ``tasks`` (:func:`eval.report.animate.render_gifs`)."""
    from . import animate as A
    scenes: dict[str, Any] = {}

    def scene(cond):
        if cond not in scenes:
            r = next(x for x in recs if x["condition"]["name"] == cond)
            scenes[cond] = A.scene_for(env_id, r["condition"]["kwargs"])
        return scenes[cond]

    def note(c, sh):
        r = _record(recs, sh["condition"], c)
        agent = r is not None and r["kind"] == "agent"
        return f"seed {sh['seed']}" + (f", agent {sh['member']}" if agent else "")

    gifs = []
    for c in ctrls:
        sh = showcase.get((scen, c))
        if sh is None or "trace" not in sh:
            continue
        p = out / "gifs" / f"{scen}_{c}.gif"
        tasks.append(("episode", (p, scene(sh["condition"]), sh["trace"], c, sh["condition"]),
                      {"note": note(c, sh)}))
        gifs.append((c, str(p.relative_to(out))))
    compare = None
    shown = [showcase[(scen, c)] for c in ctrls if (scen, c) in showcase]
    if shown:
        cond = shown[0]["condition"]
        pair = [best_of(recs, "baseline", cond, env_id), best_of(recs, "agent", cond, env_id)]
        if all(c is not None and (scen, c) in showcase for c in pair):
            main = _main_metric(env_id)
            eps = [{"trace": showcase[(scen, c)]["trace"], "controller": c,
                    "note": f"best {k}: {main} {_fmt(_record(recs, cond, c)['metrics'][main], main)}\n"
                            + note(c, showcase[(scen, c)])}
                   for c, k in zip(pair, ("baseline", "agent"))]
            p = out / "gifs" / f"{scen}_best-baseline-vs-best-agent.gif"
            tasks.append(("side_by_side", (p, scene(cond), eps, cond), {"title": f"{scen}: best baseline vs best agent"}))
            compare = (f"{pair[0]} vs {pair[1]}", str(p.relative_to(out)))
    return gifs, compare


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


def _criteria_heatmaps(out, doc, P):
    """One heat map per task: controllers (best overall first) × robustness criteria, and the overall score."""
    try:
        tabs = LB.tables(doc)
    except LB.LeaderboardError:
        return []
    paths = []
    for t in tabs:
        rows = t["rows"]
        vals = np.array([[x["criteria"][c]["mean"] if c in x["criteria"] else np.nan for c in t["criteria"]]
                         for x in rows])
        short = "arm" if t["task"] == ARM_ID else "pendulum"
        paths.append(P.criteria_heatmap(out / "plots" / f"robustness_heatmap_{short}.png",
                                        f"{TASK_TITLE[t['task']]}: success fraction per robustness criterion "
                                        f"({t['engine']})", [x["controller"] for x in rows], t["criteria"], vals,
                                        [x["overall"]["mean"] for x in rows]))
    return paths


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


def _overlap(a: dict, b: dict) -> bool:
    return a["ci_low"] <= b["ci_high"] and b["ci_low"] <= a["ci_high"]


def verdict(doc: dict, scen_order: list[str]) -> list[str]:
    """A few sentences from the numbers, per task: the best classical, the best learned, where they separate.

    A robustness run: :func:`eval.report.leaderboard.sentences` (overall score and criteria).  Any other
    suite: per scenario and condition the best baseline and the best agent by the main metric
    (:func:`best_of`), separated where their 95 % intervals do not overlap.
    """
    recs = doc["records"]
    if any(r["condition"].get("criteria") and r["condition"]["criteria"] != ["custom"] for r in recs):
        try:
            return LB.sentences(LB.tables(doc))
        except LB.LeaderboardError:
            pass
    out = []
    for task in (PENDULUM_ID, ARM_ID):
        trec = [r for r in recs if r["task"] == task]
        if not trec:
            continue
        main = _main_metric(task)
        unit = "success rate" if main == "success_rate" else "RMS error (deg)"
        cells, wins = [], {"baseline": {}, "agent": {}}
        for scen in [s for s in scen_order if any(r["scenario"] == s for r in trec)]:
            srec = [r for r in trec if r["scenario"] == scen]
            for cond in dict.fromkeys(r["condition"]["name"] for r in srec):
                pair = {k: best_of(srec, k, cond, task) for k in ("baseline", "agent")}
                for k, c in pair.items():
                    if c is not None:
                        wins[k][c] = wins[k].get(c, 0) + 1
                if None not in pair.values():
                    a, b = (_record(srec, cond, pair[k])["metrics"][main] for k in ("baseline", "agent"))
                    cells.append((f"{scen}/{cond}", pair["baseline"], a, pair["agent"], b, not _overlap(a, b)))
        name = "arm" if task == ARM_ID else "pendulum"
        n = len(dict.fromkeys((r["scenario"], r["condition"]["name"]) for r in trec))

        def most(k):
            if not wins[k]:
                return None
            c = max(wins[k], key=wins[k].get)
            return f"{c} (best in {wins[k][c]} of {n} condition{'s' if n > 1 else ''})"
        b, a = most("baseline"), most("agent")
        if b is None or a is None:
            out.append(f"On the {name}, only {'agents' if b is None else 'classical controllers'} ran; the best by "
                       f"{unit}: {a or b}.")
            continue
        s = f"On the {name}, by {unit}, the best classical controller is {b} and the best learned one {a}."
        point = [c for c in cells if c[2]["ci_low"] == c[2]["ci_high"] and c[4]["ci_low"] == c[4]["ci_high"]]
        sep = [c for c in cells if c[5] and c not in point]
        same = [c for c in cells if not c[5]]
        if point:
            s += " One deterministic episode each, so no interval, in " + "; ".join(
                f"{c[0]} ({c[1]} {_fmt_mean(c[2]['mean'], main)} vs {c[3]} {_fmt_mean(c[4]['mean'], main)})"
                for c in point) + "."
        if sep:
            s += " Separated (95 % intervals apart) in " + "; ".join(
                f"{c[0]} ({c[1]} {_fmt_mean(c[2]['mean'], main)} vs {c[3]} {_fmt_mean(c[4]['mean'], main)})"
                for c in sep) + "."
        if same:
            s += " Not separated (95 % intervals overlap) in " + "; ".join(
                f"{c[0]} ({c[1]} {_fmt_mean(c[2]['mean'], main)} vs {c[3]} {_fmt_mean(c[4]['mean'], main)})"
                for c in same) + "."
        out.append(s)
    return out


def _diverged_lines(doc: dict) -> list[str]:
    """The header line on diverged episodes: none, or how many and where (a counted result, not a log file)."""
    d = doc.get("diverged")
    if d is None:
        return []
    if not d["episodes"]:
        return [f"- diverged episodes: none of {d['of']}"]
    where = "; ".join(f"{w['controller']} on {w['scenario']}/{w['condition']}: {w['episodes']} of {w['of']}"
                      for w in d["records"][:12]) + (" …" if len(d["records"]) > 12 else "")
    return [f"- **diverged episodes: {d['episodes']} of {d['of']}** (the simulation blew up: a joint rate above "
            f"envs.base.DIVERGED_RATE or a NaN; the episode is terminated there): {where}"]


def _summary(recs, scen_order) -> list[str]:
    """Who wins where: the main metric of every controller per scenario and condition, the best in bold."""
    engines = ", ".join(sorted({r.get("engine", "pybullet") for r in recs}))
    L = [f"## Summary (engine: {engines})", "",
         "Pendulum: success rate (balanced over the last 10 s); arm: RMS joint error (deg). Mean [95 % interval]. "
         "**Bold**: the best mean of the row, and every mean equal to it at the printed precision (a tie; the "
         "*best* column then lists all of them joined by \"=\"). The all-zero reference (`zero`) is never "
         "marked best, and a row where no controller succeeds (best success rate 0) marks none. *Not separated*: "
         "controllers whose 95 % interval overlaps the best's, so the data do not tell them apart.", ""]
    for task in (ARM_ID, PENDULUM_ID):
        trec = [r for r in recs if r["task"] == task]
        if trec:
            L += _summary_task(trec, [s for s in scen_order if any(r["scenario"] == s for r in trec)])
    return L


def winners(cell: dict[str, dict], metric: str) -> tuple[list[str], list[str]]:
    """The best controllers of one summary row, and those the intervals do not separate from them.

    ``cell``: {controller: {"mean", "ci_low", "ci_high"}}.  Candidates exclude
    :data:`REFERENCE_CONTROLLERS`.  Best: the highest mean success rate, or the
    lowest mean of any other metric; every candidate whose mean prints the same
    (:func:`_fmt` precision) ties with it.  A success rate whose best is 0 has no
    winner.  Not separated: candidates outside the best whose interval overlaps
    the interval of some best one.  Both lists follow ``cell``'s order.
    """
    cand = {k: v for k, v in cell.items() if k not in REFERENCE_CONTROLLERS and v is not None}
    if not cand:
        return [], []
    higher = metric in ("success_rate", "frac_upright")
    best_mean = (max if higher else min)(v["mean"] for v in cand.values())
    if higher and best_mean <= 0.0:
        return [], []
    printed = _fmt_mean(best_mean, metric)
    best = [k for k, v in cand.items() if _fmt_mean(v["mean"], metric) == printed]
    near = [k for k, v in cand.items() if k not in best
            and any(v["ci_low"] <= cand[b]["ci_high"] and cand[b]["ci_low"] <= v["ci_high"] for b in best)]
    return best, near


def _summary_task(recs, scen_order) -> list[str]:
    ctrls = _controller_order(recs)
    rows = []
    for scen in scen_order:
        srec = [r for r in recs if r["scenario"] == scen]
        env_id = srec[0]["task"]
        main = _main_metric(env_id)
        conds = []
        for r in srec:
            if r["condition"]["name"] not in conds:
                conds.append(r["condition"]["name"])
        for c in conds:
            cell = {r["controller"]: r["metrics"][main] for r in srec
                    if r["condition"]["name"] == c and main in r["metrics"]}
            if not cell:
                continue
            best, near = winners(cell, main)
            row = [scen, c, main]
            for k in ctrls:
                v = cell.get(k)
                txt = _fmt(v, main) if v is not None else "–"
                row.append(f"**{txt}**" if k in best else txt)
            row.append(" = ".join(best) + (" (tie)" if len(best) > 1 else "") if best else "none")
            row.append(", ".join(near) if near else "–")
            rows.append(row)
    return [_table(rows, ["scenario", "condition", "metric"] + ctrls + ["best", "not separated"]), ""]


def engine_lines(recs: list[dict]) -> list[str]:
    """The physics of the run, and every agent group scored on another engine than it was trained on."""
    engines = sorted({r.get("engine", "pybullet") for r in recs})
    L = [f"- physics: engine `{'`, `'.join(engines)}` for every episode of every table below (docs/engines.md)"]
    moved: dict[tuple, list[str]] = {}
    for r in recs:
        trained = [e for e in r.get("training_engine", []) if e != r.get("engine", "pybullet")]
        if r["kind"] == "agent" and trained:
            names = moved.setdefault((r.get("engine", "pybullet"), ", ".join(trained)), [])
            if r["controller"] not in names:
                names.append(r["controller"])
    for (scored, trained), names in moved.items():
        L.append(f"- **scored on {scored}, trained on {trained}**: {', '.join(names)} (a transfer between "
                 "simulators: `python -m eval --engine pybullet` scores them on their training physics)")
    return L


def report_text(doc: dict, scen_order: list[str], figs: dict, gifs: dict, compare: dict | None = None) -> str:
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
    L += engine_lines(recs)
    if doc.get("condition_override"):
        L.append(f"- conditions replaced by `--condition {' '.join(doc['condition_override'])}`")
    for n in doc.get("notes") or []:
        L.append(f"- note: {n}")
    L += _diverged_lines(doc)
    L.append("")
    if doc.get("arm_success"):
        s = doc["arm_success"]
        L += [f"Arm success: RMS joint error ≤ T_c = min(max({s['factor']:g} × R_c, {s['floor_deg']:g}°), "
              f"{s['cap_deg']:g}°), R_c = the controller's own mean RMS error in the `{s['nominal']}` condition. "
              "Pendulum success: balanced over the last 10 s (docs/SPEC.md section 2: |θ1 − 90°| < 9.5°, "
              "never within 0.5° of the ankle stop, and not fallen, |θv| < 45°; the paper's 12° region is "
              "the separate metric region12_frac).", ""]
    words = verdict(doc, scen_order) if recs else []
    if words:
        L += ["## Who wins", "", " ".join(words), ""]
    robust = doc.get("robustness") or []
    board = False
    if robust:
        try:
            L += ["## Leaderboard", "", LB.markdown(LB.tables(doc), heading="###", words=False)]
            board = True
        except LB.LeaderboardError as e:
            L += [f"(no leaderboard: {e})", ""]
    if not robust and recs:
        L += _summary(recs, scen_order)
    if robust and board:
        for f in figs.get("_robustness", []):
            L += [f"![robustness criteria]({f})", ""]
    if robust and not board:
        crits = []
        for row in robust:
            crits += [c for c in row["criteria"] if c not in crits]
        L += [f"## Robustness: success fraction per criterion (engine: "
              f"{', '.join(sorted({r.get('engine', 'pybullet') for r in recs}))})", "",
              "Each criterion is a sweep through the nominal point; its success fraction is the mean success "
              "over its conditions and episodes; overall is the mean over criteria (in the spirit of the "
              "double-pendulum robustness benchmark). **Bold**: the best overall of each task (ties at the "
              "printed precision all bold; never the all-zero reference).", ""]
        top = set()
        for task in (ARM_ID, PENDULUM_ID):
            cell = {row["controller"]: {"mean": row["overall"], "ci_low": row["overall"], "ci_high": row["overall"]}
                    for row in robust if row["task"] == task}
            top |= {(task, c) for c in winners(cell, "success_rate")[0]}
        rows = [[row["controller"], "arm" if row["task"] == ARM_ID else "pendulum"]
                + [f"{row['criteria'][c]:.2f}" if c in row["criteria"] else "–" for c in crits]
                + [f"**{row['overall']:.2f}**" if (row["task"], row["controller"]) in top else f"{row['overall']:.2f}"]
                for row in robust]
        L += [_table(rows, ["controller", "task"] + crits + ["overall"]), ""]
        for f in figs.get("_robustness", []):
            L += [f"![robustness criteria]({f})", ""]
    L += AG.report_lines(doc, (figs.get("_aggregates") or [None])[0], robustness=not board)
    for scen in scen_order:
        srec = [r for r in recs if r["scenario"] == scen]
        env_id = srec[0]["task"]
        L += [f"## {scen}: {TASK_TITLE.get(env_id, env_id)}", ""]
        base = srec[0]["condition"]["kwargs"]
        L += [f"`{env_id}` on the `{srec[0].get('engine', 'pybullet')}` engine; "
              f"{srec[0]['episodes'] // max(len(srec[0]['members']), 1)} episode(s) per condition "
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
            f"`{c}`: `{json.dumps(next(r for r in srec if r['condition']['name'] == c)['condition']['kwargs'], default=json_default)}`"
            for c in conds[:12]) + (" …" if len(conds) > 12 else ""))
        L.append("")
        for f in figs.get(scen, []):
            L += [f"![{scen}]({f})", ""]
        cmp_ = (compare or {}).get(scen)
        if cmp_:
            L += [f"Best baseline vs best agent ({cmp_[0]}; by the scenario's main metric in the showcase "
                  "condition, the all-zero reference excluded), one episode each on one time axis:", "",
                  f"![{scen}: {cmp_[0]}]({cmp_[1]})", ""]
        if gifs.get(scen):
            L += ["One episode per controller (first seed, showcase condition; drawn from the recorded trace"
                  + (", the arm's reference pose as a grey ghost):" if env_id == ARM_ID else
                     "; the ankle stop drawn red while link 1 is within 0.5° of it):"), ""]
            L += [" ".join(f"![{c}]({g})" for c, g in gifs[scen]), ""]
            L += [", ".join(f"[{c}]({g})" for c, g in gifs[scen]), ""]
        _ = base
    return "\n".join(L) + "\n"
