"""Learning curves of the trained agents: the success measure against env steps, from committed logs.

Usage::

    python -m eval.tools.learning_curves log RUN_DIR --name NAME [--group G] [--n-seeds N]
    python -m eval.tools.learning_curves baselines [--n-seeds N]
    python -m eval.tools.learning_curves report --out DIR
    python -m eval.tools.learning_curves compare GROUP_A GROUP_B --out DIR [--env ID]

``log`` scores every checkpoint of a training run of ``python -m train``
(``checkpoints/rl_model_<steps>_steps.zip`` with its VecNormalize statistics,
and the final ``model.zip``) with :func:`agents.score.score` on the first N
(default 5) committed quick-score seeds :data:`agents.score.EVAL_SEEDS`, and
writes ``agents/trained/curves/<NAME>/curve.csv`` (one row per checkpoint) next to
a copy of the run's ``evaluations.npz`` (the in-training reward evaluations on
the eval env seeded 500000 + seed) and ``run.json``.  It resumes: checkpoints
already in the CSV are not scored again.  The in-training evaluation of
``python -m train`` logs only the (shaped) training reward, not the success
measure, hence this pass over the checkpoints (no retraining).

``baselines`` scores the classical baselines of both tasks on the same seeds
into ``agents/trained/curves/baselines.csv``.

``report`` reads only those committed files and draws, per task and agent
family (``group``), the success measure against env steps -- pendulum: the
balanced fraction of the random starts; arm: RMS tracking error (deg, log
scale) -- as the mean over training seeds with a 95 % Student-t interval
(mean ± t₀.₉₇₅,ₙ₋₁·s/√n, n training seeds; no band for one seed), the
baselines as horizontal lines; PNGs and ``learning_curves.md`` in DIR.
``compare`` draws two families of one task on one figure (means, 95 % bands, each seed) and writes
``DIR/<task>_<A>_vs_<B>.md``: both families at every checkpoint they share, each run's final measure,
and the difference of the final means with a 95 % Welch interval and the Welch t-test's p-value (e.g. one
recipe trained on single envs and on the batched env).
All writes are atomic (:func:`envs.files.atomic_write`).
"""
from __future__ import annotations

import argparse
import csv
import io
import json
import math
import re
import shutil
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from envs.files import atomic_write

__all__ = ["LOGS_DIR", "BASELINES_CSV", "PEN", "ARM", "MEASURE", "CURVE_FIELDS", "CurveError", "score_row",
           "read_csv", "write_csv", "run_checkpoints", "log_run", "log_baselines", "t_quantile_975", "Curve",
           "load_logs", "aggregate", "draw", "report", "welch", "compare", "Args", "parse_args", "main"]

LOGS_DIR = Path(__file__).resolve().parents[2] / "agents" / "trained" / "curves"
BASELINES_CSV = "baselines.csv"
PEN = "DoublePendulumBalance-v0"
ARM = "TwoLinkArmTracking-v0"
#: per task: (CSV column plotted, axis label, log scale, higher is better)
MEASURE = {PEN: ("random_balanced", "balanced fraction of random starts", False, True),
           ARM: ("rms_deg", "RMS tracking error (deg)", True, False)}
CURVE_FIELDS = ("name", "group", "env_id", "seed", "steps", "n_seeds", "paper_balanced", "random_balanced",
                "rms_theta1_deg", "on_stop_fraction", "rms_deg")


class CurveError(ValueError):
    """A run or a log that cannot be turned into a learning curve."""


def _log_ylim(ax, arrays) -> None:
    """A log axis that shows the data: the positive finite values of ``arrays``, with a factor 3 of room."""
    pos = np.concatenate([np.asarray(v, float).ravel() for v in arrays])
    pos = pos[np.isfinite(pos) & (pos > 0)]
    if pos.size:
        ax.set_ylim(pos.min() / 3.0, pos.max() * 3.0)


def _fmt(v) -> str:
    return "" if v is None else (repr(float(v)) if isinstance(v, (float, np.floating)) else str(v))


