"""A quick, self-contained score of an agent (or any controller) on its task.

Used to record each committed agent's score in the manifest and by the test
that checks the committed agents still reach it.  The evaluation pipeline
(``eval/``) is the authoritative scorer; this mirrors SPEC's definitions:

* ``DoublePendulumBalance-v0``: *balanced* (SPEC section 2) -- over the last
  10 s of a 20 s episode |θ1 − 90°| < 9.5° at every step and both |θ1 − 90°|
  and |θv| < 12°; quality = RMS of θ1 − 90° (and of θv) over that window.
  Scored from the paper's start (θ1 = 100°, θ2 = −25°) and from seeded random
  starts.
* ``TwoLinkArmTracking-v0``: RMS tracking error per joint over the 8 s episode
  (deg), from ``info["error"]``, and their root mean square over both joints.

Episodes are seeded one by one (``reset(seed=s)``) with :data:`EVAL_SEEDS`,
disjoint from the training env seeds (``16·seed + i``), from eval/seeds.json (1000-1099) and from the
in-training eval env's (500000 + seed).
"""
from __future__ import annotations

import math

import numpy as np

from envs.pendulum import window_balanced

#: the committed evaluation seeds of this quick score (training env seeds are 16·seed + i < 160)
EVAL_SEEDS = tuple(range(900_000, 900_020))


def rollout(policy, env, seed: int) -> dict:
    """One episode of ``policy`` on ``env`` from ``reset(seed=seed)``; per-step traces."""
    obs, info = env.reset(seed=int(seed))
    trace = {"qpos": [], "qvel": [], "torque": [], "theta_v": [], "on_stop": [], "error": []}
    start = True
    done = False
    steps = 0
    while not done:
        action, _ = policy.predict(obs, episode_start=np.array([start]), deterministic=True)
        start = False
        obs, _, term, trunc, info = env.step(action)
        steps += 1
        done = term or trunc
        trace["qpos"].append(np.array(info["qpos"]))
        trace["qvel"].append(np.array(info["qvel"]))
        trace["torque"].append(np.array(info["torque"], dtype=float).reshape(-1))
        if "theta_v" in info:
            trace["theta_v"].append(info["theta_v"])
            trace["on_stop"].append(info["on_stop"])
        if "error" in info:
            trace["error"].append(np.array(info["error"]))
    trace["steps"] = steps
    trace["terminated"] = bool(term)
    return trace


def pendulum_episode(trace: dict, dt: float, max_steps: int, window_s: float = 10.0) -> dict:
    """Balanced flag and RMS of θ1 − 90°, θv (deg) over the last ``window_s``."""
    n = int(round(window_s / dt))
    d1 = np.degrees(np.array([q[0] for q in trace["qpos"]]) - math.pi / 2)[-n:]
    tv = np.degrees(np.array(trace["theta_v"]))[-n:]
    full = trace["steps"] == max_steps and not trace["terminated"]
    balanced = bool(full and window_balanced(d1, tv))
    return {"balanced": balanced, "rms_theta1_deg": float(np.sqrt(np.mean(d1 ** 2))),
            "rms_theta_v_deg": float(np.sqrt(np.mean(tv ** 2))),
            "on_stop_fraction": float(np.mean(np.array(trace["on_stop"])[-n:]))}


