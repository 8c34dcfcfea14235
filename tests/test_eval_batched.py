"""The evaluation on the vector envs: the same episodes as the single env, and results that depend on
neither the batch size nor the worker count."""
import json

import pytest

import baselines
from envs.episode import PENDULUM_ID
from eval.__main__ import run
from eval.run import plan as plan_mod
from eval.run import suites as S
from eval.run.prepare import EvalArgs, prepare
from eval.tools import vector_check

# a committed agent beside the baselines (agents go through the padded batched predict)
AGENTS = ["ppo-dip-s0"]
# every baseline but dip-hybrid-adaptive, whose 625 candidates at 200 Hz cost 4.8 CPU s here (11.5 on 5 s
# episodes), half as much as the six others together; its batch form equals its scalar form row for row on every
# condition kind in tests/test_baselines_batched.py, and the vector job's path is the same for every baseline
BASELINES = [n for n in baselines.names() if n != "dip-hybrid-adaptive"]


EPISODE_S = 2.5     # s, every episode of the check (the paper's are 8 s and 20 s)


def test_vector_jobs_give_the_single_env_episodes(monkeypatch):
    """Every baseline but dip-hybrid-adaptive (BASELINES) and zero on the paper suite's scenarios, one episode
    per condition (a vector job then spans the scenario's two conditions), and one agent: the metrics of each
    episode from the vector env equal those of the single analytic env (scalar baselines through OneEnv; the
    agent through envs.episode.rollout_batch) to the issue's 1e-6 relative, every verdict the same
    (measured: equal to the last bit, max rel 0; the full suite's check is in docs/engines.md).

    Episodes of 2.5 s (5 s before: 28 CPU s then, 12.5 now): every condition as in the suite, 1.25
    periods of the default disturbance (both signs of its swing), the arm's references past their turn at
    2 s (the move back), and on the pendulum what the 5 s had, asserted: the ankle stop's contacts (in some
    episode of every controller: measured up to 26 contacts an episode, none only in dip-sfc's two paper
    starts and dip-hybrid-predicted's undisturbed one) and dip-sfc's saturated random starts (94-95 % of
    the steps)."""
    vector = []
    real = vector_check.run_job

    def run_job(job):          # the vector jobs' episodes, kept to check what happened in them
        out = real(job)
        if job.get("vector", True):
            vector.extend(dict(r, env_id=job["env_id"]) for r in out[1])
        return out

    monkeypatch.setattr(vector_check, "run_job", run_job)
    res = vector_check.compare("paper", BASELINES + ["zero"] + AGENTS, episodes=1, episode_s=EPISODE_S)
    assert res["ok"], res["rows"]
    assert {r["controller"] for r in res["rows"]} >= {"arm-ecc", "arm-mvc", "arm-mvc-scheduled", "dip-sfc",
                                                     "dip-hybrid", "dip-hybrid-predicted", "zero", *AGENTS}
    # a task's 2 scenarios x 2 conditions (zero runs on both tasks)
    assert all(r["episodes"] == (8 if r["controller"] == "zero" else 4) for r in res["rows"])
    assert len(vector) == sum(r["episodes"] for r in res["rows"])
    pen = [r for r in vector if r["env_id"] == PENDULUM_ID]
    for c in {r["member"] for r in pen}:
        m = [r["metrics"] for r in pen if r["member"] == c]
        assert any(x["stop_contacts"] > 0 for x in m), c
    assert max(r["metrics"]["saturation_frac"] for r in pen if r["member"] == "dip-sfc") > 0.9


def _doc(out):
    d = json.loads((out / "results.json").read_text())
    for k in ("timing", "git", "host", "executor"):
        d.pop(k)
    return d


@pytest.mark.full   # three paper-quick runs (about 24 CPU s): make test-full; make test keeps tests/test_eval.py's
#                    1- and 2-worker smoke runs and tests/test_agents.py's agent alone and in a batch
def test_results_do_not_depend_on_batch_size_or_workers(tmp_path, monkeypatch):
    """paper-quick (2 episodes per condition) with batches of 128 on 1 and 2 workers and of 3 on 1 worker: the
    same results.json (timing and provenance aside), though the plans differ.  Its scenarios run 5 s episodes
    (conditions and the arm's success criterion as in the suite), to keep the three runs quick."""
    suite = S.get_suite

    def short(name):
        doc = suite(name)
        for sc in doc["scenarios"]:
            sc["base"] = dict(sc["base"], episode_s=5.0)
        return doc

    monkeypatch.setattr(S, "get_suite", short)
    common = dict(suite="paper-quick", episodes=2, controllers=["dip-hybrid", "arm-mvc"] + AGENTS,
                  quiet=True, no_plots=True)
    sizes = {}
    for key, batch, workers in (("a", 128, 1), ("b", 3, 1), ("c", 128, 2)):
        monkeypatch.setattr(plan_mod, "VECTOR_BATCH", batch)
        _, _, jobs, _ = prepare(EvalArgs(out=str(tmp_path / key), **common), [])
        sizes[key] = max(len(j["episodes"]) for j in jobs)
        assert run(EvalArgs(out=str(tmp_path / key), workers=workers, **common)) == 0
    assert sizes["a"] == 8 and sizes["b"] == 3     # the pendulum: 2 scenarios x 2 conditions x 2 seeds in one batch, or not
    a = _doc(tmp_path / "a")
    assert a["engine"] == ["analytic"]
    assert a == _doc(tmp_path / "b")
    assert a == _doc(tmp_path / "c")


def test_engine_flag_and_condition_must_agree(tmp_path):
    with pytest.raises(Exception, match="--engine pybullet and --condition engine=analytic disagree"):
        prepare(EvalArgs(suite="smoke", out=str(tmp_path), engine="pybullet", condition=["engine=analytic"]), [])
    _, _, jobs, _ = prepare(EvalArgs(suite="smoke", out=str(tmp_path), engine="pybullet",
                                     controllers=["arm-mvc"]), [])
    assert {ep["kwargs"]["engine"] for j in jobs for ep in j["episodes"]} == {"pybullet"}
