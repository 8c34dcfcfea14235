"""Figures of an evaluation run (matplotlib, Agg backend) and the episode GIFs (imageio).

Every function writes one file atomically (a temporary file in the same
folder, then ``os.replace``) and returns its path.
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .report import _publish  # noqa: E402  (the one atomic-publish helper)
from .rollout import ARM_ID  # noqa: E402

COLORS = plt.rcParams["axes.prop_cycle"].by_key()["color"]


def _color(i: int) -> str:
    return COLORS[i % len(COLORS)]


def _save(fig, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix="." + path.stem, suffix=path.suffix)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=110, bbox_inches="tight")
        _publish(tmp, path)
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.remove(tmp)
    return path


def trajectories(path, env_id: str, title: str, traces: dict[str, dict]) -> Path:
    """All controllers of one scenario on shared axes.

    Arm: θ1 and θ2 (deg) with the reference dashed, and the error norm.
    Pendulum: θ1 − 90° and θv (deg) with the ankle stop (±9.5°) and the 12°
    band marked.
    """
    names = list(traces)
    if env_id == ARM_ID:
        fig, axes = plt.subplots(3, 1, figsize=(8, 7.5), sharex=True)
        for i, n in enumerate(names):
            tr = traces[n]
            t, q = tr["time"], np.degrees(tr["qpos"])
            for j in (0, 1):
                axes[j].plot(t, q[:, j], color=_color(i), lw=1.2, label=n)
            err = (np.degrees(tr["error"]) + 180.0) % 360.0 - 180.0   # wrapped, as in eval.metrics
            axes[2].plot(t, np.maximum(np.linalg.norm(err, axis=1), 1e-3), color=_color(i), lw=1.0, label=n)
        ref = np.degrees(traces[names[0]]["reference"])
        t0 = traces[names[0]]["time"]
        for j in (0, 1):
            axes[j].plot(t0, ref[:, j], "k--", lw=1.0, label="reference")
            axes[j].set_ylabel(f"θ{j + 1} (deg)")
            lo, hi = float(np.min(ref[:, j])), float(np.max(ref[:, j]))
            axes[j].set_ylim(lo - 15.0, hi + 15.0)  # a controller that loses the arm leaves the axis
        axes[2].set_ylabel("‖θd − θ‖ (deg, wrapped)")
        axes[2].set_yscale("log")
        axes[2].set_ylim(1e-3, 400.0)
    else:
        fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
        for i, n in enumerate(names):
            tr = traces[n]
            t = tr["time"]
            axes[0].plot(t, np.degrees(tr["qpos"][:, 0]) - 90.0, color=_color(i), lw=1.2, label=n)
            axes[1].plot(t, np.degrees(tr["theta_v"]), color=_color(i), lw=1.2, label=n)
        for lim in (9.5, -9.5):
            axes[0].axhline(lim, color="grey", ls=":", lw=1.0)
        for ax in axes:
            for lim in (12.0, -12.0):
                ax.axhline(lim, color="lightgrey", ls="--", lw=0.8)
        t_end = max(traces[n]["time"][-1] for n in names)
        for ax in axes:
            ax.axvspan(t_end - 10.0, t_end, color="0.95", zorder=0)
        axes[0].set_ylabel("θ1 − 90° (deg)")
        axes[1].set_ylabel("θv (deg)")
        axes[1].set_ylim(-45, 45)
    axes[0].legend(loc="upper right", fontsize=8, ncol=2)
    axes[-1].set_xlabel("time (s)")
    axes[0].set_title(title)
    for ax in axes:
        ax.grid(alpha=0.3)
    return _save(fig, path)


def bars(path, title: str, conditions: Sequence[str], controllers: Sequence[str],
         panels: Sequence[tuple[str, dict]]) -> Path:
    """Grouped bar charts with interval whiskers.

    ``panels``: (ylabel, {(condition, controller): {"mean", "ci_low", "ci_high"}}).
    """
    n_c, n_k = len(conditions), len(controllers)
    fig, axes = plt.subplots(len(panels), 1, figsize=(min(max(6.0, 1.2 + 0.3 * n_c * n_k), 16.0),
                                                      3.2 * len(panels)), squeeze=False)
    width = 0.8 / max(n_k, 1)
    x = np.arange(n_c)
    for ax, (label, vals) in zip(axes[:, 0], panels):
        for k, ctrl in enumerate(controllers):
            m = np.array([vals.get((c, ctrl), {}).get("mean", np.nan) for c in conditions])
            lo = np.array([vals.get((c, ctrl), {}).get("ci_low", np.nan) for c in conditions])
            hi = np.array([vals.get((c, ctrl), {}).get("ci_high", np.nan) for c in conditions])
            pos = x - 0.4 + width * (k + 0.5)
            ax.bar(pos, m, width * 0.9, color=_color(k), label=ctrl)
            ax.errorbar(pos, m, yerr=[np.nan_to_num(m - lo), np.nan_to_num(hi - m)], fmt="none", ecolor="k",
                        capsize=2, lw=0.8)
        ax.set_ylabel(label)
        ax.set_xticks(x)
        ax.set_xticklabels(conditions, rotation=20 if n_c > 3 else 0, ha="right" if n_c > 3 else "center",
                           fontsize=8)
        ax.grid(axis="y", alpha=0.3)
    axes[0, 0].set_title(title)
    axes[0, 0].legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return _save(fig, path)


def heatmaps(path, title: str, amplitudes: Sequence[float], freqs: Sequence[float],
             grids: dict[str, np.ndarray], amp_unit: str = "× default") -> Path:
    """Success rate over disturbance amplitude × frequency, one panel per controller."""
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


def gif(path, frames: Sequence[np.ndarray], fps: float) -> Path:
    """An animated GIF (looping) of RGB frames."""
    import imageio.v3 as iio
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix="." + path.stem, suffix=".gif")
    os.close(fd)
    try:
        # imageio v3 / pillow: duration per frame in milliseconds
        iio.imwrite(tmp, np.stack([np.asarray(f, dtype=np.uint8) for f in frames]), extension=".gif",
                    duration=int(round(1000.0 / fps)), loop=0)
        _publish(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    return path
