"""python -m train.bench_offpolicy's logic without its trainings: the target rule, resume, ratios, the table;
the per-evaluation log it reads (one tiny real run); the optional sbx-sac algorithm's missing-package error."""
from __future__ import annotations

import importlib
import inspect
import json
from pathlib import Path

import pytest

from train import bench_offpolicy as bo
from train import config as cfgmod

ROOT = Path(__file__).resolve().parent.parent
PEN = "DoublePendulumBalance-v0"


def _eval(steps, frac, cpu, wall, eval_cpu, cpu0=5.0):
    return {"episodes": 10, "balanced_fraction": frac, "timesteps": steps, "cpu_s": cpu, "cpu_start_s": cpu0,
            "wall_s": wall, "eval_cpu_s": eval_cpu}


def test_args_are_checked():
    bo.StudyArgs(out="x").check()
    for kw, msg in [({"routes": ["sac-ref", "ppo"]}, "unknown route"), ({"routes": ["crossq", "crossq"]}, "twice"),
                    ({"cap": 0}, "cap must be"), ({"eval_freq": 70_000}, "above the cap"),
                    ({"target": 0.0}, "target must be"), ({"target": 1.5}, "target must be"),
                    ({"seed": -1}, "seed must be")]:
        with pytest.raises(bo.StudyError, match=msg):
            bo.StudyArgs(out="x", **kw).check()


def test_route_command_puts_checkpoints_on_the_evaluations():
    a = bo.StudyArgs(out="o", seed=3, cap=1000, eval_freq=250, eval_episodes=4)
    cmd = bo.route_command(bo.ROUTES["sac-utd025"], a, Path("o/sac-utd025-s3"))
    assert cmd[1:3] == ["-m", "train"]
    assert cmd[cmd.index("--save-freq") + 1] == cmd[cmd.index("--eval-freq") + 1] == "250"
    assert cmd[cmd.index("--hyperparams") + 1:] == ["train_freq:8", "gradient_steps:2", "batch_size:1024"]
    assert cmd[cmd.index("--engine") + 1] == "analytic" and cmd[cmd.index("--seed") + 1] == "3"


def test_read_evals_drops_a_cut_last_line_only(tmp_path):
    p = tmp_path / "task_evals.jsonl"
    assert bo.read_evals(p) == []
    p.write_text(json.dumps(_eval(2000, 0.1, 20, 15, 3)) + "\n" + '{"episodes": 1')
    assert [e["timesteps"] for e in bo.read_evals(p)] == [2000]
    p.write_text('{"episodes"\n' + json.dumps(_eval(2000, 0.1, 20, 15, 3)) + "\n")
    with pytest.raises(bo.StudyError, match=":1: not a JSON line"):
        bo.read_evals(p)


def test_first_target_needs_the_fraction_and_the_paper_start():
    evals = [_eval(2000, 0.5, 20.0, 15.0, 3.0), _eval(4000, 0.9, 45.5, 31.0, 6.0),
             _eval(6000, 0.8, 70.0, 47.0, 9.0), _eval(8000, 1.0, 96.25, 63.0, 12.0)]
    asked = []

    def paper(steps):
        asked.append(steps)
        return {"paper": steps >= 8000, "score_random_success": 0.95}
    hit = bo.first_target(evals, 0.9, paper)
    # only the evaluations at or past 90 % are checked, in order, until one balances the paper start
    assert asked == [4000, 8000]
    assert hit["steps"] == 8000 and hit["candidates_rejected"] == 1
    assert hit["cpu_s"] == pytest.approx(91.25) and hit["eval_cpu_s"] == 12.0 and hit["wall_s"] == 63.0
    assert bo.first_target(evals, 0.9, lambda s: {"paper": False}) is None
    assert bo.first_target(evals[:1], 0.9, paper) is None


def _result(name, target, steps_per_wall, steps_per_cpu):
    if target is not None:
        target = dict(target, eval_cpu_s=50.0, paper=True, score_random_success=0.95)
    return {"route": name, "target": target, "steps_per_wall_s": steps_per_wall, "steps_per_cpu_s": steps_per_cpu,
            "best_balanced_fraction": 0.7}


def test_ratios_against_the_reference():
    res = {"sac-ref": _result("sac-ref", {"steps": 40000, "cpu_s": 400.0, "wall_s": 800.0}, 50.0, 100.0),
           "crossq": _result("crossq", {"steps": 20000, "cpu_s": 300.0, "wall_s": 200.0}, 100.0, 80.0),
           "sbx-sac": _result("sbx-sac", None, 150.0, 300.0)}
    r = bo.ratios(res)
    assert r["sac-ref"] == {"steps": 1.0, "cpu_s": 1.0, "wall_s": 1.0, "steps_per_wall_s": 1.0, "steps_per_cpu_s": 1.0}
    assert r["crossq"] == {"steps": 0.5, "cpu_s": 0.75, "wall_s": 0.25, "steps_per_wall_s": 2.0,
                           "steps_per_cpu_s": 0.8}
    assert r["sbx-sac"]["cpu_s"] is None and r["sbx-sac"]["steps_per_cpu_s"] == 3.0
    no_ref = bo.ratios({"crossq": res["crossq"]})
    assert set(no_ref["crossq"].values()) == {None}
    res["crossq-cut"] = dict(_result("crossq", None, 30.0, 20.0), stopped_dominated=True, cpu_limit_s=400.0,
                             env_steps=9000)
    rows = bo.table(res, bo.ratios(res), 60_000)
    assert "not reached by 9,000: stopped past the reference's 400 CPU s (best eval 70%)" in rows[5]
    assert rows[3].startswith("| crossq | 20,000 | 300 (50) | 200 | 0.75 | 0.25 | 100 | 80 | yes, 95% |"), rows[3]
    assert "not reached by 60,000 (best eval 70%)" in rows[4]


