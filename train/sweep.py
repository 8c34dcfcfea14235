"""Hyperparameter sweeps on Ray Tune (+ Optuna): ``python -m train.sweep SWEEP.yml``.

Usage::

    python -m train.sweep SWEEP.yml [--out DIR] [--resume] [--ray-address ADDR] [--num-cpus N]

A sweep file (format: docs/sweeps.md, :data:`SWEEP_KEYS`) names the algorithm(s),
env id(s), seeds and timesteps, and either a ``grid`` of overrides or an Optuna
``search`` space (Ray Tune's ``OptunaSearch``, an ASHA pruning scheduler on the
periodic evaluation, ``num_samples`` trials, ``max_concurrent`` at once).
Overrides reach hyperparameters (``learning_rate``), ``policy_kwargs.<key>``,
``env_kwargs.<key>`` (``control_hz`` ...) and ``env_wrapper.<Wrapper>.<key>``
(reward shaping terms of :mod:`agents.wrappers`).

Each trial runs exactly :func:`train.run.train` in its own run folder
``DIR/trials/<trial_id>`` (absolute paths), reports every periodic seeded
evaluation (pendulum: balanced fraction and RMS θ1 − 90°; arm: RMS error) to
Tune with ``ray.tune.report`` plus a checkpoint naming its run folder, and
resumes from it (``ray.tune.get_checkpoint``) when Tune restarts it.  An
interrupted sweep continues with ``--resume`` (``Tuner.restore``): finished
trials are not retrained.  Results: ``DIR/results.csv``, ``DIR/results.md`` (one
row per trial: parameters, metric, steps, wall time), ``DIR/best.yml`` (the best
configuration in agents/hyperparams' conventions); ``python -m train.export
--sweep DIR --trial ID`` turns a trial into an agent.

Seeds: a trial's training envs are seeded ``16·seed + i`` and its periodic
evaluation ``500000 + seed`` (:mod:`train.run`), apart from eval/seeds.json
(1000-1099) and agents.score (900000-900019); :func:`train.run.check_seed` refuses overlaps.
"""
from __future__ import annotations

import argparse
import csv
import hashlib
import itertools
import json
import math
import os
import socket
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from . import config as cfgmod
from .run import TRAIN_SEED_STRIDE, TrainArgs, TrainError, check_seed, train

__all__ = ["SweepError", "SweepArgs", "Sweep", "load_sweep", "apply_overrides", "run_sweep", "main",
           "SWEEP_KEYS", "DISTRIBUTIONS", "PROJECT_ROOT"]

PROJECT_ROOT = Path(__file__).resolve().parent.parent
PEN, ARM = "DoublePendulumBalance-v0", "TwoLinkArmTracking-v0"

#: every key a sweep file may hold, with its meaning (docs/sweeps.md repeats this)
SWEEP_KEYS = {
    "name": "sweep name (default: the file's stem)",
    "algo": "ppo | sac | td3 | tqc | crossq, or a list (grid sweeps)",
    "env_id": "env id, or a list (grid sweeps)",
    "seeds": "training seeds (list; a search sweep takes one)",
    "timesteps": "env steps per trial",
    "conf_file": "base hyperparameter yml (default agents/hyperparams/<algo>.yml)",
    "fixed": "overrides applied to every trial (same keys as grid/search)",
    "grid": "{override: [values]}: every combination is a trial",
    "search": "{override: {distribution: args}}: an Optuna search space",
    "num_samples": "search: number of trials; grid: repeats of the grid (default 1)",
    "max_concurrent": "trials running at once (default 2)",
    "metric": "reported metric to optimize (default score)",
    "mode": "max | min (default max)",
    "scheduler": "{type: asha | none, grace_period, reduction_factor}",
    "optuna_seed": "seed of Optuna's TPE sampler (default 0)",
    "eval_freq": "env steps between periodic evaluations (default timesteps/10)",
    "eval_episodes": "episodes per evaluation (default 5)",
    "threads": "torch threads per trial, also its CPU request (default 1)",
}
#: Optuna-samplable distributions of a ``search`` entry
DISTRIBUTIONS = {
    "uniform": "[low, high]", "loguniform": "[low, high], low > 0", "quniform": "[low, high, q]",
    "randint": "[low, high] (high inclusive)", "choice": "[values] of str/int/float/bool/null, or {label: value}",
}
SCHEDULER_KEYS = ("type", "grace_period", "reduction_factor")
REPORTED = ("score", "mean_reward", "balanced_fraction", "rms_theta1_deg", "rms_deg", "timesteps")


