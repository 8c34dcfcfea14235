"""Commit a finished training run as an agent: ``python -m train.export RUN_DIR --name ppo-dip-s0``.

Copies the run's model zip and VecNormalize stats to ``agents/trained/<name>.zip``
and ``<name>_vecnormalize.pkl``, scores the agent with :func:`agents.score.score`
on the committed evaluation seeds, and writes its manifest entry (files and
sha256, the command that reproduces it, wall time, timesteps, env steps/s,
hardware, versions, score).
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
from pathlib import Path

import yaml


def _write_atomic(path: Path, doc: dict) -> None:
    """Write the manifest through a temp file and a rename: an interrupted export never leaves half a file."""
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n")
    os.replace(tmp, path)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m train.export", description=__doc__.split("\n\n")[0])
    p.add_argument("run_dir")
    p.add_argument("--name", required=True, help="agent name, e.g. ppo-dip-s0")
    p.add_argument("--which", default="final", choices=("final", "best"),
                   help="the final model or the best in-training evaluation's")
    p.add_argument("--note", default="", help="free text stored in the entry")
    p.add_argument("--group", default=None,
                   help="the agent's family in agents.groups (default: the algo, or <algo>-res when the run's "
                        "env_wrapper holds a prior the network adds to)")
    a = p.parse_args(argv)

    import agents
    from agents.policy import interface_kwargs, sha256_of
    from agents.score import EVAL_SEEDS, score

    run = Path(a.run_dir)
    with open(run / "config.yml") as f:
        cfg = yaml.safe_load(f)
    info = json.loads((run / "run.json").read_text())
    if info.get("status") != "finished":
        raise SystemExit(f"{run}: run status is {info.get('status')!r}, not finished")
    src_model = run / ("model.zip" if a.which == "final" else "best_model.zip")
    src_stats = run / ("vecnormalize.pkl" if a.which == "final" else "best_vecnormalize.pkl")
    out = agents.TRAINED_DIR
    out.mkdir(parents=True, exist_ok=True)
    files = {"model": {"path": f"{a.name}.zip"}}
    shutil.copyfile(src_model, out / files["model"]["path"])
    if cfg.get("normalize") is not None:
        files["vecnormalize"] = {"path": f"{a.name}_vecnormalize.pkl"}
        shutil.copyfile(src_stats, out / files["vecnormalize"]["path"])
    for v in files.values():
        v["sha256"] = sha256_of(out / v["path"])
        v["bytes"] = (out / v["path"]).stat().st_size
    cmds = [s["command"] for s in info["sessions"]]
    from agents.wrappers import get_wrapper, normalize_spec
    has_prior = any(getattr(get_wrapper(n), "needs_obs", False) for n, _ in normalize_spec(cfg.get("env_wrapper")))
    group = a.group or (f"{cfg['algo']}-res" if has_prior else cfg["algo"])
    entry = {
        "algo": cfg["algo"], "group": group, "env_id": cfg["env_id"], "seed": cfg["seed"],
        "env_kwargs": interface_kwargs(cfg["env_kwargs"]), "train_env_kwargs": cfg["env_kwargs"],
        "env_wrapper": cfg.get("env_wrapper"), "normalize": cfg.get("normalize"),
        "files": files, "model": a.which,
        "command": cmds[0] if len(cmds) == 1 else cmds,
        "hyperparams": cfg["hyperparams"],
        "timesteps": info["num_timesteps"], "wall_time_s": info["wall_time_s"],
        "env_steps_per_s": info["env_steps_per_s"], "cpu_time_s": info.get("cpu_time_s"),
        "env_steps_per_cpu_s": info.get("env_steps_per_cpu_s"), "hardware": info["hardware"], "versions": info["versions"],
        "note": a.note,
    }
    manifest_path = agents.MANIFEST
    doc = agents.read_manifest(manifest_path) if manifest_path.is_file() else {"agents": {}}
    doc["agents"][a.name] = entry
    doc["eval_seeds"] = {"first": EVAL_SEEDS[0], "count": len(EVAL_SEEDS), "list": list(EVAL_SEEDS)}
    doc["security"] = ("Loading a stable-baselines3 zip or VecNormalize pickle executes pickled code: "
                       "agents.load checks every file's sha256 against this manifest before loading.")
    _write_atomic(manifest_path, doc)  # files verifiable now
    pol = agents.load(a.name)
    entry["score"] = score(pol, seeds=EVAL_SEEDS)
    entry["check"] = score(pol, seeds=EVAL_SEEDS[:3])  # what tests/test_agents.py re-checks
    entry["score_command"] = f"python -m agents.score {a.name}"
    doc["agents"][a.name] = entry
    _write_atomic(manifest_path, doc)
    print(a.name, json.dumps(entry["score"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
