"""Off-policy training throughput measured on the time to the nominal target: ``python -m train.bench_offpolicy``.

Usage::

    python -m train.bench_offpolicy --out DIR [--routes sac-ref sac-utd025 crossq sbx-sac] [--seed 0]
        [--cap 60000] [--eval-freq 2000] [--eval-episodes 10] [--target 0.9] [--to-cap] [--to-the-end] [--quiet]

For each route (:data:`ROUTES`: an algorithm, a recipe and hyperparameter overrides), one at a time, runs
``python -m train`` on DoublePendulumBalance-v0 (engine analytic, one core) as a child process in its own run
folder ``DIR/<route>-s<seed>`` up to ``--cap`` env steps, with a periodic evaluation every ``--eval-freq`` steps
of ``--eval-episodes`` seeded random starts and a checkpoint at each evaluation.  The nominal target is met at
the first periodic evaluation that balances at least ``--target`` of its random starts
(:func:`train.callbacks.task_metrics`' ``balanced_fraction``) and whose checkpoint also balances from the paper
start (:func:`agents.score.score`, which also gives that checkpoint's success over its 20 random starts, shown
as a confirmation).  Per route: env steps, CPU seconds and wall seconds of the training process at that
evaluation (``train.callbacks.TaskEval``'s ``task_evals.jsonl``: CPU counted from the start of training, the
periodic evaluations included, their share given apart), or "not reached by <cap>"; the whole run's env steps
per wall second and per CPU second (the child's ``getrusage``), set-up (imports, JIT) included.  A route
stops once it meets the target (the study scores each candidate checkpoint while the child trains on, then
sends it SIGTERM: ``python -m train`` saves a checkpoint and exits); ``--to-cap`` trains every route to the cap.
A route after the reference is also stopped once its CPU seconds pass the reference's to the target without
meeting it (it cannot beat the reference any more: "not reached by <steps>"); ``--to-the-end`` trains it on.

Prints a markdown table and writes ``DIR/study-s<seed>.json`` (atomically) with the ratios of each route's
figures to the reference route's (:data:`REFERENCE`) measured in the same invocation.  Resumable: a route
whose ``route.json`` is in its run folder (same command) is kept and skipped; a route's folder left without
one (an interrupted run) is trained again from the start.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import shlex
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

from envs.files import write_json_atomic

from .run import EVAL_LOG

__all__ = ["Route", "ROUTES", "REFERENCE", "StudyArgs", "StudyError", "route_command", "read_evals",
           "first_target", "cpu_so_far", "ratios", "run_study", "table", "main", "ENV_ID", "CHILD_ENV"]

ENV_ID = "DoublePendulumBalance-v0"
#: the child's extra environment: JAX (SBX) on one intra-op thread, as torch is (python -m train --threads 1)
CHILD_ENV = {"XLA_FLAGS": "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"}
ROUTE_FILE = "route.json"
POLL_S = 2.0   # s between looks at the child's task_evals.jsonl


class StudyError(ValueError):
    """Bad study arguments, or a run folder that is not this study's."""


@dataclass(frozen=True)
class Route:
    """One way to train: ``python -m train --algo algo --conf-file conf_file --hyperparams *hyperparams``."""

    name: str
    label: str
    algo: str
    conf_file: str
    hyperparams: tuple[str, ...] = ()


ROUTES = {r.name: r for r in (
    Route("sac-ref", "SB3 SAC, sac-tuned-dip as is (train_freq 4, gradient_steps 4, batch 512: UTD 1)", "sac",
          "agents/hyperparams/tuned/sac.yml"),
    Route("sac-utd025", "SB3 SAC, train_freq 8, gradient_steps 2, batch 1024 (UTD 0.25)", "sac",
          "agents/hyperparams/tuned/sac.yml", ("train_freq:8", "gradient_steps:2", "batch_size:1024")),
    Route("crossq", "sb3-contrib CrossQ, tuned/crossq.yml (UTD 1, batch 256, policy_delay 3)", "crossq",
          "agents/hyperparams/tuned/crossq.yml"),
    Route("sbx-sac", "SBX SAC (JAX), sac-tuned-dip's hyperparameters", "sbx-sac",
          "agents/hyperparams/tuned/sac.yml"),
)}
#: the route every ratio is taken against
REFERENCE = "sac-ref"


