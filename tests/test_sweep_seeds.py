"""Searches for randomized recipes: the periodic evaluation on the randomized task (``--eval-randomize``) and
a search trial over several tuning seeds reporting the mean (train.sweeps.seeds).

The trial's children are replaced by a stand-in script (the same stdout protocol, no training), so the mean,
its timing against the final step and the resume are checked in a second; the real children are the
``python -m train`` runs every other training test covers.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from train.run import EVAL_ENV_SEED_OFFSET, TrainArgs, TrainError, make_config, make_envs
from train.sweeps.seeds import MARK, STATE_FILE, SeedMeans, mean_metrics, run_seeds, seed_dir, trial_info

ROOT = Path(__file__).resolve().parent.parent
PEN, ARM = "DoublePendulumBalance-v0", "TwoLinkArmTracking-v0"
RAND_PPO = str(ROOT / "agents" / "hyperparams" / "randomized" / "ppo.yml")


def _arm(t, rms):
    return {"timesteps": t, "rms_deg": rms, "mean_reward": -10 * rms, "episodes": 3, "eval_time_s": 1.0}


def test_mean_over_seeds_and_when_it_is_reported():
    # pendulum: score = balanced − rms/100, the mean of the seeds' scores (= the score of the means)
    m = mean_metrics(PEN, {20: {"timesteps": 100, "balanced_fraction": 1.0, "rms_theta1_deg": 2.0, "episodes": 5},
                           21: {"timesteps": 100, "balanced_fraction": 0.4, "rms_theta1_deg": 6.0, "episodes": 5}})
    assert m["balanced_fraction"] == pytest.approx(0.7) and m["rms_theta1_deg"] == pytest.approx(4.0)
    assert m["score"] == pytest.approx((0.98 + 0.34) / 2) and m["score_min"] == pytest.approx(0.34)
    assert m["score_s20"] == pytest.approx(0.98) and m["episodes"] == 10 and m["seeds"] == 2
    with pytest.raises(ValueError, match="different steps"):
        mean_metrics(ARM, {20: _arm(100, 1.0), 21: _arm(200, 1.0)})

    sm = SeedMeans(ARM, [20, 21], timesteps=200)
    sm.add(20, _arm(100, 1.0))
    sm.add(20, _arm(200, 0.5))
    assert sm.ready() == []                          # seed 21 has not reached step 100
    sm.add(21, _arm(100, 3.0))
    (r,) = sm.ready()
    assert r["timesteps"] == 100 and r["score"] == pytest.approx(-2.0) and r["rms_deg"] == pytest.approx(2.0)
    assert sm.ready() == []                          # reported once
    sm.add(21, _arm(200, 1.5))
    assert sm.ready() == []                          # the final step waits for every seed's saved run
    sm.finish(20)
    sm.finish(21)
    (r,) = sm.ready()
    assert r["timesteps"] == 200 and r["score"] == pytest.approx(-1.0) and r["score_min"] == pytest.approx(-1.5)
    again = SeedMeans(ARM, [20, 21], 200, json.loads(json.dumps(sm.state())))
    assert again.reported == 200 and again.history == sm.history
    with pytest.raises(ValueError, match="not this trial's"):
        SeedMeans(ARM, [20, 22], 200, sm.state())


# a stand-in for ``python -m train.sweeps.seeds ARGS``: the arm's RMS at step t is (seed − 19) · 1000 / t deg,
# reported at every 100 steps up to ``timesteps``; a resumed seed starts after its folder's checkpoint step
FAKE = '''
import json, os, sys, time
from pathlib import Path
kw = json.loads(sys.argv[-1])
run, seed, total = Path(kw["out"]), kw["seed"], kw["timesteps"]
run.mkdir(parents=True, exist_ok=True)
start = int((run / "ck").read_text()) if kw["resume"] else 0
(run / "config.yml").write_text("x")
(run / "resumed").write_text(str(kw["resume"]))
(run / "pid").write_text(str(os.getpid()))
print("a line of the run's own output", flush=True)
last = None
for t in range(start + 100, total + 1, 100):
    last = {"timesteps": t, "rms_deg": (seed - 19) * 1000.0 / t, "episodes": 2}
    print(MARK + json.dumps({"kind": "eval", "metrics": last}), flush=True)
    (run / "ck").write_text(str(t))
    if kw.get("hyperparams", {}).get("stop_at") == t:
        wait = kw["hyperparams"].get("wait_for")  # a sibling's run.json: its evaluations are out before we die
        while wait and not Path(wait).is_file():
            time.sleep(0.01)
        sys.exit(3)
    time.sleep(kw.get("hyperparams", {}).get("sleep", 0))
(run / "run.json").write_text(json.dumps({"status": "finished", "num_timesteps": total, "last_eval": last,
                                          "wall_time_s": 1.0}))
print(MARK + json.dumps({"kind": "done", "status": "finished", "last_eval": last}), flush=True)
'''


def _fake_python(tmp_path) -> str:
    p = tmp_path / "fake-python"
    p.write_text(f"#!{sys.executable}\nMARK = {MARK!r}\n" + FAKE)
    p.chmod(0o755)
    return str(p)


def test_trial_over_seeds_reports_the_mean_and_resumes(tmp_path):
    trial = tmp_path / "trials" / "abc"
    args = {s: {"seed": s, "timesteps": 300, "out": str(seed_dir(trial, s)), "hyperparams": {}} for s in (20, 21)}
    got = []
    run_seeds(ARM, args, 300, trial / STATE_FILE, got.append, python=_fake_python(tmp_path))
    # seed 20 has RMS 1000/t, seed 21 2000/t: the mean 1500/t at every step, each step once, in order
    assert [r["timesteps"] for r in got] == [100, 200, 300]
    assert [r["score"] for r in got] == pytest.approx([-15.0, -7.5, -5.0])
    assert [r["score_min"] for r in got] == pytest.approx([-20.0, -10.0, 20000 / -3000])
    assert trial_info(trial, [20, 21], 300) == {"status": "finished", "num_timesteps": 300, "wall_time_s": 2.0}

    # interrupted: seed 21 stops after step 200, its trial raises (Tune restarts it); steps 100, 200 reported
    trial2 = tmp_path / "trials" / "def"
    args2 = {s: dict(a, out=str(seed_dir(trial2, s))) for s, a in args.items()}
    # (seed 21 waits for seed 20's saved run before it dies, so both seeds' steps 100, 200 are out by then)
    args2[21]["hyperparams"] = {"stop_at": 200, "wait_for": str(seed_dir(trial2, 20) / "run.json")}
    got = []
    with pytest.raises(RuntimeError, match="tuning seed 21 .* ended without finishing"):
        run_seeds(ARM, args2, 300, trial2 / STATE_FILE, got.append, python=_fake_python(tmp_path))
    assert [r["timesteps"] for r in got] == [100, 200]
    assert trial_info(trial2, [20, 21], 300)["status"] == "unfinished"
    # restarted: seed 20 finished (not retrained), seed 21 resumes from its checkpoint; only step 300 reported
    (seed_dir(trial2, 20) / "resumed").unlink()
    args2[21]["hyperparams"] = {}
    got = []
    run_seeds(ARM, args2, 300, trial2 / STATE_FILE, got.append, python=_fake_python(tmp_path))
    assert [r["timesteps"] for r in got] == [300] and got[0]["score"] == pytest.approx(-5.0)
    assert not (seed_dir(trial2, 20) / "resumed").exists()
    assert (seed_dir(trial2, 21) / "resumed").read_text() == "True"
    assert json.loads((trial2 / STATE_FILE).read_text())["reported"] == 300


def test_a_stopped_trial_stops_its_seeds(tmp_path):
    """Tune stops a pruned trial by raising out of its report (SystemExit): the seeds' processes end too."""
    import os
    trial = tmp_path / "trials" / "p"
    args = {s: {"seed": s, "timesteps": 100_000, "out": str(seed_dir(trial, s)), "hyperparams": {"sleep": 0.05}}
            for s in (20, 21)}

    def pruned(m):
        raise SystemExit(0)
    with pytest.raises(SystemExit):
        run_seeds(ARM, args, 100_000, trial / STATE_FILE, pruned, python=_fake_python(tmp_path))
    for s in (20, 21):
        pid = int((seed_dir(trial, s) / "pid").read_text())
        with pytest.raises(ProcessLookupError):  # ended (SIGTERM) and reaped, long before its 1,000 evaluations
            os.kill(pid, 0)
        assert not (seed_dir(trial, s) / "run.json").exists()
    assert json.loads((trial / STATE_FILE).read_text())["reported"] == 100


