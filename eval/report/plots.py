"""Figures of an evaluation run (matplotlib, Agg backend); the animations are in :mod:`eval.report.animate`.

Every function writes one file atomically (:func:`envs.files.atomic_path`: a temporary file in the
same folder, then ``os.replace``) and returns its path.
"""
from __future__ import annotations

from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from envs.files import atomic_path  # noqa: E402
from envs.scoring import REGION_DEG as UPRIGHT_DEG, STOP_DEV_DEG, WINDOW_S  # noqa: E402  (judged window, bands)

from ..run.rollout import ARM_ID  # noqa: E402

__all__ = ["YLIM_PENDULUM", "COLORS", "trajectories", "LOG_DECADES", "use_log_scale", "bars", "heatmaps",
           "criteria_heatmap"]

YLIM_PENDULUM = 25.0   # deg: the pendulum panels' axis (θv beyond it is marked as off scale)

COLORS = plt.rcParams["axes.prop_cycle"].by_key()["color"]


def _color(i: int) -> str:
    return COLORS[i % len(COLORS)]


def _save(fig, path: Path) -> Path:
    path = Path(path)
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=110, bbox_inches="tight")
    finally:
        plt.close(fig)
    return path


def _grid(n: int, cols: int = 2, w: float = 5.2, h: float = 2.5, extra: float = 0.0):
    cols = max(1, min(cols, n))
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(w * cols + 0.6, h * rows + 1.0 + extra), sharex=True,
                             sharey=True, squeeze=False)
    for ax in axes.flat[n:]:
        ax.axis("off")
    return fig, axes


def trajectories(path, env_id: str, title: str, traces: dict[str, dict],
                 outcomes: dict[str, str] | None = None) -> Path:
    """One panel per controller (shared axes) of one scenario's showcase episode.

    Arm: θd − θ per joint (deg, wrapped), symmetric-log axis so that 0.01° and
    50° both read.  Pendulum: θ1 − 90° and θv (deg) with the judged window
    (last 10 s) shaded, the stop margin ±9.5° and the paper's ±12° region drawn
    and labelled; θv beyond the axis is marked.  ``outcomes`` adds a note per
    controller to its panel title (e.g. the scenario's success rate).
    """
    names = list(traces)
    if not names:
        raise ValueError("trajectories: no traces to plot")
    outcomes = outcomes or {}
    fig, axes = _grid(len(names))
    flat = list(axes.flat)
    if env_id == ARM_ID:
        for ax, n in zip(flat, names):
            tr = traces[n]
            err = (np.degrees(np.asarray(tr["error"])) + 180.0) % 360.0 - 180.0   # wrapped, as in eval.stats.metrics
            for j, c in ((0, _color(0)), (1, _color(1))):
                ax.plot(tr["time"], err[:, j], color=c, lw=1.0, label=f"joint {j + 1}")
            ax.axhline(0.0, color="k", lw=0.6)
            ax.set_yscale("symlog", linthresh=0.01, linscale=0.6)
            ax.set_ylim(-200.0, 200.0)
            ax.set_yticks([-100, -1, -0.01, 0, 0.01, 1, 100])
            ax.set_yticklabels(["−100", "−1", "−0.01", "0", "0.01", "1", "100"], fontsize=7)
        for ax in axes[:, 0]:
            ax.set_ylabel("θd − θ (deg)")
        flat[0].legend(loc="upper right", fontsize=7, ncol=2)
    else:
        t_end = max(float(traces[n]["time"][-1]) for n in names)
        w0 = max(0.0, t_end - WINDOW_S)
        for k, (ax, n) in enumerate(zip(flat, names)):
            tr = traces[n]
            t = tr["time"]
            tv = np.degrees(np.asarray(tr["theta_v"]))
            ax.axvspan(w0, t_end, color="#e3f0e8", zorder=0, label=f"judged window (last {WINDOW_S:g} s)")
            ax.axhspan(-UPRIGHT_DEG, UPRIGHT_DEG, color="0.93", zorder=0)
            for sgn in (1, -1):
                ax.axhline(sgn * STOP_DEV_DEG, color="#c81e1e", ls=":", lw=1.0,
                           label=f"±{STOP_DEV_DEG:g}°: stop margin (success: |θ1 − 90°| below)" if sgn > 0 else None)
                ax.axhline(sgn * UPRIGHT_DEG, color="0.45", ls="--", lw=0.8,
                           label=f"±{UPRIGHT_DEG:g}°: paper's upright region (separate metric)" if sgn > 0 else None)
            ax.plot(t, np.degrees(np.asarray(tr["qpos"])[:, 0]) - 90.0, color=_color(0), lw=1.1, label="θ1 − 90°")
            ax.plot(t, np.clip(tv, -YLIM_PENDULUM, YLIM_PENDULUM), color=_color(1), lw=0.9, alpha=0.85, label="θv")
            off = np.abs(tv) > YLIM_PENDULUM
            if off.any():
                ax.text(0.99, 0.04, f"θv off scale (max |θv| {np.max(np.abs(tv)):.0f}°)", transform=ax.transAxes,
                        ha="right", va="bottom", fontsize=7, color=_color(1))
            ax.set_ylim(-YLIM_PENDULUM, YLIM_PENDULUM)
        for ax in axes[:, 0]:
            ax.set_ylabel("angle (deg)")
        h, lab = flat[0].get_legend_handles_labels()
        fig.legend(h, lab, loc="lower center", ncol=3, fontsize=8, frameon=False, bbox_to_anchor=(0.5, 0.0))
    for ax, n in zip(flat, names):
        ax.set_title(n + (f" — {outcomes[n]}" if n in outcomes else ""), fontsize=9)
        ax.grid(alpha=0.3)
    rows, cols = axes.shape
    for j in range(cols):   # the lowest used panel of each column carries the time axis
        used = [i for i in range(rows) if i * cols + j < len(names)]
        if used:
            ax = axes[used[-1], j]
            ax.xaxis.set_tick_params(labelbottom=True)
            ax.set_xlabel("time (s)")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0.07 if env_id != ARM_ID else 0, 1, 0.97))
    return _save(fig, path)