class SweepError(ValueError):
    """A sweep that cannot start (bad file, unreachable Ray, a folder of another sweep); nothing was written."""


@dataclass
class SweepArgs:
    """Arguments of ``python -m train.sweep``."""

    sweep_file: str
    out: str | None = None
    resume: bool = False
    ray_address: str | None = None
    num_cpus: int | None = None
    ray_timeout_s: float = 5.0
    report: bool = False       # rewrite the result tables from the saved state, train nothing


@dataclass
class Sweep:
    """A validated sweep file."""

    path: Path
    sha256: str
    name: str
    algos: list[str]
    env_ids: list[str]
    seeds: list[int]
    timesteps: int
    conf_file: str | None
    fixed: dict
    grid: dict
    search: dict
    num_samples: int
    max_concurrent: int
    metric: str
    mode: str
    scheduler: dict
    optuna_seed: int
    eval_freq: int
    eval_episodes: int
    threads: int
    raw: dict = field(default_factory=dict)

    @property
    def kind(self) -> str:
        return "search" if self.search else "grid"


# --------------------------------------------------------------------------------------------- overrides
class _Sym:
    """A name inside a policy_kwargs string (``nn.Tanh``) kept as text."""

    def __init__(self, text: str):
        self.text = text

    def __repr__(self) -> str:
        return self.text


class _NN:
    def __getattr__(self, k: str) -> _Sym:
        if k.startswith("_"):
            raise AttributeError(k)
        return _Sym(f"nn.{k}")


ACTIVATIONS = {"tanh": "nn.Tanh", "relu": "nn.ReLU", "elu": "nn.ELU", "leaky_relu": "nn.LeakyReLU"}


def _policy_kwargs_dict(text: str | dict | None) -> dict:
    """A zoo policy_kwargs string -> dict with nn.<X> kept as symbols (validated like train.config does)."""
    if text is None:
        return {}
    if isinstance(text, dict):
        return dict(text)
    import ast
    cfgmod._eval_policy_kwargs(text)  # the same safety check as training
    tree = ast.parse(text, mode="eval")
    return eval(compile(tree, "<policy_kwargs>", "eval"), {"__builtins__": {}, "dict": dict, "nn": _NN()})


def _policy_kwargs_str(d: dict) -> str:
    def fmt(v):
        if isinstance(v, str) and v in ACTIVATIONS:
            return ACTIVATIONS[v]
        return repr(v)
    return "dict(" + ", ".join(f"{k}={fmt(v)}" for k, v in d.items()) + ")"


def _short(name: str) -> str:
    return name.rsplit(".", 1)[-1]


def apply_overrides(algo: str, env_id: str, conf_file: str | None, overrides: dict) -> tuple[dict, dict]:
    """(hyperparams, env_kwargs) of the base yml with a trial's overrides applied.

    Keys: ``env_kwargs.<k>``; ``policy_kwargs.<k>`` (merged into the zoo string;
    ``activation_fn`` takes tanh | relu | elu | leaky_relu); ``env_wrapper.<Wrapper>.<k>``
    (the wrapper of that class name in the yml's env_wrapper list; appended if absent);
    anything else is a hyperparameter of the algorithm or a zoo key.

    Raises
    ------
    SweepError : an unknown hyperparameter or wrapper (the valid ones listed).
    """
    from agents.wrappers import WRAPPERS
    try:
        hp, env_kwargs = cfgmod.load_hyperparams(algo, env_id, conf_file)
    except (ValueError, FileNotFoundError) as e:
        raise SweepError(str(e)) from None
    valid_hp = _valid_hyperparams(algo)
    pk = None
    spec = None
    for key, value in overrides.items():
        parts = key.split(".")
        if parts[0] == "env_kwargs" and len(parts) == 2:
            env_kwargs[parts[1]] = value
        elif parts[0] == "policy_kwargs" and len(parts) == 2:
            valid_pk = _valid_policy_kwargs(algo, hp.get("policy", "MlpPolicy"))
            if parts[1] not in valid_pk:
                raise SweepError(f"override {key!r}: {parts[1]!r} is not a keyword of {algo}'s policy; valid: "
                                 f"{sorted(valid_pk)}")
            pk = _policy_kwargs_dict(hp.get("policy_kwargs")) if pk is None else pk
            pk[parts[1]] = value
        elif parts[0] == "env_wrapper" and len(parts) == 3:
            from agents.wrappers import normalize_spec
            spec = normalize_spec(hp.get("env_wrapper")) if spec is None else spec
            full = [n for n in WRAPPERS if _short(n) == parts[1] or n == parts[1]]
            if not full:
                raise SweepError(f"override {key!r}: unknown wrapper {parts[1]!r}; valid: "
                                 f"{sorted(_short(n) for n in WRAPPERS)}")
            for name, kw in spec:
                if name == full[0]:
                    kw[parts[2]] = value
                    break
            else:
                spec.append((full[0], {parts[2]: value}))
        elif len(parts) == 1 and key in valid_hp:
            hp[key] = value
        else:
            raise SweepError(f"override {key!r} is not a hyperparameter of {algo} nor env_kwargs.<k>, "
                             f"policy_kwargs.<k>, env_wrapper.<Wrapper>.<k>; hyperparameters: {sorted(valid_hp)}")
    if pk is not None:
        hp["policy_kwargs"] = _policy_kwargs_str(pk)
    if spec is not None:
        hp["env_wrapper"] = [{n: kw} if kw else n for n, kw in spec]
    return hp, env_kwargs


