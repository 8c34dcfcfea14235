"""Training throughput, single envs against the batched env: ``python -m train.bench``.

Usage::

    python -m train.bench [--algo ppo] [--env TwoLinkArmTracking-v0] [--conf-file agents/hyperparams/tuned/ppo.yml]
        [--timesteps 16384] [--repeats 2] [--quiet]

Builds the training of ``python -m train`` for the recipe (its hyperparameters, wrappers, ``n_envs``,
VecNormalize; no periodic evaluation, no checkpoints) three ways -- ``n_envs`` single PyBullet envs in a
DummyVecEnv (what ``python -m train`` runs by default on the recipe), single analytic envs, and the batched env
(:class:`train.vec_env.BatchedVecEnv` on :mod:`envs.vector`) -- and runs ``model.learn(timesteps)`` on each, the
three interleaved, ``repeats`` times after a warm-up learn() of one rollout each (numba loads the vector env's
loops from its cache, or compiles them, at their first call), on one core (torch one thread).  Times are CPU seconds
(``time.process_time``, less distorted by other load than wall time); each row is its best repeat.

Per row: env steps per CPU second, and where the time goes -- ``env``: the VecEnv's ``step`` (VecNormalize and
everything below it: the envs, the wrappers, SB3's autoreset), ``update``: the algorithm's ``train()`` (PPO's
epochs of gradient steps), ``rest``: the rollout collection around the env (the policy's forward pass, the
rollout buffer, callbacks).  Then the ratios against the single PyBullet envs, and, for the batched env alone, the
cost of :class:`BatchedVecEnv`'s own Python (its infos list and episode statistics) per step, apart from the
vector env stack below it.
"""
from __future__ import annotations

import argparse
import sys
import time

from stable_baselines3.common.vec_env import VecEnvWrapper

from envs.progress import progress_bar

__all__ = ["MODES", "bench_mode", "adapter_overhead", "main"]

#: (label, vec, engine)
MODES = (("single pybullet", "single", "pybullet"), ("single analytic", "single", "analytic"),
         ("batched analytic", "batched", "analytic"))


class _TimedVecEnv(VecEnvWrapper):
    """CPU time spent in the wrapped VecEnv's ``reset`` and ``step``."""

    def __init__(self, venv):
        super().__init__(venv)
        self.cpu = 0.0

    def reset(self):
        c = time.process_time()
        out = self.venv.reset()
        self.cpu += time.process_time() - c
        return out

    def step_wait(self):
        c = time.process_time()
        out = self.venv.step_wait()
        self.cpu += time.process_time() - c
        return out

    def step_async(self, actions):
        c = time.process_time()
        self.venv.step_async(actions)
        self.cpu += time.process_time() - c


def _recipe(algo: str, env_id: str, conf_file: str | None):
    import gymnasium as gym
    import envs  # noqa: F401
    from . import config as cfgmod
    hp, env_kwargs = cfgmod.load_hyperparams(algo, env_id, conf_file)
    probe = gym.make(env_id, **env_kwargs)
    n_actions = probe.action_space.shape[0]
    probe.close()
    return cfgmod.resolve(algo, hp, n_actions), env_kwargs


def bench_mode(algo: str, env_id: str, conf_file: str | None, vec: str, engine: str, timesteps: int,
               seed: int = 0) -> dict:
    """One ``model.learn(timesteps)`` of the recipe on ``vec`` envs of ``engine``: steps, CPU s, env and update CPU s."""
    import torch
    from agents.algos import algo_class
    from .run import TRAIN_SEED_STRIDE, build_vec_env
    torch.set_num_threads(1)
    res, env_kwargs = _recipe(algo, env_id, conf_file)
    env_kwargs = dict(env_kwargs, engine=engine)
    gamma = float(res["algo_kwargs"].get("gamma", 0.99))
    venv = _TimedVecEnv(build_vec_env(env_id, env_kwargs, res["env_wrapper"], res["n_envs"],
                                      TRAIN_SEED_STRIDE * seed, res["normalize"], gamma, vec=vec))
    model = algo_class(algo)(res["policy"], venv, seed=seed, device="cpu", verbose=0, **res["algo_kwargs"])
    update = {"cpu": 0.0}
    inner_train = model.train

    def timed_train():
        c = time.process_time()
        inner_train()
        update["cpu"] += time.process_time() - c
    model.train = timed_train
    venv.cpu = 0.0
    c0 = time.process_time()
    model.learn(timesteps)
    cpu = time.process_time() - c0
    venv.close()
    return {"steps": int(model.num_timesteps), "cpu_s": cpu, "env_s": venv.cpu, "update_s": update["cpu"]}