#: values spanning more than this many decades (largest / smallest positive) get a log axis
LOG_DECADES = 1.5


def use_log_scale(values) -> bool:
    """True when the positive finite ``values`` span more than :data:`LOG_DECADES` decades."""
    v = np.asarray([x for x in values if x is not None and np.isfinite(x) and x > 0], dtype=float)
    return v.size >= 2 and float(np.log10(v.max() / v.min())) > LOG_DECADES


def bars(path, title: str, conditions: Sequence[str], controllers: Sequence[str],
         panels: Sequence[tuple[str, dict]]) -> Path:
    """Grouped bar charts with interval whiskers.

    ``panels``: (ylabel, {(condition, controller): {"mean", "ci_low", "ci_high"}}).
    A panel whose positive values span more than 1.5 decades gets a log axis.  A
    value of exactly 0 is drawn as a "0" mark at the axis floor (on a log axis a
    zero bar would be invisible); a missing value as a hatched grey "n/a" bar.
    """
    n_c, n_k = len(conditions), len(controllers)
    fig, axes = plt.subplots(len(panels), 1, figsize=(min(max(6.0, 1.2 + 0.3 * n_c * n_k), 16.0),
                                                      3.2 * len(panels)), squeeze=False)
    width = 0.8 / max(n_k, 1)
    x = np.arange(n_c)
    for ax, (label, vals) in zip(axes[:, 0], panels):
        means = [v.get("mean") for v in vals.values()]
        lows = [v.get("ci_low") for v in vals.values()]
        log = use_log_scale(means + lows)
        pos_vals = [m for m in means + lows if m is not None and np.isfinite(m) and m > 0]
        if log:
            ax.set_yscale("log")
            floor = 10 ** np.floor(np.log10(min(pos_vals)) - 0.3)
            top = 10 ** np.ceil(np.log10(max(v.get("ci_high", 0) or 0 for v in vals.values()) or 1.0) + 0.1)
            ax.set_ylim(floor, top)
        else:
            floor = 0.0
            top = max([v.get("ci_high") or 0 for v in vals.values()] + [1e-12])
            ax.set_ylim(0.0, top * 1.12)
        y0, y1 = ax.get_ylim()
        na_h = (y0 * (y1 / y0) ** 0.18) if log else 0.18 * (y1 - y0)   # height of an "n/a" placeholder
        for k, ctrl in enumerate(controllers):
            pos = x - 0.4 + width * (k + 0.5)
            for ci, cond in enumerate(conditions):
                v = vals.get((cond, ctrl))
                m = None if v is None else v.get("mean")
                if m is None or not np.isfinite(m):
                    ax.bar(pos[ci], na_h - (floor if log else 0.0), width * 0.9, bottom=floor if log else 0.0,
                           color="white", edgecolor="0.6", hatch="///", lw=0.6)
                    ax.text(pos[ci], na_h, "n/a", ha="center", va="bottom", fontsize=6, color="0.4", rotation=90)
                    continue
                if m == 0:
                    ax.text(pos[ci], y0, "0", ha="center", va="bottom", fontsize=8, color=_color(k),
                            fontweight="bold")
                    continue
                lo, hi = v.get("ci_low", m), v.get("ci_high", m)
                ax.bar(pos[ci], m - (floor if log else 0.0), width * 0.9, bottom=floor if log else 0.0,
                       color=_color(k))
                lo_c = max(lo, floor) if log else lo
                ax.errorbar(pos[ci], m, yerr=[[max(m - lo_c, 0.0)], [max(hi - m, 0.0)]], fmt="none", ecolor="k",
                            capsize=2, lw=0.8)
            ax.bar([np.nan], [np.nan], color=_color(k), label=ctrl)   # legend entry
        ax.set_ylabel(label + (" (log)" if log else ""))
        ax.set_xticks(x)
        ax.set_xticklabels(conditions, rotation=20 if n_c > 3 else 0, ha="right" if n_c > 3 else "center",
                           fontsize=8)
        ax.grid(axis="y", alpha=0.3)
    axes[0, 0].set_title(title)
    h, lab = axes[0, 0].get_legend_handles_labels()
    from matplotlib.patches import Patch
    h += [Patch(facecolor="white", edgecolor="0.6", hatch="///")]
    lab += ["n/a: not measured"]
    axes[0, 0].legend(h, lab, fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0),
                      title='"0": value is 0', title_fontsize=7)
    return _save(fig, path)


