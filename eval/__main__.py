"""``python -m eval``: score baselines and trained agents side by side on one suite.

Usage::

    python -m eval --suite {smoke,paper,robustness} --out DIR [--controllers NAME ...]
                   [--workers N] [--condition KEY=VALUE ...] [--episodes N]

``--controllers`` takes baseline names (``baselines.names()``), ``zero`` (the
all-zero reference), agent groups (``ppo``, ``sac``: all training seeds of that
algorithm on each task), single agents (``ppo-dip-s0``), or ``all`` /
``baselines`` / ``agents``.  Default: every available baseline and agent group,
plus ``zero`` except in the robustness suite.  ``--condition`` replaces each
scenario's conditions by one of your own, merged on top of the scenario's base
kwargs (values are JSON or Python literals; ``disturbance.frequency_hz=1.5``
sets one key of a dict kwarg); scenarios whose env does not take the keys are
dropped with a note.

Everything is checked before the first episode runs: the suite name, the
controller names, every agent's files (sha256 against the manifest, then
loaded), every env's kwargs.  Episodes run in ``--workers`` processes
('spawn' context; default: the number of CPUs); each job is self-contained
(its own envs, seeds and controller), and results are ordered by job, so the
numbers do not depend on ``--workers``.

Output in DIR (each file written atomically): ``results.json``,
``results.csv``, ``report.md``, ``plots/*.png``, ``gifs/*.gif``.
"""
from __future__ import annotations

import argparse
import datetime as _dt
import importlib
import multiprocessing as mp
import os
import platform
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from . import report
from . import suites as S
from . import aggregates
from .metrics import ARM_METRICS, PENDULUM_METRICS, metric_interval
from .rollout import ARM_ID, PENDULUM_ID, make_env, run_job, set_threads

AGENT_CHUNK = 24        # episodes of one agent run in lockstep (fixed by the suite, not by --workers)
BOOT = {"n_boot": 2000, "confidence": 0.95, "seed": 0}


class EvalError(Exception):
    """A problem found before anything runs (bad suite, controller, condition, model)."""


# ------------------------------------------------------------------ controllers
def _agents_module():
    try:
        return importlib.import_module("agents")
    except ModuleNotFoundError as e:
        if e.name == "agents":
            return None
        raise


def resolve_controllers(tokens: list[str] | None, env_ids: list[str], suite_name: str,
                        manifest: str | None, notes: list[str]) -> dict[str, list[dict]]:
    """Controller units per env id: ``{env_id: [{"key", "kind", "members", "algo", ...}]}``.

    A unit is a baseline, ``zero``, or an agent group (its members: the training
    seeds).  Raises EvalError for an unknown or unavailable name the user asked
    for; unavailable ones in the defaults are skipped with a note.
    """
    import baselines
    agents = _agents_module()
    groups = {}
    if agents is not None:
        try:
            groups = {e: agents.groups(e, manifest=manifest) for e in env_ids}
        except ValueError as e:
            raise EvalError(str(e)) from e
    all_agents = {n: e for e in env_ids for g in groups.get(e, {}).values() for n in g}
    explicit = tokens is not None and len(tokens) > 0
    if not explicit:
        tokens = ["baselines", "agents"] + ([] if suite_name == "robustness" else ["zero"])
    units: dict[str, list[dict]] = {e: [] for e in env_ids}
    seen = set()

    def add(env_id, unit):
        if (env_id, unit["key"]) not in seen:
            seen.add((env_id, unit["key"]))
            units[env_id].append(unit)

    valid = sorted(set(baselines.names()) | {"zero", "all", "baselines", "agents"}
                   | {g for e in groups.values() for g in e} | set(all_agents))
    for tok in tokens:
        if tok in ("all", "baselines"):
            for e in env_ids:
                for b in baselines.names(e):
                    add(e, {"key": b, "kind": "baseline", "members": [b], "requested": explicit and tok != "all"})
        if tok in ("all", "agents"):
            any_agent = False
            for e in env_ids:
                for algo, members in groups.get(e, {}).items():
                    any_agent = True
                    add(e, {"key": algo, "kind": "agent", "algo": algo, "members": list(members)})
            if any_agent:
                for e in env_ids:
                    if not groups.get(e):
                        notes.append(f"no trained agents for {e}: only baselines there")
            if not any_agent:
                msg = ("no trained agents available (agents/trained/manifest.json lists none"
                       + ("" if agents is not None else "; the agents package is missing") + ")")
                if explicit and tok == "agents":
                    raise EvalError(msg)
                notes.append(msg + ": agents skipped")
        if tok in ("all", "zero"):
            for e in env_ids:
                add(e, {"key": "zero", "kind": "baseline", "members": ["zero"]})
        if tok in ("all", "baselines", "agents", "zero"):
            continue
        if tok in baselines.names():
            e = baselines.env_id_of(tok)
            if e not in units:
                raise EvalError(f"controller {tok!r} runs on {e}, which this suite/condition does not evaluate")
            add(e, {"key": tok, "kind": "baseline", "members": [tok], "requested": True})
        elif any(tok in g for g in groups.values()):
            for e in env_ids:
                if tok in groups.get(e, {}):
                    add(e, {"key": tok, "kind": "agent", "algo": tok, "members": list(groups[e][tok])})
                else:
                    notes.append(f"no {tok} agents for {e}")
        elif tok in all_agents:
            e = all_agents[tok]
            add(e, {"key": tok, "kind": "agent", "algo": None, "members": [tok]})
        else:
            raise EvalError(f"unknown controller {tok!r}; valid: {valid}"
                            + ("" if all_agents else " (no trained agents are committed yet)"))
    return units


