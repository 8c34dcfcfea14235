"""A sweep's tables: ``results.csv``, ``results.md`` (one row per trial) and ``best.yml``.

Written at the end of a sweep from Tune's saved state (:func:`write_results`), and while it runs each time a
trial ends (:func:`write_live_results`, called by :func:`train.sweeps.tune.run_sweep`'s trial callback): a
sweep that is still running, or was stopped without Tune saving its state, has the table of every trial that
ended so far, the others listed ``unfinished``.

Which trials ended is kept in the sweep folder's ``ended.json`` (:data:`ENDED_FILE`), written by the live
callback as each trial ends.  At the end of a sweep that file decides, not Tune's saved experiment state:
Tune saves that state every few minutes, so after a Ctrl-C it can list as running a trial the scheduler
stopped since, or lack a trial started since; and the in-memory trials all read TERMINATED after a Ctrl-C.
A trial missing from ``ended.json`` takes the saved state's status (it may have ended before the folder had
an ``ended.json``), and ``unfinished`` where that has none: ``--resume`` continues it.  Sweep folders with
no ``ended.json`` take the saved state alone."""
from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import yaml

from envs.files import atomic_write

from .overrides import apply_overrides, trial_overrides
from .seeds import STATE_FILE, mean_metrics, trial_info
from .spec import Sweep, objective

ENDED_FILE = "ended.json"

__all__ = ["ENDED_FILE", "score_history", "ended_trials", "saved_trial_status", "write_results", "write_live_results", "write_tables", "write_best_yml"]


def score_history(sw: Sweep, run_dir: Path, cfg: dict) -> dict[int, float]:
    """``{timesteps: metric}`` of every evaluation a trial reported to Tune, read from its run folder(s): a
    trial over several tuning seeds their means (``seeds.json``, :func:`train.sweeps.seeds.mean_metrics`) up to the
    step it reported last, a one-seed trial its run's evaluation log (:func:`train.callbacks.read_eval_log`, the
    ``score`` added as :func:`train.sweeps.tune.run_trial` adds it).  The table keeps it (``scores``) so that a
    search continued from the table can give ASHA the values its rungs recorded (:mod:`train.sweeps.prior`)."""
    env_id, out = cfg.get("env_id"), {}
    if "seeds" in cfg:
        p = Path(run_dir) / STATE_FILE
        if not p.is_file():
            return {}
        doc = json.loads(p.read_text())
        hist = {int(s): h for s, h in doc.get("history", {}).items()}
        seeds = [int(x) for x in cfg["seeds"]]
        if not seeds or any(s not in hist for s in seeds):
            return {}
        common = set.intersection(*(set(hist[s]) for s in seeds))
        for step in sorted(common, key=int):
            if int(step) > int(doc.get("reported") or 0):
                continue    # evaluated but not yet reported (the other seed had not reached it)
            m = mean_metrics(env_id, {s: hist[s][step] for s in seeds})
            if isinstance(m.get(sw.metric), (int, float)):
                out[int(m["timesteps"])] = float(m[sw.metric])
        return out
    from train.callbacks import read_eval_log
    from train.run import EVAL_LOG
    for m in read_eval_log(Path(run_dir) / EVAL_LOG):
        m = dict(m, score=objective(env_id, m))
        if isinstance(m.get(sw.metric), (int, float)) and "timesteps" in m:
            out[int(m["timesteps"])] = float(m[sw.metric])
    return out


def saved_trial_status(tune_dir: Path) -> dict:
    """{trial_id: status} from Tune's newest saved experiment state (empty if none can be read)."""
    files = sorted(Path(tune_dir).glob("experiment_state-*.json"), key=lambda p: p.stat().st_mtime)
    if not files:
        return {}
    try:
        doc = json.loads(files[-1].read_text())
        out = {}
        for item in doc.get("trial_data", []):
            meta = json.loads(item[0]) if isinstance(item, list) else item
            if isinstance(meta, dict) and "trial_id" in meta:
                out[meta["trial_id"]] = meta.get("status")
        return out
    except (OSError, ValueError, TypeError, IndexError):
        return {}


def ended_trials(out: Path) -> dict | None:
    """{trial_id: "TERMINATED" | "ERROR"} of the trials that ended, from ``out/ended.json``; None without one."""
    p = Path(out) / ENDED_FILE
    if not p.is_file():
        return None
    try:
        doc = json.loads(p.read_text())
    except ValueError as e:
        raise ValueError(f"{p} is not JSON ({e}); delete it to fall back to Tune's saved state") from None
    if not isinstance(doc, dict) or not all(v in ("TERMINATED", "ERROR") for v in doc.values()):
        raise ValueError(f"{p} is not a {{trial_id: TERMINATED | ERROR}} map")
    return doc


