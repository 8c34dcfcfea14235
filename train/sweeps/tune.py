"""Running a sweep on Ray Tune (+ Optuna): the trial (:func:`run_trial`), its search space, the sweep folder, Ray,
and :func:`run_sweep`."""
from __future__ import annotations

import json
import os
import socket
import sys
import time
from pathlib import Path
from typing import Any

from envs.files import atomic_write, write_json_atomic
from envs.progress import progress_bar

from ..run import TrainArgs, train
from .load import load_sweep, same_document
from .overrides import apply_overrides, env_kwargs_diff, hyperparams_diff, train_command, trial_overrides
from .spec import PROJECT_ROOT, Sweep, SweepArgs, SweepError, objective
from .tables import write_live_results, write_results

__all__ = ["n_trials", "trial_cpus", "objective", "run_trial", "trial_args", "param_space", "optuna_search", "check_ray_address", "prepare_folder", "init_ray", "run_sweep"]


def trial_args(config: dict, sweep: dict, seed: int, run_dir: Path) -> dict:
    """The keyword arguments of :class:`train.run.TrainArgs` of one seed of a trial (JSON-able, no callbacks)."""
    algo, env_id = config["algo"], config["env_id"]
    hp, env_kwargs = apply_overrides(algo, env_id, sweep["conf_file"], trial_overrides(config))
    hp_diff = hyperparams_diff(algo, env_id, sweep["conf_file"], hp)
    ekw_diff = env_kwargs_diff(algo, env_id, sweep["conf_file"], env_kwargs)
    er = bool(sweep.get("eval_randomize", False))
    return dict(algo=algo, env=env_id, seed=int(seed), timesteps=sweep["timesteps"], env_kwargs=ekw_diff,
                hyperparams=hp_diff, conf_file=sweep["conf_file"], out=str(run_dir), resume=False,
                eval_freq=sweep["eval_freq"], eval_episodes=sweep["eval_episodes"], save_freq=sweep["eval_freq"],
                threads=sweep["threads"], eval_randomize=er,
                command=train_command(algo, env_id, seed, sweep["timesteps"], sweep["conf_file"], hp_diff, ekw_diff,
                                      sweep["eval_freq"], sweep["eval_episodes"], run_dir, eval_randomize=er))


def _report(metrics: dict, run_dir: Path) -> None:
    """``tune.report`` with a small checkpoint naming the trial's folder and the step."""
    import tempfile
    from ray import tune
    with tempfile.TemporaryDirectory() as d:
        (Path(d) / "trial.json").write_text(json.dumps({"run_dir": str(run_dir), "timesteps": metrics["timesteps"]}))
        tune.report(metrics, checkpoint=tune.Checkpoint.from_directory(d))


def run_trial(config: dict, sweep: dict) -> None:
    """One Tune trial: :func:`train.run.train` in ``<out>/trials/<trial_id>``, reporting every evaluation;
    a trial over several tuning seeds (``config["seeds"]``) trains each in ``<trial>/seed-<s>`` and reports
    the mean over the seeds (:func:`train.sweeps.seeds.run_seeds`)."""
    from ray import tune
    trial_id = tune.get_context().get_trial_id()
    run_dir = Path(sweep["out"]) / "trials" / trial_id
    env_id = config["env_id"]
    if "seeds" in config:
        from .seeds import STATE_FILE, run_seeds, seed_dir
        seeds = [int(s) for s in config["seeds"]]
        run_seeds(env_id, {s: trial_args(config, sweep, s, seed_dir(run_dir, s)) for s in seeds},
                  sweep["timesteps"], run_dir / STATE_FILE, lambda m: _report(m, run_dir))
        return
    seed = int(config["seed"])
    ck = tune.get_checkpoint()
    resume = (run_dir / "config.yml").is_file()
    info_path = run_dir / "run.json"
    if resume and info_path.is_file():
        info = json.loads(info_path.read_text())
        if info.get("status") == "finished" and info.get("num_timesteps", 0) >= sweep["timesteps"]:
            # finished before the sweep was interrupted, its final report lost: report it, never retrain
            m = dict(info.get("last_eval") or {"timesteps": info["num_timesteps"]})
            metrics = {k: v for k, v in m.items() if isinstance(v, (int, float))}
            metrics["score"] = objective(env_id, m)
            tune.report(metrics)
            return
    if ck is not None and not resume:  # pragma: no cover - a checkpoint without its run folder
        raise RuntimeError(f"trial {trial_id}: Tune restored a checkpoint but {run_dir} holds no run")

    held = {}

    def report(m: dict, final: bool = False) -> None:
        if m["timesteps"] >= sweep["timesteps"] and not final:
            held["last"] = m  # reported once the run folder is complete (Tune stops a trial at max_t at once)
            return
        metrics = {k: v for k, v in m.items() if isinstance(v, (int, float))}
        metrics["score"] = objective(env_id, m)
        _report(metrics, run_dir)

    kw = dict(trial_args(config, sweep, seed, run_dir), resume=resume)
    res = train(TrainArgs(**kw, progress_bar=False, handle_signals=False, on_eval=report))
    last = held.get("last") or (res.info.get("last_eval") if res.last_eval is None else None)
    if res.status == "finished" and last is not None:  # the final evaluation, after model and run.json are saved
        report(last, final=True)


