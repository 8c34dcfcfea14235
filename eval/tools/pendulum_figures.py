"""Nam & Yi Fig. 2-3 redrawn from simulation: the pendulum's recovery from the paper's start.

``draw(out_dir)`` writes (PNG, atomically):

* ``nam_yi_fig3_recovery.png`` -- joint angles over time (θ1 − 90°, θ2, θv, θ3)
  from θ1 = 100°, θ2 = −25° with the default disturbance, under the switching
  controller (``dip-hybrid``), the controller in charge shaded (SFC vs fuzzy +
  NFC); below, the torque τ2 and the fuzzy reference θ2d.  Left: the first 12 s
  (the recovery), right: the whole 20 s episode.
* ``nam_yi_fig2_snapshots.png`` -- a strip of stick figures (from the true
  joint angles with :meth:`envs.models.PlanarChain.joint_positions`) at the
  moments of the paper's Fig. 2 (a)-(e): the start on the ankle stop, the first
  entry into the SFC region, the exit, the final entry, and the disturbed
  balance.
* ``nam_yi_random_starts.png`` -- only when a survey JSON is given (``python -m
  eval.tools.pendulum_figures --survey 50`` runs one, or pass the file written by
  ``python -m baselines.pendulum --json``): success per start (Δθ1, θ2) for
  state feedback alone and for the switching controller.

Run: ``python -m eval.tools.pendulum_figures --out runs/figures [--survey 50]``.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from envs.files import atomic_path, atomic_write  # noqa: E402

__all__ = ["SFC_COLOR", "FUZZY_COLOR", "paper_run", "recovery_figure", "snapshot_times", "snapshots_figure",
           "survey_figure", "draw", "main"]

SFC_COLOR, FUZZY_COLOR = "#cfe8cf", "#f6dcc0"


def _save(fig, path: Path) -> str:
    path = Path(path)
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=110, bbox_inches="tight")
    finally:
        plt.close(fig)
    return str(path)


def paper_run(seed: int = 0, disturbance="default"):
    """The paper's scenario under ``dip-hybrid`` on the one loop (:func:`envs.episode.rollout`).

    Returns (trace, controller, env); the trace is :mod:`envs.scoring`'s plus the
    per-step views the figures draw (the states after each step): ``t``, ``q``
    (θ1, θ2, θ3, rad), ``tv`` (θv, rad), ``tau`` (τ2, N·m), ``mode`` and
    ``theta2d`` (the controller's mode and fuzzy reference after each step).
    """
    import baselines
    from baselines.base import OneEnv
    from envs.episode import make_env, rollout

    env = make_env("DoublePendulumBalance-v0", {"start": "paper", "disturbance": disturbance})
    ctrl = baselines.make("dip-hybrid", env)
    tr, _ = rollout(env, OneEnv(ctrl), seed, attrs=("mode", "theta2d"))   # scalar form: str modes per step
    tr.update(t=tr["time"][1:], q=tr["qpos"][1:], tv=tr["theta_v"][1:], tau=tr["torque"][:, 0],
              theta2d=np.asarray(tr["theta2d"], dtype=float))
    return tr, ctrl, env


def _segments(t, modes):
    """[(t0, t1, mode)] runs of equal mode."""
    out, start = [], 0
    for i in range(1, len(modes) + 1):
        if i == len(modes) or modes[i] != modes[start]:
            t0 = t[start] - (t[1] - t[0])
            out.append((t0, t[i - 1], modes[start]))
            start = i
    return out


def _shade(ax, segs, t_max):
    for t0, t1, m in segs:
        if t0 > t_max:
            break
        ax.axvspan(t0, min(t1, t_max), color=SFC_COLOR if m == "sfc" else FUZZY_COLOR, lw=0, zorder=0)


def recovery_figure(tr, path) -> str:
    from baselines.pendulum import balance_metrics

    t = tr["t"]
    d1 = np.degrees(tr["q"][:, 0] - math.pi / 2)
    th2, th3 = np.degrees(tr["q"][:, 1]), np.degrees(tr["q"][:, 2])
    tv = np.degrees(tr["tv"])
    segs = _segments(t, tr["mode"])
    m = balance_metrics(tr)
    fig, axes = plt.subplots(2, 2, figsize=(13, 6.5), sharex="col", gridspec_kw={"height_ratios": [2.2, 1],
                                                                                   "width_ratios": [1.6, 1]})
    for col, t_max in enumerate((12.0, t[-1])):
        ax = axes[0, col]
        _shade(ax, segs, t_max)
        w = t <= t_max
        ax.plot(t[w], d1[w], color="k", lw=1.4, label="θ1 − 90° (link 1, passive)")
        ax.plot(t[w], th2[w], color="C0", lw=1.0, label="θ2 (joint 2)")
        ax.plot(t[w], tv[w], color="C3", lw=1.0, ls="--", label="θv (virtual link)")
        ax.plot(t[w], th3[w], color="C2", lw=0.7, alpha=0.7, label="θ3 (disturbance link)")
        for y, st, lab in ((10, "-", "ankle stop ±10°"), (12, ":", "hand-back ±12°"), (2, "-.", "SFC entry ±2°")):
            ax.axhline(y, color="0.4", ls=st, lw=0.7, label=lab if col == 0 else None)
            ax.axhline(-y, color="0.4", ls=st, lw=0.7)
        ax.set_ylim(-32, 32)
        ax.set_ylabel("angle [deg]")
        ax.grid(alpha=0.3)
        ax = axes[1, col]
        _shade(ax, segs, t_max)
        ax.plot(t[w], tr["tau"][w], color="C4", lw=0.8, label="τ2 [N·m]")
        ax.plot(t[w], np.degrees(tr["theta2d"][w]) / 10, color="C1", lw=0.9, label="θ2d / 10 [deg] (fuzzy)")
        ax.set_ylim(-2.2, 2.2)
        ax.set_xlabel("time [s]")
        ax.grid(alpha=0.3)
        ax.set_xlim(0, t_max)
    axes[0, 0].set_title("recovery (first 12 s)")
    axes[0, 1].set_title("whole episode (20 s)")
    from matplotlib.patches import Patch
    h, lab = axes[0, 0].get_legend_handles_labels()
    h += [Patch(color=SFC_COLOR), Patch(color=FUZZY_COLOR)]
    lab += ["SFC in charge", "fuzzy + NFC in charge"]
    axes[0, 0].legend(h, lab, loc="lower right", fontsize=7.5, ncol=3)
    axes[1, 0].legend(loc="lower right", fontsize=7.5, ncol=2)
    n_entries = sum(1 for s in segs if s[2] == "sfc")
    fig.suptitle("Nam & Yi Fig. 3 redrawn: switching controller (fuzzy reference + NFC, SFC near upright) "
                 "from θ1 = 100°, θ2 = −25°, disturbance θ3 = 24°·sin(πt)\n"
                 f"SFC entered {n_entries}×; last 10 s: balanced = {m['balanced']}, "
                 f"RMS(θ1 − 90°) = {m['rms_theta1_deg']:.2f}°, RMS(θv) = {m['rms_theta_v_deg']:.2f}°, "
                 f"max|θ1 − 90°| = {m['max_theta1_deg']:.2f}°", fontsize=10)
    return _save(fig, path)


def snapshot_times(tr):
    """The moments of Fig. 2 (a)-(e) in this run: [(label, index)]."""
    modes, t = tr["mode"], tr["t"]
    entries = [i for i in range(1, len(modes)) if modes[i] == "sfc" and modes[i - 1] != "sfc"]
    exits = [i for i in range(1, len(modes)) if modes[i] != "sfc" and modes[i - 1] == "sfc"]
    n = len(t)
    out = [("(a) start, on the stop", 0)]
    mid = entries[0] // 2 if entries else n // 20
    out.append(("fuzzy + NFC", mid))
    if entries:
        out.append(("(b) enters SFC region", entries[0]))
    if exits:
        out.append(("(c) leaves: too fast", exits[0]))
        back = [i for i in entries if i > exits[0]]
        if back:
            out.append(("(c) re-entry attempt", back[0]))
    if entries:
        out.append(("(d) final SFC entry", entries[-1]))
    # (d)/(e): disturbed balance, at the extremes and the middle of one disturbance period
    # over the last disturbance period (2 s = 400 steps at 200 Hz)
    last = np.abs(tr["q"][-400:, 0] - math.pi / 2)
    tail = sorted([(int(np.argmax(last)) + n - 400, "(d)-(e) disturbed: max lean"),
                   (int(np.argmin(last)) + n - 400, "(d)-(e) disturbed: upright")])
    out += [(lab, k) for k, lab in tail]
    return out


def snapshots_figure(tr, params, path) -> str:
    from envs.models import pendulum_chain

    chain = pendulum_chain(params)
    picks = snapshot_times(tr)
    fig, axes = plt.subplots(1, len(picks), figsize=(2.4 * len(picks), 4.4), sharey=True)
    lim = params.ankle_limit
    for ax, (label, i) in zip(axes, picks):
        q = tr["q"][i]
        pts = chain.joint_positions(q)
        mode = tr["mode"][i]
        ax.set_facecolor(SFC_COLOR if mode == "sfc" else FUZZY_COLOR)
        r = 0.16
        for s in (-1, 1):  # the ankle stop
            a = math.pi / 2 + s * lim
            ax.plot([0, r * math.cos(a)], [0, r * math.sin(a)], color="0.5", lw=0.8, ls=":")
        ax.plot([-0.12, 0.12], [0, 0], color="0.3", lw=3)
        ax.plot(pts[:2, 0], pts[:2, 1], color="k", lw=4, solid_capstyle="round")
        ax.plot(pts[1:3, 0], pts[1:3, 1], color="C0", lw=3.5, solid_capstyle="round")
        ax.plot(pts[2:4, 0], pts[2:4, 1], color="C2", lw=2.5, solid_capstyle="round")
        ax.plot(pts[:3, 0], pts[:3, 1], "o", color="0.2", ms=4)
        # virtual link's centre of mass
        com = chain.com_positions(q)
        m2, m3 = params.links()[1].mass, params.links()[2].mass
        c = (m2 * com[1] + m3 * com[2]) / (m2 + m3)
        ax.plot(*c, "x", color="C3", ms=7, mew=2)
        ax.plot([0, 0], [0, 0.56], color="0.7", lw=0.5)
        ax.set_xlim(-0.28, 0.28)
        ax.set_ylim(-0.03, 0.58)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        d1 = math.degrees(q[0] - math.pi / 2)
        ax.set_title(f"{label}\nt = {tr['t'][i]:.2f} s", fontsize=8)
        ax.set_xlabel(f"θ1−90° = {d1:+.1f}°\nθ2 = {math.degrees(q[1]):+.1f}°, θ3 = {math.degrees(q[2]):+.0f}°\n"
                      f"{'SFC' if mode == 'sfc' else 'fuzzy + NFC'}", fontsize=7.5)
    fig.suptitle("Nam & Yi Fig. 2 redrawn: snapshots of the recovery (black: link 1 on the passive ankle, dotted: "
                 "its ±10° stop; blue: link 2; green: disturbance link 3; ×: virtual link's CoM; "
                 "background: controller in charge)", fontsize=9)
    return _save(fig, path)


def survey_figure(rows, path) -> str:
    labels = list(dict.fromkeys(r["controller"] for r in rows))
    fig, axes = plt.subplots(1, len(labels), figsize=(4.6 * len(labels), 4.0), sharey=True, squeeze=False)
    for ax, lab in zip(axes[0], labels):
        rs = [r for r in rows if r["controller"] == lab]
        ok = np.array([r["balanced"] for r in rs])
        x = np.array([r["dtheta1_deg"] for r in rs])
        y = np.array([r["theta2_deg"] for r in rs])
        ax.scatter(x[ok], y[ok], marker="o", color="C2", label=f"balanced ({ok.sum()})")
        ax.scatter(x[~ok], y[~ok], marker="x", color="C3", label=f"failed ({(~ok).sum()})")
        ax.plot([10], [-25], "*", color="k", ms=12, label="paper start (location only)")
        note = "" if lab in ("dip-sfc", "dip-hybrid") else " (variant, not the paper's)"
        ax.set_title(f"{lab}{note}: {ok.sum()}/{len(rs)} balanced", fontsize=10)
        ax.set_xlabel("initial θ1 − 90° [deg]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7.5, loc="upper right")
    axes[0, 0].set_ylabel("initial θ2 [deg]")
    fig.suptitle("Seeded random starts (at rest, default disturbance): which starts each controller recovers from "
                 "(balanced over the last 10 s of 20 s)", fontsize=9.5)
    return _save(fig, path)


def draw(out_dir, survey=None) -> list[str]:
    """Write the pendulum figures into ``out_dir``; return the written paths.

    Parameters
    ----------
    out_dir : path
    survey : None, a path to a JSON of :func:`baselines.pendulum.survey_starts` rows, or a list of rows
        Draws ``nam_yi_random_starts.png`` when given (or when ``out_dir/pendulum_survey.json`` exists).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    tr, ctrl, env = paper_run()
    written = [recovery_figure(tr, out / "nam_yi_fig3_recovery.png"),
               snapshots_figure(tr, env.unwrapped.nominal_params, out / "nam_yi_fig2_snapshots.png")]
    env.close()
    if survey is None and (out / "pendulum_survey.json").exists():
        survey = out / "pendulum_survey.json"
    if survey is not None:
        rows = survey if isinstance(survey, list) else json.loads(Path(survey).read_text())
        written.append(survey_figure(rows, out / "nam_yi_random_starts.png"))
    return written


def main(argv=None) -> int:
    import argparse

    ap = argparse.ArgumentParser(prog="python -m eval.tools.pendulum_figures", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="runs/figures")
    ap.add_argument("--survey", type=int, default=0,
                    help="also run N seeded random starts (≈ 2 s each per controller) and map them")
    ap.add_argument("--controllers", default="dip-sfc,dip-hybrid",
                    help="survey controllers, comma-separated (labels of baselines.pendulum.SURVEY)")
    a = ap.parse_args(argv)
    survey = None
    if a.survey > 0:
        from baselines.pendulum import survey_starts

        survey = survey_starts(range(a.survey), tuple(a.controllers.split(",")))
        atomic_write(Path(a.out) / "pendulum_survey.json", json.dumps(survey, indent=1))
    for p in draw(a.out, survey):
        print(p)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
