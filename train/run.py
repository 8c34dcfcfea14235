"""One training run as steps: config -> envs -> callbacks -> learn -> save (:func:`train`).

``python -m train`` (:mod:`train.__main__`, a thin CLI) and every trial of
``python -m train.sweep`` call :func:`train` with a :class:`TrainArgs`: one code
path.  The steps follow rl-baselines3-zoo's ``exp_manager.py``:

1. :func:`make_config` -- the resolved configuration (yml + overrides, or the
   run folder's ``config.yml`` on ``resume``), validated before anything is written;
2. :func:`make_envs` -- the training VecEnv (seeds ``16·seed + i``: ``n_envs`` single envs in a
   ``DummyVecEnv``, or one batched env of :mod:`envs.vector` in a :class:`train.vec_env.BatchedVecEnv`,
   :func:`choose_vec`) and the evaluation VecEnv (seed ``500000 + seed``, single envs; the nominal task, or
   the recipe's ``randomize`` ranges with ``eval_randomize``), VecNormalize restored on resume;
3. :func:`make_model` -- a new model, or the newest checkpoint's (with its replay buffer);
4. :func:`make_callbacks` -- seeded periodic evaluation with the task metric
   (:class:`train.callbacks.TaskEval`), checkpoints, stop flag;
5. :func:`learn` and :func:`save` -- the final model and stats, ``run.json``.

The run folder's content is described in :mod:`train.__main__`.
"""
from __future__ import annotations

import datetime
import json
import math
import os
import platform
import signal
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import yaml

from envs.files import atomic_write, json_default, write_json_atomic

from . import config as cfgmod
from .checkpoints import Checkpoints, latest_checkpoint, save_checkpoint, save_final

__all__ = ["TrainArgs", "TrainError", "RunResult", "run_engine", "train", "make_config", "make_envs", "make_model",
           "make_callbacks", "learn", "save", "default_eval_schedule", "eval_command", "check_seed", "steps_run",
           "latest_checkpoint", "save_checkpoint", "choose_vec", "build_vec_env", "pin_fixed_dims", "ENV_SHORT", "TRAIN_SEED_STRIDE",
           "EVAL_ENV_SEED_OFFSET", "DEFAULT_VEC", "EVAL_LOG"]

ENV_SHORT = {"DoublePendulumBalance-v0": "dip", "TwoLinkArmTracking-v0": "arm"}
TRAIN_SEED_STRIDE = 16          # training env i (< 16) of seed s is seeded 16·s + i: seeds 0-61 stay below 1000,
                                # apart from eval/seeds.json (1000-1099) and agents.score (900000+)
EVAL_ENV_SEED_OFFSET = 500_000  # the in-training eval env: 500000 + s (never a training or scoring seed)
RESERVED_SEEDS = ((1000, 1099, "eval/seeds.json"), (900_000, 900_019, "agents.score"))
#: each periodic evaluation's metrics, one JSON line each (train.callbacks.TaskEval's log_file)
EVAL_LOG = "task_evals.jsonl"
EVAL_BUDGET = 0.15              # default periodic evaluation: at most this fraction of the run's env steps
MAX_EVALS, MAX_EVAL_EPISODES = 20, 5
#: the training VecEnv of a new run that names none (neither ``--vec`` nor the recipe's ``vec_env``), by engine:
#: the batched env on the analytic engine (the only engine it runs on), single envs on the others
DEFAULT_VEC = {"analytic": "batched"}


class TrainError(ValueError):
    """A training run that cannot start (bad arguments, a run folder in the way); nothing was written."""


def run_engine(flag: str | None, in_kwargs: str | None) -> str:
    """The training physics: ``--engine`` (``flag``), else the env kwargs' ``engine``, else
    :data:`envs.engines.RUN_ENGINE`; a TrainError when the two are given and differ."""
    from envs.engines import ENGINES, RUN_ENGINE
    if flag is not None and in_kwargs is not None and flag != in_kwargs:
        raise TrainError(f"--engine {flag} and the env kwargs' engine {in_kwargs!r} disagree: give one of them")
    engine = flag or in_kwargs or RUN_ENGINE
    if engine not in ENGINES:
        raise TrainError(f"--engine {engine!r}: valid engines are {list(ENGINES)}")
    return engine