def score(policy, env_id: str | None = None, env_kwargs: dict | None = None, seeds=EVAL_SEEDS) -> dict:
    """Score ``policy`` on its task with the default disturbance.

    Parameters
    ----------
    policy : a Policy (its ``env_kwargs`` are used) or any controller with predict.
    env_id : defaults to ``policy.env_id``.
    env_kwargs : extra env kwargs merged on top of ``policy.env_kwargs``.
    seeds : evaluation episode seeds.

    Returns
    -------
    dict; pendulum: ``paper`` (one episode: the paper's start is deterministic)
    and ``random`` (success_rate, mean/max RMS θ1 − 90°) ; arm: ``rms_deg``
    (mean over episodes of the root-mean-square over both joints), ``rms_joint_deg``.
    """
    import gymnasium as gym
    import envs  # noqa: F401

    env_id = env_id or policy.env_id
    kw = dict(getattr(policy, "env_kwargs", {}) or {})
    kw.update(env_kwargs or {})
    seeds = [int(s) for s in seeds]
    out = {"env_id": env_id, "env_kwargs": kw, "seeds": [seeds[0], seeds[-1], len(seeds)]}
    if env_id == "DoublePendulumBalance-v0":
        for start, ss in (("paper", seeds[:1]), ("random", seeds)):
            env = gym.make(env_id, start=start, **kw)
            u = env.unwrapped
            eps = [pendulum_episode(rollout(policy, env, s), u.dt, u.max_steps) for s in ss]
            env.close()
            rms = [e["rms_theta1_deg"] for e in eps]
            out[start] = {"episodes": len(eps), "success_rate": float(np.mean([e["balanced"] for e in eps])),
                          "rms_theta1_deg_mean": float(np.mean(rms)), "rms_theta1_deg_max": float(np.max(rms)),
                          "rms_theta_v_deg_mean": float(np.mean([e["rms_theta_v_deg"] for e in eps])),
                          "on_stop_fraction_mean": float(np.mean([e["on_stop_fraction"] for e in eps]))}
    elif env_id == "TwoLinkArmTracking-v0":
        env = gym.make(env_id, **kw)
        per = []
        for s in seeds:
            e = np.degrees(np.array(rollout(policy, env, s)["error"]))
            per.append(np.sqrt(np.mean(e ** 2, axis=0)))
        env.close()
        per = np.array(per)
        both = np.sqrt(np.mean(per ** 2, axis=1))
        out.update(episodes=len(seeds), rms_deg=float(np.mean(both)), rms_deg_max=float(np.max(both)),
                   rms_joint_deg=[float(x) for x in per.mean(axis=0)])
    else:
        raise ValueError(f"no score for env {env_id!r}")
    return out


