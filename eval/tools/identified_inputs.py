"""``python -m eval.tools.identified_inputs``: what an agent with :class:`agents.wrappers.IdentifiedPlant` is fed.

An IdentifiedPlant agent (the pure recipe ``agents/hyperparams/randomized/sac-hist-1f-id.yml``) appends the plant
scales its baseline's online identification has chosen, minus 1, to every observation; its network sees them after
the frozen observation normalization of training (VecNormalize: (x − mean) / std, clipped at ± clip).  The tool
prints, per agent:

* the normalization's std of each appended value, and how many stds a scale 0.1 off nominal (one step of the
  candidates' grid) enters the network as: the inputs' scale the network learned on;
* per condition (the nominal task and the measurement noise 0.001 rad, 0.01 rad/s, the robustness suite's smallest;
  ``--noise`` sets it), over ``--episodes`` episodes from the tuning seeds 3000, 3001, ... (never the evaluation
  seeds of ``eval/seeds.json``): the fraction of steps on which the identification is off the nominal candidate, and
  how many episodes end upright (|θ1 − 90°| < 9.5° over the last 10 s of a 15 s episode, the suite's balanced band
  without its stop margin).

It answers why such an agent can lose conditions whose plant is nominal: when noise moves the identification off
the nominal candidate, the network gets inputs many training stds away from what it mostly saw.
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

__all__ = ["IdentifiedInputsError", "feature_scales", "episode_stats", "main"]

TUNING_SEED = 3000
UPRIGHT_DEG = 9.5


class IdentifiedInputsError(ValueError):
    """A bad argument (names it)."""


def _observer(policy):
    if getattr(policy, "observer", None) is None:
        raise IdentifiedInputsError(f"{policy.name} has no agents.wrappers.IdentifiedPlant in its env_wrapper spec")
    return policy.observer


def feature_scales(policy) -> np.ndarray:
    """The normalization std of each appended value of the agent's current observation, ``(k,)`` (ones without
    normalization)."""
    from agents.wrappers import IdentifiedPlant
    k = IdentifiedPlant.n_features(_observer(policy))
    d = policy.obs_dim
    if policy._mean is None:
        return np.ones(k)
    return np.asarray(policy._std[d:d + k], dtype=np.float64)


def episode_stats(policy, env_kwargs: dict, episodes: int, seconds: float = 15.0) -> tuple[float, int]:
    """(mean fraction of steps off the nominal candidate, episodes upright over their last 10 s) for the agent on
    ``env_kwargs`` (its own control rate), ``episodes`` episodes from the tuning seeds."""
    from envs.episode import PENDULUM_ID, make_env
    _observer(policy)
    kw = {"engine": "analytic", **policy.env_kwargs, "episode_s": seconds, **env_kwargs}
    off, upright = [], 0
    for i in range(episodes):
        env = make_env(PENDULUM_ID, kw)
        o, _ = env.reset(seed=TUNING_SEED + i)
        n_judged = int(round(10.0 / env.unwrapped.dt))
        state, k, dev = None, 0, []
        for t in range(env.unwrapped.max_steps):
            a, state = policy.predict(o, state, episode_start=(t == 0))
            k += int(np.asarray(state.controller.model)[0] != state.controller.start_model)
            o, _, te, tr, _ = env.step(a)
            dev.append(abs(np.degrees(o[0]) - 90.0))
            if te or tr:
                break
        off.append(k / (t + 1))
        upright += int(len(dev) >= n_judged and max(dev[-n_judged:]) < UPRIGHT_DEG)
    return float(np.mean(off)), upright


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m eval.tools.identified_inputs", description=__doc__.split("\n\n")[0])
    ap.add_argument("agents", nargs="+", help="agent names (agents/trained/manifest.json) or a group")
    ap.add_argument("--episodes", type=int, default=5, help="episodes per condition (tuning seeds 3000, ...)")
    ap.add_argument("--noise", type=float, nargs=2, default=(0.001, 0.01), metavar=("ANGLE", "RATE"),
                    help="the noisy condition's std, rad and rad/s")
    args = ap.parse_args(argv)
    import agents
    t0 = time.process_time()
    try:
        if args.episodes < 1:
            raise IdentifiedInputsError(f"--episodes must be >= 1, got {args.episodes}")
        if min(args.noise) < 0:
            raise IdentifiedInputsError(f"--noise must be >= 0, got {args.noise}")
        groups = agents.groups()
        names = [m for a in args.agents for m in (groups[a] if a in groups else [a])]
        unknown = [n for n in names if n not in agents.names()]
        if unknown:
            raise IdentifiedInputsError(f"unknown agent(s) {unknown}")
        print("| agent | std of the appended values | a 0.1 step in stds | nominal: off-nominal, upright | "
              f"noise {args.noise[0]:g} rad, {args.noise[1]:g} rad/s: off-nominal, upright |")
        print("|---|---|---|---|---|")
        for name in names:
            pol = agents.load(name)
            std = feature_scales(pol)
            cells = []
            for kw in ({}, {"obs_noise": tuple(args.noise)}):
                off, up = episode_stats(pol, kw, args.episodes)
                cells.append(f"{off:.2f}, {up}/{args.episodes}")
            print(f"| {name} | {' '.join(f'{s:.3f}' for s in std)} | {' '.join(f'{0.1 / s:.0f}' for s in std)} | "
                  f"{cells[0]} | {cells[1]} |")
    except IdentifiedInputsError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"\n{len(names)} agent(s), {time.process_time() - t0:.1f} CPU s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