def check_controllers(units: dict[str, list[dict]], manifest: str | None, notes: list[str]) -> dict[str, Any]:
    """Build every baseline once and load every agent (sha256 checked) before anything runs.

    Returns ``{agent name: interface env kwargs}``.  Unavailable baselines that
    were not requested by name are dropped with a note; others raise EvalError.
    """
    import baselines
    agent_kwargs: dict[str, Any] = {}
    agents = _agents_module()
    for us in units.values():  # every agent file's sha256 first, before anything is unpickled
        for u in us:
            for name in (u["members"] if u["kind"] == "agent" else []):
                try:
                    agents.verify(name, manifest=manifest)
                except Exception as e:
                    raise EvalError(f"agent {name!r} cannot be loaded: {type(e).__name__}: {e}") from e
    for env_id, us in units.items():
        keep = []
        env = None
        for u in us:
            if u["kind"] == "baseline" and u["key"] != "zero":
                env = env or make_env(env_id)
                try:
                    baselines.make(u["key"], env)
                except ModuleNotFoundError as e:
                    msg = f"baseline {u['key']!r} is not available ({e})"
                    if u.get("requested"):
                        raise EvalError(msg) from e
                    notes.append(msg + ": skipped")
                    continue
                except Exception as e:  # a broken baseline is an error, not a skip
                    raise EvalError(f"baseline {u['key']!r} cannot be built: {type(e).__name__}: {e}") from e
            elif u["kind"] == "agent":
                seeds = []
                for name in u["members"]:
                    try:
                        pol = agents.load(name, manifest=manifest)
                    except Exception as e:
                        raise EvalError(f"agent {name!r} cannot be loaded: {type(e).__name__}: {e}") from e
                    agent_kwargs[name] = dict(pol.env_kwargs)
                    seeds.append(int(pol.seed))
                u["train_seeds"] = seeds
            keep.append(u)
        if env is not None:
            env.close()
        units[env_id] = keep
    return agent_kwargs


