"""Train a stable-baselines3 agent on one of the testbed's envs.

Usage::

    python -m train --algo {ppo,sac,td3} --env <id> --seed N [--timesteps T]
        [--env-kwargs key:value ...] [--hyperparams key:value ...] [--out DIR] [--resume]

Hyperparameters come from ``agents/hyperparams/<algo>.yml`` (rl-baselines3-zoo's
conventions, see :mod:`train.config`), the env kwargs from that file's
``env_kwargs`` section with ``--env-kwargs`` on top.  The run folder (default
``runs/train/<algo>-<env>-s<seed>``) receives:

* ``model.zip`` and ``vecnormalize.pkl`` (the final model and its observation statistics),
  ``best_model.zip`` / ``best_vecnormalize.pkl`` (best in-training evaluation),
* ``config.yml`` (resolved configuration), ``command.txt``, ``run.json`` (seed,
  versions of torch / stable-baselines3 / gymnasium / pybullet, hardware, wall
  time, env steps/s, per session),
* ``progress.csv`` and ``tb/`` (TensorBoard), ``evaluations.npz`` (EvalCallback),
* ``checkpoints/`` (periodic: model, VecNormalize stats, replay buffer for SAC/TD3).

``--resume`` continues from the newest checkpoint (its VecNormalize stats and
replay buffer included) up to the run's total timesteps; Ctrl-C (or SIGTERM)
saves a checkpoint before exiting.  Each run uses one core
(``torch.set_num_threads(1)``, DummyVecEnv: on 2 shared cores subprocess envs
cost more in IPC than they gain).  Same seed -> same run (an uninterrupted run;
a resumed run continues with fresh env episodes, so it is not bit-identical).
"""
from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import re
import shlex
import signal
import sys
import time
from pathlib import Path

import yaml

from . import config as cfgmod

ENV_SHORT = {"DoublePendulumBalance-v0": "dip", "TwoLinkArmTracking-v0": "arm"}
TRAIN_SEED_STRIDE = 16          # training env i (< 16) of seed s is seeded 16·s + i: seeds 0-9 stay below 160,
                                # apart from eval/seeds.json (1000-1099) and agents.score (900000+)
EVAL_ENV_SEED_OFFSET = 500_000  # the in-training eval env: 500000 + s (never a training or scoring seed)


def parse_args(argv=None):
    p = argparse.ArgumentParser(prog="python -m train", description=__doc__.split("\n\n")[0])
    p.add_argument("--algo", required=True, choices=cfgmod.ALGOS)
    p.add_argument("--env", required=True, help="env id, e.g. DoublePendulumBalance-v0")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--timesteps", type=float, default=None, help="total env steps (default: the yml's n_timesteps)")
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY:VALUE",
                   help="env kwargs on top of the yml's env_kwargs (values in YAML: 50, true, {phase: random})")
    p.add_argument("--hyperparams", "-params", nargs="*", default=[], metavar="KEY:VALUE",
                   help="override hyperparameters (zoo syntax), e.g. n_envs:4 gamma:0.98")
    p.add_argument("--conf-file", default=None, help="hyperparameter yml (default agents/hyperparams/<algo>.yml)")
    p.add_argument("--out", default=None, help="run folder (default runs/train/<algo>-<env>-s<seed>)")
    p.add_argument("--resume", action="store_true", help="continue the run in --out from its last checkpoint")
    p.add_argument("--eval-freq", type=int, default=None, help="env steps between evaluations (default T/20)")
    p.add_argument("--eval-episodes", type=int, default=5)
    p.add_argument("--save-freq", type=int, default=None, help="env steps between checkpoints (default T/10)")
    p.add_argument("--no-progress-bar", action="store_true", help="no progress bar (for logs of background runs)")
    p.add_argument("--verbose", type=int, default=0)
    return p.parse_args(argv)


def versions() -> dict:
    from importlib.metadata import version
    out = {"python": platform.python_version()}
    for pkg in ("torch", "stable-baselines3", "gymnasium", "pybullet", "numpy"):
        try:
            out[pkg] = version(pkg)
        except Exception:  # pragma: no cover
            out[pkg] = None
    return out


def hardware() -> dict:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:  # pragma: no cover
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "threads_used": 1, "platform": platform.platform()}


def make_env_fn(env_id, env_kwargs, wrapper_name):
    """A picklable factory for make_vec_env."""
    def factory(**kw):
        import gymnasium as gym
        import envs  # noqa: F401  (registers the ids)
        from agents.wrappers import apply_wrappers
        return apply_wrappers(gym.make(env_id, **kw), wrapper_name)
    return factory