def _valid_policy_kwargs(algo: str, policy: str) -> set[str]:
    import inspect
    from agents.algos import algo_class
    cls = algo_class(algo).policy_aliases.get(policy)
    if cls is None:
        raise SweepError(f"{algo}: unknown policy {policy!r}")
    return set(inspect.signature(cls.__init__).parameters) - {"self", "observation_space", "action_space",
                                                               "lr_schedule"}


def _valid_hyperparams(algo: str) -> set[str]:
    import inspect
    from agents.algos import algo_class
    params = set(inspect.signature(algo_class(algo).__init__).parameters)
    params -= {"self", "env", "policy", "seed", "device", "verbose", "tensorboard_log", "_init_setup_model"}
    return params | set(cfgmod.ZOO_KEYS) - {"n_timesteps"}


# ------------------------------------------------------------------------------------------------ loading
def _as_list(v, what: str, typ) -> list:
    items = v if isinstance(v, list) else [v]
    if not items or not all(isinstance(x, typ) and not isinstance(x, bool) for x in items):
        raise SweepError(f"{what}: expected {typ.__name__} or a non-empty list of them, got {v!r}")
    return items


def _check_distribution(key: str, spec) -> None:
    if not isinstance(spec, dict) or len(spec) != 1:
        raise SweepError(f"search.{key}: expected one {{distribution: args}} of {sorted(DISTRIBUTIONS)}, got {spec!r}")
    (dist, args), = spec.items()
    if dist not in DISTRIBUTIONS:
        raise SweepError(f"search.{key}: unknown distribution {dist!r}; Optuna samples: "
                         + ", ".join(f"{k} {v}" for k, v in DISTRIBUTIONS.items()))
    if dist == "choice":
        if isinstance(args, dict):
            if not args or not all(isinstance(k, str) for k in args):
                raise SweepError(f"search.{key}: choice mapping needs string labels, got {args!r}")
        elif not isinstance(args, list) or not args or not all(
                x is None or isinstance(x, (str, int, float, bool)) for x in args):
            raise SweepError(f"search.{key}: Optuna's categorical choices must be str/int/float/bool/null; "
                             f"for lists or dicts use a {{label: value}} mapping, got {args!r}")
        return
    n = 3 if dist == "quniform" else 2
    if not (isinstance(args, list) and len(args) == n and all(
            isinstance(x, (int, float)) and not isinstance(x, bool) for x in args)):
        raise SweepError(f"search.{key}: {dist} takes {DISTRIBUTIONS[dist]}, got {args!r}")
    lo, hi = args[0], args[1]
    if not lo < hi:
        raise SweepError(f"search.{key}: {dist} needs low < high, got {args!r}")
    if dist == "loguniform" and lo <= 0:
        raise SweepError(f"search.{key}: loguniform needs low > 0, got {args!r}")
    if dist == "randint" and not (float(lo).is_integer() and float(hi).is_integer()):
        raise SweepError(f"search.{key}: randint needs integer bounds, got {args!r}")
    if dist == "quniform" and not args[2] > 0:
        raise SweepError(f"search.{key}: quniform needs q > 0, got {args!r}")


def _first_value(spec: dict):
    """A representative value of a distribution (for validating a trial config before Ray starts)."""
    (dist, args), = spec.items()
    if dist == "choice":
        return list(args.values())[0] if isinstance(args, dict) else args[0]
    if dist == "randint":
        return int(args[0])
    return float(args[0])


def _choice_values(spec: dict) -> list:
    (dist, args), = spec.items()
    return list(args.values()) if isinstance(args, dict) else list(args)