# ------------------------------------------------------------------ planning
def plan(suite: dict, units: dict[str, list[dict]], agent_kwargs: dict, seeds: list[int],
         episodes: int | None, manifest: str | None) -> tuple[list[dict], list[dict]]:
    """Jobs (what a worker runs) and record slots (what results.json reports)."""
    jobs, slots = [], []
    for sc in suite["scenarios"]:
        env_id = sc["env_id"]
        n_ep = int(episodes if episodes is not None else sc["episodes"])
        ep_seeds = seeds[:n_ep]
        for u in units.get(env_id, []):
            for ci, cond in enumerate(sc["conditions"]):
                slots.append({"scenario": sc["name"], "condition_index": ci, "unit": u["key"], "env_id": env_id})
            show = sc.get("showcase")
            if u["kind"] == "baseline":
                for ci, cond in enumerate(sc["conditions"]):
                    kw = S.merge_kwargs(sc["base"], cond["kwargs"])
                    jobs.append({"kind": "baseline", "controller": u["key"], "env_id": env_id, "manifest": None,
                                 "episodes": [{"scenario": sc["name"], "condition_index": ci, "member": u["key"],
                                               "seed": s, "kwargs": kw,
                                               "showcase": cond["name"] == show and k == 0}
                                              for k, s in enumerate(ep_seeds)]})
            else:
                for mi, member in enumerate(u["members"]):
                    eps = []
                    for ci, cond in enumerate(sc["conditions"]):
                        kw = S.merge_kwargs(agent_kwargs[member], sc["base"], cond["kwargs"])
                        eps += [{"scenario": sc["name"], "condition_index": ci, "member": member, "seed": s,
                                 "kwargs": kw, "showcase": cond["name"] == show and k == 0 and mi == 0}
                                for k, s in enumerate(ep_seeds)]
                    for c0 in range(0, len(eps), AGENT_CHUNK):
                        jobs.append({"kind": "agent", "controller": member, "env_id": env_id, "manifest": manifest,
                                     "episodes": eps[c0:c0 + AGENT_CHUNK]})
    for i, j in enumerate(jobs):
        j["id"] = i
    return jobs, slots


def check_env_kwargs(suite: dict, agent_kwargs: dict, units: dict) -> None:
    """Make every scenario × condition env once (and once per agent interface) so bad kwargs fail now."""
    for sc in suite["scenarios"]:
        extra = [{}] + [agent_kwargs[m] for u in units.get(sc["env_id"], []) if u["kind"] == "agent"
                        for m in u["members"]]
        distinct = []
        for x in extra:
            if x not in distinct:
                distinct.append(x)
        for cond in sc["conditions"]:
            for x in distinct if cond is sc["conditions"][0] else [{}]:
                kw = S.merge_kwargs(x, sc["base"], cond["kwargs"])
                try:
                    make_env(sc["env_id"], kw).close()
                except Exception as e:
                    raise EvalError(f"scenario {sc['name']!r}, condition {cond['name']!r}: {sc['env_id']} "
                                    f"rejects kwargs {kw}: {type(e).__name__}: {e}") from e


def apply_user_condition(suite: dict, user_kw: dict, notes: list[str]) -> None:
    """Replace each scenario's conditions by the user's (dropping scenarios whose env rejects the keys)."""
    name = S.condition_name(user_kw)
    kept, errors = [], []
    for sc in suite["scenarios"]:
        kw = S.merge_kwargs(sc["base"], user_kw)
        try:
            make_env(sc["env_id"], kw).close()
        except TypeError as e:  # an unknown key for this env: drop the scenario
            notes.append(f"scenario {sc['name']!r} dropped: {sc['env_id']} does not take {sorted(user_kw)} ({e})")
            errors.append(f"{sc['env_id']}: {e}")
            continue
        except Exception as e:
            raise EvalError(f"--condition {user_kw}: {sc['env_id']} rejects it: {type(e).__name__}: {e}") from e
        sc["conditions"] = [S._cond(name, user_kw, ["custom"])]
        sc["showcase"] = name if sc.get("showcase") else None
        kept.append(sc)
    if not kept:
        raise EvalError(f"--condition {user_kw}: no environment of suite {suite['name']!r} accepts it: "
                        + "; ".join(errors))
    suite["scenarios"] = kept
    # the arm's success is relative to the nominal condition, which a custom condition replaces
    if suite.pop("arm_success", None) is not None:
        notes.append("arm success not scored: it is relative to the suite's nominal condition, replaced by "
                     "--condition")


