"""The evaluation on the vector envs: the same episodes as the single env, and results that depend on
neither the batch size nor the worker count."""
import json

import pytest

from eval.__main__ import run
from eval.run import plan as plan_mod
from eval.run.prepare import EvalArgs, prepare
from eval.tools import vector_check

# one committed agent per task beside the baselines (agents go through the padded batched predict)
AGENTS = ["ppo-dip-s0", "sac-res-arm-s0"]


def test_vector_jobs_give_the_single_env_episodes():
    """Every baseline (and zero) on the paper suite's scenarios, two episodes per condition, and one agent per
    task: the metrics of each episode from the vector env equal those of the single analytic env (scalar
    baselines through OneEnv) to the issue's 1e-6 relative, every verdict the same (measured: equal to the
    last bit, max rel 0)."""
    res = vector_check.compare("paper", ["baselines", "zero"] + AGENTS, episodes=2)
    assert res["ok"], res["rows"]
    assert {r["controller"] for r in res["rows"]} >= {"arm-ecc", "arm-mvc", "arm-mvc-scheduled", "dip-sfc",
                                                     "dip-hybrid", "dip-hybrid-predicted", "zero", *AGENTS}
    assert all(r["episodes"] >= 8 for r in res["rows"])


def _doc(out):
    d = json.loads((out / "results.json").read_text())
    for k in ("timing", "git", "host", "executor"):
        d.pop(k)
    return d


def test_results_do_not_depend_on_batch_size_or_workers(tmp_path, monkeypatch):
    """paper-quick (3 episodes per condition) with batches of 128 on 1 and 2 workers and of 4 on 1 worker: the
    same results.json (timing and provenance aside), though the plans differ."""
    common = dict(suite="paper-quick", episodes=3, controllers=["dip-hybrid", "arm-mvc", "zero"] + AGENTS,
                  quiet=True, no_plots=True)
    sizes = {}
    for key, batch, workers in (("a", 128, 1), ("b", 4, 1), ("c", 128, 2)):
        monkeypatch.setattr(plan_mod, "VECTOR_BATCH", batch)
        _, _, jobs, _ = prepare(EvalArgs(out=str(tmp_path / key), **common), [])
        sizes[key] = max(len(j["episodes"]) for j in jobs)
        assert run(EvalArgs(out=str(tmp_path / key), workers=workers, **common)) == 0
    assert sizes["a"] == 6 and sizes["b"] == 4     # a pendulum scenario's 2 conditions x 3 seeds in one batch, or not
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