def load_sweep(path: str | Path, validate_trials: bool = True) -> Sweep:
    """Read and validate a sweep file; raises :class:`SweepError` naming the problem.

    Checks the keys (unknown ones listed against :data:`SWEEP_KEYS`), the search space
    (Optuna-samplable, :data:`DISTRIBUTIONS`), every override key, the seeds, and
    (``validate_trials``) builds the configuration of representative trials with
    :func:`train.run.make_config` (env kwargs, hyperparameters) without writing anything.
    """
    path = Path(path)
    if not path.is_file():
        raise SweepError(f"sweep file {path} not found")
    data = path.read_bytes()
    try:
        raw = yaml.safe_load(data) or {}
    except yaml.YAMLError as e:
        raise SweepError(f"{path}: not valid YAML: {e}") from None
    if not isinstance(raw, dict):
        raise SweepError(f"{path}: expected a mapping of {sorted(SWEEP_KEYS)}")
    unknown = sorted(set(raw) - set(SWEEP_KEYS))
    if unknown:
        raise SweepError(f"{path}: unknown key(s) {unknown}; valid keys: {sorted(SWEEP_KEYS)}")
    for req in ("algo", "env_id", "seeds", "timesteps"):
        if req not in raw:
            raise SweepError(f"{path}: missing key {req!r} ({SWEEP_KEYS[req]})")
    algos = _as_list(raw["algo"], "algo", str)
    for a in algos:
        if a not in cfgmod.ALGOS:
            raise SweepError(f"{path}: unknown algo {a!r}; valid: {list(cfgmod.ALGOS)}")
    env_ids = _as_list(raw["env_id"], "env_id", str)
    seeds = _as_list(raw["seeds"], "seeds", int)
    timesteps = raw["timesteps"]
    if isinstance(timesteps, str):
        try:
            timesteps = float(timesteps)
        except ValueError:
            raise SweepError(f"{path}: timesteps must be a number, got {timesteps!r}") from None
    if not isinstance(timesteps, (int, float)) or isinstance(timesteps, bool) or timesteps < 1:
        raise SweepError(f"{path}: timesteps must be a positive number, got {raw['timesteps']!r}")
    timesteps = int(timesteps)
    grid, search = raw.get("grid") or {}, raw.get("search") or {}
    fixed = raw.get("fixed") or {}
    for k, v in (("grid", grid), ("search", search), ("fixed", fixed)):
        if not isinstance(v, dict):
            raise SweepError(f"{path}: {k} must be a mapping of override: ..., got {v!r}")
    if grid and search:
        raise SweepError(f"{path}: give either grid or search, not both")
    for k, v in grid.items():
        if not isinstance(v, list) or not v:
            raise SweepError(f"{path}: grid.{k} must be a non-empty list of values, got {v!r}")
    for k, v in search.items():
        try:
            _check_distribution(k, v)
        except SweepError as e:
            raise SweepError(f"{path}: {e}") from None
    if search and (len(algos) > 1 or len(env_ids) > 1 or len(seeds) > 1):
        raise SweepError(f"{path}: a search sweep takes one algo, one env_id and one seed (one Optuna study); "
                         f"use one file per task, or a grid")
    num_samples = raw.get("num_samples", 1)
    max_concurrent = raw.get("max_concurrent", 2)
    threads = raw.get("threads", 1)
    for k, v in (("num_samples", num_samples), ("max_concurrent", max_concurrent), ("threads", threads)):
        if not isinstance(v, int) or isinstance(v, bool) or v < 1:
            raise SweepError(f"{path}: {k} must be a positive integer, got {v!r}")
    mode = raw.get("mode", "max")
    if mode not in ("max", "min"):
        raise SweepError(f"{path}: mode must be max or min, got {mode!r}")
    metric = raw.get("metric", "score")
    if metric not in REPORTED:
        raise SweepError(f"{path}: metric {metric!r} is not reported; reported: {list(REPORTED)}")
    sched = raw.get("scheduler") or {"type": "none"}
    if not isinstance(sched, dict) or set(sched) - set(SCHEDULER_KEYS) or sched.get("type", "asha") not in (
            "asha", "none"):
        raise SweepError(f"{path}: scheduler must be {{type: asha | none, grace_period, reduction_factor}}, "
                         f"got {sched!r}")
    sched = {"type": sched.get("type", "asha"), "grace_period": int(sched.get("grace_period", timesteps // 4)),
             "reduction_factor": int(sched.get("reduction_factor", 3))}
    if sched["type"] == "asha" and not (1 <= sched["grace_period"] <= timesteps and sched["reduction_factor"] >= 2):
        raise SweepError(f"{path}: scheduler needs 1 <= grace_period <= timesteps and reduction_factor >= 2")
    eval_freq = int(raw.get("eval_freq", max(timesteps // 10, 1)))
    eval_episodes = int(raw.get("eval_episodes", 5))
    if eval_freq < 1 or eval_episodes < 1:
        raise SweepError(f"{path}: eval_freq and eval_episodes must be >= 1")
    for s in seeds:
        try:
            check_seed(s, TRAIN_SEED_STRIDE)  # the widest vector env a trial may use
        except TrainError as e:
            raise SweepError(f"{path}: {e}") from None
    conf_file = raw.get("conf_file")
    if conf_file is not None:  # relative to the current folder, else to the project root; absolute for the workers
        c = Path(conf_file)
        c = c if c.is_absolute() else (Path.cwd() / c if (Path.cwd() / c).is_file() else PROJECT_ROOT / c)
        if not c.is_file():
            raise SweepError(f"{path}: conf_file {conf_file} not found")
        conf_file = str(c.resolve())
    sw = Sweep(path=path.resolve(), sha256=hashlib.sha256(data).hexdigest(), name=str(raw.get("name", path.stem)),
               algos=algos, env_ids=env_ids, seeds=seeds, timesteps=timesteps, conf_file=conf_file,
               fixed=dict(fixed), grid=dict(grid), search=dict(search), num_samples=num_samples,
               max_concurrent=max_concurrent, metric=metric, mode=mode, scheduler=sched,
               optuna_seed=int(raw.get("optuna_seed", 0)), eval_freq=eval_freq, eval_episodes=eval_episodes,
               threads=threads, raw=raw)
    for algo, env_id in itertools.product(sw.algos, sw.env_ids):
        for k, vals in _all_values(sw).items():  # every override key and value, without building envs
            for v in vals:
                try:
                    apply_overrides(algo, env_id, sw.conf_file, {k: v})
                except (SweepError, ValueError) as e:
                    raise SweepError(f"{path}: {e}") from None
    if validate_trials:
        for overrides, algo, env_id, seed in _representative_trials(sw):
            try:
                hp, env_kwargs = apply_overrides(algo, env_id, sw.conf_file, overrides)
                from .run import make_config
                import tempfile
                with tempfile.TemporaryDirectory() as d:
                    make_config(TrainArgs(algo=algo, env=env_id, seed=seed, timesteps=sw.timesteps,
                                          hyperparams=_hp_diff(algo, env_id, sw.conf_file, hp),
                                          env_kwargs=env_kwargs, conf_file=sw.conf_file, out=str(Path(d) / "r")))
            except (SweepError, TrainError) as e:
                raise SweepError(f"{path}: trial {overrides} of {algo} on {env_id}: {e}") from None
    return sw


def _representative_trials(sw: Sweep):
    """Two trial configurations per task (every override at its first / its last value or bound):
    each is built with make_config (envs included) before Ray starts."""
    base = dict(sw.fixed)
    if sw.grid:
        ends = [{k: v[0] for k, v in sw.grid.items()}, {k: v[-1] for k, v in sw.grid.items()}]
    elif sw.search:
        last = {}
        for k, v in sw.search.items():
            (dist, args), = v.items()
            last[k] = _choice_values(v)[-1] if dist == "choice" else (int(args[1]) if dist == "randint"
                                                                         else float(args[1]))
        ends = [{k: _first_value(v) for k, v in sw.search.items()}, last]
    else:
        ends = [{}]
    return [({**base, **e}, algo, env_id, seed)
            for algo, env_id, seed in itertools.product(sw.algos, sw.env_ids, sw.seeds[:1]) for e in ends]


def _all_values(sw: Sweep) -> dict:
    """{override: [every value a trial can get]} (bounds for continuous distributions)."""
    out = {k: [v] for k, v in sw.fixed.items()}
    for k, vals in sw.grid.items():
        out[k] = list(vals)
    for k, v in sw.search.items():
        (dist, args), = v.items()
        out[k] = _choice_values(v) if dist == "choice" else [args[0], args[1]]
    return out


def _hp_diff(algo, env_id, conf_file, hp: dict) -> dict:
    """The hyperparameters of ``hp`` that differ from the base yml's (the trial's --hyperparams)."""
    base, _ = cfgmod.load_hyperparams(algo, env_id, conf_file)
    return {k: v for k, v in hp.items() if base.get(k, object()) != v}


def _ekw_diff(algo, env_id, conf_file, env_kwargs: dict) -> dict:
    _, base = cfgmod.load_hyperparams(algo, env_id, conf_file)
    return {k: v for k, v in env_kwargs.items() if base.get(k, object()) != v}


def _cli_value(v) -> str:
    if isinstance(v, str):
        text = yaml.safe_dump(v, default_style="'", width=10 ** 9).strip()
    else:
        text = yaml.safe_dump(v, default_flow_style=True, width=10 ** 9).strip()
    return text[:-4].strip() if text.endswith("\n...") else text


def train_command(algo, env_id, seed, timesteps, conf_file, hp_diff, ekw_diff, eval_freq, eval_episodes,
                  out) -> str:
    """The ``python -m train`` command that reproduces a trial (same seed, overrides and schedule)."""
    import shlex
    parts = ["python", "-m", "train", "--algo", algo, "--env", env_id, "--seed", str(seed), "--timesteps",
             str(timesteps), "--eval-freq", str(eval_freq), "--eval-episodes", str(eval_episodes),
             "--save-freq", str(eval_freq), "--no-progress-bar", "--out", str(out)]
    if conf_file:
        parts += ["--conf-file", str(conf_file)]
    if hp_diff:
        parts += ["--hyperparams"] + [f"{k}:{_cli_value(v)}" for k, v in hp_diff.items()]
    if ekw_diff:
        parts += ["--env-kwargs"] + [f"{k}:{_cli_value(v)}" for k, v in ekw_diff.items()]
    return " ".join(shlex.quote(p) for p in parts)


# ------------------------------------------------------------------------------------------------- trials
def objective(env_id: str, m: dict) -> float:
    """The default ``score`` (higher is better): pendulum ``balanced_fraction − rms_theta1_deg / 100``
    (balanced first, then lower RMS); arm ``−rms_deg``."""
    if env_id == PEN and "balanced_fraction" in m:
        return float(m["balanced_fraction"] - m["rms_theta1_deg"] / 100.0)
    if env_id == ARM and "rms_deg" in m:
        return float(-m["rms_deg"])
    return float(m.get("mean_reward", -math.inf))


def trial_overrides(config: dict) -> dict:
    """A Tune trial config -> its overrides (choice labels mapped to their values)."""
    labels = config.get("__labels__", {})
    out = dict(config.get("__fixed__", {}))
    for k, v in config.items():
        if k.startswith("__") or k in ("algo", "env_id", "seed"):
            continue
        out[k] = labels[k][v] if k in labels else v
    return out


def run_trial(config: dict, sweep: dict) -> None:
    """One Tune trial: :func:`train.run.train` in ``<out>/trials/<trial_id>``, reporting every evaluation."""
    import tempfile
    from ray import tune
    trial_id = tune.get_context().get_trial_id()
    run_dir = Path(sweep["out"]) / "trials" / trial_id
    algo, env_id, seed = config["algo"], config["env_id"], int(config["seed"])
    overrides = trial_overrides(config)
    hp, env_kwargs = apply_overrides(algo, env_id, sweep["conf_file"], overrides)
    hp_diff = _hp_diff(algo, env_id, sweep["conf_file"], hp)
    ekw_diff = _ekw_diff(algo, env_id, sweep["conf_file"], env_kwargs)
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
        with tempfile.TemporaryDirectory() as d:
            (Path(d) / "trial.json").write_text(json.dumps({"run_dir": str(run_dir), "timesteps": m["timesteps"]}))
            tune.report(metrics, checkpoint=tune.Checkpoint.from_directory(d))

    args = TrainArgs(algo=algo, env=env_id, seed=seed, timesteps=sweep["timesteps"], env_kwargs=ekw_diff,
                     hyperparams=hp_diff, conf_file=sweep["conf_file"], out=str(run_dir), resume=resume,
                     eval_freq=sweep["eval_freq"], eval_episodes=sweep["eval_episodes"],
                     save_freq=sweep["eval_freq"], progress_bar=False, threads=sweep["threads"],
                     command=train_command(algo, env_id, seed, sweep["timesteps"], sweep["conf_file"], hp_diff,
                                           ekw_diff, sweep["eval_freq"], sweep["eval_episodes"], run_dir),
                     handle_signals=False, on_eval=report)
    res = train(args)
    last = held.get("last") or (res.info.get("last_eval") if res.last_eval is None else None)
    if res.status == "finished" and last is not None:  # the final evaluation, after model and run.json are saved
        report(last, final=True)


# ---------------------------------------------------------------------------------------------- the sweep
def _param_space(sw: Sweep) -> tuple[dict, dict]:
    from ray import tune
    space: dict[str, Any] = {"__fixed__": dict(sw.fixed)}
    labels: dict[str, dict] = {}
    if sw.search:
        space.update(algo=sw.algos[0], env_id=sw.env_ids[0], seed=sw.seeds[0])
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


def prepare_folder(sw: Sweep, out: Path, resume: bool, flag: str = "--resume") -> None:
    """Check the sweep folder belongs to this sweep (sha256 of the sweep file), then record it.

    ``resume``: the folder must already hold this sweep's Tune state (``flag`` names the option in errors).
    """
    meta_path = out / "sweep.json"
    state = out / "tune"
    if meta_path.is_file():
        meta = json.loads(meta_path.read_text())
        if meta.get("sha256") != sw.sha256:
            raise SweepError(f"{out} belongs to another sweep (its sweep file {meta.get('sweep_file')} has sha256 "
                             f"{str(meta.get('sha256'))[:12]}..., {sw.path.name} has {sw.sha256[:12]}...): "
                             f"choose another --out")
        if not resume and state.is_dir():
            raise SweepError(f"{out} already holds this sweep: pass --resume to continue it")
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
        tmp = meta_path.with_name("sweep.json.tmp")
        tmp.write_text(json.dumps(meta, indent=1) + "\n")
        os.replace(tmp, meta_path)
        (out / "sweep.yml").write_bytes(sw.path.read_bytes())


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


def run_sweep(args: SweepArgs) -> tuple[Path, list[dict]]:
    """Validate, run (or resume) the sweep, write the results; returns the sweep folder and the table's rows."""
    sw = load_sweep(args.sweep_file)
    out = Path(args.out) if args.out else Path("runs") / "sweeps" / sw.name
    out = out.resolve()
    address = args.ray_address or os.environ.get("RAY_ADDRESS") or None
    if address:
        check_ray_address(address, args.ray_timeout_s)  # before anything is written
    prepare_folder(sw, out, args.resume or args.report, "--report" if args.report else "--resume")
    os.environ.setdefault("RAY_CHDIR_TO_TRIAL_DIR", "0")
    started = init_ray(args.ray_address, args.num_cpus, args.ray_timeout_s, sw.threads)
    import ray
    from ray import tune
    try:
        sweep_ctx = {"out": str(out), "conf_file": sw.conf_file, "timesteps": sw.timesteps,
                     "eval_freq": sw.eval_freq, "eval_episodes": sw.eval_episodes, "threads": sw.threads}
        trainable = tune.with_resources(tune.with_parameters(run_trial, sweep=sweep_ctx), {"cpu": sw.threads})
        state = out / "tune"
        if args.resume or args.report:
            tuner = tune.Tuner.restore(str(state), trainable=trainable, resume_unfinished=True,
                                       resume_errored=True)
        else:
            space, _ = _param_space(sw)
            scheduler = None
            if sw.scheduler["type"] == "asha":
                from ray.tune.schedulers import ASHAScheduler
                scheduler = ASHAScheduler(time_attr="timesteps", max_t=sw.timesteps,
                                          grace_period=sw.scheduler["grace_period"],
                                          reduction_factor=sw.scheduler["reduction_factor"])
            if sw.search:
                from ray.tune.search import ConcurrencyLimiter
                from ray.tune.search.optuna import OptunaSearch
                search_alg = ConcurrencyLimiter(OptunaSearch(seed=sw.optuna_seed), max_concurrent=sw.max_concurrent)
                tune_cfg = tune.TuneConfig(metric=sw.metric, mode=sw.mode, search_alg=search_alg,
                                           scheduler=scheduler, num_samples=sw.num_samples,
                                           trial_dirname_creator=_trial_dirname)
            else:
                tune_cfg = tune.TuneConfig(metric=sw.metric, mode=sw.mode, scheduler=scheduler,
                                           num_samples=sw.num_samples, max_concurrent_trials=sw.max_concurrent,
                                           trial_dirname_creator=_trial_dirname)
            run_cfg = tune.RunConfig(name="tune", storage_path=str(out), verbose=1,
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


def _saved_trial_status(tune_dir: Path) -> dict:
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


def write_results(sw: Sweep, out: Path, grid) -> list[dict]:
    """results.csv, results.md and best.yml from Tune's ResultGrid and the trials' run folders."""
    rows = []
    params = sorted(set(sw.grid) | set(sw.search) | set(sw.fixed))
    saved = _saved_trial_status(out / "tune")
    for t in grid._experiment_analysis.trials:  # Trial objects: id, config, status, last result
        cfg = t.config or {}
        run_dir = out / "trials" / t.trial_id
        info = json.loads((run_dir / "run.json").read_text()) if (run_dir / "run.json").is_file() else {}
        ov = trial_overrides(cfg) if cfg else {}
        m = t.last_result or {}
        # after Ctrl-C the in-memory trials read TERMINATED; the saved experiment state keeps the ones that were
        # running as RUNNING, and those are what --resume continues
        t_status = saved.get(t.trial_id, t.status)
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
               "seed": cfg.get("seed"), **{p: _cell(ov.get(p)) for p in params},
               "metric": m.get(sw.metric), "best_metric": best,
               "balanced_fraction": m.get("balanced_fraction"), "rms_theta1_deg": m.get("rms_theta1_deg"),
               "rms_deg": m.get("rms_deg"), "mean_reward": m.get("mean_reward"),
               "timesteps": info.get("num_timesteps", m.get("timesteps")), "wall_time_s": info.get("wall_time_s"),
               "run_dir": str(run_dir), "overrides": json.dumps(ov, sort_keys=True)}
        rows.append(row)
    scored = [r for r in rows if isinstance(r["metric"], (int, float)) and r["status"] == "finished"]
    scored.sort(key=lambda r: r["metric"], reverse=sw.mode == "max")
    for i, r in enumerate(scored):
        r["rank"] = i + 1
    rows.sort(key=lambda r: (r.get("rank") or 10 ** 9, str(r["trial_id"])))
    cols = ["rank", "trial_id", "status", "algo", "env_id", "seed", *params, "metric", "best_metric",
            "balanced_fraction", "rms_theta1_deg", "rms_deg", "mean_reward", "timesteps", "wall_time_s", "run_dir",
            "overrides"]
    tmp = out / "results.csv.tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        for r in rows:
            w.writerow({c: r.get(c, "") if r.get(c) is not None else "" for c in cols})
    os.replace(tmp, out / "results.csv")
    md_cols = [c for c in cols if c not in ("run_dir", "overrides")]
    lines = [f"# Sweep {sw.name}", "", f"sweep file `{sw.path.name}` (sha256 {sw.sha256[:12]}), metric `{sw.metric}` "
             f"({sw.mode}), {len(rows)} trials, {len(scored)} finished with a metric.", "",
             "| " + " | ".join(md_cols) + " |", "|" + "---|" * len(md_cols)]
    for r in rows:
        lines.append("| " + " | ".join(_md(r.get(c)) for c in md_cols) + " |")
    tmp = out / "results.md.tmp"
    tmp.write_text("\n".join(lines) + "\n")
    os.replace(tmp, out / "results.md")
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
    tmp = out / "best.yml.tmp"
    tmp.write_text(header + yaml.safe_dump({row["env_id"]: section}, sort_keys=False))
    os.replace(tmp, out / "best.yml")


def _cell(v):
    return json.dumps(v) if isinstance(v, (list, dict)) else v


def _md(v) -> str:
    if v is None or v == "":
        return "–"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v).replace("|", "\\|")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m train.sweep", description=__doc__.split("\n\n")[0])
    p.add_argument("sweep_file")
    p.add_argument("--out", default=None, help="sweep folder (default runs/sweeps/<name>)")
    p.add_argument("--resume", action="store_true", help="continue an interrupted sweep in --out (Tuner.restore)")
    p.add_argument("--ray-address", default=None,
                   help="Ray cluster address as for ray.init(address=...) (default: $RAY_ADDRESS, else a local Ray)")
    p.add_argument("--num-cpus", type=int, default=None, help="logical CPUs of a local Ray (default: all)")
    p.add_argument("--ray-timeout", type=float, default=5.0, help="seconds to wait for --ray-address (default 5)")
    p.add_argument("--report", action="store_true",
                   help="rewrite results.csv / results.md / best.yml of the sweep in --out from its saved state, "
                        "without training (e.g. of an interrupted sweep)")
    a = p.parse_args(argv)
    if a.report and a.resume:
        p.error("--report and --resume exclude each other")
    try:
        _, rows = run_sweep(SweepArgs(sweep_file=a.sweep_file, out=a.out, resume=a.resume,
                                      ray_address=a.ray_address, num_cpus=a.num_cpus, ray_timeout_s=a.ray_timeout,
                                      report=a.report))
    except SweepError as e:
        raise SystemExit(f"python -m train.sweep: {e}") from None
    return 130 if any(r["status"] == "unfinished" for r in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