def run_jobs(jobs: list[dict], workers: int, progress: bool = True) -> tuple[dict[int, list[dict]], dict]:
    """Run all jobs (in-process for one worker); results keyed by job id."""
    from tqdm import tqdm
    total = sum(len(j["episodes"]) for j in jobs)
    out: dict[int, list[dict]] = {}
    job_s = {}
    # longest first (pendulum agent chunks, then ...), for load balance; order does not affect results
    cost = {ARM_ID: 1.0, PENDULUM_ID: 2.5}
    order = sorted(jobs, key=lambda j: -cost[j["env_id"]] * len(j["episodes"]) * (1.0 if j["kind"] == "agent" else 2.0))
    bar = tqdm(total=total, unit="episode", desc="eval", disable=not progress, file=sys.stderr, smoothing=0.1)
    if workers <= 1:
        set_threads()
        for j in order:
            jid, res, secs = run_job(j)
            out[jid], job_s[jid] = res, secs
            bar.update(len(res))
    else:
        ctx = mp.get_context("spawn")
        with ctx.Pool(workers, initializer=set_threads) as pool:
            for jid, res, secs in pool.imap_unordered(run_job, order, chunksize=1):
                out[jid], job_s[jid] = res, secs
                bar.update(len(res))
    bar.close()
    return out, job_s


# ------------------------------------------------------------------ aggregation
def aggregate(suite: dict, units: dict, slots: list[dict], jobs: list[dict], results: dict[int, list[dict]],
              stratified: bool = False):
    """Records (one per task, controller, condition) and the showcase traces/frames."""
    by_slot: dict[tuple, list[dict]] = {}
    showcase: dict[tuple, dict] = {}
    unit_of = {}
    for env_id, us in units.items():
        for u in us:
            for m in u["members"]:
                unit_of[(env_id, m)] = u
    for j in jobs:
        for r in results[j["id"]]:
            u = unit_of[(j["env_id"], r["member"])]
            by_slot.setdefault((r["scenario"], r["condition_index"], u["key"]), []).append(r)
            if "trace" in r:
                cname = next(sc for sc in suite["scenarios"]
                             if sc["name"] == r["scenario"])["conditions"][r["condition_index"]]["name"]
                showcase[(r["scenario"], u["key"])] = {"trace": r["trace"], "frames": r["frames"], "member": r["member"],
                                                       "gif_fps": r["gif_fps"], "condition": cname,
                                                       "seed": r["seed"]}
    scen = {sc["name"]: sc for sc in suite["scenarios"]}
    records = []
    for sl in slots:
        sc = scen[sl["scenario"]]
        cond = sc["conditions"][sl["condition_index"]]
        u = next(x for x in units[sl["env_id"]] if x["key"] == sl["unit"])
        eps = by_slot[(sl["scenario"], sl["condition_index"], sl["unit"])]
        names = ARM_METRICS if sl["env_id"] == ARM_ID else PENDULUM_METRICS
        members = list(u["members"])
        ep_seeds = sorted({r["seed"] for r in eps})
        mat = {k: np.array([[next(r["metrics"][k] for r in eps if r["member"] == m and r["seed"] == s)
                             for s in ep_seeds] for m in members]) for k in names}
        rec = {
            "task": sl["env_id"], "scenario": sl["scenario"], "controller": u["key"], "kind": u["kind"],
            "condition": {"name": cond["name"], "kwargs": S.merge_kwargs(sc["base"], cond["kwargs"]),
                          "criteria": cond["criteria"], "grid": cond["grid"]},
            "episodes": len(eps), "members": members, "eval_seeds": ep_seeds,
            "_matrix": mat,
        }
        if u["kind"] == "agent":
            rec["algo"] = u.get("algo")
            rec["train_seeds"] = u.get("train_seeds", [])
        records.append(rec)
    # arm success (robustness): relative to the same controller's nominal error
    spec = suite.get("arm_success")
    if spec:
        nominal = {(r["scenario"], r["controller"]): float(np.mean(r["_matrix"]["rms_error_deg"]))
                   for r in records if r["task"] == ARM_ID and r["condition"]["name"] == spec["nominal"]}
        for r in records:
            if r["task"] == ARM_ID and (r["scenario"], r["controller"]) in nominal:
                thr = S.arm_threshold(nominal[(r["scenario"], r["controller"])], spec)
                r["success_threshold_deg"] = thr
                r["_matrix"]["success"] = (r["_matrix"]["rms_error_deg"] <= thr).astype(float)
    for r in records:
        mat = r.pop("_matrix")
        r["per_episode"] = {k: m.tolist() for k, m in mat.items()}  # training seeds × eval_seeds
        metrics = {}
        for k, m in mat.items():
            ci = metric_interval(k, m, stratified=stratified, **BOOT)
            metrics["success_rate" if k == "success" else k] = ci
        r["metrics"] = metrics
        if len(r["members"]) > 1:
            r["per_member_mean"] = {mem: {("success_rate" if k == "success" else k): float(np.mean(mat[k][i]))
                                          for k in mat} for i, mem in enumerate(r["members"])}
    return records, showcase