@dataclass
class StudyArgs:
    """The arguments of one study invocation (``python -m train.bench_offpolicy``)."""

    out: str
    routes: list[str] = field(default_factory=lambda: list(ROUTES))
    seed: int = 0
    cap: int = 60_000
    eval_freq: int = 2_000
    eval_episodes: int = 10
    target: float = 0.9
    stop_at_target: bool = True
    stop_dominated: bool = True
    quiet: bool = False

    def check(self) -> None:
        """Raise :class:`StudyError` naming the first bad argument."""
        bad = [r for r in self.routes if r not in ROUTES]
        if bad:
            raise StudyError(f"unknown route(s) {bad}; valid: {list(ROUTES)}")
        if len(set(self.routes)) != len(self.routes):
            raise StudyError(f"routes given twice: {self.routes}")
        for name in ("cap", "eval_freq", "eval_episodes"):
            if int(getattr(self, name)) < 1:
                raise StudyError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.eval_freq > self.cap:
            raise StudyError(f"eval_freq {self.eval_freq} is above the cap {self.cap}: no evaluation would run")
        if not 0.0 < self.target <= 1.0:
            raise StudyError(f"target must be in (0, 1], got {self.target}")
        if self.seed < 0:
            raise StudyError(f"seed must be >= 0, got {self.seed}")


def route_command(route: Route, a: StudyArgs, run_dir: Path) -> list[str]:
    """The child's ``python -m train`` argv (the checkpoints fall on the evaluations' steps)."""
    cmd = [sys.executable, "-m", "train", "--algo", route.algo, "--env", ENV_ID, "--conf-file", route.conf_file,
           "--seed", str(a.seed), "--timesteps", str(a.cap), "--engine", "analytic", "--eval-freq", str(a.eval_freq),
           "--eval-episodes", str(a.eval_episodes), "--save-freq", str(a.eval_freq), "--out", str(run_dir), "--quiet"]
    if route.hyperparams:
        cmd += ["--hyperparams", *route.hyperparams]
    return cmd


def read_evals(path: Path) -> list[dict]:
    """The periodic evaluations of ``task_evals.jsonl``, in order; a cut last line (a killed run) is dropped."""
    from .callbacks import read_eval_log
    try:
        return read_eval_log(path)
    except ValueError as e:
        raise StudyError(str(e)) from None


def first_target(evals: list[dict], target: float, paper_check) -> dict | None:
    """The first evaluation meeting the nominal target, or None.

    Parameters
    ----------
    evals : :func:`read_evals`' rows (``timesteps``, ``balanced_fraction``, ``cpu_s``, ``cpu_start_s``, ``wall_s``,
        ``eval_cpu_s``).
    target : the least balanced fraction of the random starts.
    paper_check : ``f(timesteps) -> dict`` with ``paper`` (bool: balanced from the paper start), called in order
        on the evaluations that pass ``target`` only, until one passes.

    Returns
    -------
    dict with ``steps``, ``cpu_s`` (since training started, evaluations included), ``eval_cpu_s`` (their part),
    ``wall_s``, ``balanced_fraction``, the check's dict and ``candidates_rejected`` (evaluations past
    ``target`` whose paper start failed), or None.
    """
    rejected = 0
    for e in evals:
        if e.get("balanced_fraction", 0.0) < target - 1e-12:
            continue
        check = paper_check(int(e["timesteps"]))
        if not check["paper"]:
            rejected += 1
            continue
        return {"steps": int(e["timesteps"]), "cpu_s": round(e["cpu_s"] - e["cpu_start_s"], 2),
                "eval_cpu_s": round(e["eval_cpu_s"], 2), "wall_s": round(e["wall_s"], 2),
                "balanced_fraction": e["balanced_fraction"], **check, "candidates_rejected": rejected}
    return None