def score_row(s: dict) -> dict:
    """The CSV measures of one :func:`agents.score.score` result."""
    if s["env_id"] == PEN:
        return {"paper_balanced": s["paper"]["success_rate"], "random_balanced": s["random"]["success_rate"],
                "rms_theta1_deg": s["random"]["rms_theta1_deg_mean"],
                "on_stop_fraction": s["random"]["on_stop_fraction_mean"], "rms_deg": None}
    return {"paper_balanced": None, "random_balanced": None, "rms_theta1_deg": None, "on_stop_fraction": None,
            "rms_deg": s["rms_deg"]}


def read_csv(path: Path) -> list[dict]:
    """Rows of a curve or baselines CSV, numbers parsed (empty cells -> None)."""
    if not path.is_file():
        raise CurveError(f"no log {path}")
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    out = []
    for r in rows:
        d = {}
        for k, v in r.items():
            if k in ("name", "group", "env_id"):
                d[k] = v
            elif k in ("seed", "steps", "n_seeds"):
                d[k] = int(v)
            else:
                d[k] = None if v == "" else float(v)
        out.append(d)
    return out


def write_csv(path: Path, rows: list[dict], fields) -> None:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(fields), lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: _fmt(r.get(k)) for k in fields})
    atomic_write(path, buf.getvalue())


def run_checkpoints(run_dir: Path) -> list[tuple[int, Path, Path | None]]:
    """(steps, model zip, stats pkl or None) of a run's checkpoints and final model, by steps."""
    out = {}
    for p in (run_dir / "checkpoints").glob("rl_model_*_steps.zip"):
        m = re.fullmatch(r"rl_model_(\d+)_steps\.zip", p.name)
        if m:
            n = int(m.group(1))
            st = run_dir / "checkpoints" / f"rl_model_vecnormalize_{n}_steps.pkl"
            out[n] = (p, st if st.is_file() else None)
    info = run_dir / "run.json"
    if (run_dir / "model.zip").is_file() and info.is_file():
        n = int(json.loads(info.read_text())["num_timesteps"])
        st = run_dir / "vecnormalize.pkl"
        out[n] = (run_dir / "model.zip", st if st.is_file() else None)
    return [(n, m, s) for n, (m, s) in sorted(out.items())]


def log_run(run_dir, name: str, group: str | None = None, n_seeds: int = 5, logs_dir: Path = LOGS_DIR,
            echo=print) -> Path:
    """Score each checkpoint of ``run_dir`` and write ``logs_dir/name/curve.csv`` (resuming)."""
    import yaml

    from agents.policy import build_policy, interface_kwargs
    from agents.score import EVAL_SEEDS, score

    run_dir = Path(run_dir)
    if not (run_dir / "config.yml").is_file():
        raise CurveError(f"{run_dir} is not a training run folder: no config.yml")
    if not 1 <= n_seeds <= len(EVAL_SEEDS):
        raise CurveError(f"n_seeds must be in 1..{len(EVAL_SEEDS)}, got {n_seeds}")
    cfg = yaml.safe_load((run_dir / "config.yml").read_text())
    group = group or cfg["algo"]
    out_dir = Path(logs_dir) / name
    path = out_dir / "curve.csv"
    rows = read_csv(path) if path.is_file() else []
    if rows and (rows[0]["n_seeds"] != n_seeds or rows[0]["env_id"] != cfg["env_id"]):
        raise CurveError(f"{path} was logged with {rows[0]['n_seeds']} seeds on {rows[0]['env_id']}; "
                         f"asked for {n_seeds} on {cfg['env_id']}: remove it first")
    done = {r["steps"] for r in rows}
    cks = run_checkpoints(run_dir)
    if not cks:
        raise CurveError(f"{run_dir} has no checkpoints and no final model")
    for steps, model, stats in cks:
        if steps in done:
            continue
        if cfg.get("normalize") is not None and stats is None:
            raise CurveError(f"{model}: VecNormalize statistics missing")
        pol = build_policy(model, stats if cfg.get("normalize") is not None else None, name=name, algo=cfg["algo"],
                           seed=cfg["seed"], env_id=cfg["env_id"], env_kwargs=interface_kwargs(cfg["env_kwargs"]),
                           train_env_kwargs=cfg["env_kwargs"], wrapper=cfg.get("env_wrapper"))
        s = score(pol, seeds=EVAL_SEEDS[:n_seeds])
        rows.append(dict(name=name, group=group, env_id=cfg["env_id"], seed=cfg["seed"], steps=steps,
                         n_seeds=n_seeds, **score_row(s)))
        rows.sort(key=lambda r: r["steps"])
        write_csv(path, rows, CURVE_FIELDS)  # after every checkpoint: an interrupted pass loses nothing
        echo(f"{name} {steps}: " + ", ".join(f"{k} {rows[-1][k]:.4g}" for k in ("random_balanced", "rms_deg")
                                              if rows[-1].get(k) is not None))
    for extra in ("evaluations.npz", "run.json", "config.yml"):
        if (run_dir / extra).is_file():
            shutil.copyfile(run_dir / extra, out_dir / extra)
    return path


