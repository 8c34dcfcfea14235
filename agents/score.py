"""A quick, self-contained score of an agent (or any controller) on its task.

Used to record each committed agent's score in the manifest (``python -m
agents.score --update-manifest``) and by the test that checks the committed
agents still reach it.  The evaluation pipeline (``eval/``) is the
authoritative scorer; this one runs the same loop (:mod:`envs.episode`) and the
same metrics (:mod:`envs.scoring`), on its own seeds:

* ``DoublePendulumBalance-v0``: *balanced* (SPEC section 2,
  :func:`envs.scoring.balanced`) -- over the last 10 s of a 20 s episode link 1
  never within 0.5° of the ankle stop (|θ1 − 90°| < 9.5°) and the upper body not
  fallen (|θv| < 45°); quality = RMS of θ1 − 90° (and of θv) over that window;
  the paper's 12° region as the fraction of the window inside it.  Scored from
  the paper's start (θ1 = 100°, θ2 = −25°) and from seeded random starts.
* ``TwoLinkArmTracking-v0``: RMS tracking error per joint over the 8 s episode
  (deg), and their root mean square over both joints.

Episodes are seeded one by one (``reset(seed=s)``) with :data:`EVAL_SEEDS`,
disjoint from the training env seeds (``16·seed + i``), from eval/seeds.json (1000-1099) and from the
in-training eval env's (500000 + seed).
"""
from __future__ import annotations

import math

import numpy as np

from envs.episode import PAD_ROWS, _is_batched, make_env, rollout as _rollout, rollout_batch, run_episodes
from envs.files import update_json_locked
from envs.scoring import arm_metrics, judged_window, pendulum_metrics, wrap_deg

#: the committed evaluation seeds of this quick score (training env seeds are 16·seed + i < 160)
EVAL_SEEDS = tuple(range(900_000, 900_020))
#: the manifest's ``check`` (:func:`check`): this many of :data:`EVAL_SEEDS`, on this physics engine (the
#: evaluation pipeline's default; the 20-seed ``score`` stays on ``gym.make``'s default, PyBullet)
N_CHECK = 3
CHECK_ENGINE = "analytic"


#: the per-episode values a record of :func:`score` keeps with ``per_episode=True`` (as :func:`check` does), one
#: list each beside ``seed``, in the order of the seeds; the record's aggregates follow from them (:func:`aggregates`)
EPISODE_KEYS = {"DoublePendulumBalance-v0": ("success", "rms_theta1_deg", "rms_theta_v_deg", "region12_frac",
                                             "on_stop_frac"),
                "TwoLinkArmTracking-v0": ("rms_error_deg", "rms_error_j1_deg", "rms_error_j2_deg")}


def _columns(env_id: str, seeds, metrics: list[dict]) -> dict:
    """The per-episode values of :data:`EPISODE_KEYS` (and ``seed``) of the episodes ``metrics``, one list each."""
    return {"seed": [int(s) for s in seeds], **{k: [float(m[k]) for m in metrics] for k in EPISODE_KEYS[env_id]}}


def _pendulum_summary(cols: dict) -> dict:
    rms1 = cols["rms_theta1_deg"]
    return {"episodes": len(rms1), "success_rate": float(np.mean(cols["success"])),
            "rms_theta1_deg_mean": float(np.mean(rms1)), "rms_theta1_deg_max": float(np.max(rms1)),
            "rms_theta_v_deg_mean": float(np.mean(cols["rms_theta_v_deg"])),
            "region12_frac_mean": float(np.mean(cols["region12_frac"])),
            "on_stop_fraction_mean": float(np.mean(cols["on_stop_frac"]))}


def _arm_summary(cols: dict) -> dict:
    both = cols["rms_error_deg"]
    return {"episodes": len(both), "rms_deg": float(np.mean(both)), "rms_deg_max": float(np.max(both)),
            "rms_joint_deg": [float(np.mean(cols["rms_error_j1_deg"])), float(np.mean(cols["rms_error_j2_deg"]))]}