def ratios(results: dict[str, dict], reference: str = REFERENCE) -> dict[str, dict]:
    """Per route: its to-target steps, CPU s and wall s and its env steps/s over the reference's (None when
    either did not reach the target, or the reference was not run)."""
    ref = results.get(reference)
    out = {}
    for name, r in results.items():
        row = {}
        for key in ("steps", "cpu_s", "wall_s"):
            ok = ref is not None and r.get("target") and ref.get("target")
            row[key] = round(r["target"][key] / ref["target"][key], 3) if ok and ref["target"][key] else None
        for key in ("steps_per_wall_s", "steps_per_cpu_s"):
            row[key] = round(r[key] / ref[key], 3) if ref is not None and ref.get(key) else None
        out[name] = row
    return out


def _paper_check(run_dir: Path):
    """``f(steps)``: :func:`agents.score.score` of the checkpoint at ``steps`` (paper start, 20 random starts)."""
    import yaml
    from agents.policy import build_policy, interface_kwargs
    from agents.score import score

    def check(steps: int) -> dict:
        cfg = yaml.safe_load((run_dir / "config.yml").read_text())
        ck = run_dir / "checkpoints"
        model, stats = ck / f"rl_model_{steps}_steps.zip", ck / f"rl_model_vecnormalize_{steps}_steps.pkl"
        if not model.is_file():
            raise StudyError(f"{run_dir}: no checkpoint at {steps} steps ({model.name}): the checkpoints must fall "
                             f"on the evaluations (--save-freq = --eval-freq)")
        pol = build_policy(model, stats if cfg.get("normalize") is not None else None, name=f"{run_dir.name}@{steps}",
                           algo=cfg["algo"], seed=cfg["seed"], env_id=cfg["env_id"],
                           env_kwargs=interface_kwargs(cfg["env_kwargs"]), train_env_kwargs=cfg["env_kwargs"],
                           wrapper=cfg.get("env_wrapper"), meta=cfg)
        s = score(pol)
        return {"paper": s["paper"]["success_rate"] == 1.0, "score_random_success": s["random"]["success_rate"],
                "score_random_episodes": s["random"]["episodes"]}
    return check


def cpu_so_far(evals: list[dict]) -> float:
    """CPU seconds since training started at the newest evaluation of ``evals`` (0 with none)."""
    return evals[-1]["cpu_s"] - evals[-1]["cpu_start_s"] if evals else 0.0