def log_baselines(n_seeds: int = 5, logs_dir: Path = LOGS_DIR) -> Path:
    """Score the baselines of both tasks on the first ``n_seeds`` quick-score seeds (default disturbance)."""
    import gymnasium as gym

    import baselines
    import envs  # noqa: F401
    from agents.score import EVAL_SEEDS, score
    rows = []
    for env_id in (PEN, ARM):
        for b in baselines.names(env_id):
            s = score(baselines.make(b, gym.make(env_id)), env_id, {}, seeds=EVAL_SEEDS[:n_seeds])
            rows.append(dict(name=b, group="baseline", env_id=env_id, seed=0, steps=0, n_seeds=n_seeds, **score_row(s)))
    path = Path(logs_dir) / BASELINES_CSV
    write_csv(path, rows, CURVE_FIELDS)
    return path


def t_quantile_975(dof: int) -> float:
    """Student-t 97.5 % quantile (scipy)."""
    from scipy.stats import t
    return float(t.ppf(0.975, dof))


@dataclass
class Curve:
    """One family's aggregated curve: steps, mean, 95 % interval (lo, hi; NaN for one seed), members."""
    env_id: str
    group: str
    steps: np.ndarray
    mean: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    members: list
    per_seed: np.ndarray  # (n members, n steps)
    raw: dict             # member -> (its own checkpoint steps, its measure there): every logged point


def load_logs(logs_dir: Path = LOGS_DIR) -> tuple[list[dict], list[dict]]:
    """All curve rows and the baseline rows of ``logs_dir``."""
    logs_dir = Path(logs_dir)
    rows = []
    for p in sorted(logs_dir.glob("*/curve.csv")):
        rows += read_csv(p)
    base = read_csv(logs_dir / BASELINES_CSV) if (logs_dir / BASELINES_CSV).is_file() else []
    return rows, base


def aggregate(rows: list[dict]) -> list[Curve]:
    """Per (task, family): the measure at the checkpoint steps every member logged; mean and t interval (and each member's own points)."""
    by = {}
    for r in rows:
        by.setdefault((r["env_id"], r["group"]), {}).setdefault(r["name"], {})[r["steps"]] = r
    curves = []
    for (env_id, group), members in sorted(by.items()):
        col = MEASURE[env_id][0]
        names = sorted(members)
        common = sorted(set.intersection(*(set(members[n]) for n in names)))
        if not common:
            raise CurveError(f"{group} on {env_id}: its members share no checkpoint steps")
        y = np.array([[members[n][s][col] for s in common] for n in names], dtype=float)
        mean = y.mean(axis=0)
        if len(names) > 1:
            half = t_quantile_975(len(names) - 1) * y.std(axis=0, ddof=1) / math.sqrt(len(names))
            lo, hi = mean - half, mean + half
        else:
            lo = hi = np.full_like(mean, np.nan)
        raw = {n: (np.array(sorted(members[n]), dtype=float),
                   np.array([members[n][s][col] for s in sorted(members[n])], dtype=float)) for n in names}
        curves.append(Curve(env_id, group, np.array(common, dtype=float), mean, lo, hi, names, y, raw))
    return curves