def param_space(sw: Sweep) -> tuple[dict, dict]:
    from ray import tune
    space: dict[str, Any] = {"__fixed__": dict(sw.fixed)}
    labels: dict[str, dict] = {}
    if sw.search:
        space.update(algo=sw.algos[0], env_id=sw.env_ids[0])
        if sw.multi_seed:
            space["seeds"] = list(sw.seeds)  # every trial trains on each (train.sweeps.seeds)
        else:
            space["seed"] = sw.seeds[0]
        for k, spec in sw.search.items():
            (dist, args), = spec.items()
            if dist == "choice":
                if isinstance(args, dict):
                    labels[k] = dict(args)
                    space[k] = tune.choice(list(args))
                else:
                    space[k] = tune.choice(list(args))
            elif dist == "uniform":
                space[k] = tune.uniform(float(args[0]), float(args[1]))
            elif dist == "loguniform":
                space[k] = tune.loguniform(float(args[0]), float(args[1]))
            elif dist == "quniform":
                space[k] = tune.quniform(float(args[0]), float(args[1]), float(args[2]))
            elif dist == "randint":
                space[k] = tune.randint(int(args[0]), int(args[1]) + 1)
    else:
        space.update(algo=tune.grid_search(sw.algos), env_id=tune.grid_search(sw.env_ids),
                     seed=tune.grid_search(sw.seeds))
        for k, vals in sw.grid.items():
            if all(v is None or isinstance(v, (str, int, float, bool)) for v in vals):
                space[k] = tune.grid_search(list(vals))
            else:  # lists / dicts as values: grid over labels
                labels[k] = {f"v{i}": v for i, v in enumerate(vals)}
                space[k] = tune.grid_search(list(labels[k]))
    space["__labels__"] = labels
    return space, labels


def optuna_search(sw: Sweep, prior=None):
    """Ray's ``OptunaSearch`` of a search: TPE seeded ``optuna_seed``; continuing a table (``prior``), told its
    ended trials' points and metrics first and seeded :func:`train.sweeps.prior.continued_seed`."""
    from ray.tune.search.optuna import OptunaSearch
    if prior is None:
        return OptunaSearch(seed=sw.optuna_seed)
    from .prior import continued_seed, searcher_points
    points, rewards = searcher_points(sw, prior.rows)
    seed = continued_seed(sw, len(prior.rows))
    if not points:
        return OptunaSearch(seed=seed)
    return OptunaSearch(seed=seed, points_to_evaluate=points, evaluated_rewards=rewards)


def _trial_dirname(trial) -> str:
    return f"trial_{trial.trial_id}"