def score(policy, env_id: str | None = None, env_kwargs: dict | None = None, seeds=EVAL_SEEDS,
          per_episode: bool = False) -> dict:
    """Score ``policy`` on its task with the default disturbance.

    Parameters
    ----------
    policy : a Policy (its ``env_kwargs`` are used) or any controller with predict.
    env_id : defaults to ``policy.env_id``.
    env_kwargs : extra env kwargs merged on top of ``policy.env_kwargs``.
    seeds : evaluation episode seeds.
    per_episode : also keep each episode's values (:data:`EPISODE_KEYS` and its ``seed``, one list each) as
        ``per_episode`` beside the aggregates they give: in ``paper`` and ``random`` for the pendulum, at the top
        for the arm.

    Returns
    -------
    dict; pendulum: ``paper`` (one episode: the paper's start is deterministic)
    and ``random`` (success_rate, mean/max RMS θ1 − 90°) ; arm: ``rms_deg``
    (mean over episodes of the root-mean-square over both joints), ``rms_joint_deg``.
    """
    env_id = env_id or policy.env_id
    kw = dict(getattr(policy, "env_kwargs", {}) or {})
    kw.update(env_kwargs or {})
    seeds = [int(s) for s in seeds]
    out = {"env_id": env_id, "env_kwargs": kw, "seeds": [seeds[0], seeds[-1], len(seeds)]}
    if env_id == "DoublePendulumBalance-v0":
        if _is_batched(policy) and len(seeds) < PAD_ROWS:
            # the paper's start and the random starts in one lockstep batch: one predict a step instead of
            # two, the same traces (the network's input is padded to PAD_ROWS rows either way)
            envs_ = [make_env(env_id, dict(kw, start="paper"))] + [make_env(env_id, dict(kw, start="random"))
                                                                   for _ in seeds]
            try:
                traces = rollout_batch(envs_, policy, seeds[:1] + seeds)[0]
            finally:
                for e in envs_:
                    e.close()
            parts = {"paper": (seeds[:1], traces[:1]), "random": (seeds, traces[1:])}
        else:
            parts = {start: (ss, run_episodes(lambda: make_env(env_id, dict(kw, start=start)), policy, ss))
                     for start, ss in (("paper", seeds[:1]), ("random", seeds))}
        for start, (ss, traces) in parts.items():
            cols = _columns(env_id, ss, [pendulum_metrics(tr) for tr in traces])
            out[start] = dict(_pendulum_summary(cols), **({"per_episode": cols} if per_episode else {}))
    elif env_id == "TwoLinkArmTracking-v0":
        traces = run_episodes(lambda: make_env(env_id, kw), policy, seeds)   # lockstep for a batched policy
        cols = _columns(env_id, seeds, [arm_metrics(tr) for tr in traces])
        out.update(_arm_summary(cols), **({"per_episode": cols} if per_episode else {}))
    else:
        raise ValueError(f"no score for env {env_id!r}")
    return out


def aggregates(record: dict) -> dict:
    """The aggregates that the per-episode values of ``record`` (a :func:`score` record with ``per_episode``, e.g.
    a manifest entry's ``check``) give, laid out as in the record: pendulum ``{"paper": ..., "random": ...}``, arm
    the top-level ones.  Equal to the record's own aggregates unless the record was edited (or was written
    by another formula).

    Raises
    ------
    ValueError
        The record has no per-episode values (one written before :func:`check` kept them), or they do not
        match its ``seeds``.
    """
    env_id = record.get("env_id")
    parts = {"DoublePendulumBalance-v0": ("paper", "random"), "TwoLinkArmTracking-v0": (None,)}.get(env_id)
    if parts is None:
        raise ValueError(f"no score for env {env_id!r}")
    first, last, n = record["seeds"]
    keys = ("seed",) + EPISODE_KEYS[env_id]
    out = {}
    for part in parts:
        sub = record if part is None else record[part]
        where = f"{env_id} record" + ("" if part is None else f" ({part!r} start)")
        cols = sub.get("per_episode")
        if cols is None:
            raise ValueError(f"{where} has no per-episode values (per_episode): it was written before "
                             "agents.score.check kept them")
        ends = [first, first, 1] if part == "paper" else [first, last, n]
        seeds = cols.get("seed") or [None]
        if set(cols) != set(keys) or any(len(cols[k]) != len(seeds) for k in keys) \
                or [seeds[0], seeds[-1], len(seeds)] != ends:
            raise ValueError(f"{where}: per_episode must hold {list(keys)} for {ends[2]} seeds from {ends[0]} to "
                             f"{ends[1]} (the record's seeds {record['seeds']}); it holds "
                             f"{ {k: len(v) for k, v in cols.items()} }, seeds {cols.get('seed')}")
        agg = (_arm_summary if part is None else _pendulum_summary)(cols)
        if part is None:
            out.update(agg)
        else:
            out[part] = agg
    return out


