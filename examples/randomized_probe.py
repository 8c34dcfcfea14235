"""How a committed pendulum agent fares on the randomized training distribution, one part of it at a time.

``python examples/randomized_probe.py AGENT [PARTS]``: 12 episodes (20 s, random starts, env seeds
7000-7011) of ``DoublePendulumBalance-v0`` at the agent's control rate with ``randomize=`` the shipped
pendulum ranges (agents/hyperparams/randomized/sac.yml) restricted to PARTS (comma-separated top-level
keys, e.g. ``plant`` or ``action_delay_s,torque_lag_s``; ``none``: the nominal task; default: all).
Prints the episodes balanced (off the stop and |θv| < 45° over the last 10 s, the episode run to its end).
A quick feasibility check of a training distribution, not an evaluation (those are ``python -m eval``'s).
"""
import math
import sys

import gymnasium as gym
import numpy as np
import yaml

import agents
import envs  # noqa: F401  (registers the ids)

ENV = "DoublePendulumBalance-v0"


def main(argv):
    name = argv[0]
    parts = argv[1] if len(argv) > 1 else None
    spec = yaml.safe_load(open("agents/hyperparams/randomized/sac.yml"))[ENV]["env_kwargs"]["randomize"]
    if parts == "none":
        spec = None
    elif parts:
        spec = {k: v for k, v in spec.items() if k in parts.split(",")}
    pol = agents.load(name)
    env = gym.make(ENV, randomize=spec, **pol.env_kwargs)
    steps = int(round(20.0 * float(pol.env_kwargs.get("control_hz", 200.0))))
    ok = 0
    for ep in range(12):
        obs, info = env.reset(seed=7000 + ep)
        good, state = True, None      # a recurrent agent's LSTM state, fresh each episode (None for MLP agents)
        for t in range(steps):
            a, state = pol.predict(obs[None], state=state, episode_start=np.array([t == 0]), deterministic=True)
            obs, r, term, trunc, info = env.step(a[0])
            if t >= steps // 2 and (info["on_stop"] or abs(info["theta_v"]) > math.radians(45)):
                good = False
            if term or trunc:
                break
        ok += good and not term
    print(f"{name} randomize={parts or 'all'}: {ok}/12 balanced")


if __name__ == "__main__":
    main(sys.argv[1:])
