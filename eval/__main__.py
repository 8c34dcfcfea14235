"""``python -m eval``: score baselines and trained agents side by side on one suite.

Usage::

    python -m eval --suite {smoke,paper,paper-quick,robustness,robustness-fresh} --out DIR [--controllers NAME ...]
                   [--workers N] [--condition KEY=VALUE ...] [--episodes N] [--seed-offset K]
                   [--executor {local,ray}] [--ray-address HOST:PORT] [--retries N]
                   [--engine {analytic,pybullet,mujoco}]

``--controllers`` takes baseline names (``baselines.names()``), ``zero`` (the
all-zero reference), agent groups (``ppo``, ``sac``: all training seeds of that
algorithm on each task), single agents (``ppo-dip-s0``), or ``all`` /
``baselines`` / ``agents``, a plug-in ``package.module:function`` or
``path/to/file.py:function`` (a factory ``function(env) -> controller``), or a
training run folder of ``python -m train`` (docs/controllers.md).  Default: every available baseline and agent group,
plus ``zero`` except in the robustness suites (``robustness``, ``robustness-fresh``).  ``--condition`` replaces each
scenario's conditions by one of your own, merged on top of the scenario's base
kwargs (values are JSON or Python literals; ``disturbance.frequency_hz=1.5``
sets one key of a dict kwarg); scenarios whose env does not take the keys are
dropped with a note.

``--episodes N`` runs N episodes per condition on the first N committed evaluation seeds
(``eval/seeds.json``); ``--seed-offset K`` starts at the K-th instead (seeds K .. K+N-1 of the list), for a
confirmation run on seeds that no earlier result was read on, e.g. of a recipe chosen after the suite's own
seeds were seen (docs/statistics.md, "How many episodes, and why").  Every record names its seeds, so the leaderboard
refuses to merge such a run with one on other seeds.

``--engine`` chooses the physics of every episode: ``analytic`` (the default,
``envs.engines.RUN_ENGINE``: each job is one batch of a vector env,
:mod:`envs.vector`), ``pybullet`` or ``mujoco`` (one single env per episode);
``--condition engine=...`` still works (the two must agree when both are given).
results.json, results.csv and report.md name the engine, and the report flags
agents scored on another engine than they were trained on (docs/engines.md).

Everything is checked before the first episode runs: the suite name, the
controller names, every agent's files (sha256 against the manifest, then
loaded), every env's kwargs.  Episodes run on an executor
(:mod:`eval.run.executors`): ``local`` (default: ``--workers`` processes, 'spawn'
context, default the number of CPUs) or ``ray`` (Ray tasks on the cluster at
``--ray-address`` / ``RAY_ADDRESS``, else on a local Ray with ``--workers``
CPUs; docs/cluster.md).  Each job is self-contained (its own envs, seeds and
controller), and results are ordered by job, so the numbers do not depend on
the executor or ``--workers``.  Jobs whose worker died are run again
(``--retries``); if any still fails, results.json is not written (the finished jobs are kept for a
rerun, below).

Modules (docs/layout.md): :mod:`eval.run.prepare` (the checks, then
:mod:`eval.run.controllers`: what ``--controllers`` means, and
:mod:`eval.run.plan`: the jobs), :mod:`eval.run.executors`,
:mod:`eval.stats.records` (records from episodes), :mod:`eval.stats.aggregates`,
:mod:`eval.run.provenance`, :mod:`eval.report.report_md` (files).

Exit status: 0 done; 2 bad input or an unreachable cluster (nothing ran); 3 jobs
failed even after their retries (results.json not written); 130 interrupted (Ctrl-C).

An interrupted run resumes: each job's results are kept in ``DIR/partial/`` as the job ends
(:mod:`eval.run.journal`), and the same command again runs only the jobs that are missing, with the
same numbers; a changed argument, controller or code runs a job again.  The folder is removed once
results.json is written.

Output in DIR (each file written atomically): ``results.json``,
``results.csv``, ``report.md``, ``report.html`` (the same, one static page), ``plots/*.png``, ``gifs/*.gif``.
A progress bar (episodes done / total, time left) on a terminal, none with ``--quiet`` or off one.
"""
from __future__ import annotations

from .run.threads import one_thread_per_process

one_thread_per_process()    # before numpy is imported (eval.run.threads): one BLAS thread per process and worker

import argparse  # noqa: E402  (after the thread settings, on purpose)
import datetime as _dt
import os
import sys
import time
from pathlib import Path

