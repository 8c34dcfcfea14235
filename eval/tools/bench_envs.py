"""Speed benchmark: env.step throughput against a bare engine loop, per engine, and Acrobot-v1.

``python -m eval.tools.bench_envs [--seconds S] [--repeats R] [--control-hz HZ] [--engines pybullet,mujoco,analytic]
[--integrator RK4|Euler|implicitfast] [--vector-sizes 1,16,64,256,1024]``

For each engine and environment, in one process (one core), interleaved and repeated so
that machine noise hits all alike (the best of R repeats is kept):

* ``env``: ``gym.make(id, engine=...).step`` with random actions (the user's view,
  wrappers included) and the unwrapped env's step;
* ``bare``: a bare loop of the same engine on the same model doing the work the env's
  physics must do: per control step, ``n_sub`` times (set all joint torques, read the
  disturbance joint, one physics step), then one read of all joint states.  (MuJoCo with
  no servo joint: set the torques once and ``mj_step(m, d, n_sub)``, as the env does);
* ``acrobot``: Gymnasium's ``Acrobot-v1`` ``step`` with random actions;
* ``vector/N``: the vector env (:mod:`envs.vector`, the analytic engine) stepped with random
  actions, N envs at once on one core, counted in control steps (N per batch step), against
  the single PyBullet env of the same run (``vector_over_pybullet``, target >= 10 at N = 256);
  then the kernel alone (:func:`envs.engines.analytic.control_step` over 1024 envs) in ns per
  env and physics sub-step, the flops one sub-step costs (:data:`FLOPS_PER_SUBSTEP`, counted
  from the kernel's code) and the rate they run at, against this core's rate on independent
  multiply-adds (the physical limit of scalar code, measured in the same run).

Prints steps/s, the ratios env/bare (target >= 0.8) and env/acrobot, MuJoCo's env
steps/s against PyBullet's (same env id, same run), and a final JSON line.  The
machine may be shared: only the ratios measured side by side mean anything.
"""
from __future__ import annotations

import argparse
import json
import platform
import sys
import time

import gymnasium as gym
import numpy as np

import envs
from envs.engines import ENGINES
from envs.progress import progress_bar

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


def _bare_analytic(u):
    w = u.world
    tau = [0.0] * len(u.actuated)

    def step():
        w.control_step(tau, 0.0)
        w.state_lists()
    return step


def _bare_stepper(env_id: str, kwargs):
    u = gym.make(env_id, **kwargs).unwrapped
    u.reset(seed=0)
    bare = {"mujoco": _bare_mujoco, "analytic": _bare_analytic}.get(u.engine, _bare_pybullet)
    return bare(u), u


# flops of one physics sub-step of the kernel by chain length, counted from envs/engines/analytic.py (a
# sin/cos pair counted as 20, the cost of its polynomial).  3 links, per q̈ evaluation (_accel):
# kinematics, M and the Newton-Euler pass 157, torques 9, M⁻¹ 30, M⁻¹h 15, 3 sin/cos pairs 60 -> ~275; RK4:
# 4 evaluations + 90 for the stage states and the update; the servo law 12 + a pair 20 -> 1222.
# 2 links (the arm without payload, no servo): ~150 an evaluation, 4 x 150 + 60 -> 660.
FLOPS_PER_SUBSTEP = {3: 4 * 275 + 90 + 32, 2: 4 * 150 + 60}


def _vector_stepper(env_id: str, n: int, control_hz: float, randomize=None):
    v = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", control_hz=control_hz,
                     randomize=randomize)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-0.2, 0.2, (16, n) + v.single_action_space.shape).astype(np.float32)
    state = {"i": 0}
    v.reset(seed=0)

    def step():
        i = state["i"] = (state["i"] + 1) % len(actions)
        v.step(actions[i])
    return step, v


