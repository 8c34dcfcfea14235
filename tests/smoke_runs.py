"""The smoke-suite runs that several test files read (their fixtures are in tests/conftest.py, session-scoped,
so the runs are made once per test session, on one worker): the ``python -m eval`` command's own entry, run
in the test's process (:func:`tests.cli.run_here`; the 2-worker run's spawned workers start fresh), with
throw-away agents for the agent path.

The agents are untrained PPO models saved in a temporary folder with their own manifest
(``--agents-manifest``) and their own group ``fake-ppo`` and names, so that they neither clash with nor depend
on the committed agents whether a user manifest replaces the committed one or is added to it.
"""
from __future__ import annotations

import hashlib
import json
from pathlib import Path

from tests.cli import ROOT, eval_here

__all__ = ["ROOT", "SMOKE_CONTROLLERS", "sha256_of", "make_fake_agents", "run_smoke"]

#: the smoke runs' controllers: two baselines, zero, and the throw-away agents of :func:`make_fake_agents`
SMOKE_CONTROLLERS = ["dip-hybrid", "zero", "arm-mvc", "fake-ppo"]


def sha256_of(p):
    return hashlib.sha256(Path(p).read_bytes()).hexdigest()


class _NoOptimizer:
    """The optimizer of an agent that is saved untrained: it holds nothing (its saved state: ``{}``).  torch's
    first real optimizer in a process imports ``torch._dynamo`` (2.3 CPU s, measured), which nothing else of
    the smoke runs' tests needs: the evaluation loads agents without their optimizers
    (:func:`agents.inference.load_model`)."""

    def __init__(self, params, **kwargs):
        del params, kwargs

    def state_dict(self) -> dict:
        return {}


def make_fake_agents(d: Path) -> Path:
    """Untrained PPO agents (group ``fake-ppo``: two seeds on the pendulum, one on the arm) and their
    ``manifest.json`` in the folder ``d``; returns ``d``.

    Each is stable-baselines3's PPO, built and saved as ``PPO("MlpPolicy", env, seed=s, ...)`` would be, with the
    same weights (the optimizer is built after them and draws nothing: ``policy.pth`` byte for byte) and the same
    saved data (but the object addresses in its printed reprs), with a policy optimizer that holds nothing
    (:class:`_NoOptimizer`; its saved state is empty): the evaluation never reads it."""
    import gymnasium as gym
    from stable_baselines3 import PPO
    import envs  # noqa: F401  (registers the tasks)
    entries = {}
    for env_id, short, seeds in (("DoublePendulumBalance-v0", "dip", (0, 1)), ("TwoLinkArmTracking-v0", "arm", (0,))):
        env = gym.make(env_id)
        for s in seeds:
            name = f"fake-ppo-{short}-s{s}"
            model = PPO("MlpPolicy", env, seed=s, n_steps=64, batch_size=64, policy_kwargs={"net_arch": [16]},
                        device="cpu", _init_setup_model=False)
            model.policy_kwargs["optimizer_class"] = _NoOptimizer
            model._setup_model()          # what PPO(...) runs last, the policy's optimizer the inert one
            del model.policy_kwargs["optimizer_class"]   # the saved data as PPO(...)'s
            model.save(d / f"{name}.zip")
            entries[name] = {"env_id": env_id, "algo": "ppo", "group": "fake-ppo", "seed": s, "env_kwargs": {},
                             "files": {"model": {"path": f"{name}.zip", "sha256": sha256_of(d / f"{name}.zip")}}}
        env.close()
    (d / "manifest.json").write_text(json.dumps({"agents": entries}))
    return d


def run_smoke(out: Path, man: Path) -> dict:
    """The smoke suite run three ways into the folder ``out`` (``man``: the fake agents' manifest): ``a`` on 2 workers with plots and GIFs (the
    report the browser test opens), ``b`` on 1 worker without plots (the same command otherwise), and
    ``pybullet``: the single-env path on PyBullet (gym.make's default engine), the baselines only.
    Returns each run's results.json by key, and ``dir``, the folder holding the runs."""
    runs = {}
    for key, workers, extra in (("a", 2, []), ("b", 1, ["--no-plots"])):
        p = eval_here("--suite", "smoke", "--out", out / key, "--workers", workers, "--controllers",
                      *SMOKE_CONTROLLERS, "--agents-manifest", man, "--quiet", *extra)
        assert p.returncode == 0, p.stderr[-3000:]
        runs[key] = json.loads((out / key / "results.json").read_text())
    p = eval_here("--suite", "smoke", "--out", out / "pybullet", "--workers", 1, "--controllers", "dip-hybrid", "zero",
                  "arm-mvc", "--engine", "pybullet", "--no-plots", "--quiet")
    assert p.returncode == 0, p.stderr[-3000:]
    runs["pybullet"] = json.loads((out / "pybullet" / "results.json").read_text())
    runs["dir"] = out
    return runs