def robustness_summary(records: list[dict]) -> list[dict]:
    """Per task, scenario and controller: success fraction per criterion and overall (their mean)."""
    out = {}
    for r in records:
        if "success_rate" not in r["metrics"]:
            continue
        for c in r["condition"]["criteria"]:
            if c == "custom":
                continue
            key = (r["task"], r["scenario"], r["controller"])
            d = out.setdefault(key, {"kind": r["kind"], "crit": {}})
            d["crit"].setdefault(c, []).append((r["metrics"]["success_rate"]["mean"], r["episodes"]))
    rows = []
    for (task, scen, ctrl), d in out.items():
        crit = {c: float(sum(m * n for m, n in v) / sum(n for _, n in v)) for c, v in d["crit"].items()}
        rows.append({"task": task, "scenario": scen, "controller": ctrl, "kind": d["kind"],
                     "criteria": crit, "n_conditions": {c: len(v) for c, v in d["crit"].items()},
                     "overall": float(np.mean(list(crit.values())))})
    return rows


# ------------------------------------------------------------------ provenance
def versions() -> dict[str, str]:
    """Python's and the installed distributions' versions (read from metadata, nothing imported)."""
    from importlib import metadata
    out = {"python": platform.python_version()}
    for dist in ("numpy", "gymnasium", "stable-baselines3", "torch", "pybullet", "scipy", "control",
                 "matplotlib", "imageio"):
        try:
            out[dist.replace("-", "_")] = metadata.version(dist)
        except metadata.PackageNotFoundError:  # pragma: no cover
            out[dist.replace("-", "_")] = "missing"
    return out


def git_info() -> dict[str, Any]:
    root = Path(__file__).resolve().parent.parent
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True,
                                timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root,
                               capture_output=True, text=True, timeout=10).stdout.strip() != ""
        return {"commit": commit or None, "dirty": dirty}
    except Exception:  # pragma: no cover
        return {"commit": None, "dirty": None}


# ------------------------------------------------------------------ CLI
def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m eval", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--suite", help=f"one of {list(S.SUITE_NAMES)}")
    p.add_argument("--out", help="output directory (created)")
    p.add_argument("--list", action="store_true", help="list the suites and the available controllers, then exit")
    p.add_argument("--controllers", nargs="+", default=None,
                   help="baseline names, zero, agent groups (ppo, sac), agent names, all, baselines, agents")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="worker processes (default: CPUs)")
    p.add_argument("--condition", nargs="+", action="extend", default=None, metavar="KEY=VALUE",
                   help="evaluate under these env kwargs instead of the suite's conditions")
    p.add_argument("--episodes", type=int, default=None, help="episodes per condition (default: the suite's)")
    p.add_argument("--bootstrap", choices=("two-stage", "stratified"), default="two-stage",
                   help="interval resampling for agent groups (see eval.metrics.bootstrap_ci)")
    p.add_argument("--agents-manifest", default=None, help="alternative agents manifest (tests)")
    p.add_argument("--no-plots", action="store_true", help="write results.json/csv and report.md without PNG/GIF")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def prepare(args, notes: list[str]):
    """Everything that can fail, before anything runs."""
    try:
        suite = S.get_suite(args.suite)
    except ValueError as e:
        raise EvalError(str(e)) from e
    if args.workers < 1:
        raise EvalError(f"--workers must be >= 1, got {args.workers}")
    if args.episodes is not None and not 1 <= args.episodes <= len(S.eval_seeds()):
        raise EvalError(f"--episodes must be in 1..{len(S.eval_seeds())} (the committed seeds), got {args.episodes}")
    if args.condition:
        try:
            user_kw = S.parse_conditions(args.condition)
        except ValueError as e:
            raise EvalError(str(e)) from e
        apply_user_condition(suite, user_kw, notes)
    env_ids = sorted({sc["env_id"] for sc in suite["scenarios"]})
    units = resolve_controllers(args.controllers, env_ids, suite["name"], args.agents_manifest, notes)
    agent_kwargs = check_controllers(units, args.agents_manifest, notes)
    if not any(units.values()):
        raise EvalError("no controller to evaluate (" + "; ".join(notes) + ")")
    check_env_kwargs(suite, agent_kwargs, units)
    seeds = S.eval_seeds()
    jobs, slots = plan(suite, units, agent_kwargs, seeds, args.episodes, args.agents_manifest)
    return suite, units, jobs, slots


