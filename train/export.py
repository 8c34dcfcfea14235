"""Turn a finished training run (or sweep trial) into an agent with a manifest entry.

Usage::

    python -m train.export RUN_DIR --name NAME [--which final|best] [--group G] [--manifest PATH | --committed]
    python -m train.export --sweep SWEEP_DIR --trial TRIAL_ID|best --name NAME [...]

Copies the run's model zip and VecNormalize stats beside the target manifest
(``<name>.zip``, ``<name>_vecnormalize.pkl``), scores the agent with
:func:`agents.score.score` on the committed evaluation seeds, and writes its
manifest entry (files and sha256, the command that reproduces it, wall time,
timesteps, env steps/s, hardware, versions, score; schema in docs/manifest.md).
A run trained with SBX's SAC or TQC (``--algo sbx-sac``, ``--algo sbx-tqc``) is written
as stable-baselines3's SAC or sb3-contrib's TQC (:mod:`train.convert`, its actions and
critics checked on probe inputs), so that the agent loads without JAX: the entry's
``algo`` is ``sac`` or ``tqc`` (:data:`train.convert.CONVERTED`), its ``command`` keeps
the ``--algo`` trained with, and its ``converted_from`` names the trained zip's sha256
and the check's largest differences.

By default the entry goes to the **user manifest** ``agents/user/manifest.json``
(gitignored; ``--manifest PATH`` for another), which :mod:`agents` adds to the
committed one.  Writing into the committed ``agents/trained/manifest.json`` needs
``--committed`` (the project's own agents).  A user's agent never joins a
committed group silently: its default group is the name without ``-s<seed>``, and
a group (default or ``--group``) that the committed manifest already uses is refused
without ``--committed``.  A name already defined in another manifest is refused;
re-exporting a name into the same manifest needs ``--replace``.
"""
from __future__ import annotations

import argparse
import csv
import json
import re
import shutil
import sys
from dataclasses import dataclass
from pathlib import Path

import yaml

from envs.files import update_json_locked

from .convert import CONVERTED, ConvertError, sbx_to_sb3

__all__ = ["ExportArgs", "ExportError", "export", "put_entry", "main"]


class ExportError(ValueError):
    """An export that cannot be done (nothing was written)."""


@dataclass
class ExportArgs:
    """Arguments of ``python -m train.export``."""

    run_dir: str | None
    name: str
    which: str = "final"
    note: str = ""
    group: str | None = None
    manifest: str | None = None
    committed: bool = False
    replace: bool = False
    sweep: str | None = None
    trial: str | None = None
    no_score: bool = False


def trial_run_dir(sweep_dir: Path, trial: str) -> tuple[Path, dict]:
    """The run folder of a sweep trial (``best``: the best row of the sweep's results.csv) and its row."""
    table = Path(sweep_dir) / "results.csv"
    if not table.is_file():
        raise ExportError(f"{sweep_dir} has no results.csv: not a finished python -m train.sweep folder")
    with open(table, newline="") as f:
        rows = list(csv.DictReader(f))
    if trial == "best":
        ranked = [r for r in rows if r.get("rank")]
        if not ranked:
            raise ExportError(f"{table}: no trial has a metric")
        row = min(ranked, key=lambda r: int(r["rank"]))
    else:
        match = [r for r in rows if r["trial_id"] == trial]
        if not match:
            raise ExportError(f"{table}: no trial {trial!r}; trials: {[r['trial_id'] for r in rows]}")
        row = match[0]
    run = Path(row["run_dir"])
    if not run.exists():
        from train.sweeps.prior import PRIOR_FILE, prior_rows
        if any(r["trial_id"] == row["trial_id"] for r in prior_rows(Path(sweep_dir) / PRIOR_FILE)):
            raise ExportError(f"trial {row['trial_id']} ran in the search this folder continues ({run}, not here): "
                              f"train its configuration anew, e.g. from {Path(sweep_dir) / 'best.yml'} if it is the "
                              f"best (python -m train --conf-file ...)")
    return run, row


def put_entry(manifest_path: Path, name: str, entry: dict, top: dict | None = None) -> None:
    """Write one agent's entry (and the top-level fields ``top``) into the manifest, keeping every other entry.

    The file is read again under an exclusive lock (``<manifest>.lock``: :func:`envs.files.update_json_locked`)
    and written atomically before the lock is released, so that exports running at the same time (the seeds of a group,
    each scored for about a minute between reading the manifest and writing it) add their entries instead of
    the last one to finish dropping the others'."""
    def put(doc):
        doc.update(top or {})
        doc.setdefault("agents", {})[name] = entry
    update_json_locked(manifest_path, put, default={"agents": {}}, indent=1, sort_keys=True)