def check(policy) -> dict:
    """The manifest's ``check`` record of ``policy`` (what tests/test_agents.py re-measures and compares):
    :func:`score` on the first :data:`N_CHECK` evaluation seeds on the :data:`CHECK_ENGINE` engine, about half
    the CPU time of PyBullet's (measured: 13.3 against 28.4 CPU s for 8 committed agents of both tasks, twice).
    The engine is in the record's ``env_kwargs``; each episode's values are in its ``per_episode`` lists (so that
    ``make test`` can re-score one episode of each start against them, and :func:`aggregates` re-derives the
    record's aggregates)."""
    return score(policy, env_kwargs={"engine": CHECK_ENGINE}, seeds=EVAL_SEEDS[:N_CHECK], per_episode=True)


def diagnose(policy, env_id: str | None = None, env_kwargs: dict | None = None, seeds=EVAL_SEEDS[:3],
             window: int = 15, starts=("paper", "random")) -> list[dict]:
    """Per-episode diagnostics behind agents/README.md's account of how controllers fail.

    Pendulum (the paper's start, with the first of ``seeds``, then the random starts of ``seeds``; ``starts``
    keeps one of them), over the last 10 s: ``max_dev1_deg``
    (max |θ1 − 90°|), ``stop_steps``, ``torque_rms`` and ``mean_dtau`` (mean |Δτ|
    between steps, N·m), ``max_lqr_cost`` (xᵀPx,
    :func:`agents.wrappers.pendulum_lqr_cost_matrix`), and ``before_touch``: rows
    (t, θ1 − 90°, θv, xᵀPx, τ) of the ``window`` steps up to the first touch of the
    stop in that window (empty without one).  Arm: ``rms_deg``, ``rms_after_1s_deg``
    (per joint) and ``max_first_1s_deg``.  :func:`diagnose_lines` prints them.
    """
    from baselines.pendulum import virtual_state
    from .wrappers import pendulum_lqr_cost_matrix

    env_id = env_id or policy.env_id
    kw = dict(getattr(policy, "env_kwargs", {}) or {})
    kw.update(env_kwargs or {})
    rows = []
    if env_id == "DoublePendulumBalance-v0":
        P = pendulum_lqr_cost_matrix()
        unknown = set(starts) - {"paper", "random"}
        if unknown:
            raise ValueError(f"starts: {sorted(unknown)}; the pendulum's are 'paper' and 'random'")
        for start, ss in (("paper", [int(seeds[0])]), ("random", [int(s) for s in seeds])):
            if start not in starts:
                continue
            env = make_env(env_id, dict(kw, start=start))
            for seed in ss:
                tr, _ = _rollout(env, policy, seed)
                t = tr["time"][1:]                       # the states after each step
                d1 = np.degrees(tr["qpos"][1:, 0] - math.pi / 2)
                tv = np.degrees(tr["theta_v"][1:])
                tau = tr["torque"][:, 0]
                xs = [virtual_state(env.unwrapped.nominal_params, np.concatenate([q, w]))
                      for q, w in zip(tr["qpos"][1:], tr["qvel"][1:])]
                v = np.array([x @ P @ x for x in xs])
                stop = tr["on_stop"][1:]
                last = np.flatnonzero(judged_window(t, tr["episode_s"]))
                last = slice(int(last[0]), len(t)) if last.size else slice(len(t), len(t))
                touches = np.flatnonzero(stop[last]) + last.start
                before = ([(t[k], d1[k], tv[k], v[k], tau[k]) for k in range(max(0, touches[0] - window), touches[0] + 1)]
                          if len(touches) else [])
                rows.append({"start": start, "seed": seed, "max_dev1_deg": float(np.abs(d1[last]).max()),
                             "stop_steps": int(stop[last].sum()), "torque_rms": float(np.sqrt(np.mean(tau[last] ** 2))),
                             "mean_dtau": float(np.abs(np.diff(tau[last])).mean()),
                             "max_lqr_cost": float(v[last].max()), "before_touch": before})
            env.close()
    elif env_id == "TwoLinkArmTracking-v0":
        env = make_env(env_id, kw)
        n1 = int(round(1.0 / env.unwrapped.dt))
        for seed in seeds:
            e = np.degrees(_rollout(env, policy, int(seed))[0]["error"][1:])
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
                f"| {r['rms_theta1_deg_mean']:.2f} | {r['on_stop_fraction_mean']:.3f} | {r['region12_frac_mean']:.3f} |")
    j1, j2 = s["rms_joint_deg"]
    return f"| {name} | {s['rms_deg']:.4f} | {s['rms_deg_max']:.4f} | {j1:.4f} / {j2:.4f} |"