def adapter_overhead(env_id: str, env_kwargs: dict, wrapper, n_envs: int, steps: int = 4000) -> dict:
    """CPU µs per step of :class:`BatchedVecEnv` itself (infos list, episode statistics, the partial reset's
    call), apart from the vector env stack below it, under random actions."""
    import numpy as np
    from gymnasium.vector import VectorWrapper
    from .vec_env import make_batched_vec_env

    class Timed(VectorWrapper):
        cpu = 0.0

        def step(self, actions):
            c = time.process_time()
            out = self.env.step(actions)
            Timed.cpu += time.process_time() - c
            return out

        def reset(self, *, seed=None, options=None):
            c = time.process_time()
            out = self.env.reset(seed=seed, options=options)
            Timed.cpu += time.process_time() - c
            return out

    b = make_batched_vec_env(env_id, dict(env_kwargs, engine="analytic"), wrapper, n_envs, 0)
    b.venv = Timed(b.venv)
    b.reset()
    rng = np.random.default_rng(0)
    acts = rng.uniform(-1, 1, (steps, n_envs) + b.action_space.shape).astype(np.float32)
    Timed.cpu = 0.0
    c0 = time.process_time()
    for a in acts:
        b.step_async(a)
        b.step_wait()
    total = time.process_time() - c0
    b.close()
    return {"total_us": 1e6 * total / steps, "stack_us": 1e6 * Timed.cpu / steps,
            "adapter_us": 1e6 * (total - Timed.cpu) / steps}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m train.bench", description=__doc__.split("\n\n")[0])
    p.add_argument("--algo", default="ppo")
    p.add_argument("--env", default="TwoLinkArmTracking-v0")
    p.add_argument("--conf-file", default="agents/hyperparams/tuned/ppo.yml")
    p.add_argument("--timesteps", type=int, default=16384, help="env steps per learn() (default 16384)")
    p.add_argument("--repeats", type=int, default=2, help="repeats of each mode, interleaved (default 2)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    a = p.parse_args(argv)
    if a.timesteps < 1 or a.repeats < 1:
        p.error("--timesteps and --repeats must be >= 1")
    best: dict[str, dict] = {}
    for label, vec, engine in MODES:  # warm-up: numba's first call of the vector env's loops, once per process
        bench_mode(a.algo, a.env, a.conf_file, vec, engine, 1)
    bar = progress_bar(a.repeats * len(MODES), "bench-train", unit="learn", quiet=a.quiet)  # envs.progress
    say = print if bar.disable else (lambda line: bar.write(line, file=sys.stdout))
    for r in range(a.repeats):
        for label, vec, engine in MODES:
            m = bench_mode(a.algo, a.env, a.conf_file, vec, engine, a.timesteps)
            if label not in best or m["cpu_s"] < best[label]["cpu_s"]:
                best[label] = m
            bar.update()
            say(f"  repeat {r + 1}: {label}: {m['steps'] / m['cpu_s']:.0f} env steps/CPU s")
    bar.close()
    res, env_kwargs = _recipe(a.algo, a.env, a.conf_file)
    print(f"\n{a.algo} on {a.env}, {a.conf_file}: n_envs {res['n_envs']}, {best[MODES[0][0]]['steps']} env steps a "
          f"learn(), best of {a.repeats}, one core, CPU time\n")
    print("| VecEnv | env steps/s | × single pybullet | env | update | rest | env µs/step |")
    print("|---|---|---|---|---|---|---|")
    ref = best[MODES[0][0]]["steps"] / best[MODES[0][0]]["cpu_s"]
    for label, _, _ in MODES:
        m = best[label]
        sps = m["steps"] / m["cpu_s"]
        rest = m["cpu_s"] - m["env_s"] - m["update_s"]
        print(f"| {label} | {sps:,.0f} | {sps / ref:.2f} | {m['env_s'] / m['cpu_s']:.0%} | "
              f"{m['update_s'] / m['cpu_s']:.0%} | {rest / m['cpu_s']:.0%} | {1e6 * m['env_s'] / m['steps']:.1f} |")
    s, b = best[MODES[0][0]], best[MODES[2][0]]
    print(f"\nenv time per env step: single pybullet {1e6 * s['env_s'] / s['steps']:.1f} µs, batched "
          f"{1e6 * b['env_s'] / b['steps']:.1f} µs ({s['env_s'] / s['steps'] / (b['env_s'] / b['steps']):.1f}× less); "
          f"learner time (update + rest) per env step: {1e6 * (s['cpu_s'] - s['env_s']) / s['steps']:.1f} µs and "
          f"{1e6 * (b['cpu_s'] - b['env_s']) / b['steps']:.1f} µs")
    ov = adapter_overhead(a.env, env_kwargs, res["env_wrapper"], res["n_envs"])
    print(f"BatchedVecEnv's own Python: {ov['adapter_us']:.1f} µs per VecEnv step of {res['n_envs']} envs "
          f"(the vector env stack below it {ov['stack_us']:.1f} µs; random actions)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