def diagnose(policy, env_id: str | None = None, env_kwargs: dict | None = None, seeds=EVAL_SEEDS[:3],
             window: int = 15) -> list[dict]:
    """Per-episode diagnostics behind agents/README.md's account of how controllers fail.

    Pendulum (the paper's start, then ``seeds``), over the last 10 s: ``max_dev1_deg``
    (max |θ1 − 90°|), ``stop_steps``, ``torque_rms`` and ``mean_dtau`` (mean |Δτ|
    between steps, N·m), ``max_lqr_cost`` (xᵀPx,
    :func:`agents.wrappers.pendulum_lqr_cost_matrix`), and ``before_touch``: rows
    (t, θ1 − 90°, θv, xᵀPx, τ) of the ``window`` steps up to the first touch of the
    stop in that window (empty without one).  Arm: ``rms_deg``, ``rms_after_1s_deg``
    (per joint) and ``max_first_1s_deg``.  :func:`diagnose_lines` prints them.
    """
    import gymnasium as gym

    import envs  # noqa: F401
    from baselines.pendulum import virtual_state
    from .wrappers import pendulum_lqr_cost_matrix

    env_id = env_id or policy.env_id
    kw = dict(getattr(policy, "env_kwargs", {}) or {})
    kw.update(env_kwargs or {})
    rows = []
    if env_id == "DoublePendulumBalance-v0":
        P = pendulum_lqr_cost_matrix()
        for start, ss in (("paper", [int(seeds[0])]), ("random", [int(s) for s in seeds])):
            env = gym.make(env_id, start=start, **kw)
            u = env.unwrapped
            n = int(round(10.0 / u.dt))
            for seed in ss:
                tr = rollout(policy, env, seed)
                t = (np.arange(tr["steps"]) + 1) * u.dt
                d1 = np.degrees(np.array([q[0] for q in tr["qpos"]]) - math.pi / 2)
                tv = np.degrees(np.array(tr["theta_v"]))
                tau = np.array([x[0] for x in tr["torque"]])
                xs = [virtual_state(u.nominal_params, np.concatenate([q, w])) for q, w in zip(tr["qpos"], tr["qvel"])]
                v = np.array([x @ P @ x for x in xs])
                stop = np.array(tr["on_stop"])
                last = slice(max(0, tr["steps"] - n), tr["steps"])
                touches = np.flatnonzero(stop[last]) + last.start
                before = ([(t[k], d1[k], tv[k], v[k], tau[k]) for k in range(max(0, touches[0] - window), touches[0] + 1)]
                          if len(touches) else [])
                rows.append({"start": start, "seed": seed, "max_dev1_deg": float(np.abs(d1[last]).max()),
                             "stop_steps": int(stop[last].sum()), "torque_rms": float(np.sqrt(np.mean(tau[last] ** 2))),
                             "mean_dtau": float(np.abs(np.diff(tau[last])).mean()),
                             "max_lqr_cost": float(v[last].max()), "before_touch": before})
            env.close()
    elif env_id == "TwoLinkArmTracking-v0":
        env = gym.make(env_id, **kw)
        n1 = int(round(1.0 / env.unwrapped.dt))
        for seed in seeds:
            e = np.degrees(np.array(rollout(policy, env, int(seed))["error"]))
            rows.append({"seed": int(seed), "rms_deg": np.sqrt(np.mean(e ** 2, axis=0)).tolist(),
                         "rms_after_1s_deg": np.sqrt(np.mean(e[n1:] ** 2, axis=0)).tolist(),
                         "max_first_1s_deg": np.abs(e[:n1]).max(axis=0).tolist()})
        env.close()
    else:
        raise ValueError(f"no diagnostics for env {env_id!r}")
    return rows


def diagnose_lines(rows: list[dict]) -> list[str]:
    """Text lines for :func:`diagnose`'s rows."""
    lines = []
    for r in rows:
        if "start" in r:
            lines.append(f"{r['start']} seed {r['seed']}: last 10 s max|θ1−90°| {r['max_dev1_deg']:.2f}°, on the "
                         f"stop {r['stop_steps']} steps, torque RMS {r['torque_rms']:.3f} N·m, mean |Δτ| "
                         f"{r['mean_dtau']:.3f} N·m, max xᵀPx {r['max_lqr_cost']:.2f}")
            if r["before_touch"]:
                lines.append("    t (s)   θ1−90°    θv     xᵀPx   τ (N·m)   up to the first touch")
                lines += [f"    {t:6.2f} {d:7.2f} {v:7.2f} {c:8.2f} {tau:8.3f}" for t, d, v, c, tau in r["before_touch"]]
        else:
            (a1, a2), (b1, b2), (m1, m2) = r["rms_deg"], r["rms_after_1s_deg"], r["max_first_1s_deg"]
            lines.append(f"seed {r['seed']}: RMS {a1:.4f} / {a2:.4f}°, after the first second {b1:.4f} / {b2:.4f}°, "
                         f"max in the first second {m1:.2f} / {m2:.2f}°")
    return lines


def table_row(name: str, s: dict) -> str:
    """One markdown row of a score (pendulum: success and RMS per start; arm: RMS both / per joint)."""
    if "paper" in s:
        p, r = s["paper"], s["random"]
        return (f"| {name} | {p['success_rate']:.2f} | {p['rms_theta1_deg_mean']:.2f} | {r['success_rate']:.2f} "
                f"| {r['rms_theta1_deg_mean']:.2f} | {r['on_stop_fraction_mean']:.3f} |")
    j1, j2 = s["rms_joint_deg"]
    return f"| {name} | {s['rms_deg']:.4f} | {s['rms_deg_max']:.4f} | {j1:.4f} / {j2:.4f} |"


