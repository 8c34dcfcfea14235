"""Redraw the papers' figures from simulation.

``python -m eval.tools.paper_figures --out DIR`` writes PNG files:

* Han & Hong (1998) manipulator, Fig. 4-9: target vs. actual joint trajectories,
  position errors and velocity errors of the multivariable controller (``arm-mvc``)
  and the error-compensation controller (``arm-ecc``), for the trapezoidal-velocity
  reference (Fig. 4-7) and the cosine reference of eq. (45) (Fig. 8-9), simulated on
  ``TwoLinkArmTracking-v0`` from the paper's start θ = (0, 0) at rest.  The paper
  simulates the bare arm, so the set without the payload disturbance
  (``fig4_...png``) is the paper's; the same figures with the default payload
  disturbance (2 kg, 0.2 m, 45°·sin(πt)) carry the suffix ``_payload``.  One extra
  figure, ``arm_error_comparison.png``, lays the two controllers' errors side by side.
* Nam & Yi pendulum, Fig. 2-3: drawn by ``eval.tools.pendulum_figures.draw(out_dir)`` when
  that module exists (it is optional here).

Every file is written atomically (:func:`envs.files.atomic_path`: temporary file, then ``os.replace``); the list of
files written is printed at the end.
"""
from __future__ import annotations

import argparse
import importlib
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from envs.files import atomic_path  # noqa: E402
from envs.progress import progress_bar  # noqa: E402

__all__ = ["CONTROLLERS", "REFERENCES", "PAPER_FIGURES", "JOINT_COLORS", "simulate_arm", "draw_arm",
           "draw_pendulum", "main"]

CONTROLLERS = {
    "arm-mvc": "multivariable controller (arm-mvc)",
    "arm-ecc": "error-compensation controller (arm-ecc)",
}
REFERENCES = {"trapezoid": "trapezoidal-velocity reference", "cosine": "cosine reference, eq. (45)"}
# (figure number, controller, reference, kind) as in the paper
PAPER_FIGURES = [
    (4, "arm-mvc", "trapezoid", "position"),
    (5, "arm-mvc", "trapezoid", "velocity"),
    (6, "arm-ecc", "trapezoid", "position"),
    (7, "arm-ecc", "trapezoid", "velocity"),
    (8, "arm-mvc", "cosine", "position"),
    (9, "arm-ecc", "cosine", "position"),
]
JOINT_COLORS = ("tab:blue", "tab:orange")


def simulate_arm(name: str, reference: str, disturbance, episode_s: float = 8.0, seed: int = 0) -> dict:
    """One episode of baseline ``name`` on ``TwoLinkArmTracking-v0`` from θ = (0, 0) at rest.

    Returns
    -------
    dict of arrays, angles in degrees: ``t`` (s, the time of each sample), ``q``, ``qd``
    (deg, deg/s, shape (T, 2)), ``q_ref``, ``qd_ref``, ``err`` (θd − θ), ``err_d``
    (θ̇d − θ̇), ``torque`` (N·m).  Sample 0 is the initial state.
    """
    import baselines
    from envs.episode import make_env, rollout

    env = make_env("TwoLinkArmTracking-v0", {"reference": reference, "disturbance": disturbance,
                                             "episode_s": episode_s})
    try:
        tr, _ = rollout(env, baselines.make(name, env), seed, options={"qpos": [0.0, 0.0], "qvel": [0.0, 0.0]})
    finally:
        env.close()
    q, qd = np.degrees(tr["qpos"][:, :2]), np.degrees(tr["qvel"][:, :2])
    ref, ref_d = np.degrees(tr["reference"]), np.degrees(tr["reference_rate"])
    torque = np.vstack([np.zeros((1, tr["torque"].shape[1])), tr["torque"]])
    return {"t": tr["time"], "q": q, "qd": qd, "q_ref": ref, "qd_ref": ref_d,
            "err": ref - q, "err_d": ref_d - qd, "torque": torque}


def _rms(x):
    return np.sqrt(np.mean(np.asarray(x) ** 2, axis=0))


