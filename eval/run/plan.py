"""Planning an evaluation: jobs (what a worker runs) and record slots (what results.json reports).

A job is self-contained (``eval.run.rollout.run_job``'s dict: ``id``, ``kind``,
``controller``, ``env_id``, ``manifest``, ``episodes``), so any executor, any
worker count and any node gives the same numbers.  Which episodes share a job
is fixed here by the suite (``AGENT_CHUNK``, ``VECTOR_BATCH``), never by the executor.

On the analytic engine a job is one batch of a vector env (:func:`envs.episode.rollout_vector`): a
controller's episodes of one task, across its scenarios, conditions and seeds, grouped by what a batch must
share (:func:`envs.vector.batch_key`: the env kwargs outside the per-env keys, which include the
agent's interface kwargs and the nominal model) and cut into batches of at most ``VECTOR_BATCH``
in plan order.  An episode's numbers do not depend on its batch (each env of a vector env is the
single env bit for bit; networks' inputs are padded to ``envs.episode.PAD_ROWS`` rows), so neither
``--workers`` nor the batch size changes a result.  On PyBullet and MuJoCo the jobs run the single
envs: a baseline's episodes of one condition per job, an agent's in chunks of ``AGENT_CHUNK``.
"""
from __future__ import annotations

from envs.vector import batch_key

from . import suites as S
from .controllers import EvalError
from .rollout import BATCHED_ENGINES, make_env

__all__ = ["AGENT_CHUNK", "VECTOR_BATCH", "plan", "check_env_kwargs", "apply_user_condition", "describe_job",
           "apply_engine", "engine_of"]

AGENT_CHUNK = 24        # episodes of one agent run in lockstep on single envs (fixed by the suite, not by --workers)
#: episodes of one vector-env job (a multiple of envs.episode.PAD_ROWS, so no prediction is padded beyond it):
#: large enough that a network's per-call cost is shared by many episodes, small enough that two workers get
#: a dozen jobs or more from the paper suite
VECTOR_BATCH = 128


def engine_of(kwargs: dict) -> str:
    """The engine of an episode's env kwargs (``gym.make``'s default, PyBullet, when it names none)."""
    return kwargs.get("engine") or "pybullet"


def apply_engine(suite: dict, engine: str) -> None:
    """Every scenario's base kwargs run on ``engine`` (a condition's own ``engine`` still wins)."""
    for sc in suite["scenarios"]:
        sc["base"] = dict(sc["base"], engine=engine)


def _batches(eps: list[dict], env_id: str, size: int) -> list[list[dict]]:
    """``eps`` grouped by :func:`envs.vector.batch_key` (groups in order of first appearance), each group cut
    into runs of at most ``size``."""
    groups: dict[str, list[dict]] = {}
    for ep in eps:
        groups.setdefault(batch_key(env_id, ep["kwargs"]), []).append(ep)
    return [g[c0:c0 + size] for g in groups.values() for c0 in range(0, len(g), size)]