def check_ray_address(address: str, timeout_s: float) -> None:
    """Refuse an unreachable Ray address within ``timeout_s`` (``auto`` / ``local`` are left to Ray)."""
    if address in ("auto", "local"):
        return
    hostport = address.split("://", 1)[-1].rstrip("/")
    host, _, port = hostport.rpartition(":")
    if not host or not port.isdigit():
        raise SweepError(f"--ray-address {address!r}: expected HOST:PORT, ray://HOST:PORT or auto")
    try:
        with socket.create_connection((host, int(port)), timeout=timeout_s):
            pass
    except OSError as e:
        raise SweepError(f"cannot reach Ray at {address} within {timeout_s:g} s ({e}); is the cluster up "
                         f"(docs/cluster.md)?") from None


def prepare_folder(sw: Sweep, out: Path, resume: bool, flag: str = "--resume", prior=None) -> None:
    """Check the sweep folder belongs to this sweep (sha256 of the sweep file), then record it.

    ``resume``: the folder must already hold this sweep's Tune state (``flag`` names the option in errors).
    A sweep file whose bytes changed since the folder was made but whose YAML document did not (an edited
    comment: the folder's copy ``sweep.yml`` and the file parse to the same document) is the same sweep: the folder
    takes the file's new sha256 and copy, the old sha256 kept in ``sweep.json``'s ``previous_sha256``, with a note.

    ``prior`` (a :class:`train.sweeps.prior.Prior`, ``--continue-from``): a new folder starts as the continuation of
    that table: its copy ``prior.csv`` (:data:`~train.sweeps.prior.PRIOR_FILE`) is written and ``sweep.json``
    records it (``continues``: the table, its sha256, the ended trials told, the unfinished ones drawn again).
    """
    meta_path = out / "sweep.json"
    state = out / "tune"
    if meta_path.is_file():
        meta = json.loads(meta_path.read_text())
        if meta.get("sha256") != sw.sha256 and same_document(out / "sweep.yml", sw.path):
            print(f"note: {sw.path.name} changed since {out} was made (sha256 {str(meta.get('sha256'))[:12]}... -> "
                  f"{sw.sha256[:12]}...) but its YAML document did not (comments only): the same sweep", flush=True)
            meta = dict(meta, sha256=sw.sha256,
                        previous_sha256=list(meta.get("previous_sha256", [])) + [meta.get("sha256")])
            atomic_write(out / "sweep.yml", sw.path.read_bytes())
            write_json_atomic(meta_path, meta, indent=1)
        if meta.get("sha256") != sw.sha256:
            raise SweepError(f"{out} belongs to another sweep (its sweep file {meta.get('sweep_file')} has sha256 "
                             f"{str(meta.get('sha256'))[:12]}..., {sw.path.name} has {sw.sha256[:12]}...): "
                             f"choose another --out")
        if not resume and state.is_dir():
            raise SweepError(f"{out} already holds this sweep: pass --resume to continue it")
        if prior is not None:
            raise SweepError(f"--continue-from: {out} already holds a sweep; continue it with --resume, or choose a "
                             f"new --out")
    elif out.exists() and any(out.iterdir()):
        raise SweepError(f"{out} exists and is not a sweep folder (no sweep.json): choose another --out")
    elif resume:
        raise SweepError(f"{flag}: {out} holds no sweep")
    if resume and not state.is_dir():
        raise SweepError(f"{flag}: {out} has no Tune state ({state}); nothing to read")
    out.mkdir(parents=True, exist_ok=True)
    if not meta_path.is_file():
        meta = {"sha256": sw.sha256, "sweep_file": str(sw.path), "name": sw.name, "kind": sw.kind,
                "metric": sw.metric, "mode": sw.mode,
                "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
        if prior is not None:
            from .prior import PRIOR_FILE
            atomic_write(out / PRIOR_FILE, prior.source.read_bytes())
            meta["continues"] = {"table": str(prior.source), "csv_sha256": prior.csv_sha256,
                                 "ended_trials": [r["trial_id"] for r in prior.rows], "redrawn": prior.dropped}
        atomic_write(out / "sweep.yml", sw.path.read_bytes())
        write_json_atomic(meta_path, meta, indent=1)   # last: a folder with sweep.json is complete


def init_ray(address: str | None, num_cpus: int | None, timeout_s: float, threads: int):
    """``ray.init`` as ``ray.init(address=...)`` would: ``--ray-address``, else ``RAY_ADDRESS``, else a local Ray."""
    import ray
    address = address or os.environ.get("RAY_ADDRESS") or None
    if address:
        check_ray_address(address, timeout_s)
    env_vars = {"PYTHONPATH": os.pathsep.join([str(PROJECT_ROOT)] + [p for p in os.environ.get(
        "PYTHONPATH", "").split(os.pathsep) if p]), "OMP_NUM_THREADS": str(threads), "MKL_NUM_THREADS": str(threads),
        "RAY_CHDIR_TO_TRIAL_DIR": "0"}
    if ray.is_initialized():
        return False
    kw: dict[str, Any] = {"runtime_env": {"env_vars": env_vars}, "include_dashboard": False,
                          "logging_level": "WARNING", "log_to_driver": True}
    if address:
        try:
            ray.init(address=address, **kw)
        except (ConnectionError, RuntimeError, ValueError) as e:
            raise SweepError(f"cannot connect to Ray at {address}: {e} (docs/cluster.md)") from None
    else:
        ray.init(address="local", num_cpus=num_cpus, **kw)  # a new local Ray, never another user's cluster
    return True


def trial_cpus(sw: Sweep) -> int:
    """The CPUs a trial requests: ``threads``, times the tuning seeds of a multi-seed search (trained at once)."""
    return sw.threads * (len(sw.seeds) if sw.multi_seed else 1)


def n_trials(sw: Sweep, n_prior: int = 0) -> int:
    """How many trials the sweep runs: ``num_samples`` draws of a search (less the ``n_prior`` ended trials of the
    table it continues), or that many of every grid point."""
    if sw.search:
        return int(sw.num_samples) - int(n_prior)
    n = len(sw.algos) * len(sw.env_ids) * len(sw.seeds)
    for vals in sw.grid.values():
        n *= len(vals)
    return int(sw.num_samples) * n


def _trial_callback(sw: Sweep, out: Path, total: int, quiet: bool):
    """A Ray Tune callback: a bar of trials done / total with the time left (:func:`envs.progress.progress_bar`),
    and the sweep's tables rewritten each time a trial ends (:func:`train.sweeps.tables.write_live_results`)."""
    from ray.tune import Callback

    class TrialCallback(Callback):
        def __init__(self):
            self.bar = progress_bar(total, "sweep", unit="trial", quiet=quiet, smoothing=0.0)

        def _ended(self, trials, trial, error: bool) -> None:
            self.bar.update()
            try:
                write_live_results(sw, out, trials, ended=trial, error=error)
            except (OSError, ValueError, KeyError) as e:  # the sweep goes on; the final tables are written at its end
                print(f"warning: the tables of {out} were not rewritten after trial {trial.trial_id}: {e}",
                      file=sys.stderr, flush=True)

        def on_trial_complete(self, iteration, trials, trial, **info):
            self._ended(trials, trial, error=False)

        def on_trial_error(self, iteration, trials, trial, **info):
            self._ended(trials, trial, error=True)

        def on_experiment_end(self, trials, **info):
            self.bar.close()
    return TrialCallback()


def run_sweep(args: SweepArgs) -> tuple[Path, list[dict]]:
    """Validate, run (or resume) the sweep, write the results; returns the sweep folder and the table's rows."""
    sw = load_sweep(args.sweep_file)
    out = Path(args.out) if args.out else Path("runs") / "sweeps" / sw.name
    out = out.resolve()
    address = args.ray_address or os.environ.get("RAY_ADDRESS") or None
    if address:
        check_ray_address(address, args.ray_timeout_s)  # before anything is written
    cpus = trial_cpus(sw)
    if not address and args.num_cpus is not None and args.num_cpus < cpus:
        raise SweepError(f"--num-cpus {args.num_cpus}: a trial of {sw.name} needs {cpus} CPUs (threads {sw.threads} "
                         f"× {len(sw.seeds)} tuning seeds trained side by side)")
    prior = None
    if args.continue_from and (args.resume or args.report):
        raise SweepError("--continue-from starts a new sweep folder; --resume and --report read the folder's own "
                         "copy of the table")
    if args.continue_from:
        from .prior import load_prior
        prior = load_prior(sw, args.continue_from)
    prepare_folder(sw, out, args.resume or args.report, "--report" if args.report else "--resume", prior=prior)
    os.environ.setdefault("RAY_CHDIR_TO_TRIAL_DIR", "0")
    started = init_ray(args.ray_address, args.num_cpus, args.ray_timeout_s, sw.threads)
    import ray
    from ray import tune
    try:
        sweep_ctx = {"out": str(out), "conf_file": sw.conf_file, "timesteps": sw.timesteps,
                     "eval_freq": sw.eval_freq, "eval_episodes": sw.eval_episodes, "threads": sw.threads,
                     "eval_randomize": sw.eval_randomize}
        have = ray.cluster_resources().get("CPU", 0)
        if have < cpus:
            raise SweepError(f"Ray has {have:g} CPUs; a trial of {sw.name} needs {cpus} (threads {sw.threads} × "
                             f"{len(sw.seeds) if sw.multi_seed else 1} seed(s) trained side by side)")
        trainable = tune.with_resources(tune.with_parameters(run_trial, sweep=sweep_ctx), {"cpu": cpus})
        state = out / "tune"
        if args.resume or args.report:
            tuner = tune.Tuner.restore(str(state), trainable=trainable, resume_unfinished=True,
                                       resume_errored=True)
            if args.resume and sw.scheduler["type"] == "asha":   # Tune rebuilt it with empty rungs
                from .prior import resume_asha
                print(f"resumed: ASHA's rungs hold the {resume_asha(tuner, sw, out)} values the trials reported "
                      "before (train.sweeps.prior.resume_asha)", flush=True)
        else:
            space, _ = param_space(sw)
            scheduler = None
            if sw.scheduler["type"] == "asha":
                from ray.tune.schedulers import ASHAScheduler
                scheduler = ASHAScheduler(time_attr="timesteps", max_t=sw.timesteps,
                                          grace_period=sw.scheduler["grace_period"],
                                          reduction_factor=sw.scheduler["reduction_factor"])
                if prior is not None:
                    from .prior import preload_asha
                    preload_asha(scheduler, sw, prior.rows)
            n_prior = len(prior.rows) if prior is not None else 0
            if sw.search:
                from ray.tune.search import ConcurrencyLimiter
                search_alg = ConcurrencyLimiter(optuna_search(sw, prior), max_concurrent=sw.max_concurrent)
                tune_cfg = tune.TuneConfig(metric=sw.metric, mode=sw.mode, search_alg=search_alg,
                                           scheduler=scheduler, num_samples=n_trials(sw, n_prior),
                                           trial_dirname_creator=_trial_dirname)
            else:
                tune_cfg = tune.TuneConfig(metric=sw.metric, mode=sw.mode, scheduler=scheduler,
                                           num_samples=sw.num_samples, max_concurrent_trials=sw.max_concurrent,
                                           trial_dirname_creator=_trial_dirname)
            bar = _trial_callback(sw, out, n_trials(sw, n_prior), args.quiet)
            run_cfg = tune.RunConfig(name="tune", storage_path=str(out), verbose=1 if bar.bar.disable else 0,
                                     callbacks=[bar],
                                     checkpoint_config=tune.CheckpointConfig(num_to_keep=1),
                                     failure_config=tune.FailureConfig(max_failures=0))
            tuner = tune.Tuner(trainable, param_space=space, tune_config=tune_cfg, run_config=run_cfg)
        grid = tuner.get_results() if args.report else tuner.fit()
        rows = write_results(sw, out, grid)
    finally:
        if started:
            ray.shutdown()
    done = sum(r["status"] == "finished" for r in rows)
    print(f"sweep {sw.name}: {done}/{len(rows)} trials finished; results in {out / 'results.md'}", flush=True)
    if any(r["status"] == "unfinished" for r in rows):
        print(f"unfinished trials: continue with python -m train.sweep {args.sweep_file} --out {out} --resume",
              flush=True)
    return out, rows