def _kernel_ns(env_id: str, control_hz: float, n: int = 1024, seconds: float = 1.0) -> float:
    """CPU ns per env and physics sub-step of the analytic kernel alone (random torques, n envs), and
    the chain's number of links."""
    v = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", control_hz=control_hz)
    v.reset(seed=0)
    u = v.unwrapped
    b = u.batch
    cmd = np.zeros((n, b.n))
    cmd[:, u.actuated] = np.random.default_rng(0).uniform(-0.2, 0.2, (n, len(u.actuated))) * u.torque_limit
    mask = np.ones(n, bool)
    rate = _rate(lambda: b.step(cmd, mask, u.n_sub), seconds)  # batch steps/s (200 at a time)
    v.close()
    return 1e9 / (rate * n * u.n_sub), b.n


def _core_gflops(seconds: float = 0.5) -> float:
    """This core's rate on independent scalar multiply-adds (8 chains), GFLOP/s: numba, as the kernel."""
    from numba import njit

    @njit
    def madd(k):
        a0 = a1 = a2 = a3 = a4 = a5 = a6 = a7 = 1.0
        for _ in range(k):
            a0 = a0 * 0.9999999 + 1e-7
            a1 = a1 * 0.9999998 + 1e-7
            a2 = a2 * 0.9999997 + 1e-7
            a3 = a3 * 0.9999996 + 1e-7
            a4 = a4 * 0.9999995 + 1e-7
            a5 = a5 * 0.9999994 + 1e-7
            a6 = a6 * 0.9999993 + 1e-7
            a7 = a7 * 0.9999992 + 1e-7
        return a0 + a1 + a2 + a3 + a4 + a5 + a6 + a7

    madd(10)
    k, t0 = 10_000_000, time.process_time()
    madd(k)
    return 16 * k / (time.process_time() - t0) / 1e9