from .report import report_md as report
from .report.files import write_json
from .run import suites as S
from .run.controllers import EvalError, agents_module, manifest_arg
from .run.executors import EXECUTORS, make_executor
from .run.journal import PARTIAL_DIR, Journal
from .run.prepare import EvalArgs, prepare
from .run.rollout import DEFAULT_ENGINE, ENGINES
from .run.provenance import git_info, host_info, versions
from .stats import aggregates
from .stats.records import BOOT, aggregate, diverged_summary, robustness_summary


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m eval", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--suite", help=f"one of {list(S.SUITE_NAMES)}")
    p.add_argument("--out", help="output directory (created)")
    p.add_argument("--list", action="store_true", help="list the suites and the available controllers, then exit")
    p.add_argument("--controllers", nargs="+", default=None,
                   help="baseline names, zero, agent groups (ppo, sac), agent names, all, baselines, agents, "
                        "plug-ins module:function or file.py:function, training run folders")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                   help="worker processes, or a local Ray's CPUs (default: CPUs)")
    p.add_argument("--condition", nargs="+", action="extend", default=None, metavar="KEY=VALUE",
                   help="evaluate under these env kwargs instead of the suite's conditions")
    p.add_argument("--episodes", type=int, default=None, help="episodes per condition (default: the suite's)")
    p.add_argument("--seed-offset", type=int, default=0, metavar="K",
                   help="start at the K-th committed evaluation seed (default 0): a confirmation run on other seeds")
    p.add_argument("--bootstrap", choices=("two-stage", "stratified"), default="two-stage",
                   help="interval resampling for agent groups (see eval.stats.metrics.metric_interval)")
    p.add_argument("--agents-manifest", action="append", default=None, metavar="PATH",
                   help="a user agents manifest (repeatable), passed to the agents package")
    p.add_argument("--no-plots", action="store_true", help="write results.json/csv and report.md without PNG/GIF")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--executor", choices=EXECUTORS, default="local",
                   help="local (process pool, default) or ray (docs/cluster.md)")
    p.add_argument("--ray-address", default=None, metavar="HOST:PORT",
                   help="the Ray cluster to attach to (default: RAY_ADDRESS; none: start a local Ray)")
    p.add_argument("--retries", type=int, default=3, help="re-runs of a job whose worker died (default 3)")
    p.add_argument("--engine", choices=ENGINES, default=None,
                   help=f"the physics of every episode (default {DEFAULT_ENGINE}; analytic runs each job as one "
                        "batch of a vector env, the others one env per episode; docs/engines.md)")
    return p


def list_all(manifest) -> int:
    """Print the suites (scenarios, conditions, episodes) and the controllers one could ask for."""
    import baselines
    for name in S.SUITE_NAMES:
        suite = S.get_suite(name)
        print(f"suite {name}: {suite['description']}")
        for sc in suite["scenarios"]:
            print(f"  {sc['name']:<24} {sc['env_id']:<26} {len(sc['conditions']):>3} condition(s) x "
                  f"{sc['episodes']} episode(s)")
    print("baselines: " + ", ".join(baselines.names()) + "; reference: zero")
    agents = agents_module()
    groups = {}
    if agents is not None:
        try:
            groups = agents.groups(manifest=manifest)
        except (ValueError, TypeError) as e:
            print(f"agents: {e}")
    print("agent groups: " + (", ".join(f"{g} ({', '.join(m)})" for g, m in groups.items()) or "none committed"))
    print("also: plug-ins package.module:function or file.py:function, training run folders "
          "(docs/controllers.md)")
    return 0


def document(args: EvalArgs, suite, units, records, notes) -> dict:
    """results.json (before timing): the records and what produced them."""
    robust = robustness_summary(records) if suite["name"] == "robustness" or suite.get("arm_success") else []
    doc = {
        "suite": suite["name"],
        "description": suite["description"],
        "records": records,
        "robustness": robust,
        "seeds": sorted({s for r in records for s in r["eval_seeds"]}),
        "seeds_file": "eval/seeds.json",
        "bootstrap": dict(BOOT, method=("percentile; " + (
            "stratified: training seeds resampled per episode (rliable)" if args.bootstrap == "stratified"
            else "two-stage: training seeds, then episodes within each") + " (eval.stats.metrics.metric_interval)")),
        "arm_success": suite.get("arm_success"),
        "controllers": {e: [{k: u[k] for k in ("key", "kind", "members") if k in u} for u in us]
                        for e, us in units.items()},
        "engine": sorted({r["engine"] for r in records}),
        "training_engines": {e: {u["key"]: u["training_engine"] for u in us if "training_engine" in u}
                             for e, us in units.items()},
        "condition_override": args.condition,
        "diverged": diverged_summary(records),
        "notes": notes,
        "versions": versions(),
        "git": git_info(),
    }
    aggregates.attach(doc)  # 95 % intervals per robustness criterion and overall; rliable aggregates
    return doc