def _save(fig, path: str) -> str:
    try:
        with atomic_path(path) as tmp, open(tmp, "wb") as f:
            fig.savefig(f, format="png", dpi=110)
    finally:
        plt.close(fig)
    return path


def _condition(disturbance) -> str:
    return "payload disturbance on (2 kg, 0.2 m, 45°·sin πt)" if disturbance else "no disturbance (the paper's bare arm)"


def _position_figure(num, name, reference, disturbance, run):
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(10, 6.5), sharex=True, constrained_layout=True)
    for j in range(2):
        c = JOINT_COLORS[j]
        ax1.plot(run["t"], run["q_ref"][:, j], "--", color=c, lw=1.2, label=f"joint {j + 1} target $\\theta_{{d{j + 1}}}$")
        ax1.plot(run["t"], run["q"][:, j], "-", color=c, lw=2.2, alpha=0.6, label=f"joint {j + 1} actual $\\theta_{{{j + 1}}}$")
    ax1.set_ylabel("joint angle (deg)")
    ax1.set_title("(a) target and actual trajectory of each joint")
    ax1.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    rms = _rms(run["err"])
    for j in range(2):
        ax2.plot(run["t"], run["err"][:, j], color=JOINT_COLORS[j],
                 label=f"joint {j + 1} (RMS {rms[j]:.3f}°)")
    ax2.axhline(0, color="k", lw=0.5)
    ax2.set_ylabel(r"position error $\theta_d - \theta$ (deg)")
    ax2.set_xlabel("time (s)")
    ax2.set_title("(b) position error")
    ax2.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    fig.suptitle(f"Han & Hong Fig. {num}: {CONTROLLERS[name]}, {REFERENCES[reference]}\n"
                 f"{_condition(disturbance)}; start θ = (0, 0) at rest", fontsize=10)
    return fig


def _velocity_figure(num, name, reference, disturbance, run):
    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True, constrained_layout=True)
    for j in range(2):
        ax, c = axes[j], JOINT_COLORS[j]
        ax.plot(run["t"], run["qd_ref"][:, j], "--", color="k", lw=1.2, label=f"target $\\dot\\theta_{{d{j + 1}}}$")
        ax.plot(run["t"], run["qd"][:, j], "-", color=c, lw=2.0, alpha=0.7, label=f"actual $\\dot\\theta_{{{j + 1}}}$")
        ax.set_ylabel("angular velocity (deg/s)")
        ax.set_title(f"({'ab'[j]}) target and actual velocity of joint {j + 1}")
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    rms = _rms(run["err_d"])
    for j in range(2):
        axes[2].plot(run["t"], run["err_d"][:, j], color=JOINT_COLORS[j],
                     label=f"joint {j + 1} (RMS {rms[j]:.2f}°/s)")
    axes[2].axhline(0, color="k", lw=0.5)
    axes[2].set_ylabel(r"velocity error $\dot\theta_d - \dot\theta$ (deg/s)")
    axes[2].set_xlabel("time (s)")
    axes[2].set_title("(c) velocity error of each joint")
    axes[2].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle(f"Han & Hong Fig. {num}: {CONTROLLERS[name]}, {REFERENCES[reference]}\n"
                 f"{_condition(disturbance)}; start θ = (0, 0) at rest", fontsize=10)
    return fig


def _comparison_figure(runs, conditions):
    refs = list(REFERENCES)
    fig, axes = plt.subplots(len(refs), len(conditions), figsize=(6 * len(conditions), 7),
                             sharex=True, squeeze=False, constrained_layout=True)
    styles = {"arm-mvc": "-", "arm-ecc": ":"}
    for r, ref in enumerate(refs):
        for c, dist in enumerate(conditions):
            ax = axes[r][c]
            for name in CONTROLLERS:
                run = runs[(name, ref, dist)]
                rms = _rms(run["err"])
                for j in range(2):
                    ax.plot(run["t"], run["err"][:, j], styles[name], color=JOINT_COLORS[j], lw=1.4,
                            label=f"{name} joint {j + 1} (RMS {rms[j]:.3f}°)")
            ax.axhline(0, color="k", lw=0.5)
            ax.set_title(f"{REFERENCES[ref]}; {'payload on' if dist else 'no disturbance'}", fontsize=9)
            ax.set_ylabel(r"position error $\theta_d - \theta$ (deg)")
            ax.grid(alpha=0.3)
            ax.legend(loc="upper right", fontsize=7)
        for ax in axes[-1]:
            ax.set_xlabel("time (s)")
    fig.suptitle("Han & Hong manipulator: position error of the two controllers (start θ = (0, 0))", fontsize=10)
    return fig


