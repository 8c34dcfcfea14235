"""Speed benchmark: env.step throughput against a bare engine loop, per engine, and Acrobot-v1.

``python -m eval.tools.bench_envs [--seconds S] [--repeats R] [--control-hz HZ] [--engines pybullet,mujoco]
[--integrator RK4|Euler|implicitfast]``

For each engine and environment, in one process (one core), interleaved and repeated so
that machine noise hits all alike (the best of R repeats is kept):

* ``env``: ``gym.make(id, engine=...).step`` with random actions (the user's view,
  wrappers included) and the unwrapped env's step;
* ``bare``: a bare loop of the same engine on the same model doing the work the env's
  physics must do: per control step, ``n_sub`` times (set all joint torques, read the
  disturbance joint, one physics step), then one read of all joint states.  (MuJoCo with
  no servo joint: set the torques once and ``mj_step(m, d, n_sub)``, as the env does);
* ``acrobot``: Gymnasium's ``Acrobot-v1`` ``step`` with random actions.

Prints steps/s, the ratios env/bare (target >= 0.8) and env/acrobot, MuJoCo's env
steps/s against PyBullet's (same env id, same run), and a final JSON line.  The
machine may be shared: only the ratios measured side by side mean anything.
"""
from __future__ import annotations

import argparse
import json
import platform
import time

import gymnasium as gym
import numpy as np

import envs
from envs.engines import ENGINES

__all__ = ["main"]


def _rate(fn, seconds: float) -> float:
    n, t0 = 0, time.process_time()
    while True:
        for _ in range(200):
            fn()
        n += 200
        dt = time.process_time() - t0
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


def _bare_pybullet(u):
    import pybullet as pb
    w = u.world
    cid, body, joints, n_sub, dj = w.cid, w.body, w.joints, u.n_sub, u.disturbance_joint
    tau = [0.0] * len(joints)

    def step():
        for _ in range(n_sub):
            pb.setJointMotorControlArray(body, joints, pb.TORQUE_CONTROL, forces=tau, physicsClientId=cid)
            if dj is not None:
                pb.getJointState(body, dj, physicsClientId=cid)
            pb.stepSimulation(physicsClientId=cid)
        pb.getJointStates(body, joints, physicsClientId=cid)
    return step


def _bare_mujoco(u):
    import mujoco
    w = u.world
    m, d, n_sub, dj = w.model, w.data, u.n_sub, u.disturbance_joint
    qpos, qvel, qfrc = d.qpos, d.qvel, d.qfrc_applied
    tau = [0.0] * w.n
    mj_step = mujoco.mj_step

    def step():
        if dj is None:
            qfrc[:] = tau
            mj_step(m, d, n_sub)
        else:
            for _ in range(n_sub):
                qfrc[:] = tau
                float(qpos[dj]), float(qvel[dj])
                mj_step(m, d)
        qpos.tolist(), qvel.tolist()
    return step


def _bare_stepper(env_id: str, kwargs):
    u = gym.make(env_id, **kwargs).unwrapped
    u.reset(seed=0)
    return (_bare_mujoco(u) if u.engine == "mujoco" else _bare_pybullet(u)), u


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(prog="python -m eval.tools.bench_envs", description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=1.5, help="measuring time per contender per repeat")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--control-hz", type=float, default=200.0,
                    help="the envs' control rate (physics stays at 1 kHz): 200 (default) is 5 sub-steps a step")
    ap.add_argument("--engines", default=",".join(ENGINES), help="comma-separated: pybullet,mujoco")
    ap.add_argument("--integrator", default=None, help="MuJoCo's integrator (default: the env's, RK4)")
    args = ap.parse_args(argv)
    engines = [e.strip() for e in args.engines.split(",") if e.strip()]
    for e in engines:
        if e not in ENGINES:
            ap.error(f"unknown engine {e!r}; valid: {list(ENGINES)}")
    acro = gym.make("Acrobot-v1")
    acro_step = _env_stepper(acro)
    out = {"control_hz": args.control_hz, "mujoco_integrator": args.integrator or "RK4", "machine": platform.processor() or platform.machine(),
           "python": platform.python_version(), "envs": {}}
    for env_id in envs.ENV_IDS:
        contenders, keep = {"acrobot": acro_step}, []
        for eng in engines:
            kw = {"control_hz": args.control_hz, "engine": eng}
            if eng == "mujoco" and args.integrator is not None:
                kw["integrator"] = args.integrator
            made, raw = gym.make(env_id, **kw), gym.make(env_id, **kw).unwrapped
            bare, u = _bare_stepper(env_id, kw)
            contenders.update({f"{eng}/env": _env_stepper(made), f"{eng}/env_unwrapped": _env_stepper(raw),
                               f"{eng}/bare": bare})
            keep += [made, raw, u]
        best = {k: 0.0 for k in contenders}
        for _ in range(args.repeats):
            for k, fn in contenders.items():
                best[k] = max(best[k], _rate(fn, args.seconds))
        res = {k: round(v) for k, v in best.items()}
        for eng in engines:
            res[f"{eng}/env_over_bare"] = round(best[f"{eng}/env"] / best[f"{eng}/bare"], 3)
            res[f"{eng}/env_unwrapped_over_bare"] = round(best[f"{eng}/env_unwrapped"] / best[f"{eng}/bare"], 3)
            res[f"{eng}/env_over_acrobot"] = round(best[f"{eng}/env"] / best["acrobot"], 3)
            print(f"{env_id:26s} {eng:8s} env {best[f'{eng}/env']:8.0f} steps/s (unwrapped "
                  f"{best[f'{eng}/env_unwrapped']:8.0f})  bare {best[f'{eng}/bare']:8.0f}  |  env/bare "
                  f"{res[f'{eng}/env_over_bare']:.2f} (unwrapped {res[f'{eng}/env_unwrapped_over_bare']:.2f}, "
                  f"target >= 0.8)  env/Acrobot-v1 {res[f'{eng}/env_over_acrobot']:.2f}")
        if {"pybullet", "mujoco"} <= set(engines):
            res["mujoco_over_pybullet"] = round(best["mujoco/env"] / best["pybullet/env"], 3)
            print(f"{env_id:26s} MuJoCo env / PyBullet env {res['mujoco_over_pybullet']:.2f}  "
                  f"(Acrobot-v1 {best['acrobot']:.0f} steps/s)")
        res["physics_substeps"] = keep[-1].n_sub
        out["envs"][env_id] = res
        for e in keep:
            e.close()
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