def build_vec_env(env_id, env_kwargs, wrapper, n_envs, seed, normalize, gamma, training=True, stats=None):
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize
    venv = make_vec_env(make_env_fn(env_id, env_kwargs, wrapper), n_envs=n_envs, seed=seed,
                        env_kwargs=env_kwargs, vec_env_cls=DummyVecEnv)
    if normalize is not None:
        if stats is not None:
            venv = VecNormalize.load(str(stats), venv)
            venv.training = training
        else:
            kw = dict(normalize)
            kw.setdefault("gamma", gamma)
            if not training:
                kw.update(training=False, norm_reward=False)
            venv = VecNormalize(venv, **kw)
    return venv


def latest_checkpoint(run_dir: Path):
    """(steps, model zip) of the newest checkpoint in run_dir/checkpoints, or None."""
    best = None
    for p in (run_dir / "checkpoints").glob("rl_model_*_steps.zip"):
        m = re.fullmatch(r"rl_model_(\d+)_steps\.zip", p.name)
        if m and (best is None or int(m.group(1)) > best[0]):
            best = (int(m.group(1)), p)
    return best


def prune_replay_buffers(run_dir: Path) -> None:
    """Delete all but the newest replay-buffer checkpoint."""
    bufs = []
    for p in (run_dir / "checkpoints").glob("rl_model_replay_buffer_*_steps.pkl"):
        m = re.fullmatch(r"rl_model_replay_buffer_(\d+)_steps\.pkl", p.name)
        if m:
            bufs.append((int(m.group(1)), p))
    for _, p in sorted(bufs)[:-1]:
        p.unlink()


def save_checkpoint(model, run_dir: Path, off_policy: bool) -> int:
    ck = run_dir / "checkpoints"
    ck.mkdir(parents=True, exist_ok=True)
    n = int(model.num_timesteps)
    model.save(ck / f"rl_model_{n}_steps.zip")
    vn = model.get_vec_normalize_env()
    if vn is not None:
        vn.save(str(ck / f"rl_model_vecnormalize_{n}_steps.pkl"))
    if off_policy:
        model.save_replay_buffer(ck / f"rl_model_replay_buffer_{n}_steps.pkl")
        prune_replay_buffers(run_dir)
    return n


def _json_default(o):
    try:
        import numpy as np
        if isinstance(o, np.generic):
            return o.item()
        if isinstance(o, np.ndarray):
            return o.tolist()
    except ImportError:  # pragma: no cover
        pass
    return str(o)