@dataclass
class TrainArgs:
    """The arguments of one training run (``python -m train`` and each sweep trial).

    ``hyperparams`` and ``env_kwargs`` go on top of the yml's; ``timesteps``
    overrides its ``n_timesteps``; ``eval_freq`` / ``eval_episodes`` / ``save_freq``
    default to :func:`default_eval_schedule` and ``timesteps / 10``.
    ``vec`` (``"batched"`` / ``"single"``) and ``engine`` go on top of the recipe's ``vec_env`` and
    ``env_kwargs["engine"]`` (:func:`choose_vec`).
    ``eval_randomize`` gives the periodic evaluation env the recipe's ``randomize`` spec too (the randomized
    task, same seed ``500000 + seed``); False (the default) evaluates on the nominal task.
    ``on_eval`` is called with each periodic evaluation's metrics (the sweep's
    report to Ray Tune); ``handle_signals`` installs the Ctrl-C / SIGTERM handler
    (main thread only); ``command`` is recorded in ``command.txt`` / ``run.json``.
    """

    algo: str
    env: str
    seed: int = 0
    timesteps: int | None = None
    env_kwargs: dict = field(default_factory=dict)
    hyperparams: dict = field(default_factory=dict)
    conf_file: str | None = None
    out: str | None = None
    resume: bool = False
    eval_freq: int | None = None
    eval_episodes: int | None = None
    save_freq: int | None = None
    progress_bar: bool = True
    verbose: int = 0
    threads: int = 1
    vec: str | None = None
    command: str | None = None
    engine: str | None = None     # the physics (None: envs.engines.RUN_ENGINE, unless env_kwargs name one)
    eval_randomize: bool | None = None  # periodic evaluation on the recipe's randomize spec (None: new run False,
                                        # a resumed run what its config.yml recorded)
    handle_signals: bool = True
    on_eval: Callable[[dict], None] | None = None

    def run_dir(self) -> Path:
        short = ENV_SHORT.get(self.env, self.env)
        return Path(self.out) if self.out else Path("runs") / "train" / f"{self.algo}-{short}-s{self.seed}"


@dataclass
class RunResult:
    """What :func:`train` returns: the run folder, ``"finished"`` or ``"interrupted"``, the last evaluation."""

    run_dir: Path
    status: str
    num_timesteps: int
    last_eval: dict | None
    info: dict

    @property
    def exit_code(self) -> int:
        return 0 if self.status == "finished" else 130


def check_seed(seed: int, n_envs: int) -> None:
    """Refuse a seed whose training env seeds or eval env seed fall in a reserved evaluation range."""
    if seed < 0:
        raise TrainError(f"seed must be >= 0, got {seed}")
    if not 1 <= n_envs <= TRAIN_SEED_STRIDE:
        raise TrainError(f"n_envs must be 1..{TRAIN_SEED_STRIDE} (env seeds are {TRAIN_SEED_STRIDE}·seed + i)")
    used = [(TRAIN_SEED_STRIDE * seed, TRAIN_SEED_STRIDE * seed + n_envs - 1, "training envs"),
            (EVAL_ENV_SEED_OFFSET + seed, EVAL_ENV_SEED_OFFSET + seed, "in-training evaluation")]
    for lo, hi, what in used:
        for rlo, rhi, owner in RESERVED_SEEDS:
            if lo <= rhi and rlo <= hi:
                raise TrainError(f"seed {seed}: its {what} seeds {lo}-{hi} overlap {owner}'s {rlo}-{rhi} "
                                 f"(training env i of seed s is seeded {TRAIN_SEED_STRIDE}·s + i): use another seed, "
                                 f"e.g. 0-61")