def test_too_few_cpus_and_a_seed_folder_export_are_refused(tmp_path):
    from train.export import ExportArgs, ExportError, export
    from train.sweeps.spec import SweepArgs, SweepError
    from train.sweeps.tune import run_sweep
    doc = yaml.safe_load((ROOT / "agents" / "sweeps" / "ppo-rand-arm.yml").read_text())
    (tmp_path / "s.yml").write_text(yaml.safe_dump(doc))
    out = tmp_path / "out"
    with pytest.raises(SweepError, match="--num-cpus 1: a trial of ppo-rand-arm-optuna needs 2 CPUs"):
        run_sweep(SweepArgs(str(tmp_path / "s.yml"), out=str(out), num_cpus=1))
    assert not out.exists()
    trial = tmp_path / "trials" / "t"
    for s in (20, 21):
        seed_dir(trial, s).mkdir(parents=True)
        (seed_dir(trial, s) / "config.yml").write_text("x")
    with pytest.raises(ExportError, match=r"trial over tuning seeds \(seed-20, seed-21\).*seed-20 --name"):
        export(ExportArgs(run_dir=str(trial), name="x", no_score=True))


def _reset_draws(eval_env):
    eval_env.reset()
    return eval_env.venv.reset_infos[0].get("randomization")


def test_eval_randomize_gives_the_eval_env_the_recipe_ranges(tmp_path):
    import gymnasium as gym
    import envs  # noqa: F401
    spec = yaml.safe_load(open(RAND_PPO))[ARM]["env_kwargs"]["randomize"]
    kw = dict(algo="ppo", env=ARM, seed=20, conf_file=RAND_PPO, timesteps=2048, hyperparams={"n_envs": 1})
    cfg, res = make_config(TrainArgs(**kw, out=str(tmp_path / "r"), eval_randomize=True))
    assert cfg["eval_randomize"] is True and cfg["eval_env_seed"] == EVAL_ENV_SEED_OFFSET + 20 == 500020
    assert cfg["eval_env_kwargs"]["randomize"] == spec and "randomize" not in cfg["policy_env_kwargs"]
    _, eval_env, _ = make_envs(TrainArgs(**kw), cfg, res, tmp_path / "r")
    eval_env.seed(cfg["eval_env_seed"])
    draws = _reset_draws(eval_env)
    # the same draws as a single env of the recipe's ranges reset with seed 500020 (TaskEval reseeds it so
    # before every evaluation: every evaluation sees the same episodes)
    ref = gym.make(ARM, **cfg["eval_env_kwargs"])
    _, info = ref.reset(seed=500020)
    assert draws == info["randomization"] and draws["mass1"] != 1.0
    assert 0.7 <= draws["mass1"] <= 1.1 and 0.0 <= draws["disturbance.amplitude"] <= 56.25
    eval_env.seed(cfg["eval_env_seed"])
    assert _reset_draws(eval_env) == draws
    eval_env.close()

    # the default: the nominal task (nothing drawn), as before the option
    cfg0, res0 = make_config(TrainArgs(**kw, out=str(tmp_path / "n")))
    assert cfg0["eval_randomize"] is False and "randomize" not in cfg0["eval_env_kwargs"]
    _, nominal, _ = make_envs(TrainArgs(**kw), cfg0, res0, tmp_path / "n")
    nominal.seed(cfg0["eval_env_seed"])
    assert not _reset_draws(nominal)
    nominal.close()

    # a recipe without ranges is refused by name; a resumed run keeps what its config.yml recorded
    with pytest.raises(TrainError, match="--eval-randomize: .* no randomize spec"):
        make_config(TrainArgs(algo="ppo", env=ARM, out=str(tmp_path / "x"), eval_randomize=True))
    (tmp_path / "r").mkdir()
    (tmp_path / "r" / "config.yml").write_text(yaml.safe_dump(cfg))
    resumed, _ = make_config(TrainArgs(**kw, out=str(tmp_path / "r"), resume=True))
    assert resumed["eval_env_kwargs"]["randomize"] == spec
    with pytest.raises(TrainError, match="trained with --eval-randomize True, not False"):
        make_config(TrainArgs(**kw, out=str(tmp_path / "r"), resume=True, eval_randomize=False))


def test_cli_flag_and_the_trial_command():
    from train.__main__ import parse_args
    from train.sweeps.overrides import train_command
    assert parse_args(["--algo", "ppo", "--env", ARM]).eval_randomize is None
    assert parse_args(["--algo", "ppo", "--env", ARM, "--eval-randomize"]).eval_randomize is True
    cmd = train_command("ppo", ARM, 21, 1000, RAND_PPO, {}, {}, 500, 2, "/tmp/t/seed-21", eval_randomize=True)
    args = parse_args(cmd.split()[3:])
    assert args.eval_randomize is True and args.seed == 21 and args.out == "/tmp/t/seed-21"
    assert np.isfinite(args.timesteps)
