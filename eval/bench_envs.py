"""Speed benchmark: env.step throughput against a bare PyBullet loop and Acrobot-v1.

``python -m eval.bench_envs [--seconds S] [--repeats R] [--control-hz HZ]``

For each environment, in one process (one core), interleaved and repeated so that
machine noise hits all alike (the best of R repeats is kept):

* ``env``: ``gym.make(id).step`` with random actions (the user's view, wrappers
  included) and the unwrapped env's step;
* ``bare``: a bare PyBullet loop on the same body doing the same work the env's
  physics must do: per control step, ``n_sub`` times (set all joint torques, read
  the disturbance joint, ``stepSimulation``), then one read of all joint states;
* ``acrobot``: Gymnasium's ``Acrobot-v1`` ``step`` with random actions.

Prints steps/s, the ratios env/bare (target ≥ 0.75) and env/acrobot (target ≥ 1.5),
and a final JSON line.
"""
from __future__ import annotations

import argparse
import json
import platform
import time

import gymnasium as gym
import numpy as np
import pybullet as pb

import envs


def _rate(fn, seconds: float) -> float:
    n, t0 = 0, time.perf_counter()
    while True:
        for _ in range(200):
            fn()
        n += 200
        dt = time.perf_counter() - t0
        if dt >= seconds:
            return n / dt


def _env_stepper(env):
    rng = np.random.default_rng(0)
    if isinstance(env.action_space, gym.spaces.Discrete):
        actions = [int(a) for a in rng.integers(0, env.action_space.n, 4096)]
    else:
        actions = rng.uniform(-0.2, 0.2, (4096,) + env.action_space.shape).astype(np.float32)
    state = {"i": 0}
    env.reset(seed=0)

    def step():
        i = state["i"] = (state["i"] + 1) % len(actions)
        _, _, term, trunc, _ = env.step(actions[i])
        if term or trunc:
            env.reset()
    return step


def _bare_stepper(env_id: str, kwargs):
    u = gym.make(env_id, **kwargs).unwrapped
    u.reset(seed=0)
    w = u.world
    cid, body, joints, n_sub = w.client._client, w.body, w.joints, u.n_sub
    dj = u.disturbance_joint
    tau = [0.0] * len(joints)

    def step():
        for _ in range(n_sub):
            pb.setJointMotorControlArray(body, joints, pb.TORQUE_CONTROL, forces=tau, physicsClientId=cid)
            if dj is not None:
                pb.getJointState(body, dj, physicsClientId=cid)
            pb.stepSimulation(physicsClientId=cid)
        pb.getJointStates(body, joints, physicsClientId=cid)
    return step, u


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=1.5, help="measuring time per contender per repeat")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--control-hz", type=float, default=200.0,
                    help="the envs' control rate (physics stays at 1 kHz): 200 (default) is 5 sub-steps a step")
    args = ap.parse_args(argv)
    kw = {"control_hz": args.control_hz}
    acro = gym.make("Acrobot-v1")
    acro_step = _env_stepper(acro)
    out = {"control_hz": args.control_hz, "machine": platform.processor() or platform.machine(), "python": platform.python_version(),
           "pybullet": pb.getAPIVersion(), "envs": {}}
    for env_id in envs.ENV_IDS:
        made = gym.make(env_id, **kw)
        raw = gym.make(env_id, **kw).unwrapped
        bare, keep = _bare_stepper(env_id, kw)
        contenders = {"env": _env_stepper(made), "env_unwrapped": _env_stepper(raw), "bare": bare,
                      "acrobot": acro_step}
        best = {k: 0.0 for k in contenders}
        for _ in range(args.repeats):
            for k, fn in contenders.items():
                best[k] = max(best[k], _rate(fn, args.seconds))
        res = {k: round(v) for k, v in best.items()}
        res["env_over_bare"] = round(best["env"] / best["bare"], 3)
        res["env_unwrapped_over_bare"] = round(best["env_unwrapped"] / best["bare"], 3)
        res["env_over_acrobot"] = round(best["env"] / best["acrobot"], 3)
        res["physics_substeps"] = keep.n_sub
        out["envs"][env_id] = res
        print(f"{env_id:28s} env {best['env']:8.0f} steps/s (unwrapped {best['env_unwrapped']:8.0f})  "
              f"bare PyBullet {best['bare']:8.0f}  Acrobot-v1 {best['acrobot']:8.0f}  |  "
              f"env/bare {res['env_over_bare']:.2f} (unwrapped {res['env_unwrapped_over_bare']:.2f}, target >= 0.75)  "
              f"env/Acrobot {res['env_over_acrobot']:.2f} (target >= 1.5)")
        for e in (made, raw, keep):
            e.close()
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