def plan(suite: dict, units: dict[str, list[dict]], agent_kwargs: dict, seeds: list[int],
         episodes: int | None, manifest, batch: int | None = None) -> tuple[list[dict], list[dict]]:
    """Jobs (what a worker runs) and record slots (what results.json reports); ``batch``: episodes per
    vector-env job (default :data:`VECTOR_BATCH`; results do not depend on it: the tests run two sizes)."""
    batch = VECTOR_BATCH if batch is None else int(batch)
    if batch < 1:
        raise EvalError(f"batch must be >= 1, got {batch}")
    jobs, slots = [], []
    vector: dict[tuple, list[dict]] = {}   # (env id, kind, controller) -> its vector-env episodes
    manifests: dict[tuple, object] = {}
    for sc in suite["scenarios"]:
        env_id = sc["env_id"]
        n_ep = int(episodes if episodes is not None else sc["episodes"])
        ep_seeds = seeds[:n_ep]
        for u in units.get(env_id, []):
            for ci, cond in enumerate(sc["conditions"]):
                slots.append({"scenario": sc["name"], "condition_index": ci, "unit": u["key"], "env_id": env_id})
            show = sc.get("showcase")
            if u["kind"] in ("baseline", "plugin"):
                # a plug-in runs like a baseline, built in the worker from its spec string
                ctrl = u.get("spec", u["key"])
                for ci, cond in enumerate(sc["conditions"]):
                    kw = S.merge_kwargs(sc["base"], cond["kwargs"])
                    eps = [{"scenario": sc["name"], "condition_index": ci, "member": u["key"], "seed": s,
                            "kwargs": kw, "showcase": cond["name"] == show and k == 0} for k, s in enumerate(ep_seeds)]
                    if engine_of(kw) in BATCHED_ENGINES:
                        vector.setdefault((env_id, "baseline", ctrl), []).extend(eps)
                    else:
                        jobs.append({"kind": "baseline", "controller": ctrl, "env_id": env_id, "manifest": None,
                                     "episodes": eps})
            else:
                for mi, member in enumerate(u["members"]):
                    eps = []
                    for ci, cond in enumerate(sc["conditions"]):
                        kw = S.merge_kwargs(agent_kwargs[member], sc["base"], cond["kwargs"])
                        eps += [{"scenario": sc["name"], "condition_index": ci, "member": member, "seed": s,
                                 "kwargs": kw, "showcase": cond["name"] == show and k == 0 and mi == 0}
                                for k, s in enumerate(ep_seeds)]
                    # a run folder's agent is loaded in the worker by its absolute path
                    ctrl = u.get("run", {}).get(member, member)
                    man = None if "run" in u else manifest
                    manifests[(env_id, "agent", ctrl)] = man
                    vector.setdefault((env_id, "agent", ctrl), []).extend(
                        ep for ep in eps if engine_of(ep["kwargs"]) in BATCHED_ENGINES)
                    single = [ep for ep in eps if engine_of(ep["kwargs"]) not in BATCHED_ENGINES]
                    jobs += [{"kind": "agent", "controller": ctrl, "env_id": env_id, "manifest": man,
                              "episodes": single[c0:c0 + AGENT_CHUNK]} for c0 in range(0, len(single), AGENT_CHUNK)]
    for (env_id, kind, ctrl), eps in vector.items():
        man = manifests.get((env_id, kind, ctrl))
        jobs += [{"kind": kind, "controller": ctrl, "env_id": env_id, "manifest": man, "episodes": b}
                 for b in _batches(eps, env_id, batch) if b]
    for i, j in enumerate(jobs):
        j["id"] = i
    return jobs, slots


def describe_job(job: dict) -> str:
    """``job 3 (arm-cosine × arm-mvc, seeds [1000, 1001])``: how an error names a job."""
    scen = sorted({ep["scenario"] for ep in job["episodes"]})
    seeds = sorted({ep["seed"] for ep in job["episodes"]})
    return f"job {job['id']} ({', '.join(scen)} × {job['controller']}, seeds {seeds})"


def check_env_kwargs(suite: dict, agent_kwargs: dict, units: dict) -> None:
    """Make every scenario × condition env once (and once per agent interface) so bad kwargs fail now."""
    for sc in suite["scenarios"]:
        extra = [{}] + [agent_kwargs[m] for u in units.get(sc["env_id"], []) if u["kind"] == "agent"
                        for m in u["members"]]
        distinct = []
        for x in extra:
            if x not in distinct:
                distinct.append(x)
        for cond in sc["conditions"]:
            for x in distinct if cond is sc["conditions"][0] else [{}]:
                kw = S.merge_kwargs(x, sc["base"], cond["kwargs"])
                try:
                    make_env(sc["env_id"], kw).close()
                except Exception as e:
                    raise EvalError(f"scenario {sc['name']!r}, condition {cond['name']!r}: {sc['env_id']} "
                                    f"rejects kwargs {kw}: {type(e).__name__}: {e}") from e


def apply_user_condition(suite: dict, user_kw: dict, notes: list[str]) -> None:
    """Replace each scenario's conditions by the user's (dropping scenarios whose env rejects the keys)."""
    name = S.condition_name(user_kw)
    kept, errors = [], []
    for sc in suite["scenarios"]:
        kw = S.merge_kwargs(sc["base"], user_kw)
        try:
            make_env(sc["env_id"], kw).close()
        except TypeError as e:  # an unknown key for this env: drop the scenario
            notes.append(f"scenario {sc['name']!r} dropped: {sc['env_id']} does not take {sorted(user_kw)} ({e})")
            errors.append(f"{sc['env_id']}: {e}")
            continue
        except Exception as e:
            raise EvalError(f"--condition {user_kw}: {sc['env_id']} rejects it: {type(e).__name__}: {e}") from e
        sc["conditions"] = [S.condition(name, user_kw, ["custom"])]
        sc["showcase"] = name if sc.get("showcase") else None
        kept.append(sc)
    if not kept:
        raise EvalError(f"--condition {user_kw}: no environment of suite {suite['name']!r} accepts it: "
                        + "; ".join(errors))
    suite["scenarios"] = kept
    # the arm's success is relative to the nominal condition, which a custom condition replaces
    if suite.pop("arm_success", None) is not None:
        notes.append("arm success not scored: it is relative to the suite's nominal condition, replaced by "
                     "--condition")
