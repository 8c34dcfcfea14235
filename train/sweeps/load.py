"""Loading a sweep file: every key, distribution and override checked (:func:`load_sweep`) before a trial runs."""
from __future__ import annotations

import hashlib
import itertools
from pathlib import Path

import yaml

from .. import config as cfgmod
from ..run import TRAIN_SEED_STRIDE, TrainArgs, TrainError, check_seed
from .overrides import apply_overrides, hyperparams_diff
from .spec import DISTRIBUTIONS, PROJECT_ROOT, REPORTED, SCHEDULER_KEYS, SWEEP_KEYS, Sweep, SweepError

__all__ = ["load_sweep", "same_document"]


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
        raw = yaml.load(data, Loader=cfgmod.SAFE_LOADER) or {}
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
    if search and (len(algos) > 1 or len(env_ids) > 1):
        raise SweepError(f"{path}: a search sweep takes one algo and one env_id (one Optuna study); "
                         f"use one file per task, or a grid")
    dup = sorted({s for s in seeds if seeds.count(s) > 1})
    if dup:
        raise SweepError(f"{path}: seeds must be distinct; seed(s) {dup} given more than once in {seeds}")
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
    eval_randomize = raw.get("eval_randomize", False)
    if not isinstance(eval_randomize, bool):
        raise SweepError(f"{path}: eval_randomize must be true or false, got {eval_randomize!r}")
    eval_freq = int(raw.get("eval_freq", max(timesteps // 10, 1)))
    eval_episodes = int(raw.get("eval_episodes", 5))
    if eval_freq < 1 or eval_episodes < 1:
        raise SweepError(f"{path}: eval_freq and eval_episodes must be >= 1")
    for s in seeds:
        try:
            check_seed(s, TRAIN_SEED_STRIDE)  # the widest vector env a trial may use
        except TrainError as e:
            raise SweepError(f"{path}: seeds: {e}") from None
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
               threads=threads, eval_randomize=eval_randomize, raw=raw)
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
                from ..run import make_config
                import tempfile
                with tempfile.TemporaryDirectory() as d:
                    make_config(TrainArgs(algo=algo, env=env_id, seed=seed, timesteps=sw.timesteps,
                                          hyperparams=hyperparams_diff(algo, env_id, sw.conf_file, hp),
                                          env_kwargs=env_kwargs, conf_file=sw.conf_file, out=str(Path(d) / "r"),
                                          eval_randomize=sw.eval_randomize))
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


def same_document(copy: Path, path: Path) -> bool:
    """Whether a copy of a sweep file (a sweep folder's ``sweep.yml``, a committed table's) and the file parse to
    one YAML document (False if the copy is missing or either does not parse)."""
    try:
        return copy.is_file() and cfgmod.load_yaml(copy) == cfgmod.load_yaml(path)
    except (OSError, ValueError, yaml.YAMLError):   # unreadable: not the same sweep; the sha256 refusal names the folder
        return False
