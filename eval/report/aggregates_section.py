"""The report's aggregates section: the figure of :func:`eval.stats.aggregates.compute`'s output, its markdown,
and the provenance (seeds, records) of every report figure."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from envs.files import atomic_path

from ..stats.aggregates import ARM_ID, PENDULUM_ID

__all__ = ["figure", "write_figure", "report_lines", "poi_text", "figure_sources"]


def figure(agg: dict):
    """A matplotlib figure of ``compute``'s output: per robot IQM, P(improvement), performance profile."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tasks = list(agg["tasks"])
    fig, axes = plt.subplots(max(len(tasks), 1), 3, figsize=(15, 3.8 * max(len(tasks), 1)), squeeze=False,
                             constrained_layout=True)
    for row, task in zip(axes, tasks):
        res = agg["tasks"][task]
        short = "pendulum" if task == PENDULUM_ID else "arm"
        units = list(res["iqm"])
        y = np.arange(len(units))
        m = np.array([res["iqm"][u]["mean"] for u in units])
        lo = np.array([res["iqm"][u]["ci_low"] for u in units])
        hi = np.array([res["iqm"][u]["ci_high"] for u in units])
        colors = ["C0" if res["kind"][u] == "agent" else "C3" for u in units]
        row[0].barh(y, hi - lo, left=lo, color=colors, alpha=0.35)
        row[0].plot(m, y, "k|", ms=14, mew=2)
        row[0].set_yticks(y, units)
        row[0].set_xlabel("IQM of the normalized score")
        if task == ARM_ID:
            row[0].set_xscale("log")
        row[0].set_title(f"{short}: IQM, 95 % stratified-bootstrap CI\n({res['normalization']})", fontsize=9)
        poi = res["probability_of_improvement"]
        keys = list(poi)
        yk = np.arange(len(keys))
        if keys:
            pm = np.array([poi[k]["mean"] for k in keys])
            pl = np.array([poi[k]["mean"] if poi[k]["ci_low"] is None else poi[k]["ci_low"] for k in keys])
            ph = np.array([poi[k]["mean"] if poi[k]["ci_high"] is None else poi[k]["ci_high"] for k in keys])
            row[1].barh(yk, ph - pl, left=pl, color="C2", alpha=0.35)
            row[1].plot(pm, yk, "k|", ms=14, mew=2)
            row[1].set_yticks(yk, keys, fontsize=7)
        row[1].axvline(0.5, color="0.4", ls=":")
        row[1].set_xlim(0, 1)
        row[1].set_xlabel("P(agent group > baseline)")
        row[1].set_title(f"{short}: probability of improvement", fontsize=9)
        pp = res["performance_profile"]
        tau = np.asarray(pp["tau"])
        for i, u in enumerate(units):
            p = pp["profiles"][u]
            row[2].plot(tau, p["fraction"], label=u, color=f"C{i % 10}")
            row[2].fill_between(tau, p["ci_low"], p["ci_high"], color=f"C{i % 10}", alpha=0.15)
        if task == ARM_ID:
            row[2].set_xscale("log")
        row[2].set_xlabel("normalized score τ")
        row[2].set_ylabel("fraction of runs × tasks with score > τ")
        row[2].set_title(f"{short}: performance profile", fontsize=9)
        row[2].legend(fontsize=7)
        for ax in row:
            ax.grid(alpha=0.3)
    return fig


def write_figure(path, agg: dict):
    """Draw :func:`figure` to ``path`` (PNG, atomically); return the path."""
    import matplotlib.pyplot as plt
    path = Path(path)
    fig = figure(agg)
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=100)
    finally:
        plt.close(fig)
    return path