def draw(curve: Curve, base_rows: list[dict], layout: bool = True):
    """The figure of one family's curve; returns (fig, {"mean": (x, y), "lo": ..., "hi": ..., baseline: y}).

    ``layout=False`` leaves out the figure's ``tight_layout`` (most of a figure's cost; it moves the axes
    in the figure, not what is drawn in them), for a caller that reads the drawn data and saves nothing."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    col, label, logy, _ = MEASURE[curve.env_id]
    fig, ax = plt.subplots(figsize=(6.0, 3.6), dpi=110)
    (line,) = ax.plot(curve.steps, curve.mean, "o-", color="C0", label=f"{curve.group}, mean of {len(curve.members)}")
    drawn = {"mean": line}
    if len(curve.members) > 1:  # each seed at its own checkpoints (the mean needs steps every seed logged)
        for n, (xs, ys) in curve.raw.items():
            (drawn[f"seed:{n}"],) = ax.plot(xs, ys, "-", color="0.6", lw=0.8, alpha=0.8,
                                             label="each training seed" if n == curve.members[0] else None)
    if np.all(np.isfinite(curve.lo)):
        lo = np.maximum(curve.lo, 1e-6) if logy else curve.lo
        ax.fill_between(curve.steps, lo, curve.hi, color="C0", alpha=0.25, label="95 % interval (t)")
        (llo,) = ax.plot(curve.steps, curve.lo, ":", color="C0", lw=0.8)
        (lhi,) = ax.plot(curve.steps, curve.hi, ":", color="C0", lw=0.8)
        drawn.update(lo=llo, hi=lhi)
    for i, b in enumerate(r for r in base_rows if r["env_id"] == curve.env_id):
        drawn[b["name"]] = ax.axhline(b[col], color=f"C{i + 1}", ls="--", lw=1.0, label=f"{b['name']} (baseline)")
    if logy:
        ax.set_yscale("log")
        # a t interval of a positive error can reach below zero; the axis shows the data, the band is cut
        # at its bottom (arrow-free: the dotted lower bound leaves the axes there)
        vals = [curve.mean, curve.hi] + [ys for _, ys in curve.raw.values()]
        _log_ylim(ax, vals + [np.array([b[col]]) for b in base_rows if b["env_id"] == curve.env_id])
    ax.set_xlabel("env steps")
    ax.set_ylabel(label)
    ax.set_title(f"{curve.env_id}: {curve.group}")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    if layout:
        fig.tight_layout()
    data = {k: (np.asarray(v.get_xdata(), float), np.asarray(v.get_ydata(), float)) for k, v in drawn.items()}
    return fig, data


def report(out_dir, logs_dir: Path = LOGS_DIR) -> Path:
    """PNG per (task, family) and ``learning_curves.md`` in ``out_dir`` from the logs alone."""
    rows, base = load_logs(logs_dir)
    if not rows:
        raise CurveError(f"no curve logs under {logs_dir} (make them with `python -m eval.tools.learning_curves log`)")
    n = {r["n_seeds"] for r in rows} | {r["n_seeds"] for r in base}
    if len(n) != 1:
        raise CurveError(f"the logs were scored on different numbers of seeds {sorted(n)}")
    n_seeds = n.pop()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    lines = ["# Learning curves", "",
             f"Success measure against env steps, scored at each training checkpoint on the quick-score seeds "
             f"900000-{900000 + n_seeds - 1} ({n_seeds} episodes; pendulum: random starts) with the default disturbance. "
             "Line: mean over the family's training seeds; band: 95 % Student-t interval; dashed: the baselines "
             "on the same seeds. Regenerate: `python -m eval.tools.learning_curves report --out DIR` (reads "
             "`agents/trained/curves/` only).", ""]
    import matplotlib.pyplot as plt
    for c in aggregate(rows):
        fig, _ = draw(c, base)
        png = f"{c.env_id.split('-')[0]}_{c.group}.png"
        buf = io.BytesIO()
        fig.savefig(buf, format="png")
        plt.close(fig)
        atomic_write(out_dir / png, buf.getvalue())
        col = MEASURE[c.env_id][0]
        lines += [f"## {c.env_id}: {c.group} ({', '.join(c.members)})", "", f"![{c.group}]({png})", "",
                  f"| env steps | {col} mean | 95 % interval |", "|---|---|---|"]
        lines += [f"| {int(s)} | {m:.4g} | " + (f"{lo:.4g} – {hi:.4g}" if np.isfinite(lo) else "–") + " |"
                  for s, m, lo, hi in zip(c.steps, c.mean, c.lo, c.hi)]
        bl = [f"{b['name']} {b[col]:.4g}" for b in base if b["env_id"] == c.env_id]
        lines += ["", "Baselines: " + (", ".join(bl) if bl else "not logged"), ""]
    return atomic_write(out_dir / "learning_curves.md", "\n".join(lines) + "\n")


def welch(a, b) -> dict:
    """Difference of means ``mean(b) − mean(a)``, its 95 % Welch interval and the two-sided Welch t-test p-value."""
    from scipy.stats import t as student_t
    a, b = np.asarray(a, float), np.asarray(b, float)
    if len(a) < 2 or len(b) < 2:
        raise CurveError(f"a Welch comparison needs >= 2 runs a side, got {len(a)} and {len(b)}")
    va, vb = a.var(ddof=1) / len(a), b.var(ddof=1) / len(b)
    diff, se = float(b.mean() - a.mean()), math.sqrt(va + vb)
    if se == 0.0:
        return {"diff": diff, "lo": diff, "hi": diff, "p": 1.0 if diff == 0 else 0.0, "dof": math.inf}
    dof = (va + vb) ** 2 / (va ** 2 / (len(a) - 1) + vb ** 2 / (len(b) - 1))
    half = float(student_t.ppf(0.975, dof)) * se
    p = float(2.0 * student_t.sf(abs(diff) / se, dof))
    return {"diff": diff, "lo": diff - half, "hi": diff + half, "p": p, "dof": float(dof)}


def compare(groups, out_dir, env_id: str | None = None, logs_dir: Path = LOGS_DIR) -> Path:
    """Two families of one task on one figure, and ``<task>_<A>_vs_<B>.md`` (see the module docstring)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if len(groups) != 2 or groups[0] == groups[1]:
        raise CurveError(f"compare takes two different families, got {list(groups)}")
    rows, base = load_logs(logs_dir)
    curves = {}
    for c in aggregate(rows):
        if c.group in groups and (env_id is None or c.env_id == env_id):
            if c.group in curves:
                raise CurveError(f"family {c.group} has curves on two tasks: name one with --env")
            curves[c.group] = c
    missing = [g for g in groups if g not in curves]
    if missing:
        known = sorted({r["group"] for r in rows})
        raise CurveError(f"no logged family {missing} (of {known}) under {logs_dir}")
    a, b = (curves[g] for g in groups)
    if a.env_id != b.env_id:
        raise CurveError(f"{a.group} is on {a.env_id}, {b.group} on {b.env_id}: compare one task")
    col, label, logy, higher = MEASURE[a.env_id]
    fig, ax = plt.subplots(figsize=(6.4, 3.8), dpi=110)
    for i, c in enumerate((a, b)):
        color = f"C{i}"
        ax.plot(c.steps, c.mean, "o-", color=color, label=f"{c.group}, mean of {len(c.members)}")
        for n, (xs, ys) in c.raw.items():
            ax.plot(xs, ys, "-", color=color, lw=0.7, alpha=0.45)
        if np.all(np.isfinite(c.lo)):
            lo = np.maximum(c.lo, 1e-6) if logy else c.lo
            ax.fill_between(c.steps, lo, c.hi, color=color, alpha=0.18, label=f"{c.group} 95 % interval (t)")
    for i, r in enumerate(r for r in base if r["env_id"] == a.env_id):
        ax.axhline(r[col], color=f"C{i + 2}", ls="--", lw=1.0, label=f"{r['name']} (baseline)")
    if logy:  # as draw(): the axis shows the data, a band reaching below zero is cut at the bottom
        ax.set_yscale("log")
        vals = [c.mean for c in (a, b)] + [c.hi for c in (a, b)] + [ys for c in (a, b) for _, ys in c.raw.values()]
        _log_ylim(ax, vals + [np.array([r[col]]) for r in base if r["env_id"] == a.env_id])
    ax.set_xlabel("env steps")
    ax.set_ylabel(label)
    ax.set_title(f"{a.env_id}: {a.group} vs {b.group}", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    stem = f"{a.env_id.split('-')[0]}_{a.group}_vs_{b.group}"
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    atomic_write(out_dir / f"{stem}.png", buf.getvalue())

    def cell(c, k):
        if not np.isfinite(c.lo[k]):
            return f"{c.mean[k]:.4g}"
        return f"{c.mean[k]:.4g} [{c.lo[k]:.4g}, {c.hi[k]:.4g}]"
    common = sorted(set(a.steps.tolist()) & set(b.steps.tolist()))
    lines = [f"# {a.env_id}: {a.group} vs {b.group}", "",
             f"{label} on the quick-score seeds, scored at each checkpoint (`python -m eval.tools.learning_curves "
             f"compare {a.group} {b.group} --out DIR`, from `agents/trained/curves/`).  Mean over training seeds "
             f"[95 % Student-t interval]; {'higher' if higher else 'lower'} is better.", "",
             f"![{a.group} vs {b.group}]({stem}.png)", "",
             f"| env steps | {a.group} | {b.group} |", "|---|---|---|"]
    for s_ in common:
        lines.append(f"| {int(s_)} | {cell(a, int(np.flatnonzero(a.steps == s_)[0]))} | "
                     f"{cell(b, int(np.flatnonzero(b.steps == s_)[0]))} |")
    lines += ["", f"Each run's last checkpoint ({col}):", "", "| family | run | env steps | " + col + " |",
              "|---|---|---|---|"]
    finals = {}
    for c in (a, b):
        finals[c.group] = []
        for n in c.members:
            xs, ys = c.raw[n]
            finals[c.group].append(float(ys[-1]))
            lines.append(f"| {c.group} | {n} | {int(xs[-1])} | {ys[-1]:.4g} |")
    fa, fb = finals[a.group], finals[b.group]
    lines += ["", f"Final means: {a.group} {np.mean(fa):.4g}, {b.group} {np.mean(fb):.4g}."]
    if len(fa) > 1 and len(fb) > 1:
        w = welch(fa, fb)
        lines += [f"Difference {b.group} − {a.group}: {w['diff']:.4g}, 95 % Welch interval "
                  f"[{w['lo']:.4g}, {w['hi']:.4g}] ({w['dof']:.1f} degrees of freedom), Welch t-test p = "
                  f"{w['p']:.2g}."]
    return atomic_write(out_dir / f"{stem}.md", "\n".join(lines) + "\n")


@dataclass
class Args:
    cmd: str
    run_dir: str | None = None
    name: str | None = None
    group: str | None = None
    n_seeds: int = 5
    out: str | None = None
    groups: list | None = None
    env: str | None = None


def parse_args(argv=None) -> Args:
    p = argparse.ArgumentParser(prog="python -m eval.tools.learning_curves", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    lg = sub.add_parser("log", help="score a run's checkpoints into agents/trained/curves/NAME/curve.csv")
    lg.add_argument("run_dir")
    lg.add_argument("--name", required=True)
    lg.add_argument("--group", default=None, help="agent family (default: the algo)")
    lg.add_argument("--n-seeds", type=int, default=5)
    bl = sub.add_parser("baselines", help="score the baselines on the same seeds")
    bl.add_argument("--n-seeds", type=int, default=5)
    rp = sub.add_parser("report", help="PNGs and learning_curves.md from the committed logs")
    rp.add_argument("--out", required=True)
    cp = sub.add_parser("compare", help="two families of one task on one figure, with their final runs compared")
    cp.add_argument("groups", nargs=2, metavar="GROUP")
    cp.add_argument("--out", required=True)
    cp.add_argument("--env", default=None, help="the task, when a family has curves on both")
    return Args(**vars(p.parse_args(argv)))


def main(argv=None) -> int:
    a = parse_args(argv)
    try:
        if a.cmd == "log":
            print(log_run(a.run_dir, a.name, a.group, a.n_seeds))
        elif a.cmd == "baselines":
            print(log_baselines(a.n_seeds))
        elif a.cmd == "compare":
            print(compare(a.groups, a.out, a.env))
        else:
            print(report(a.out))
    except CurveError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