def _record_ended(out: Path, trial_id: str, status: str) -> dict:
    ended = ended_trials(out) or {}
    ended[trial_id] = status
    atomic_write(Path(out) / ENDED_FILE, json.dumps(ended, indent=1, sort_keys=True) + "\n")
    return ended


def write_results(sw: Sweep, out: Path, grid) -> list[dict]:
    """results.csv, results.md and best.yml from Tune's ResultGrid and the trials' run folders."""
    trials = grid._experiment_analysis.trials
    ended, saved = ended_trials(out), saved_trial_status(out / "tune")
    if ended is None:  # a sweep folder from before ended.json: Tune's saved state, RUNNING for unfinished
        return write_tables(sw, out, trials, saved)
    # ended.json first; a trial it lacks either ended before the folder had one (the saved state has it) or
    # did not end (RUNNING: a trial running at Ctrl-C reads TERMINATED in memory, so memory is not asked)
    return write_tables(sw, out, trials, {t.trial_id: ended.get(t.trial_id, saved.get(t.trial_id, "RUNNING"))
                                          for t in trials})


def write_live_results(sw: Sweep, out: Path, trials, ended=None, error: bool = False) -> list[dict]:
    """The tables of a running sweep, from Tune's in-memory ``trials``.

    ``ended`` is the trial whose end is being reported (Tune calls its callbacks before it sets the trial's
    status): TERMINATED, or ERROR with ``error``.  Trials still running or pending are ``unfinished``.
    """
    tune_status = {t.trial_id: t.status for t in trials}
    if ended is not None:
        tune_status[ended.trial_id] = "ERROR" if error else "TERMINATED"
        tune_status.update(_record_ended(out, ended.trial_id, tune_status[ended.trial_id]))
    return write_tables(sw, out, trials, tune_status)


def write_tables(sw: Sweep, out: Path, trials, tune_status: dict) -> list[dict]:
    """results.csv, results.md and best.yml of ``trials`` (Tune Trial objects: id, config, last result), each
    trial's Tune status taken from ``tune_status`` (``{trial_id: status}``) where it is there."""
    rows = []
    params = sorted(set(sw.grid) | set(sw.search) | set(sw.fixed))
    for t in trials:
        cfg = t.config or {}
        run_dir = out / "trials" / t.trial_id
        if "seeds" in cfg:  # a trial over several tuning seeds: its seed folders together
            info = trial_info(run_dir, [int(x) for x in cfg["seeds"]], sw.timesteps)
        else:
            info = json.loads((run_dir / "run.json").read_text()) if (run_dir / "run.json").is_file() else {}
        ov = trial_overrides(cfg) if cfg else {}
        m = t.last_result or {}
        t_status = tune_status.get(t.trial_id, t.status)
        if t_status == "ERROR":
            status = "error"
        elif info.get("status") == "finished" and info.get("num_timesteps", 0) >= sw.timesteps:
            status = "finished"
        elif t_status == "TERMINATED" and m.get("timesteps"):
            status = "pruned"  # stopped by the scheduler after reporting
        else:
            status = "unfinished"
        best = None
        ma = (getattr(t, "metric_analysis", None) or {}).get(sw.metric)
        if ma:
            best = ma.get(sw.mode)
        row = {"trial_id": t.trial_id, "status": status, "algo": cfg.get("algo"), "env_id": cfg.get("env_id"),
               "seed": _cell(cfg["seeds"]) if "seeds" in cfg else cfg.get("seed"), **{p: _cell(ov.get(p)) for p in params},
               "metric": m.get(sw.metric), "best_metric": best,
               "balanced_fraction": m.get("balanced_fraction"), "rms_theta1_deg": m.get("rms_theta1_deg"),
               "rms_deg": m.get("rms_deg"), "mean_reward": m.get("mean_reward"),
               "timesteps": info.get("num_timesteps") or m.get("timesteps"), "wall_time_s": info.get("wall_time_s"),
               "run_dir": str(run_dir), "overrides": json.dumps(ov, sort_keys=True),
               "scores": json.dumps({str(k): v for k, v in score_history(sw, run_dir, cfg).items()}) if cfg else ""}
        rows.append(row)
    prior = _prior_rows(out)
    rows += prior
    scored = [r for r in rows if isinstance(r["metric"], (int, float)) and r["status"] == "finished"]
    scored.sort(key=lambda r: r["metric"], reverse=sw.mode == "max")
    for i, r in enumerate(scored):
        r["rank"] = i + 1
    rows.sort(key=lambda r: (r.get("rank") or 10 ** 9, str(r["trial_id"])))
    cols = ["rank", "trial_id", "status", "algo", "env_id", "seed", *params, "metric", "best_metric",
            "balanced_fraction", "rms_theta1_deg", "rms_deg", "mean_reward", "timesteps", "wall_time_s", "run_dir",
            "overrides", "scores"]
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols)
    w.writeheader()
    for r in rows:
        w.writerow({c: r.get(c, "") if r.get(c) is not None else "" for c in cols})
    atomic_write(out / "results.csv", buf.getvalue())
    md_cols = [c for c in cols if c not in ("run_dir", "overrides", "scores")]
    lines = [f"# Sweep {sw.name}", "", f"sweep file `{sw.path.name}` (sha256 {sw.sha256[:12]}), metric `{sw.metric}` "
             f"({sw.mode}), {len(rows)} trials, {len(scored)} finished with a metric.", *_continues_note(out, prior), "",
             "| " + " | ".join(md_cols) + " |", "|" + "---|" * len(md_cols)]
    for r in rows:
        lines.append("| " + " | ".join(_md(r.get(c)) for c in md_cols) + " |")
    atomic_write(out / "results.md", "\n".join(lines) + "\n")
    if scored:
        write_best_yml(sw, out, scored[0])
    return rows