def test_a_finished_route_is_kept_and_an_interrupted_one_refused_if_foreign(tmp_path, monkeypatch):
    a = bo.StudyArgs(out=str(tmp_path), routes=["crossq"], seed=1)
    run_dir = tmp_path / "crossq-s1"
    run_dir.mkdir()
    cmd = bo.route_command(bo.ROUTES["crossq"], a, run_dir)
    shown = " ".join(["python", *cmd[1:]])
    kept = dict(_result("crossq", {"steps": 20000, "cpu_s": 300.0, "wall_s": 200.0}, 100.0, 80.0), command=shown,
                stop_at_target=True)
    (run_dir / bo.ROUTE_FILE).write_text(json.dumps(kept))

    def no_training(*args, **kwargs):
        raise AssertionError("a finished route was trained again")
    monkeypatch.setattr(bo.subprocess, "Popen", no_training)
    doc = bo.run_study(a)
    assert doc["routes"]["crossq"] == kept and doc["reference"] is None
    on_disk = json.loads((tmp_path / "study-s1.json").read_text())
    assert on_disk["routes"]["crossq"]["target"]["steps"] == 20000 and not list(tmp_path.glob("*.tmp"))
    # a route cut at another route's CPU limit is not kept for another limit (it would be trained again)
    (run_dir / bo.ROUTE_FILE).write_text(json.dumps(dict(kept, stopped_dominated=True, cpu_limit_s=100.0)))
    assert bo._run_route(bo.ROUTES["crossq"], a, print, cpu_limit=100.0)["cpu_limit_s"] == 100.0
    (run_dir / "command.txt").write_text(shown + "\n")
    with pytest.raises(AssertionError, match="trained again"):
        bo._run_route(bo.ROUTES["crossq"], a, print, cpu_limit=200.0)
    assert not (run_dir / bo.ROUTE_FILE).exists()  # the cut route's folder was cleared for the new run
    assert bo.cpu_so_far([]) == 0.0 and bo.cpu_so_far([_eval(2000, 0.0, 30.5, 20.0, 3.0)]) == 25.5
    # a folder without route.json that is not a training run folder is not deleted
    (run_dir / "notes.txt").write_text("mine")
    with pytest.raises(bo.StudyError, match="not a training run folder"):
        bo.run_study(a)
    assert (run_dir / "notes.txt").is_file()


def test_tuned_crossq_recipe_resolves_to_constructor_arguments():
    from agents.algos import algo_class
    hp, env_kwargs = cfgmod.load_hyperparams("crossq", PEN, ROOT / "agents/hyperparams/tuned/crossq.yml")
    sac, sac_env_kwargs = cfgmod.load_hyperparams("sac", PEN, ROOT / "agents/hyperparams/tuned/sac.yml")
    assert env_kwargs == sac_env_kwargs and hp["env_wrapper"] == sac["env_wrapper"]  # the same task design
    res = cfgmod.resolve("crossq", hp, 1)
    assert set(res["algo_kwargs"]) <= set(inspect.signature(algo_class("crossq").__init__).parameters)


@pytest.mark.slow
def test_each_evaluation_is_logged_with_its_cpu_and_wall_seconds(tmp_path):
    """One tiny SAC run (200 env steps, an evaluation of one episode every 100 steps; ~7 CPU s, most of it the
    evaluation's two 500-step episodes): task_evals.jsonl."""
    from train.run import EVAL_LOG, TrainArgs, train
    out = tmp_path / "r"
    train(TrainArgs(algo="sac", env=PEN, seed=2, timesteps=200, out=str(out), eval_freq=100, eval_episodes=1,
                    save_freq=100, progress_bar=False, vec="single", engine="analytic",
                    hyperparams={"learning_starts": 100, "buffer_size": 1000, "batch_size": 32}))
    evals = bo.read_evals(out / EVAL_LOG)
    assert [e["timesteps"] for e in evals] == [100, 200]
    for prev, e in zip([None] + evals, evals):
        assert e["episodes"] == 1 and 0.0 <= e["balanced_fraction"] <= 1.0
        assert e["cpu_s"] >= e["cpu_start_s"] > 0 and e["wall_s"] > 0 and e["eval_cpu_s"] > 0
        if prev is not None:  # counters only grow
            assert e["cpu_s"] >= prev["cpu_s"] and e["wall_s"] > prev["wall_s"]
            assert e["eval_cpu_s"] >= prev["eval_cpu_s"]


@pytest.mark.parametrize("algo", ["sbx-sac", "sbx-tqc", "sbx-crossq"])
def test_sbx_algos_name_their_missing_package(monkeypatch, algo):
    from agents import algos
    from train.run import TrainArgs, TrainError, make_config
    real = importlib.import_module

    def without_sbx(name, *args, **kwargs):
        if name == "sbx" or name.startswith("sbx."):
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)
        return real(name, *args, **kwargs)
    monkeypatch.setattr(algos.importlib, "import_module", without_sbx)
    with pytest.raises(algos.MissingPackageError, match=f"algo '{algo}' needs the optional package 'sbx-rl'.*make setup-sbx"):
        algos.algo_class(algo)
    assert isinstance(algos.MissingPackageError("x"), algos.AlgoError)
    assert algos.algo_class("sac").__name__ == "SAC"  # the others unaffected
    with pytest.raises(TrainError, match="sbx-rl"):
        make_config(TrainArgs(algo=algo, env=PEN, out="/nonexistent/never-written"))
    assert algo in algos.ALGOS and algo in algos.OFF_POLICY and algo in cfgmod.ALGOS