def run(args: EvalArgs) -> int:
    """Parse-free entry: resolve, plan, execute, aggregate, report."""
    t_start, c_start = time.time(), time.process_time()
    started = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    notes: list[str] = []
    try:
        suite, units, jobs, slots = prepare(args, notes)
        executor = make_executor(args.executor, args.workers, args.ray_address, args.retries, jobs)
        executor.start()  # e.g. an unreachable cluster: an error before any job runs
    except EvalError as e:
        print(f"python -m eval: error: {e}", file=sys.stderr)
        return 2
    out = Path(args.out)
    journal = Journal(out, jobs)
    before = journal.load()   # the jobs an interrupted run of the same command finished (eval.run.journal)
    todo = [j for j in jobs if j["id"] not in before]
    n_ep = sum(len(j["episodes"]) for j in jobs)
    ctrl_desc = {e: [u["key"] for u in us] for e, us in units.items()}
    where = "on " + (f"the Ray cluster at {executor.address}" if getattr(executor, "address", None) else
                     f"{args.workers} {'Ray CPU(s)' if args.executor == 'ray' else 'worker(s)'}")
    print(f"suite {suite['name']}: {n_ep} episodes in {len(jobs)} jobs {where}; controllers {ctrl_desc}",
          file=sys.stderr)
    for n in notes + journal.notes:
        print(f"note: {n}", file=sys.stderr)
    if before:
        print(f"note: resuming: {len(before)} of {len(jobs)} jobs ({sum(len(r) for r, _ in before.values())} "
              f"episodes) finished by an interrupted run of this command are read from {out / PARTIAL_DIR}",
              file=sys.stderr)
    t_prep, c_prep = time.time() - t_start, time.process_time() - c_start
    try:
        ran = executor.map(todo, progress=not args.quiet, on_done=journal.save) if todo else []
        exec_info = executor.describe()
    except EvalError as e:  # jobs that failed (eval.run.executors.JobsFailed): results.json is not written
        print(f"python -m eval: error: {e}", file=sys.stderr)
        kept = len(journal.load())
        if kept:
            print(f"note: {kept} of {len(jobs)} jobs finished and are kept in {out / PARTIAL_DIR}: the same "
                  "command again runs only the others", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        print(f"\npython -m eval: interrupted; the jobs that finished are kept in {out / PARTIAL_DIR}: the same "
              "command again runs only the others", file=sys.stderr)
        return 130
    finally:
        executor.close()
    done_by_id = {**before, **{j["id"]: r for j, r in zip(todo, ran)}}
    done = [done_by_id[j["id"]] for j in jobs]
    t_run = time.time() - t_start - t_prep
    results = {j["id"]: res for j, (res, _) in zip(jobs, done)}
    records, showcase = aggregate(suite, units, slots, jobs, results, stratified=args.bootstrap == "stratified")
    doc = document(args, suite, units, records, notes)
    doc["executor"] = exec_info
    doc["host"] = host_info()
    t_rep, c_rep = time.time(), _cpu_with_children()
    doc["timing"] = {"started_utc": started, "workers": args.workers, "prepare_s": round(t_prep, 2),
                     "run_s": round(t_run, 2), "episodes": n_ep, "jobs": len(jobs),
                     "cpu_s_in_jobs": round(float(sum(s for _, s in done)), 2), "prepare_cpu_s": round(c_prep, 2)}
    if getattr(executor, "startup_s", None) is not None:
        doc["timing"]["executor_startup_s"] = round(executor.startup_s, 2)
    if before:  # their CPU seconds (in cpu_s_in_jobs) were spent by the interrupted run
        doc["timing"]["resumed_jobs"] = len(before)
    write_json(out / "results.json", doc)  # first: the numbers survive a failing plot
    report.write_all(out, doc, showcase, plots=not args.no_plots, workers=args.workers)
    doc["timing"]["report_s"] = round(time.time() - t_rep, 2)
    # the parent's CPU (plots) and its GIF processes' (eval.report.animate.render_gifs)
    doc["timing"]["report_cpu_s"] = round(_cpu_with_children() - c_rep, 2)
    doc["timing"]["wall_s"] = round(time.time() - t_start, 2)
    write_json(out / "results.json", doc)
    journal.clear()   # results.json holds every job now
    print(f"wrote {out / 'report.md'} ({doc['timing']['wall_s']:.1f} s)", file=sys.stderr)
    return 0


def _cpu_with_children() -> float:
    """CPU seconds of this process and of its children that have ended (the report's GIF processes)."""
    import resource
    ch = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + ch.ru_utime + ch.ru_stime


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = EvalArgs.from_namespace(parser.parse_args(argv))
    if args.show_list:
        try:
            return list_all(manifest_arg(args.agents_manifest))
        except EvalError as e:
            print(f"python -m eval: error: {e}", file=sys.stderr)
            return 2
    if not args.suite or not args.out:
        parser.error("--suite and --out are required (or --list)")
    return run(args)


if __name__ == "__main__":
    sys.exit(main())