def list_all(manifest: str | None) -> int:
    """Print the suites (scenarios, conditions, episodes) and the controllers one could ask for."""
    import baselines
    for name in S.SUITE_NAMES:
        suite = S.get_suite(name)
        print(f"suite {name}: {suite['description']}")
        for sc in suite["scenarios"]:
            print(f"  {sc['name']:<24} {sc['env_id']:<26} {len(sc['conditions']):>3} condition(s) x "
                  f"{sc['episodes']} episode(s)")
    print("baselines: " + ", ".join(baselines.names()) + "; reference: zero")
    agents = _agents_module()
    groups = {}
    if agents is not None:
        try:
            groups = agents.groups(manifest=manifest)
        except ValueError as e:
            print(f"agents: {e}")
    print("agent groups: " + (", ".join(f"{g} ({', '.join(m)})" for g, m in groups.items()) or "none committed"))
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.list:
        return list_all(args.agents_manifest)
    if not args.suite or not args.out:
        parser.error("--suite and --out are required (or --list)")
    t_start = time.time()
    started = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    notes: list[str] = []
    try:
        suite, units, jobs, slots = prepare(args, notes)
    except EvalError as e:
        print(f"python -m eval: error: {e}", file=sys.stderr)
        return 2
    out = Path(args.out)
    n_ep = sum(len(j["episodes"]) for j in jobs)
    ctrl_desc = {e: [u["key"] for u in us] for e, us in units.items()}
    print(f"suite {suite['name']}: {n_ep} episodes in {len(jobs)} jobs on {args.workers} worker(s); "
          f"controllers {ctrl_desc}", file=sys.stderr)
    for n in notes:
        print(f"note: {n}", file=sys.stderr)
    t_prep = time.time() - t_start
    results, job_s = run_jobs(jobs, args.workers, progress=not args.quiet)
    t_run = time.time() - t_start - t_prep
    records, showcase = aggregate(suite, units, slots, jobs, results, stratified=args.bootstrap == "stratified")
    robust = robustness_summary(records) if suite["name"] == "robustness" or suite.get("arm_success") else []
    used_seeds = sorted({s for r in records for s in r["eval_seeds"]})
    doc = {
        "suite": suite["name"],
        "description": suite["description"],
        "records": records,
        "robustness": robust,
        "seeds": used_seeds,
        "seeds_file": "eval/seeds.json",
        "bootstrap": dict(BOOT, method=("percentile; " + (
            "stratified: training seeds resampled per episode (rliable)" if args.bootstrap == "stratified"
            else "two-stage: training seeds, then episodes within each") + " (eval.metrics.bootstrap_ci)")),
        "arm_success": suite.get("arm_success"),
        "controllers": {e: [{k: u[k] for k in ("key", "kind", "members") if k in u} for u in us]
                        for e, us in units.items()},
        "condition_override": args.condition,
        "notes": notes,
        "versions": versions(),
        "git": git_info(),
    }
    aggregates.attach(doc)  # 95 % intervals per robustness criterion and overall; rliable aggregates
    t_rep = time.time()
    doc["timing"] = {"started_utc": started, "workers": args.workers, "prepare_s": round(t_prep, 2),
                     "run_s": round(t_run, 2), "episodes": n_ep, "jobs": len(jobs),
                     "cpu_s_in_jobs": round(float(sum(job_s.values())), 2)}
    report.write_json(out / "results.json", doc)  # first: the numbers survive a failing plot
    report.write_all(out, doc, showcase, plots=not args.no_plots)
    doc["timing"]["report_s"] = round(time.time() - t_rep, 2)
    doc["timing"]["wall_s"] = round(time.time() - t_start, 2)
    report.write_json(out / "results.json", doc)
    print(f"wrote {out / 'report.md'} ({doc['timing']['wall_s']:.1f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