def main(argv=None) -> int:
    args = parse_args(argv)
    import torch
    torch.set_num_threads(1)
    import numpy as np
    import stable_baselines3 as sb3
    from stable_baselines3.common.callbacks import BaseCallback, CallbackList, CheckpointCallback, EvalCallback
    from stable_baselines3.common.logger import configure

    import envs  # noqa: F401
    from agents.policy import interface_kwargs

    short = ENV_SHORT.get(args.env, args.env)
    run_dir = Path(args.out) if args.out else Path("runs") / "train" / f"{args.algo}-{short}-s{args.seed}"
    argv_list = list(sys.argv[1:] if argv is None else argv)
    command = "python -m train " + " ".join(shlex.quote(a) for a in argv_list)
    off_policy = args.algo in cfgmod.OFF_POLICY
    algo_cls = getattr(sb3, args.algo.upper())

    if args.resume:
        if not (run_dir / "config.yml").is_file():
            raise SystemExit(f"--resume: {run_dir} holds no run (no config.yml)")
        with open(run_dir / "config.yml") as f:
            cfg = yaml.safe_load(f)
        if (cfg["algo"], cfg["env_id"], cfg["seed"]) != (args.algo, args.env, args.seed):
            raise SystemExit(f"--resume: {run_dir} is a run of {cfg['algo']} on {cfg['env_id']} seed {cfg['seed']}, "
                             f"not {args.algo} on {args.env} seed {args.seed}")
        if args.timesteps is not None:
            cfg["n_timesteps"] = int(args.timesteps)
    else:
        if (run_dir / "config.yml").exists():
            raise SystemExit(f"{run_dir} already holds a run: use --resume to continue it or another --out")
        hp, env_kwargs = cfgmod.load_hyperparams(args.algo, args.env, args.conf_file)
        hp.update(cfgmod.parse_key_values(args.hyperparams, "--hyperparams"))
        env_kwargs.update(cfgmod.parse_key_values(args.env_kwargs, "--env-kwargs"))
        if args.timesteps is not None:
            hp["n_timesteps"] = int(args.timesteps)
        cfg = {"name": run_dir.name, "algo": args.algo, "env_id": args.env, "seed": args.seed,
               "hyperparams": hp, "env_kwargs": env_kwargs}
    hp = cfg["hyperparams"]
    env_kwargs = cfg["env_kwargs"]
    import gymnasium as gym
    probe = gym.make(args.env, **env_kwargs)  # validates the kwargs early (unknown keys raise)
    n_actions = probe.action_space.shape[0]
    probe.close()
    res = cfgmod.resolve(args.algo, dict(hp, n_timesteps=cfg.get("n_timesteps", hp["n_timesteps"])), n_actions)
    total = int(cfg.get("n_timesteps") or res["n_timesteps"])
    cfg.update(n_timesteps=total, n_envs=res["n_envs"], normalize=res["normalize"], env_wrapper=res["env_wrapper"],
               policy=res["policy"], policy_env_kwargs=interface_kwargs(env_kwargs),
               eval_env_kwargs=interface_kwargs(env_kwargs),
               train_env_seeds=[TRAIN_SEED_STRIDE * args.seed + i for i in range(res["n_envs"])],
               eval_env_seed=EVAL_ENV_SEED_OFFSET + args.seed)
    gamma = float(res["algo_kwargs"].get("gamma", 0.99))
    if not 1 <= res["n_envs"] <= TRAIN_SEED_STRIDE:
        raise SystemExit(f"n_envs must be 1..{TRAIN_SEED_STRIDE} (env seeds are {TRAIN_SEED_STRIDE}·seed + i)")

    run_dir.mkdir(parents=True, exist_ok=True)
    with open(run_dir / "config.yml", "w") as f:
        yaml.safe_dump(cfg, f, sort_keys=False)
    with open(run_dir / "command.txt", "a") as f:
        f.write(command + "\n")

    stats = None
    ck = latest_checkpoint(run_dir) if args.resume else None
    if args.resume and ck is None and (run_dir / "model.zip").is_file():
        ck = (None, run_dir / "model.zip")
    if ck is not None and res["normalize"] is not None:
        stats = (ck[1].parent / f"rl_model_vecnormalize_{ck[0]}_steps.pkl") if ck[0] is not None \
            else run_dir / "vecnormalize.pkl"
        if not stats.is_file():
            raise SystemExit(f"--resume: normalization stats {stats} missing")
    venv = build_vec_env(args.env, env_kwargs, res["env_wrapper"], res["n_envs"], TRAIN_SEED_STRIDE * args.seed,
                         res["normalize"], gamma, training=True, stats=stats)
    eval_env = build_vec_env(args.env, cfg["eval_env_kwargs"], res["env_wrapper"], 1, cfg["eval_env_seed"],
                             res["normalize"], gamma, training=False)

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
    model.set_logger(configure(str(run_dir), ["csv", "tensorboard"] + (["stdout"] if args.verbose else [])))
    # tensorboard files land in run_dir too; sb3 names them events.out.tfevents.*

    eval_freq = args.eval_freq or max(total // 20, 1000)
    save_freq = args.save_freq or max(total // 10, 1000)
    n_envs = res["n_envs"]

    class SeededEval(EvalCallback):
        """EvalCallback that reseeds its env before every evaluation: the same episodes each time."""

        def _on_step(self) -> bool:
            if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
                self.eval_env.seed(cfg["eval_env_seed"])
            return super()._on_step()

    class SaveBestStats(BaseCallback):
        def _on_step(self) -> bool:
            vn = self.model.get_vec_normalize_env()
            if vn is not None:
                vn.save(str(run_dir / "best_vecnormalize.pkl"))
            return True

    eval_cb = SeededEval(eval_env, callback_on_new_best=SaveBestStats(), n_eval_episodes=args.eval_episodes,
                         eval_freq=max(eval_freq // n_envs, 1), log_path=str(run_dir),
                         best_model_save_path=str(run_dir / "best"), deterministic=True, verbose=0)
    class PrunedCheckpoint(CheckpointCallback):
        """CheckpointCallback that keeps only the newest replay buffer (each is tens of MB)."""

        def _on_step(self) -> bool:
            ok = super()._on_step()
            if off_policy and self.n_calls % self.save_freq == 0:
                prune_replay_buffers(run_dir)
            return ok

    ck_cb = PrunedCheckpoint(save_freq=max(save_freq // n_envs, 1), save_path=str(run_dir / "checkpoints"),
                               name_prefix="rl_model", save_replay_buffer=off_policy, save_vecnormalize=True)

    # Ctrl-C / SIGTERM: set a flag that a callback turns into a clean stop at the next env step.  An
    # exception raised asynchronously inside the handler could land in a logger's or writer's critical
    # section and leave a lock held (a hang at exit, seen on a loaded machine); a second signal still
    # raises KeyboardInterrupt at once.
    stop = {"signal": None}

    def on_signal(signum, frame):
        if stop["signal"] is not None:
            raise KeyboardInterrupt
        stop["signal"] = signum
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)

    class StopOnSignal(BaseCallback):
        def _on_step(self) -> bool:
            return stop["signal"] is None

    remaining = total - int(model.num_timesteps)
    start_steps = int(model.num_timesteps)
    t0, c0 = time.time(), time.process_time()
    status = "finished"
    try:
        if remaining > 0:
            model.learn(remaining, callback=CallbackList([StopOnSignal(), eval_cb, ck_cb]),
                        reset_num_timesteps=ck is None, progress_bar=not args.no_progress_bar, tb_log_name="tb")
        if stop["signal"] is not None:
            raise KeyboardInterrupt
    except KeyboardInterrupt:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # saving the checkpoint must not be cut short
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        status = "interrupted"
        n = save_checkpoint(model, run_dir, off_policy)
        print(f"\ninterrupted: checkpoint saved at {n} steps in {run_dir / 'checkpoints'}; "
              f"continue with the same command plus --resume", flush=True)
    wall, cpu = time.time() - t0, time.process_time() - c0
    steps = int(model.num_timesteps) - start_steps

    if status == "finished":
        model.save(run_dir / "model.zip")
        vn = model.get_vec_normalize_env()
        if vn is not None:
            vn.save(str(run_dir / "vecnormalize.pkl"))
        if (run_dir / "best" / "best_model.zip").is_file():
            os.replace(run_dir / "best" / "best_model.zip", run_dir / "best_model.zip")
    if (run_dir / "best").is_dir() and not any((run_dir / "best").iterdir()):
        (run_dir / "best").rmdir()

    info_path = run_dir / "run.json"
    info = json.loads(info_path.read_text()) if info_path.is_file() else {"sessions": []}
    info["sessions"].append({"command": command, "start_utc": datetime.datetime.fromtimestamp(
        t0, datetime.timezone.utc).isoformat(timespec="seconds"), "wall_time_s": round(wall, 2),
        "cpu_time_s": round(cpu, 2), "env_steps": steps, "status": status})
    tot_wall = sum(s["wall_time_s"] for s in info["sessions"])
    tot_steps = sum(s["env_steps"] for s in info["sessions"])
    tot_cpu = sum(s.get("cpu_time_s", 0.0) for s in info["sessions"])
    info.update(algo=args.algo, env_id=args.env, seed=args.seed, status=status, num_timesteps=int(model.num_timesteps),
                total_timesteps=total, wall_time_s=round(tot_wall, 2),
                env_steps_per_s=round(tot_steps / tot_wall, 1) if tot_wall > 0 else None,
                cpu_time_s=round(tot_cpu, 2),
                env_steps_per_cpu_s=round(tot_steps / tot_cpu, 1) if tot_cpu > 0 else None,
                load_avg_at_end=[round(x, 2) for x in os.getloadavg()],
                versions=versions(), hardware=hardware())
    try:
        ev = np.load(run_dir / "evaluations.npz")
        info["last_eval_mean_reward"] = float(ev["results"][-1].mean())
        info["best_eval_mean_reward"] = float(ev["results"].mean(axis=1).max())
    except (OSError, KeyError, IndexError):
        pass
    tmp = info_path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(info, indent=1, default=_json_default) + "\n")
    os.replace(tmp, info_path)  # atomic: an interrupted write never leaves half a run.json
    venv.close()
    eval_env.close()
    print(f"{status}: {run_dir} {int(model.num_timesteps)} steps, {wall:.1f} s this session, "
          f"{steps / max(wall, 1e-9):.0f} env steps/s", flush=True)
    return 0 if status == "finished" else 130


if __name__ == "__main__":
    sys.exit(main())