def _vector_section(env_id, sizes, args, single: dict, res: dict, bar, say) -> None:
    # keyed (kind, N): "plain", and "rand" with --randomized
    steppers = {("plain", n): _vector_stepper(env_id, n, args.control_hz) for n in sizes}
    if args.randomized:   # the task's shipped training ranges (agents/hyperparams/randomized), drawn per episode
        from ..stats.generalization import shipped_ranges
        spec = shipped_ranges(env_id)[0]
        steppers.update({("rand", n): _vector_stepper(env_id, n, args.control_hz, spec) for n in sizes})
    best = {n: 0.0 for n in steppers}
    for _ in range(args.repeats):       # the plain and randomized batches interleaved, side by side
        for key, (fn, _) in steppers.items():
            best[key] = max(best[key], key[1] * _rate(fn, args.seconds))
            bar.update()
    ref = single.get("pybullet/env")
    for n in sizes:
        plain = best[("plain", n)]
        res[f"vector/{n}"] = round(plain)
        line = f"{env_id:26s} vector N={n:<5d} {plain:9.0f} control steps/s"
        if ref:
            res[f"vector/{n}_over_pybullet"] = round(plain / ref, 2)
            line += f"  = {plain / ref:5.1f} x the single PyBullet env ({ref:.0f})"
        say(line + ("  (target >= 10 at N = 256)" if n == 256 else ""))
        if ("rand", n) in best:
            r = best[("rand", n)] / plain
            res[f"vector/{n}_randomized"], res[f"vector/{n}_randomized_ratio"] = round(best[("rand", n)]), round(r, 2)
            say(f"{env_id:26s} vector N={n:<5d} {best[('rand', n)]:9.0f} control steps/s randomized "
                f"(the shipped ranges) = {r:.2f} x unrandomized")
    for _, v in steppers.values():
        v.close()
    ns, n_links = _kernel_ns(env_id, args.control_hz)
    flops = FLOPS_PER_SUBSTEP[n_links]
    gf = _core_gflops()
    res.update({"kernel_ns_per_env_substep": round(ns, 1), "flops_per_substep": flops,
                "kernel_gflops": round(flops / ns, 2), "core_gflops": round(gf, 2)})
    say(f"{env_id:26s} kernel {ns:6.0f} ns per env-substep, ~{flops} flops -> {flops / ns:.2f} GFLOP/s; "
          f"this core {gf:.2f} GFLOP/s on independent multiply-adds: the physics at that rate "
          f"{flops / gf:.0f} ns, {ns / (flops / gf):.1f}x from it")


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(prog="python -m eval.tools.bench_envs", description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=1.5, help="measuring time per contender per repeat")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--control-hz", type=float, default=200.0,
                    help="the envs' control rate (physics stays at 1 kHz): 200 (default) is 5 sub-steps a step")
    ap.add_argument("--engines", default=",".join(ENGINES), help="comma-separated: pybullet,mujoco,analytic")
    ap.add_argument("--integrator", default=None, help="MuJoCo's integrator (default: the env's, RK4)")
    ap.add_argument("--vector-sizes", default="1,16,64,256,1024",
                    help="comma-separated N of the vector-env section ('' skips it)")
    ap.add_argument("--randomized", action="store_true",
                    help="also time each vector size with the task's shipped randomize ranges, beside the plain one")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    args = ap.parse_args(argv)
    try:
        sizes = [int(x) for x in args.vector_sizes.split(",") if x.strip()]
    except ValueError:
        ap.error(f"--vector-sizes must be comma-separated ints, got {args.vector_sizes!r}")
    if any(n < 1 for n in sizes):
        ap.error(f"--vector-sizes must be >= 1, got {sizes}")
    engines = [e.strip() for e in args.engines.split(",") if e.strip()]
    for e in engines:
        if e not in ENGINES:
            ap.error(f"unknown engine {e!r}; valid: {list(ENGINES)}")
    acro = gym.make("Acrobot-v1")
    acro_step = _env_stepper(acro)
    out = {"control_hz": args.control_hz, "mujoco_integrator": args.integrator or "RK4", "machine": platform.processor() or platform.machine(),
           "python": platform.python_version(), "envs": {}}
    # one bar over every timed contender (envs.progress: on a terminal only, never with --quiet)
    bar = progress_bar(len(envs.ENV_IDS) * args.repeats * (1 + 3 * len(engines) + len(sizes) * (1 + args.randomized)), "bench",
                       unit="timing", quiet=args.quiet)
    say = print if bar.disable else (lambda line: bar.write(line, file=sys.stdout))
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
                bar.update()
        res = {k: round(v) for k, v in best.items()}
        for eng in engines:
            res[f"{eng}/env_over_bare"] = round(best[f"{eng}/env"] / best[f"{eng}/bare"], 3)
            res[f"{eng}/env_unwrapped_over_bare"] = round(best[f"{eng}/env_unwrapped"] / best[f"{eng}/bare"], 3)
            res[f"{eng}/env_over_acrobot"] = round(best[f"{eng}/env"] / best["acrobot"], 3)
            say(f"{env_id:26s} {eng:8s} env {best[f'{eng}/env']:8.0f} steps/s (unwrapped "
                  f"{best[f'{eng}/env_unwrapped']:8.0f})  bare {best[f'{eng}/bare']:8.0f}  |  env/bare "
                  f"{res[f'{eng}/env_over_bare']:.2f} (unwrapped {res[f'{eng}/env_unwrapped_over_bare']:.2f}, "
                  f"target >= 0.8)  env/Acrobot-v1 {res[f'{eng}/env_over_acrobot']:.2f}")
        if {"pybullet", "mujoco"} <= set(engines):
            res["mujoco_over_pybullet"] = round(best["mujoco/env"] / best["pybullet/env"], 3)
            say(f"{env_id:26s} MuJoCo env / PyBullet env {res['mujoco_over_pybullet']:.2f}  "
                  f"(Acrobot-v1 {best['acrobot']:.0f} steps/s)")
        res["physics_substeps"] = keep[-1].n_sub
        if sizes:
            _vector_section(env_id, sizes, args, best, res, bar, say)
        out["envs"][env_id] = res
        for e in keep:
            e.close()
    bar.close()
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