def report_lines(doc: dict, fig_path: str | None = None, robustness: bool = True) -> list[str]:
    """The report's aggregate section (markdown lines); ``robustness=False`` leaves out the table of the
    robustness intervals (the leaderboard, :mod:`eval.report.leaderboard`, holds them)."""
    L = []
    robust = [r for r in doc.get("robustness") or [] if "criteria_ci" in r] if robustness else []
    if robust:
        crits = list(dict.fromkeys(c for r in robust for c in r["criteria_ci"]))
        L += ["## Robustness: 95 % intervals", "",
              "Success fraction per criterion (episodes of its conditions pooled; Wilson score interval, for an "
              "agent group its hull with the two-stage bootstrap) and overall (mean over criteria; bootstrap over "
              "training seeds and the episodes of every condition), eval.stats.metrics.criterion_intervals.", "",
              "| controller | task | " + " | ".join(crits) + " | overall |", "|---" * (len(crits) + 3) + "|"]
        for r in robust:
            cells = [(f"{v['mean']:.2f} [{v['ci_low']:.2f}, {v['ci_high']:.2f}] (n={v['episodes']})"
                      if (v := r["criteria_ci"].get(c)) else "–") for c in crits]
            o = r["overall_ci"]
            L.append(f"| {r['controller']} | {'arm' if r['task'] == ARM_ID else 'pendulum'} | " + " | ".join(cells)
                     + f" | **{o['mean']:.2f}** [{o['ci_low']:.2f}, {o['ci_high']:.2f}] |")
        L.append("")
    agg = doc.get("aggregates")
    if not agg or not agg.get("tasks"):
        return L
    L += ["## Aggregates (Agarwal et al. 2021, rliable)", "",
         f"{agg['method']}. Runs = training seeds (one for a baseline), tasks = scenario × condition; "
         "IQM intervals resample runs and tasks, probability-of-improvement intervals resample runs.", ""]
    for task, res in agg["tasks"].items():
        L += [f"**{'pendulum' if task == PENDULUM_ID else 'arm'}**: {len(res['task_labels'])} tasks, "
              f"normalized score = {res['normalization']}.", ""]
        L += ["| controller | IQM [95 % CI] |", "|---|---|"]
        L += [f"| {u} | {v['mean']:.3g} [{v['ci_low']:.3g}, {v['ci_high']:.3g}] |" for u, v in res["iqm"].items()]
        if res["probability_of_improvement"]:
            L += ["", "| agent group > baseline | P(improvement) [95 % CI] |", "|---|---|"]
            L += [f"| {k} | {poi_text(v)} |" for k, v in res["probability_of_improvement"].items()]
            if any(v.get("resampled") == "tasks" for v in res["probability_of_improvement"].values()):
                L += ["", "†: one run on each side, so the runs cannot be resampled; the interval resamples the "
                      "tasks instead (eval.stats.aggregates.improvement)."]
        L.append("")
    if fig_path:
        L += [f"![aggregates]({fig_path})", ""]
    return L


def poi_text(v: dict) -> str:
    """A probability of improvement as the report prints it: "0.62 [0.41, 0.80]", "†" when the tasks were
    resampled (one run each side), "n/a: one run each, one task" when nothing could be."""
    if v.get("ci_low") is None:
        return f"{v['mean']:.2f} (interval n/a: one run each, one task)"
    return f"{v['mean']:.2f} [{v['ci_low']:.2f}, {v['ci_high']:.2f}]" + (" †" if v.get("resampled") == "tasks" else "")


def figure_sources(doc: dict, figs: dict, showcase: dict | None = None) -> dict[str, dict]:
    """For every report figure: the evaluation seeds it came from and the records holding its per-episode values.

    ``figs`` is the report's ``{scenario or "_robustness"/"_aggregates": [paths]}``;
    a trajectory figure comes from one showcase episode per controller (its seed).
    """
    out = {}
    recs = doc["records"]
    for key, paths in figs.items():
        if key == "_aggregates":
            idx = list(range(len(recs)))
        elif key == "_robustness":
            idx = [i for i, r in enumerate(recs) if r["condition"]["criteria"]]
        else:
            idx = [i for i, r in enumerate(recs) if r["scenario"] == key]
        seeds = sorted({s for i in idx for s in recs[i]["eval_seeds"]})
        for p in paths:
            entry = {"seeds": seeds, "records": idx,
                     "values": "records[i].per_episode (training seeds × eval_seeds)"}
            if p.endswith("_trajectories.png") and showcase:
                entry["seeds"] = sorted({v["seed"] for (sc, _), v in showcase.items() if sc == key})
                entry["values"] = "one showcase episode per controller (first seed, first training seed)"
            out[p] = entry
    return out