def _run_route(route: Route, a: StudyArgs, say, cpu_limit: float | None = None) -> dict:
    """Train (or keep) one route; ``cpu_limit``: stop it once its CPU since training started passes this many
    seconds without the target (it can no longer beat the route that met the target in them)."""
    run_dir = Path(a.out) / f"{route.name}-s{a.seed}"
    cmd = route_command(route, a, run_dir)
    shown = " ".join(shlex.quote(x) for x in ["python", *cmd[1:]])
    done = run_dir / ROUTE_FILE
    if done.is_file():
        kept = json.loads(done.read_text())
        # a route cut at a CPU limit is kept for the same limit only; one that ran uncut, for any limit
        cut_elsewhere = kept.get("stopped_dominated") and kept.get("cpu_limit_s") != cpu_limit
        if kept.get("command") == shown and kept.get("stop_at_target") == a.stop_at_target and not cut_elsewhere:
            say(f"{route.name}: kept ({done})")
            return kept
        say(f"{route.name}: {done} is of another command; training again")
    if run_dir.exists():
        if not (run_dir / "command.txt").is_file() and any(run_dir.iterdir()):
            raise StudyError(f"{run_dir} exists and is not a training run folder: move it away")
        shutil.rmtree(run_dir)        # an interrupted route: trained again from the start (timings must be whole)
    run_dir.mkdir(parents=True)
    say(f"{route.name}: {shown}")
    env = dict(os.environ, **CHILD_ENV)
    env["PYTHONPATH"] = os.pathsep.join([str(Path.cwd())] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    load0 = os.getloadavg()
    checks: dict[int, dict] = {}
    raw_check = _paper_check(run_dir)

    def check(steps: int) -> dict:          # each checkpoint scored once (while the child runs, and at the end)
        if steps not in checks:
            checks[steps] = raw_check(steps)
            say(f"  {route.name} at {steps:,} steps: random starts past the target; paper start "
                f"{'balanced' if checks[steps]['paper'] else 'not balanced'}")
        return checks[steps]
    r0, t0 = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
    stopped, dominated = False, False
    with open(run_dir / "stdout.txt", "w") as log:
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env)
        try:
            while proc.poll() is None:
                time.sleep(POLL_S)
                if stopped:
                    continue
                evals = read_evals(run_dir / EVAL_LOG)
                if a.stop_at_target and first_target(evals, a.target, check) is not None:
                    stopped = True
                elif cpu_limit is not None and cpu_so_far(evals) > cpu_limit:
                    stopped = dominated = True
                    say(f"  {route.name}: {cpu_so_far(evals):.0f} CPU s without the target, past the reference's "
                        f"{cpu_limit:.0f} to it: stopped")
                if stopped:
                    proc.send_signal(signal.SIGTERM)   # python -m train saves a checkpoint and exits (130)
        except BaseException:
            proc.send_signal(signal.SIGTERM)
            proc.wait()
            raise
    rc = proc.returncode
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    if rc != 0 and not (stopped and rc == 130):
        tail = (run_dir / "stdout.txt").read_text().splitlines()[-5:]
        raise StudyError(f"{route.name}: python -m train exited with {rc}; last lines of {run_dir / 'stdout.txt'}:\n"
                         + "\n".join(tail))
    info = json.loads((run_dir / "run.json").read_text())
    evals = read_evals(run_dir / EVAL_LOG)
    hit = first_target(evals, a.target, check)
    steps = int(info["num_timesteps"])
    res = {"route": route.name, "label": route.label, "algo": route.algo, "conf_file": route.conf_file,
           "hyperparams": list(route.hyperparams), "seed": a.seed, "cap": a.cap, "command": shown,
           "target": hit, "stop_at_target": a.stop_at_target, "stopped_at_target": stopped and not dominated,
           "stopped_dominated": dominated, "cpu_limit_s": cpu_limit, "env_steps": steps,
           "child_wall_s": round(wall, 2), "child_cpu_s": round(cpu, 2),
           "steps_per_wall_s": round(steps / wall, 1), "steps_per_cpu_s": round(steps / cpu, 1),
           "train_wall_s": info["wall_time_s"], "train_cpu_s": info["cpu_time_s"],
           "eval_time_s": info["eval_time_s"], "evaluations": len(evals),
           "best_balanced_fraction": max((e.get("balanced_fraction", 0.0) for e in evals), default=None),
           "last_balanced_fraction": evals[-1].get("balanced_fraction") if evals else None,
           "load_avg_start": [round(x, 2) for x in load0], "load_avg_end": [round(x, 2) for x in os.getloadavg()]}
    write_json_atomic(done, res, indent=1)
    return res


def table(results: dict[str, dict], rat: dict[str, dict], cap: int) -> list[str]:
    """The markdown table of a study's routes."""
    def f(x, fmt):
        return "–" if x is None else format(x, fmt)
    lines = ["| route | env steps to target | CPU s to target (eval part) | wall s to target | × ref CPU s | "
             "× ref wall s | env steps/s (wall) | env steps/CPU s | checkpoint: paper, random 20 |",
             "|---|---|---|---|---|---|---|---|---|"]
    for name, r in results.items():
        t, q = r["target"], rat[name]
        if t is None:
            reach = f"not reached by {cap:,} (best eval {f(r['best_balanced_fraction'], '.0%')})"
            if r.get("stopped_dominated"):
                reach = (f"not reached by {r['env_steps']:,}: stopped past the reference's "
                         f"{r['cpu_limit_s']:.0f} CPU s (best eval {f(r['best_balanced_fraction'], '.0%')})")
            lines.append(f"| {name} | {reach} | – | – | – | – | {r['steps_per_wall_s']:.0f} | "
                         f"{r['steps_per_cpu_s']:.0f} | – |")
            continue
        lines.append(f"| {name} | {t['steps']:,} | {t['cpu_s']:.0f} ({t['eval_cpu_s']:.0f}) | {t['wall_s']:.0f} | "
                     f"{f(q['cpu_s'], '.2f')} | {f(q['wall_s'], '.2f')} | {r['steps_per_wall_s']:.0f} | "
                     f"{r['steps_per_cpu_s']:.0f} | {'yes' if t['paper'] else 'no'}, "
                     f"{t['score_random_success']:.0%} |")
    return lines