def heatmaps(path, title: str, amplitudes: Sequence[float], freqs: Sequence[float],
             grids: dict[str, np.ndarray], amp_unit: str = "× default") -> Path:
    """Success rate over disturbance amplitude × frequency, one panel per controller (missing cells: "n/a")."""
    names = list(grids)
    n = len(names)
    cols = min(n, 3)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols + 1.0, 3.4 * rows + 0.4), squeeze=False,
                             constrained_layout=True)
    im = None
    for ax in axes.flat[n:]:
        ax.axis("off")
    for ax, name in zip(axes.flat, names):
        g = grids[name]
        im = ax.imshow(g, origin="lower", cmap="RdYlGn", vmin=0.0, vmax=1.0, aspect="auto")
        for (i, j), v in np.ndenumerate(g):
            if np.isfinite(v):
                ax.text(j, i, f"{v:.2f}", ha="center", va="center", fontsize=7)
            else:   # not measured: hatched, unlike a measured 0.00 (red)
                ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, hatch="///", edgecolor="0.6",
                                           lw=0))
                ax.text(j, i, "n/a", ha="center", va="center", fontsize=7, color="0.4")
        ax.set_xticks(range(len(freqs)))
        ax.set_xticklabels([f"{f:g}" for f in freqs], fontsize=8)
        ax.set_yticks(range(len(amplitudes)))
        ax.set_yticklabels([f"{a:g}" for a in amplitudes], fontsize=8)
        ax.set_xlabel("frequency (Hz)")
        ax.set_ylabel(f"amplitude ({amp_unit})")
        ax.set_title(name, fontsize=10)
    fig.suptitle(title)
    if im is not None:
        fig.colorbar(im, ax=axes.ravel().tolist(), shrink=0.8, label="success rate")
    return _save(fig, path)


def criteria_heatmap(path, title: str, controllers: Sequence[str], criteria: Sequence[str],
                     values: np.ndarray, overall: Sequence[float]) -> Path:
    """Success fraction of every controller (rows, best overall first) under every robustness criterion
    (columns), with the overall score as the last column; missing cells hatched "n/a"."""
    g = np.column_stack([np.asarray(values, dtype=float), np.asarray(overall, dtype=float)])
    cols = list(criteria) + ["overall"]
    fig, ax = plt.subplots(figsize=(1.0 * len(cols) + 2.6, 0.45 * len(controllers) + 1.8), constrained_layout=True)
    im = ax.imshow(g, cmap="RdYlGn", vmin=0.0, vmax=1.0, aspect="auto")
    for (i, j), v in np.ndenumerate(g):
        if np.isfinite(v):
            ax.text(j, i, f"{v:.2f}", ha="center", va="center", fontsize=8,
                    fontweight="bold" if j == len(cols) - 1 else "normal")
        else:
            ax.add_patch(plt.Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, hatch="///", edgecolor="0.6", lw=0))
            ax.text(j, i, "n/a", ha="center", va="center", fontsize=7, color="0.4")
    ax.axvline(len(cols) - 1.5, color="k", lw=1.5)
    ax.set_xticks(range(len(cols)))
    ax.set_xticklabels(cols, rotation=35, ha="right", fontsize=8)
    ax.set_yticks(range(len(controllers)))
    ax.set_yticklabels(controllers, fontsize=9)
    ax.set_title(title, fontsize=10)
    fig.colorbar(im, ax=ax, shrink=0.9, label="success fraction")
    return _save(fig, path)