TABLE_HEAD = {
    "DoublePendulumBalance-v0": ("| controller | paper start: success | RMS θ1−90° (deg) | random starts: success "
                                 "| RMS θ1−90° (deg) | on-stop fraction | 12° region fraction |\n|---|---|---|---|---|---|---|"),
    "TwoLinkArmTracking-v0": ("| controller | RMS error (deg) | worst episode (deg) | joint 1 / joint 2 (deg) |"
                              "\n|---|---|---|---|"),
}


def update_manifest(names, manifest=None, checks_only: bool = False) -> int:
    """Re-measure ``score`` (all :data:`EVAL_SEEDS`; not with ``checks_only``) and ``check`` (:func:`check`) of
    committed agents in place.

    The manifest is rewritten atomically after each agent (an interrupted run keeps
    the agents done so far), re-read under the lock exports take (:func:`envs.files.update_json_locked`), so
    that an export running meanwhile keeps its entry; nothing else in an entry changes.
    """
    import json

    import agents
    path = agents.MANIFEST if manifest is None else manifest
    for name in names:
        pol = agents.load(name, manifest=manifest)  # sha256 first
        new = {"check": check(pol)}
        if not checks_only:
            new["score"] = score(pol, seeds=EVAL_SEEDS)

        def put(doc, name=name, new=new):   # under the export's lock, on the file as it is now
            if name not in doc.get("agents", {}):
                raise ValueError(f"{path}: agent {name!r} was removed from the manifest while it was re-scored; "
                                 "the agents before it are updated")
            doc["agents"][name].update(new)
        update_json_locked(path, put, indent=1, sort_keys=True)
        print(name, json.dumps(new["check"]), flush=True)
    return 0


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
    p.add_argument("--update-manifest", action="store_true",
                   help="re-measure the committed agents' manifest records (score: all seeds; check: the first 3, "
                        "what tests/test_agents.py re-checks) and rewrite them in agents/trained/manifest.json")
    p.add_argument("--checks-only", action="store_true",
                   help="with --update-manifest: re-measure only the check records (the first 3 seeds)")
    p.add_argument("--diagnose", action="store_true",
                   help="per-episode diagnostics instead of scores (agents.score.diagnose); with --baselines, "
                        "NAMES may be baseline names")
    p.add_argument("--no-disturbance", action="store_true",
                   help="score without the periodic disturbance (env kwarg disturbance=None), baselines too")
    a = p.parse_args(argv)
    cond = {"disturbance": None} if a.no_disturbance else {}
    if a.checks_only and not a.update_manifest:
        p.error("--checks-only goes with --update-manifest")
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
    if a.update_manifest:
        try:
            return update_manifest(a.names or agents.names(), checks_only=a.checks_only)
        except ValueError as e:   # the manifest changed under the re-score, or is not JSON: the message names it
            p.error(str(e))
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