def export(a: ExportArgs) -> dict:
    """Export; returns the manifest entry.  Raises :class:`ExportError` before writing on bad input."""
    import agents
    from agents.policy import interface_kwargs, sha256_of
    from agents.score import EVAL_SEEDS, check, score
    from agents.wrappers import has_prior

    if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]*", a.name or ""):
        raise ExportError(f"--name {a.name!r}: use letters, digits, '-', '_', '.'")
    sweep_row = None
    if a.sweep:
        if not a.trial:
            raise ExportError("--sweep needs --trial TRIAL_ID (or best)")
        run, sweep_row = trial_run_dir(Path(a.sweep), a.trial)
    elif a.run_dir:
        run = Path(a.run_dir)
    else:
        raise ExportError("give RUN_DIR or --sweep DIR --trial ID")
    if a.committed and a.manifest:
        raise ExportError("--committed and --manifest exclude each other")
    seed_runs = sorted(p.name for p in run.glob("seed-*") if (p / "config.yml").is_file())
    if not (run / "config.yml").is_file() and seed_runs:
        raise ExportError(f"{run} is a trial over tuning seeds ({', '.join(seed_runs)}): export one seed's run "
                          f"folder, e.g. python -m train.export {run / seed_runs[0]} --name NAME")
    if not (run / "config.yml").is_file() or not (run / "run.json").is_file():
        raise ExportError(f"{run} is not a training run folder (no config.yml / run.json)")
    with open(run / "config.yml") as f:
        cfg = yaml.safe_load(f)
    info = json.loads((run / "run.json").read_text())
    if info.get("status") != "finished":
        raise ExportError(f"{run}: run status is {info.get('status')!r}, not finished")
    src_model = run / ("model.zip" if a.which == "final" else "best_model.zip")
    src_stats = run / ("vecnormalize.pkl" if a.which == "final" else "best_vecnormalize.pkl")
    if not src_model.is_file():
        raise ExportError(f"{run}: no {src_model.name}")

    manifest_path = agents.MANIFEST if a.committed else Path(a.manifest or agents.USER_MANIFEST)
    committed_doc = agents.read_manifest(agents.MANIFEST)
    others = [agents.MANIFEST] if manifest_path.resolve() != agents.MANIFEST.resolve() else []
    if not a.committed and agents.USER_MANIFEST.resolve() != manifest_path.resolve() and agents.USER_MANIFEST.is_file():
        others.append(agents.USER_MANIFEST)
    for other in others:
        if a.name in agents.read_manifest(other)["agents"]:
            raise ExportError(f"agent {a.name!r} is already defined in {other}: choose another --name")
    doc = agents.read_manifest(manifest_path) if manifest_path.is_file() else {"agents": {}}
    if a.name in doc["agents"] and not a.replace:
        raise ExportError(f"agent {a.name!r} is already in {manifest_path}: pass --replace to overwrite it")
    residual = has_prior(cfg.get("env_wrapper"))
    if a.committed:
        group = a.group or (f"{cfg['algo']}-res" if residual else cfg["algo"])
    else:
        group = a.group or re.sub(r"-s\d+$", "", a.name)
        committed_groups = {e.get("group", e["algo"]) for e in committed_doc["agents"].values()}
        if group in committed_groups:
            raise ExportError(f"group {group!r} is a committed group (agents/trained/manifest.json): a user's agent "
                              f"is not added to it; pass another --group (or --committed for the project's own "
                              f"agents)")

    out = manifest_path.parent
    out.mkdir(parents=True, exist_ok=True)
    files = {"model": {"path": f"{a.name}.zip"}}
    algo, converted = cfg["algo"], None
    if algo in CONVERTED:  # committed as SB3's SAC / sb3-contrib's TQC, loadable without JAX (train.convert)
        from agents.algos import AlgoError
        try:
            converted = sbx_to_sb3(algo, str(src_model), str(out / files["model"]["path"]))
        except (ConvertError, AlgoError) as e:  # AlgoError: sbx-rl, which reads the trained zip, is not installed
            raise ExportError(f"{run}: {e}") from None
        converted["model_sha256"] = sha256_of(src_model)
        algo = CONVERTED[algo]
    else:
        shutil.copyfile(src_model, out / files["model"]["path"])
    if cfg.get("normalize") is not None:
        files["vecnormalize"] = {"path": f"{a.name}_vecnormalize.pkl"}
        shutil.copyfile(src_stats, out / files["vecnormalize"]["path"])
    for v in files.values():
        v["sha256"] = sha256_of(out / v["path"])
        v["bytes"] = (out / v["path"]).stat().st_size
    cmds = [s["command"] for s in info["sessions"]]
    entry = {
        "algo": algo, "group": group, "env_id": cfg["env_id"], "seed": cfg["seed"],
        "env_kwargs": interface_kwargs(cfg["env_kwargs"]), "train_env_kwargs": cfg["env_kwargs"],
        "randomize": cfg["env_kwargs"].get("randomize"),  # the training ranges (None: the nominal task only)
        "env_wrapper": cfg.get("env_wrapper"), "normalize": cfg.get("normalize"),
        "files": files, "model": a.which,
        "command": cmds[0],                      # what reproduces the run (a resumed run: its first session,
        "command_sessions": cmds,                # continued by the --resume sessions listed here)
        "hyperparams": cfg["hyperparams"],
        "timesteps": info["num_timesteps"], "wall_time_s": info["wall_time_s"],
        "env_steps_per_s": info["env_steps_per_s"], "cpu_time_s": info.get("cpu_time_s"),
        "env_steps_per_cpu_s": info.get("env_steps_per_cpu_s"), "hardware": info["hardware"], "versions": info["versions"],
        "note": a.note,
    }
    if converted is not None:
        entry["converted_from"] = converted  # the trained model's algorithm and sha256, the check's largest gaps
    if sweep_row is not None:
        sweep_meta = json.loads((Path(a.sweep) / "sweep.json").read_text()) if (Path(a.sweep) / "sweep.json").is_file() \
            else {}
        entry["sweep"] = {"dir": str(Path(a.sweep).resolve()), "trial_id": sweep_row["trial_id"],
                          "sweep_sha256": sweep_meta.get("sha256"), "metric": sweep_meta.get("metric"),
                          "value": sweep_row.get("metric")}
    if a.committed:
        doc["eval_seeds"] = {"first": EVAL_SEEDS[0], "count": len(EVAL_SEEDS), "list": list(EVAL_SEEDS)}
        doc["security"] = ("Loading a stable-baselines3 zip or VecNormalize pickle executes pickled code: "
                           "agents.load checks every file's sha256 against this manifest before loading.")
    else:
        doc.setdefault("note", "User agents (python -m train.export); agents.load adds them to the committed "
                               "manifest. Not committed (gitignored).")
    top = {k: doc[k] for k in ("eval_seeds", "security", "note") if k in doc}
    put_entry(manifest_path, a.name, entry, top)  # files verifiable now
    pol = agents.load(a.name, manifest=[agents.MANIFEST, manifest_path] if others else manifest_path)
    if a.no_score:
        print(f"{a.name} -> {manifest_path} (group {group!r}), not scored: python -m agents.score {a.name}")
        return entry
    entry["score"] = score(pol, seeds=EVAL_SEEDS)
    entry["check"] = check(pol)  # what tests/test_agents.py re-checks
    entry["score_command"] = f"python -m agents.score {a.name}"
    put_entry(manifest_path, a.name, entry, top)
    print(f"{a.name} -> {manifest_path} (group {group!r})", json.dumps(entry["score"]))
    return entry


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m train.export", description=__doc__.split("\n\n")[0])
    p.add_argument("run_dir", nargs="?", default=None)
    p.add_argument("--name", required=True, help="agent name, e.g. my-ppo-dip-s0")
    p.add_argument("--which", default="final", choices=("final", "best"),
                   help="the final model or the best in-training evaluation's")
    p.add_argument("--note", default="", help="free text stored in the entry")
    p.add_argument("--group", default=None,
                   help="the agent's family in agents.groups (default: the name without -s<seed>; with "
                        "--committed: the algo, or <algo>-res when the run's env_wrapper holds a prior)")
    p.add_argument("--manifest", default=None, help="user manifest to write (default agents/user/manifest.json)")
    p.add_argument("--committed", action="store_true",
                   help="write into the committed agents/trained/manifest.json (the project's own agents)")
    p.add_argument("--replace", action="store_true", help="overwrite an entry of the same name in that manifest")
    p.add_argument("--sweep", default=None, help="a python -m train.sweep folder (with --trial)")
    p.add_argument("--trial", default=None, help="trial id from the sweep's results.csv, or 'best'")
    p.add_argument("--no-score", action="store_true",
                   help="skip the score on the evaluation seeds (the entry then has no score / check)")
    a = p.parse_args(argv)
    try:
        export(ExportArgs(**vars(a)))
    except ExportError as e:
        raise SystemExit(f"python -m train.export: {e}") from None
    return 0


if __name__ == "__main__":
    sys.exit(main())