def run_study(a: StudyArgs) -> dict:
    """Run (or keep) every route of ``a``, one at a time; write and return ``study-s<seed>.json``."""
    a.check()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    say = (lambda s: None) if a.quiet else (lambda s: print(s, flush=True))
    uptime0 = os.getloadavg()
    results = {}
    for name in a.routes:
        ref = results.get(REFERENCE)
        limit = ref["target"]["cpu_s"] if a.stop_dominated and ref is not None and ref.get("target") else None
        results[name] = _run_route(ROUTES[name], a, say, cpu_limit=limit)
    rat = ratios(results)
    doc = {"env_id": ENV_ID, "args": asdict(a), "reference": REFERENCE if REFERENCE in results else None,
           "target": f"balanced_fraction >= {a.target} of {a.eval_episodes} random starts in the periodic "
                     f"evaluation, and the paper start balanced by that checkpoint",
           "load_avg_start": [round(x, 2) for x in uptime0], "load_avg_end": [round(x, 2) for x in os.getloadavg()],
           "routes": results, "ratios": rat}
    write_json_atomic(out / f"study-s{a.seed}.json", doc, indent=1)
    return doc


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m train.bench_offpolicy", description=__doc__.split("\n\n")[0])
    p.add_argument("--out", required=True, help="study folder (a run folder per route and seed, study-s<seed>.json)")
    p.add_argument("--routes", nargs="+", default=list(ROUTES), help=f"routes, in order (default all: {list(ROUTES)})")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--cap", type=int, default=60_000, help="env steps of each run (default 60000)")
    p.add_argument("--eval-freq", type=int, default=2_000, help="env steps between evaluations (default 2000)")
    p.add_argument("--eval-episodes", type=int, default=10, help="random starts per evaluation (default 10)")
    p.add_argument("--target", type=float, default=0.9, help="least balanced fraction of them (default 0.9)")
    p.add_argument("--to-cap", dest="stop_at_target", action="store_false",
                   help="train every route to the cap (default: stop a route once it meets the target)")
    p.add_argument("--to-the-end", dest="stop_dominated", action="store_false",
                   help="train a route on once its CPU s pass the reference's to the target (default: stop it)")
    p.add_argument("--quiet", action="store_true")
    ns = p.parse_args(argv)
    for key, value in CHILD_ENV.items():   # the study's own scoring of SBX checkpoints on one thread too
        os.environ.setdefault(key, value)
    a = StudyArgs(out=ns.out, routes=ns.routes, seed=ns.seed, cap=ns.cap, eval_freq=ns.eval_freq,
                  eval_episodes=ns.eval_episodes, target=ns.target, stop_at_target=ns.stop_at_target,
                  stop_dominated=ns.stop_dominated, quiet=ns.quiet)
    try:
        doc = run_study(a)
    except StudyError as e:
        raise SystemExit(f"python -m train.bench_offpolicy: {e}") from None
    print(f"\n{ENV_ID}, seed {a.seed}, cap {a.cap:,} env steps, evaluation every {a.eval_freq:,} steps "
          f"({a.eval_episodes} random starts); target: {doc['target']}; load average at start "
          f"{doc['load_avg_start']}, at end {doc['load_avg_end']}\n")
    print("\n".join(table(doc["routes"], doc["ratios"], a.cap)))
    print(f"\nwritten: {Path(a.out) / f'study-s{a.seed}.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