TABLE_HEAD = {
    "DoublePendulumBalance-v0": ("| controller | paper start: success | RMS θ1−90° (deg) | random starts: success "
                                 "| RMS θ1−90° (deg) | on-stop fraction |\n|---|---|---|---|---|---|"),
    "TwoLinkArmTracking-v0": ("| controller | RMS error (deg) | worst episode (deg) | joint 1 / joint 2 (deg) |"
                              "\n|---|---|---|---|"),
}


def main(argv=None) -> int:
    """``python -m agents.score NAME [NAME ...]``: score committed agents (after their sha256 check)."""
    import argparse
    import json

    import agents
    p = argparse.ArgumentParser(prog="python -m agents.score", description="quick score of committed agents")
    p.add_argument("names", nargs="*", help="agent names (default: all committed)")
    p.add_argument("--run", default=None, help="score a training run folder instead (agents.load_run)")
    p.add_argument("--which", default="final", choices=("final", "best"))
    p.add_argument("--n-seeds", type=int, default=len(EVAL_SEEDS))
    p.add_argument("--baselines", action="store_true",
                   help="also score the classical baselines of the agents' tasks on the same seeds (env defaults)")
    p.add_argument("--table", action="store_true", help="print markdown tables (one per task) instead of JSON")
    p.add_argument("--diagnose", action="store_true",
                   help="per-episode diagnostics instead of scores (agents.score.diagnose); with --baselines, "
                        "NAMES may be baseline names")
    p.add_argument("--no-disturbance", action="store_true",
                   help="score without the periodic disturbance (env kwarg disturbance=None), baselines too")
    a = p.parse_args(argv)
    cond = {"disturbance": None} if a.no_disturbance else {}
    if not 1 <= a.n_seeds <= len(EVAL_SEEDS):
        p.error(f"--n-seeds must be in 1..{len(EVAL_SEEDS)}")
    seeds = EVAL_SEEDS[:a.n_seeds]
    if a.diagnose:
        import gymnasium as gym

        import baselines
        targets = []
        if a.run:
            targets.append((a.run, agents.load_run(a.run, a.which), None))
        for name in a.names:
            if name in baselines.names():
                env_id = baselines.env_id_of(name)
                targets.append((name, baselines.make(name, gym.make(env_id)), env_id))
            elif name in agents.names():
                targets.append((name, agents.load(name), None))
            else:
                p.error(f"unknown agent or baseline {name!r}")
        for name, ctrl, env_id in targets:
            print(name)
            print("\n".join("  " + line for line in diagnose_lines(diagnose(ctrl, env_id, seeds=seeds))))
        return 0
    if a.run:
        print(json.dumps(score(agents.load_run(a.run, a.which), env_kwargs=cond, seeds=seeds), indent=1))
        return 0
    names = a.names or agents.names()
    unknown = [n for n in names if n not in agents.names()]
    if unknown:
        p.error(f"unknown agent(s) {unknown}; committed: {agents.names()}")
    rows: dict[str, list[str]] = {}
    env_ids = []
    for name in names:
        s = score(agents.load(name), env_kwargs=cond, seeds=seeds)
        env_ids.append(s["env_id"])
        if a.table:
            rows.setdefault(s["env_id"], []).append(table_row(name, s))
        else:
            print(name, json.dumps(s))
    if a.baselines:
        import gymnasium as gym

        import baselines
        for env_id in dict.fromkeys(env_ids):
            for b in baselines.names(env_id):
                s = score(baselines.make(b, gym.make(env_id, **cond)), env_id, cond, seeds=seeds)
                if a.table:
                    rows.setdefault(env_id, []).append(table_row(b + " (baseline)", s))
                else:
                    print(b, json.dumps(s))
    for env_id, rs in rows.items():
        print(f"\n{env_id}, seeds {seeds[0]}-{seeds[-1]}{', no disturbance' if cond else ''}\n{TABLE_HEAD[env_id]}")
        print("\n".join(rs))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