def default_eval_schedule(total_timesteps: int, episode_steps: int) -> tuple[int, int]:
    """(eval_freq, eval_episodes) whose evaluation costs at most ~15 % of the run's env steps.

    At most 20 evaluations of at most 5 episodes of ``episode_steps`` steps each,
    spending ``EVAL_BUDGET · total_timesteps`` eval env steps: first the number of
    episodes (down to 1, aiming at >= 4 evaluations), then the number of evaluations
    (at least 1).  Long runs get the old schedule (every T/20 steps, 5 episodes).
    """
    budget = EVAL_BUDGET * total_timesteps
    episode_steps = max(int(episode_steps), 1)
    episodes = int(min(MAX_EVAL_EPISODES, max(1, budget // (4 * episode_steps))))
    n_evals = int(min(MAX_EVALS, max(1, budget // (episodes * episode_steps))))
    return max(total_timesteps // n_evals, 1), episodes


def eval_command(run_dir: Path, env_id: str) -> str:
    """The command that evaluates a finished run folder beside its task's baselines (the paper suite).

    The baselines (:func:`baselines.names` of ``env_id``) are what the report compares the
    run with: without them its "best" column has nothing to mark.
    """
    import shlex
    import baselines
    name = Path(run_dir).name
    ctrls = " ".join(shlex.quote(c) for c in [str(run_dir), *baselines.names(env_id)])
    return f"python -m eval --suite paper --controllers {ctrls} --out {shlex.quote(f'runs/eval-{name}')}"


def steps_run(model, total: int) -> tuple[int, str | None]:
    """The env steps ``model.learn`` runs to reach ``total`` from ``model.num_timesteps``, and why.

    stable-baselines3 stops at the first whole collection at or past ``total``: an
    on-policy algorithm collects ``n_steps × n_envs`` steps a rollout, an off-policy one
    ``train_freq × n_envs`` (``train_freq`` in steps).  Returns (the step count at the end,
    the reason when that differs from ``total``, else None).  With ``train_freq`` in
    episodes the count is not known in advance: (total, None).
    """
    from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
    start, n_envs = int(model.num_timesteps), int(model.n_envs)
    if total <= start:
        return start, None
    if isinstance(model, OnPolicyAlgorithm):
        chunk = int(model.n_steps) * n_envs
        why = f"n_steps × n_envs = {model.n_steps} × {n_envs} = {chunk} env steps a rollout"
    else:
        tf = getattr(model, "train_freq", None)
        if tf is None or getattr(tf.unit, "value", tf.unit) != "step":
            return total, None
        chunk = int(tf.frequency) * n_envs
        why = f"train_freq × n_envs = {tf.frequency} × {n_envs} = {chunk} env steps a collection"
    end = start + math.ceil((total - start) / chunk) * chunk
    return end, (None if end == total else why)


#: Packages of the optional algorithms (``--algo tqc|crossq|ppo-lstm``, ``sbx-*``), in a run's versions when installed.
OPTIONAL_PACKAGES = ("sb3-contrib", "sbx-rl", "jax", "jaxlib", "flax", "optax")


def versions() -> dict:
    from importlib.metadata import PackageNotFoundError, version
    out = {"python": platform.python_version()}
    for pkg in ("torch", "stable-baselines3", "gymnasium", "pybullet", "numpy"):
        try:
            out[pkg] = version(pkg)
        except Exception:  # pragma: no cover
            out[pkg] = None
    for pkg in OPTIONAL_PACKAGES:  # recorded where installed: the sb3-contrib and SBX (JAX) algorithms train on them
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            pass
    return out


def hardware(threads: int = 1) -> dict:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:  # pragma: no cover
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "threads_used": int(threads), "platform": platform.platform()}


def make_env_fn(env_id, env_kwargs, wrapper_name, evaluation=False):
    """A picklable factory for make_vec_env (``evaluation``: the wrappers' training-only episode rules off)."""
    def factory(**kw):
        import gymnasium as gym
        import envs  # noqa: F401  (registers the ids)
        from agents.wrappers import apply_wrappers
        return apply_wrappers(gym.make(env_id, **kw), wrapper_name, evaluation=evaluation)
    return factory


def build_vec_env(env_id, env_kwargs, wrapper, n_envs, seed, normalize, gamma, training=True, stats=None,
                  vec="single"):
    """The VecEnv of a run: ``n_envs`` single envs in a DummyVecEnv (``vec="single"``) or one batched env
    (``"batched"``, :func:`train.vec_env.make_batched_vec_env`), env i seeded ``seed + i``, under VecNormalize
    (new, or ``stats`` loaded) when ``normalize`` is not None."""
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize
    if vec == "batched":
        from .vec_env import make_batched_vec_env
        venv = make_batched_vec_env(env_id, env_kwargs, wrapper, n_envs, seed, evaluation=not training)
    elif vec == "single":
        from stable_baselines3.common.env_util import make_vec_env
        venv = make_vec_env(make_env_fn(env_id, env_kwargs, wrapper, evaluation=not training), n_envs=n_envs,
                            seed=seed, env_kwargs=env_kwargs, vec_env_cls=DummyVecEnv)
    else:
        raise TrainError(f"vec {vec!r} is not one of {list(cfgmod.VEC_ENVS)}")
    if normalize is not None:
        if stats is not None:
            venv = VecNormalize.load(str(stats), venv)
            venv.training = training
        else:
            kw = dict(normalize)
            kw.setdefault("gamma", gamma)
            if not training:
                kw.update(training=False, norm_reward=False)
            inner = venv
            venv = VecNormalize(venv, **kw)
            pin_fixed_dims(venv, inner)
    return venv


def pin_fixed_dims(venv, inner) -> tuple[int, ...]:
    """Give the new VecNormalize ``venv`` a :class:`agents.normalization.PinnedMeanStd` when ``inner``'s wrappers
    encode entries with a fixed scale (:func:`agents.normalization.fixed_obs_dims`; e.g. IdentifiedPlant's
    ``encoding_std``), so its statistics, saved with the model, keep mean 0 and variance 1 there; the pinned
    indices (empty: nothing changed)."""
    from agents.normalization import PinnedMeanStd, fixed_obs_dims
    base = inner.envs[0] if hasattr(inner, "envs") else getattr(inner, "venv", None)
    if base is None:
        raise TrainError(f"cannot read the wrappers of a {type(inner).__name__} (a DummyVecEnv or BatchedVecEnv)")
    dims = fixed_obs_dims(base)
    if dims and getattr(venv, "norm_obs", False):
        venv.obs_rms = PinnedMeanStd(venv.obs_rms.mean.shape, dims)
    return dims


def choose_vec(env_id: str, env_kwargs: dict, wrapper, requested: str | None) -> tuple[str, dict, str | None]:
    """(the training VecEnv, the env kwargs it runs with, a note or None) for a new run.

    ``requested`` (``--vec``, else the recipe's ``vec_env``) None takes :data:`DEFAULT_VEC` of the run's engine
    (``env_kwargs["engine"]``, PyBullet when unset).  ``"batched"`` on no named engine runs on the analytic
    engine (said in the note); on another named engine it is a :class:`TrainError`.  When the recipe's wrappers
    or env kwargs cannot be batched, the run falls back to single envs on the same engine, the note saying why.
    """
    kw = dict(env_kwargs)
    engine = kw.get("engine")
    vec = requested if requested is not None else DEFAULT_VEC.get(engine or "pybullet", "single")
    if vec not in cfgmod.VEC_ENVS:
        raise TrainError(f"--vec {vec!r} is not one of {list(cfgmod.VEC_ENVS)}")
    if vec == "single":
        return vec, kw, None
    note = None
    if engine is None:
        kw["engine"] = "analytic"
        note = "the batched env runs on engine 'analytic' (the run's env kwargs name no engine)"
    elif engine != "analytic":
        raise TrainError(f"--vec batched runs on engine 'analytic' only; this run asks engine={engine!r} "
                         f"(use --engine analytic, or --vec single)")
    from agents.wrappers.vector import unbatchable
    why = unbatchable(wrapper)
    if why is None:
        import gymnasium as gym
        import envs  # noqa: F401
        from envs.engines import EngineError
        try:
            gym.make_vec(env_id, num_envs=1, vectorization_mode="vector_entry_point", autoreset_mode="disabled",
                         **kw).close()
        except (EngineError, TypeError, ValueError, gym.error.Error) as e:
            why = f"the vector env refuses these env kwargs ({e})"
    if why is not None:
        return "single", kw, (f"training on single envs (DummyVecEnv, engine 'analytic'), not the batched env: "
                              f"{why}")
    return vec, kw, note


def _json_default(o):
    """numpy scalars and arrays as numbers and lists (:func:`envs.files.json_default`), anything else as its str."""
    try:
        return json_default(o)
    except TypeError:
        return str(o)



# ----------------------------------------------------------------------------------------------- step 1: config
def make_config(args: TrainArgs) -> tuple[dict, dict]:
    """The run's configuration (``config.yml``) and its resolution (:func:`train.config.resolve`).

    Validates everything (algo, env kwargs by building one env, hyperparameters,
    seed) before the run folder is touched.  Raises :class:`TrainError`.
    """
    if args.algo not in cfgmod.ALGOS:
        raise TrainError(f"unknown algo {args.algo!r}; valid: {list(cfgmod.ALGOS)}")
    from agents.algos import MissingPackageError, algo_class
    try:
        algo_class(args.algo)           # an optional algorithm's package is checked before anything is written
    except MissingPackageError as e:
        raise TrainError(str(e)) from None
    run_dir = args.run_dir()
    if args.resume:
        if not (run_dir / "config.yml").is_file():
            raise TrainError(f"--resume: {run_dir} holds no run (no config.yml)")
        with open(run_dir / "config.yml") as f:
            cfg = yaml.safe_load(f)
        if (cfg["algo"], cfg["env_id"], cfg["seed"]) != (args.algo, args.env, args.seed):
            raise TrainError(f"--resume: {run_dir} is a run of {cfg['algo']} on {cfg['env_id']} seed {cfg['seed']}, "
                             f"not {args.algo} on {args.env} seed {args.seed}")
        if args.timesteps is not None:
            cfg["n_timesteps"] = int(args.timesteps)
        for what, asked, had in (("--vec", args.vec, cfg.get("vec_env", "single")),
                                 ("--engine", args.engine, cfg["env_kwargs"].get("engine", "pybullet")),
                                 ("--eval-randomize", args.eval_randomize, bool(cfg.get("eval_randomize", False)))):
            if asked is not None and asked != had:
                raise TrainError(f"--resume: {run_dir} was trained with {what} {had}, not {asked}")
        eval_randomize = bool(cfg.get("eval_randomize", False))  # runs from before the option: nominal
    else:
        if (run_dir / "config.yml").exists():
            raise TrainError(f"{run_dir} already holds a run: use --resume to continue it or another --out")
        try:
            hp, env_kwargs = cfgmod.load_hyperparams(args.algo, args.env, args.conf_file)
        except (ValueError, FileNotFoundError) as e:
            raise TrainError(str(e)) from None
        hp.update(args.hyperparams or {})
        env_kwargs.update(args.env_kwargs or {})
        env_kwargs["engine"] = run_engine(args.engine, env_kwargs.get("engine"))
        if args.timesteps is not None:
            hp["n_timesteps"] = int(args.timesteps)
        cfg = {"name": run_dir.name, "algo": args.algo, "env_id": args.env, "seed": args.seed,
               "hyperparams": hp, "env_kwargs": env_kwargs}
        eval_randomize = bool(args.eval_randomize)
    if eval_randomize and not cfg["env_kwargs"].get("randomize"):
        raise TrainError(f"--eval-randomize: the env kwargs of {args.algo} on {args.env} hold no randomize spec "
                         f"(a recipe of agents/hyperparams/randomized/, or --env-kwargs randomize:{{...}})")
    hp, env_kwargs = cfg["hyperparams"], cfg["env_kwargs"]
    import gymnasium as gym
    import envs  # noqa: F401
    from agents.policy import interface_kwargs
    try:
        probe = gym.make(args.env, **env_kwargs)  # validates the kwargs early (unknown keys raise)
        n_actions = probe.action_space.shape[0]
        probe.close()
        eval_kwargs = interface_kwargs(env_kwargs)
        probe = gym.make(args.env, **eval_kwargs)
        episode_steps = int(probe.unwrapped.max_steps)
        probe.close()
        res = cfgmod.resolve(args.algo, dict(hp, n_timesteps=cfg.get("n_timesteps", hp["n_timesteps"])), n_actions)
    except (TypeError, ValueError, KeyError, gym.error.Error) as e:
        raise TrainError(f"{args.algo} on {args.env}: {e}") from None
    total = int(cfg.get("n_timesteps") or res["n_timesteps"])
    check_seed(args.seed, res["n_envs"])
    if args.resume:
        vec, note = cfg.get("vec_env", "single"), cfg.get("vec_env_note")
    else:
        vec, env_kwargs, note = choose_vec(args.env, env_kwargs, res["env_wrapper"], args.vec or res["vec_env"])
        cfg["env_kwargs"] = env_kwargs
    if note is not None:
        print(f"note: {note}", flush=True)
    engine = env_kwargs.get("engine")
    eval_env_kwargs = dict(eval_kwargs, **({} if engine is None else {"engine": engine}))  # trained = evaluated physics
    if eval_randomize:  # the randomized task: the recipe's ranges (the inside ranges), drawn per evaluation episode
        eval_env_kwargs["randomize"] = env_kwargs["randomize"]
    cfg.update(n_timesteps=total, n_envs=res["n_envs"], vec_env=vec, vec_env_note=note, engine=engine or "pybullet",
               normalize=res["normalize"], env_wrapper=res["env_wrapper"],
               policy=res["policy"], policy_env_kwargs=eval_kwargs, eval_env_kwargs=eval_env_kwargs,
               train_env_seeds=[TRAIN_SEED_STRIDE * args.seed + i for i in range(res["n_envs"])],
               eval_env_seed=EVAL_ENV_SEED_OFFSET + args.seed, eval_randomize=eval_randomize)
    res["episode_steps"] = episode_steps
    return cfg, res


# ------------------------------------------------------------------------------------------------ step 2: envs
def make_envs(args: TrainArgs, cfg: dict, res: dict, run_dir: Path):
    """(training VecEnv, evaluation VecEnv, checkpoint to resume from or None)."""
    gamma = float(res["algo_kwargs"].get("gamma", 0.99))
    stats = None
    ck = latest_checkpoint(run_dir) if args.resume else None
    if args.resume and ck is None and (run_dir / "model.zip").is_file():
        ck = (None, run_dir / "model.zip")
    if ck is not None and res["normalize"] is not None:
        stats = (ck[1].parent / f"rl_model_vecnormalize_{ck[0]}_steps.pkl") if ck[0] is not None \
            else run_dir / "vecnormalize.pkl"
        if not stats.is_file():
            raise TrainError(f"--resume: normalization stats {stats} missing")
    venv = build_vec_env(args.env, cfg["env_kwargs"], res["env_wrapper"], res["n_envs"],
                         TRAIN_SEED_STRIDE * args.seed, res["normalize"], gamma, training=True, stats=stats,
                         vec=cfg.get("vec_env", "single"))
    eval_env = build_vec_env(args.env, cfg["eval_env_kwargs"], res["env_wrapper"], 1, cfg["eval_env_seed"],
                             res["normalize"], gamma, training=False)
    return venv, eval_env, ck


# ----------------------------------------------------------------------------------------------- step 3: model
def make_model(args: TrainArgs, res: dict, venv, ck, run_dir: Path):
    from stable_baselines3.common.logger import configure
    from agents.algos import algo_class
    algo_cls = algo_class(args.algo)
    off_policy = args.algo in cfgmod.OFF_POLICY
    if ck is not None:
        model = algo_cls.load(str(ck[1]), env=venv, device="cpu")
        rb = ck[1].parent / f"rl_model_replay_buffer_{ck[0]}_steps.pkl"
        if off_policy and ck[0] is not None and rb.is_file():
            model.load_replay_buffer(rb)
        print(f"resuming {run_dir} from {ck[1].name} at {model.num_timesteps} steps"
              f"{' with its replay buffer' if off_policy and rb.is_file() else ''}", flush=True)
    else:
        model = algo_cls(res["policy"], venv, seed=args.seed, device="cpu", verbose=args.verbose,
                         **res["algo_kwargs"])
    # tensorboard files land in run_dir too; sb3 names them events.out.tfevents.*
    model.set_logger(configure(str(run_dir), ["csv", "tensorboard"] + (["stdout"] if args.verbose else [])))
    return model


# ------------------------------------------------------------------------------------------- step 4: callbacks
def make_callbacks(args: TrainArgs, cfg: dict, res: dict, eval_env, run_dir: Path, stop: dict):
    """(CallbackList, the TaskEval callback, eval_freq, eval_episodes, save_freq)."""
    from stable_baselines3.common.callbacks import CallbackList
    from .callbacks import Progress, SaveBestStats, StopOnFlag, TaskEval
    total, n_envs = cfg["n_timesteps"], res["n_envs"]
    d_freq, d_eps = default_eval_schedule(total, res["episode_steps"])
    eval_freq = args.eval_freq or d_freq
    eval_episodes = args.eval_episodes or d_eps
    save_freq = args.save_freq or max(total // 10, 1000)
    eval_cb = TaskEval(eval_env, seed=cfg["eval_env_seed"], env_id=args.env, on_eval=args.on_eval,
                       log_file=run_dir / EVAL_LOG,
                       callback_on_new_best=SaveBestStats(run_dir), n_eval_episodes=eval_episodes,
                       eval_freq=max(eval_freq // n_envs, 1), log_path=str(run_dir),
                       best_model_save_path=str(run_dir / "best"), deterministic=True, verbose=0)
    ck_cb = Checkpoints(save_freq=max(save_freq // n_envs, 1), run_dir=run_dir, off_policy=args.algo in cfgmod.OFF_POLICY)
    # checkpoint before evaluation: a reported evaluation always has a checkpoint at its step
    cbs = [StopOnFlag(stop), ck_cb, eval_cb]
    if args.progress_bar:
        cbs.append(Progress(cfg.get("n_timesteps_run", total)))
    return CallbackList(cbs), eval_cb, eval_freq, eval_episodes, save_freq


# ----------------------------------------------------------------------------------------------- step 5: learn
def learn(args: TrainArgs, model, callback, cfg: dict, run_dir: Path, stop: dict, resumed: bool) -> str:
    """Train up to the run's total timesteps; ``"finished"`` or ``"interrupted"`` (checkpoint saved)."""
    remaining = cfg["n_timesteps"] - int(model.num_timesteps)
    off_policy = args.algo in cfgmod.OFF_POLICY
    try:
        if remaining > 0:
            model.learn(remaining, callback=callback, reset_num_timesteps=not resumed, tb_log_name="tb")
        if stop["signal"] is not None:
            raise KeyboardInterrupt
    except KeyboardInterrupt:
        if args.handle_signals and threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGINT, signal.SIG_IGN)  # saving the checkpoint must not be cut short
            signal.signal(signal.SIGTERM, signal.SIG_IGN)
        n = save_checkpoint(model, run_dir, off_policy)
        print(f"\ninterrupted: checkpoint saved at {n} steps in {run_dir / 'checkpoints'}; "
              f"continue with the same command plus --resume", flush=True)
        return "interrupted"
    return "finished"


def save(args: TrainArgs, model, cfg: dict, run_dir: Path, status: str, session: dict, eval_cb) -> dict:
    """Final model and stats (finished runs), and ``run.json`` (every run), written atomically."""
    import numpy as np
    if status == "finished":
        save_final(model, run_dir)
        if (run_dir / "best" / "best_model.zip").is_file():
            os.replace(run_dir / "best" / "best_model.zip", run_dir / "best_model.zip")
    if (run_dir / "best").is_dir() and not any((run_dir / "best").iterdir()):
        (run_dir / "best").rmdir()
    info_path = run_dir / "run.json"
    info = json.loads(info_path.read_text()) if info_path.is_file() else {"sessions": []}
    info["sessions"].append(session)
    tot_wall = sum(s["wall_time_s"] for s in info["sessions"])
    tot_steps = sum(s["env_steps"] for s in info["sessions"])
    tot_cpu = sum(s.get("cpu_time_s", 0.0) for s in info["sessions"])
    info.update(algo=args.algo, env_id=args.env, seed=args.seed, status=status,
                num_timesteps=int(model.num_timesteps), total_timesteps=cfg["n_timesteps"],
                wall_time_s=round(tot_wall, 2),
                env_steps_per_s=round(tot_steps / tot_wall, 1) if tot_wall > 0 else None,
                cpu_time_s=round(tot_cpu, 2),
                env_steps_per_cpu_s=round(tot_steps / tot_cpu, 1) if tot_cpu > 0 else None,
                eval_time_s=round(sum(s.get("eval_time_s", 0.0) for s in info["sessions"]), 2),
                load_avg_at_end=[round(x, 2) for x in os.getloadavg()],
                versions=versions(), hardware=hardware(args.threads))
    if eval_cb.last_metrics is not None:
        info["last_eval"] = eval_cb.last_metrics
    try:
        ev = np.load(run_dir / "evaluations.npz")
        info["last_eval_mean_reward"] = float(ev["results"][-1].mean())
        info["best_eval_mean_reward"] = float(ev["results"].mean(axis=1).max())
    except (OSError, KeyError, IndexError):
        pass
    write_json_atomic(info_path, info, indent=1, default=_json_default)
    return info


def train(args: TrainArgs) -> RunResult:
    """Run (or resume) one training run; see the module docstring for the steps.

    Raises
    ------
    TrainError
        Bad arguments or a run folder in the way, before anything is written.
    """
    import torch
    torch.set_num_threads(max(int(args.threads), 1))
    run_dir = args.run_dir()
    cfg, res = make_config(args)
    command = args.command or f"train.run.train({args.algo!r}, {args.env!r}, seed={args.seed})"

    run_dir.mkdir(parents=True, exist_ok=True)
    atomic_write(run_dir / "config.yml", yaml.safe_dump(cfg, sort_keys=False))
    with open(run_dir / "command.txt", "a") as f:
        f.write(command + "\n")

    venv, eval_env, ck = make_envs(args, cfg, res, run_dir)
    model = make_model(args, res, venv, ck, run_dir)
    end, why = steps_run(model, cfg["n_timesteps"])
    cfg["n_timesteps_run"] = end
    cfg["n_timesteps_note"] = None
    if why is not None:
        asked = "--timesteps" if args.timesteps is not None else "n_timesteps"
        cfg["n_timesteps_note"] = (f"{asked} {cfg['n_timesteps']} is run as {end} env steps: {args.algo} stops at the "
                                   f"first whole collection at or past it ({why})")
        print(f"note: {cfg['n_timesteps_note']}", flush=True)
    atomic_write(run_dir / "config.yml", yaml.safe_dump(cfg, sort_keys=False))

    # Ctrl-C / SIGTERM: set a flag that a callback turns into a clean stop at the next env step.  An
    # exception raised asynchronously inside the handler could land in a logger's or writer's critical
    # section and leave a lock held (a hang at exit, seen on a loaded machine); a second signal still
    # raises KeyboardInterrupt at once.
    stop = {"signal": None}
    if args.handle_signals and threading.current_thread() is threading.main_thread():
        def on_signal(signum, frame):
            if stop["signal"] is not None:
                raise KeyboardInterrupt
            stop["signal"] = signum
        signal.signal(signal.SIGINT, on_signal)
        signal.signal(signal.SIGTERM, on_signal)
    callback, eval_cb, eval_freq, eval_episodes, save_freq = make_callbacks(args, cfg, res, eval_env, run_dir, stop)

    start_steps = int(model.num_timesteps)
    t0, c0 = time.time(), time.process_time()
    status = learn(args, model, callback, cfg, run_dir, stop, resumed=ck is not None)
    wall, cpu = time.time() - t0, time.process_time() - c0
    steps = int(model.num_timesteps) - start_steps
    session = {"command": command, "start_utc": datetime.datetime.fromtimestamp(
        t0, datetime.timezone.utc).isoformat(timespec="seconds"), "wall_time_s": round(wall, 2),
        "cpu_time_s": round(cpu, 2), "env_steps": steps, "status": status,
        "eval_freq": int(eval_freq), "eval_episodes": int(eval_episodes), "save_freq": int(save_freq),
        "eval_time_s": round(eval_cb.eval_time_s, 2)}
    info = save(args, model, cfg, run_dir, status, session, eval_cb)
    venv.close()
    eval_env.close()
    frac = eval_cb.eval_time_s / wall if wall > 0 else math.nan
    print(f"{status}: {run_dir} {int(model.num_timesteps)} steps, {wall:.1f} s this session "
          f"({frac:.0%} in periodic evaluation), {steps / max(wall, 1e-9):.0f} env steps/s", flush=True)
    if status == "finished":
        print(f"evaluate it beside the {args.env} baselines: {eval_command(run_dir, args.env)}", flush=True)
    return RunResult(run_dir=run_dir, status=status, num_timesteps=int(model.num_timesteps),
                     last_eval=eval_cb.last_metrics, info=info)