def draw_arm(out_dir: str, disturbances=(None, "default"), episode_s: float = 8.0, quiet: bool = False) -> list[str]:
    """Draw Fig. 4-9 for each disturbance setting (None = the paper's) and the comparison.

    A progress bar over the simulations on a terminal (:func:`envs.progress.progress_bar`; none with
    ``quiet``, which also drops the per-simulation lines).  Returns the paths written.
    """
    os.makedirs(out_dir, exist_ok=True)
    runs, written = {}, []
    bar = progress_bar(len(disturbances) * len(CONTROLLERS) * len(REFERENCES), "figures", unit="run", quiet=quiet)
    say = print if bar.disable else bar.write
    for dist in disturbances:
        for name in CONTROLLERS:
            for ref in REFERENCES:
                runs[(name, ref, dist)] = simulate_arm(name, ref, dist, episode_s=episode_s)
                rms = _rms(runs[(name, ref, dist)]["err"])
                bar.update()
                if not quiet:
                    say(f"  simulated {name:8s} {ref:9s} disturbance={dist!s:7s}  RMS error "
                        f"{rms[0]:.3f}°, {rms[1]:.3f}°")
        suffix = "" if dist is None else "_payload"
        for num, name, ref, kind in PAPER_FIGURES:
            make = _position_figure if kind == "position" else _velocity_figure
            fig = make(num, name, ref, dist, runs[(name, ref, dist)])
            path = os.path.join(out_dir, f"fig{num}_{name.split('-')[1]}_{ref}_{kind}{suffix}.png")
            written.append(_save(fig, path))
    bar.close()
    written.append(_save(_comparison_figure(runs, list(disturbances)),
                         os.path.join(out_dir, "arm_error_comparison.png")))
    return written


def draw_pendulum(out_dir: str) -> list[str]:
    """Call ``eval.tools.pendulum_figures.draw(out_dir)`` if that module exists; else skip."""
    try:
        pendulum_figures = importlib.import_module("eval.tools.pendulum_figures")
    except ModuleNotFoundError as exc:
        if exc.name != "eval.tools.pendulum_figures":
            raise
        print("eval.tools.pendulum_figures not found: pendulum figures skipped")
        return []
    written = pendulum_figures.draw(out_dir)
    return [str(p) for p in (written or [])]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m eval.tools.paper_figures", description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True, help="output directory (created if missing)")
    ap.add_argument("--disturbance", choices=("none", "default", "both"), default="both",
                    help="arm figures without the payload (the paper's), with it, or both (default)")
    ap.add_argument("--episode-s", type=float, default=8.0, help="arm episode length, s (default 8)")
    ap.add_argument("--skip-pendulum", action="store_true", help="draw the manipulator figures only")
    ap.add_argument("--quiet", action="store_true", help="no progress bar, no per-simulation lines")
    args = ap.parse_args(argv)
    if not (args.episode_s > 0):
        ap.error(f"--episode-s must be > 0, got {args.episode_s}")
    dists = {"none": (None,), "default": ("default",), "both": (None, "default")}[args.disturbance]
    print(f"Han & Hong manipulator figures -> {args.out}")
    written = draw_arm(args.out, dists, args.episode_s, quiet=args.quiet)
    if not args.skip_pendulum:
        print(f"Nam & Yi pendulum figures -> {args.out}")
        written += draw_pendulum(args.out)
    print(f"wrote {len(written)} figure(s):")
    for p in written:
        print(f"  {p}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
