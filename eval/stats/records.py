"""From per-episode results to records: one per task, scenario, controller and condition.

Each record holds bootstrap intervals (:func:`eval.stats.metrics.metric_interval`) of every
metric over the unit's members (training seeds) and episodes; :func:`robustness_summary`
folds the robustness suite's success rates per criterion.  Results are read in job
order, so a record does not depend on the executor or on which job finished first.
"""
from __future__ import annotations

import numpy as np

from ..run import suites as S
from .metrics import ARM_METRICS, PENDULUM_METRICS, metric_interval
from ..run.plan import engine_of
from ..run.rollout import ARM_ID

__all__ = ["BOOT", "aggregate", "robustness_summary", "diverged_summary"]

BOOT = {"n_boot": 2000, "confidence": 0.95, "seed": 0}


def aggregate(suite: dict, units: dict, slots: list[dict], jobs: list[dict], results: dict[int, list[dict]],
              stratified: bool = False):
    """Records (one per task, controller, condition) and the showcase traces."""
    by_slot: dict[tuple, list[dict]] = {}
    showcase: dict[tuple, dict] = {}
    unit_of = {}
    for env_id, us in units.items():
        for u in us:
            for m in u["members"]:
                unit_of[(env_id, m)] = u
    for j in jobs:
        for r in results[j["id"]]:
            u = unit_of[(j["env_id"], r["member"])]
            by_slot.setdefault((r["scenario"], r["condition_index"], u["key"]), []).append(r)
            if "trace" in r:
                cname = next(sc for sc in suite["scenarios"]
                             if sc["name"] == r["scenario"])["conditions"][r["condition_index"]]["name"]
                showcase[(r["scenario"], u["key"])] = {"trace": r["trace"], "member": r["member"], "condition": cname,
                                                       "seed": r["seed"]}
    scen = {sc["name"]: sc for sc in suite["scenarios"]}
    records = []
    for sl in slots:
        sc = scen[sl["scenario"]]
        cond = sc["conditions"][sl["condition_index"]]
        u = next(x for x in units[sl["env_id"]] if x["key"] == sl["unit"])
        eps = by_slot[(sl["scenario"], sl["condition_index"], sl["unit"])]
        names = ARM_METRICS if sl["env_id"] == ARM_ID else PENDULUM_METRICS
        members = list(u["members"])
        ep_seeds = sorted({r["seed"] for r in eps})
        mat = {k: np.array([[next(r["metrics"][k] for r in eps if r["member"] == m and r["seed"] == s)
                             for s in ep_seeds] for m in members]) for k in names}
        rec = {
            "task": sl["env_id"], "scenario": sl["scenario"], "controller": u["key"], "kind": u["kind"],
            "condition": {"name": cond["name"], "kwargs": S.merge_kwargs(sc["base"], cond["kwargs"]),
                          "criteria": cond["criteria"], "grid": cond["grid"]},
            "episodes": len(eps), "members": members, "eval_seeds": ep_seeds,
            "engine": engine_of(S.merge_kwargs(sc["base"], cond["kwargs"])),
            # episodes whose simulation diverged (envs: info["diverged"]; their metrics are of the clipped state)
            "diverged_episodes": sum(bool(r.get("diverged")) for r in eps),
            "_matrix": mat,
        }
        if u["kind"] == "agent":
            rec["algo"] = u.get("algo")
            rec["train_seeds"] = u.get("train_seeds", [])
            rec["training_engine"] = u.get("training_engine", ["pybullet"])
        records.append(rec)
    # arm success (robustness): relative to the same controller's nominal error
    spec = suite.get("arm_success")
    if spec:
        nominal = {(r["scenario"], r["controller"]): float(np.mean(r["_matrix"]["rms_error_deg"]))
                   for r in records if r["task"] == ARM_ID and r["condition"]["name"] == spec["nominal"]}
        for r in records:
            if r["task"] == ARM_ID and (r["scenario"], r["controller"]) in nominal:
                thr = S.arm_threshold(nominal[(r["scenario"], r["controller"])], spec)
                r["success_threshold_deg"] = thr
                r["_matrix"]["success"] = (r["_matrix"]["rms_error_deg"] <= thr).astype(float)
    for r in records:
        mat = r.pop("_matrix")
        r["per_episode"] = {k: m.tolist() for k, m in mat.items()}  # training seeds × eval_seeds
        metrics = {}
        for k, m in mat.items():
            ci = metric_interval(k, m, stratified=stratified, **BOOT)
            metrics["success_rate" if k == "success" else k] = ci
        r["metrics"] = metrics
        if len(r["members"]) > 1:
            r["per_member_mean"] = {mem: {("success_rate" if k == "success" else k): float(np.mean(mat[k][i]))
                                          for k in mat} for i, mem in enumerate(r["members"])}
    return records, showcase


def robustness_summary(records: list[dict]) -> list[dict]:
    """Per task, scenario and controller: success fraction per criterion and overall (their mean)."""
    out = {}
    for r in records:
        if "success_rate" not in r["metrics"]:
            continue
        for c in r["condition"]["criteria"]:
            if c == "custom":
                continue
            key = (r["task"], r["scenario"], r["controller"])
            d = out.setdefault(key, {"kind": r["kind"], "crit": {}})
            d["crit"].setdefault(c, []).append((r["metrics"]["success_rate"]["mean"], r["episodes"]))
    rows = []
    for (task, scen, ctrl), d in out.items():
        crit = {c: float(sum(m * n for m, n in v) / sum(n for _, n in v)) for c, v in d["crit"].items()}
        rows.append({"task": task, "scenario": scen, "controller": ctrl, "kind": d["kind"],
                     "criteria": crit, "n_conditions": {c: len(v) for c, v in d["crit"].items()},
                     "overall": float(np.mean(list(crit.values())))})
    return rows


def diverged_summary(records: list[dict]) -> dict:
    """The run's diverged episodes: their total and, per record that has any, where and how many."""
    where = [{"task": r["task"], "scenario": r["scenario"], "controller": r["controller"],
              "condition": r["condition"]["name"], "episodes": r["diverged_episodes"], "of": r["episodes"]}
             for r in records if r.get("diverged_episodes")]
    return {"episodes": sum(w["episodes"] for w in where), "of": sum(r["episodes"] for r in records),
            "records": where}