def write_best_yml(sw: Sweep, out: Path, row: dict) -> None:
    """best.yml: the best trial's configuration keyed by env id, as in agents/hyperparams/*.yml."""
    ov = json.loads(row["overrides"])
    hp, env_kwargs = apply_overrides(row["algo"], row["env_id"], sw.conf_file, ov)
    hp["n_timesteps"] = float(sw.timesteps)
    section = dict(hp, env_kwargs=env_kwargs)
    header = (f"# {row['algo']} hyperparameters from sweep {sw.name} (sweep file sha256 {sw.sha256[:12]}), "
              f"best trial {row['trial_id']}: {sw.metric} = {row['metric']:.4g}\n"
              f"# train with: python -m train --algo {row['algo']} --env {row['env_id']} --conf-file best.yml\n")
    atomic_write(out / "best.yml", header + yaml.safe_dump({row["env_id"]: section}, sort_keys=False))


_TEXT = ("trial_id", "status", "algo", "env_id", "seed", "run_dir", "overrides", "scores")
_NUMERIC = ("metric", "best_metric", "balanced_fraction", "rms_theta1_deg", "rms_deg", "mean_reward", "wall_time_s")


def _prior_rows(out: Path) -> list[dict]:
    """The ended rows of the table a continued search started from (``out/prior.csv``), as written there."""
    from .prior import ENDED_STATUSES, PRIOR_FILE, prior_rows
    rows = []
    for r in prior_rows(Path(out) / PRIOR_FILE):
        if r.get("status") not in ENDED_STATUSES:
            continue   # unfinished there: drawn again here
        row = {k: (None if v == "" else v) for k, v in r.items() if k != "rank"}
        for k, v in row.items():   # numbers back to numbers (the tables format them), text and lists as written
            if v is not None and k not in _TEXT:
                try:
                    n = json.loads(v)
                except ValueError:
                    continue
                if isinstance(n, (int, float)) and not isinstance(n, bool):
                    row[k] = float(n) if k in _NUMERIC else n
        rows.append(row)
    return rows


def _continues_note(out: Path, prior: list[dict]) -> list[str]:
    if not prior:
        return []
    meta = json.loads((Path(out) / "sweep.json").read_text()).get("continues", {})
    return ["", f"Continued from the table `{meta.get('table', 'prior.csv')}` (csv sha256 "
            f"{str(meta.get('csv_sha256', '?'))[:12]}): {len(prior)} of these trials ended there and were told to "
            f"Optuna before it drew the others (train.sweeps.prior); their run_dir is that search's folder."]


def _cell(v):
    return json.dumps(v) if isinstance(v, (list, dict)) else v


def _md(v) -> str:
    if v is None or v == "":
        return "–"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v).replace("|", "\\|")
