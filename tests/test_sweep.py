"""python -m train.sweep: the shipped sweep files validate; bad input is refused before Ray starts;
a tiny version of a shipped file runs on a 2-CPU Ray on this machine (--ray-address), is interrupted after
its first trial and resumed by a second command without retraining it; its best trial exports into a user
manifest; a tiny multi-seed search runs on the local Ray that the command starts itself (--num-cpus).

Speed belongs to benchmarks: nothing here is timed.
"""
from __future__ import annotations

import glob
import json
import os
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

import agents
from train import config as cfgmod
from train.sweeps.load import load_sweep
from train.sweeps.overrides import apply_overrides
from train.sweeps.spec import SWEEP_KEYS, SweepArgs, SweepError
from train.sweeps.tune import run_sweep

ROOT = Path(__file__).resolve().parent.parent
PEN, ARM = "DoublePendulumBalance-v0", "TwoLinkArmTracking-v0"
SHIPPED = sorted((ROOT / "agents" / "sweeps").glob("*.yml"))


def write(tmp_path, doc, name="s.yml") -> Path:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(doc, sort_keys=False))
    return p


BASE = {"algo": "ppo", "env_id": PEN, "seeds": [0], "timesteps": 2000}


#: shipped searches that keep their recipe's control rate (test_shipped_sweep_files_are_valid)
FIXED_RATE = {"ppo-hist-mix25-arm.yml"}


def test_shipped_sweep_files_are_valid():
    """Every shipped file loads and validates (keys, Optuna space, overrides, trial configs built)."""
    import importlib.util
    has_sbx = importlib.util.find_spec("sbx") is not None
    tasks = set()
    for path in SHIPPED:
        if not has_sbx and "algo: sbx-" in path.read_text():
            # an SBX search without sbx-rl (make test's set-up): refused before anything runs, naming the package
            with pytest.raises(SweepError, match="needs the optional package 'sbx-rl'.*make setup-sbx"):
                load_sweep(path)
            continue
        sw = load_sweep(path)
        # at least 6 trials: the SAC files were sized to 6 for the session that ran them (their tables carry the sha256)
        assert sw.kind == "search" and sw.num_samples >= 6 and sw.scheduler["type"] == "asha", path.name
        keys = set(sw.search)
        # the control rate is searched, except where the file keeps its recipe's: ppo-hist-mix25-arm searches the
        # history's length in control steps, whose span in ms (what holds a delay) the rate would change with it
        assert ("env_kwargs.control_hz" in keys) != (path.name in FIXED_RATE), path.name
        assert any(k.startswith("env_wrapper.") for k in keys), path.name     # reward shaping is searched
        assert "learning_rate" in keys and "gamma" in keys
        assert all(s < 62 for s in sw.seeds)  # training env seeds stay below eval/seeds.json's 1000
        tasks.add((sw.algos[0], sw.env_ids[0]))
    assert tasks >= {(a, e) for a in ("ppo", "sac", "td3") for e in (PEN, ARM)}
    # the randomized groups' searches: 24 trials, two tuning seeds, the objective on the randomized task
    for name in ("ppo-rand-arm", "ppo-res-rand-dip", "ppo-res-hist-1f-dip", "ppo-hist-mix25-arm") + (
            ("sac-hist-1f-dip",) if has_sbx else ()):
        sw = load_sweep(ROOT / "agents" / "sweeps" / f"{name}.yml")
        assert sw.num_samples >= 24 and sw.seeds == [20, 21] and sw.multi_seed and sw.eval_randomize, name
        assert "randomized" in sw.conf_file, name


@pytest.mark.parametrize("doc,match", [
    ({**BASE, "trials": 3}, "unknown key.*'trials'.*valid keys"),
    ({**BASE, "search": {"policy_kwargs.net_arch": {"choice": [[64, 64], [256, 256]]}}}, "categorical.*label"),
    ({**BASE, "search": {"learning_rate": {"loguniform": [0.0, 1e-3]}}}, "loguniform needs low > 0"),
    ({**BASE, "search": {"learning_rate": {"normal": [0.0, 1.0]}}}, "unknown distribution 'normal'"),
    ({**BASE, "search": {"gamma": {"uniform": [0.99, 0.9]}}}, "low < high"),
    ({**BASE, "grid": {"learning_rat": [1e-4]}}, "'learning_rat' is not a hyperparameter.*learning_rate"),
    ({**BASE, "grid": {"env_wrapper.Nope.x": [1]}}, "unknown wrapper 'Nope'"),
    ({**BASE, "grid": {"policy_kwargs.netarch": [[64]]}}, "'netarch' is not a keyword of ppo's policy.*net_arch"),
    ({**BASE, "grid": {"env_kwargs.control_hzz": [50.0]}}, "control_hzz"),
    ({**BASE, "seeds": [63]}, "overlap eval/seeds.json"),
    ({**BASE, "metric": "reward"}, "metric 'reward' is not reported"),
    ({**BASE, "algo": ["ppo", "sac"], "search": {"gamma": {"uniform": [0.9, 0.99]}}}, "one algo"),
    # the tuning seeds of a search: distinct, and each apart from the evaluation seeds (named in the message)
    ({**BASE, "seeds": [20, 20], "search": {"gamma": {"uniform": [0.9, 0.99]}}}, r"distinct.*\[20\]"),
    ({**BASE, "seeds": [20, 63], "search": {"gamma": {"uniform": [0.9, 0.99]}}}, "seeds: seed 63.*eval/seeds.json"),
    ({**BASE, "seeds": [20, 56250], "search": {"gamma": {"uniform": [0.9, 0.99]}}}, "seeds: seed 56250.*agents.score"),
    ({**BASE, "seeds": [20, -1], "search": {"gamma": {"uniform": [0.9, 0.99]}}}, "seeds: seed must be >= 0"),
    ({**BASE, "eval_randomize": "yes"}, "eval_randomize must be true or false"),
    ({**BASE, "eval_randomize": True}, "eval-randomize.*no randomize spec"),   # ppo.yml's pendulum is nominal
])
def test_bad_sweep_files_are_refused(tmp_path, doc, match):
    with pytest.raises(SweepError, match=match):
        load_sweep(write(tmp_path, doc))


def test_refusals_before_anything_is_written(tmp_path):
    ok = write(tmp_path, BASE)
    # an unreachable Ray address: refused within the short timeout, no sweep folder created
    out = tmp_path / "out"
    with pytest.raises(SweepError, match="cannot reach Ray at 127.0.0.1:9"):
        run_sweep(SweepArgs(str(ok), out=str(out), ray_address="127.0.0.1:9", ray_timeout_s=1.0))
    assert not out.exists()
    # a folder of another sweep: refused, its files untouched
    other = tmp_path / "other"
    other.mkdir()
    meta = {"sha256": "0" * 64, "sweep_file": "x.yml"}
    (other / "sweep.json").write_text(json.dumps(meta))
    (other / "results.csv").write_text("keep me\n")
    with pytest.raises(SweepError, match="belongs to another sweep"):
        run_sweep(SweepArgs(str(ok), out=str(other)))
    assert json.loads((other / "sweep.json").read_text()) == meta and (other / "results.csv").read_text() == "keep me\n"
    # the same sweep with an edited comment: taken as the same (new sha256 recorded, the old kept); a changed
    # value is another sweep, refused with the folder untouched
    from train.sweeps.tune import prepare_folder
    same = tmp_path / "same"
    prepare_folder(load_sweep(ok), same, resume=False)
    first = json.loads((same / "sweep.json").read_text())
    ok.write_text("# a comment added\n" + ok.read_text())
    prepare_folder(load_sweep(ok), same, resume=False)
    meta2 = json.loads((same / "sweep.json").read_text())
    assert meta2["sha256"] == load_sweep(ok).sha256 != first["sha256"] and meta2["previous_sha256"] == [first["sha256"]]
    assert (same / "sweep.yml").read_bytes() == ok.read_bytes()
    changed = write(tmp_path, {**BASE, "timesteps": 3000}, "changed.yml")
    with pytest.raises(SweepError, match="belongs to another sweep"):
        prepare_folder(load_sweep(changed), same, resume=False)
    assert json.loads((same / "sweep.json").read_text()) == meta2
    with pytest.raises(SweepError, match="holds no sweep"):
        run_sweep(SweepArgs(str(ok), out=str(tmp_path / "none"), resume=True))
    assert set(SWEEP_KEYS) >= {"algo", "env_id", "seeds", "timesteps", "grid", "search", "num_samples",
                               "max_concurrent"}


def test_overrides_reach_policy_env_and_wrapper_kwargs():
    hp, ekw = apply_overrides("sac", PEN, None, {
        "learning_rate": 5e-4, "policy_kwargs.net_arch": [256, 256], "policy_kwargs.activation_fn": "relu",
        "env_kwargs.control_hz": 100.0, "env_wrapper.PendulumAliveBonus.w1": 3.0, "env_wrapper.ActionScale.scale": 0.3})
    base_hp, base_ekw = cfgmod.load_hyperparams("sac", PEN)
    assert hp["learning_rate"] == 5e-4 and ekw == dict(base_ekw, control_hz=100.0)
    pk = cfgmod.resolve("sac", hp, 1)["algo_kwargs"]["policy_kwargs"]
    import torch.nn as nn
    assert pk["net_arch"] == [256, 256] and pk["activation_fn"] is nn.ReLU
    (bonus, kw1), (scale, kw2) = [next(iter(d.items())) for d in hp["env_wrapper"]]
    assert bonus.endswith("PendulumAliveBonus") and kw1 == {**base_hp["env_wrapper"][0][bonus], "w1": 3.0}
    assert scale.endswith("ActionScale") and kw2 == {"scale": 0.3}


def test_grid_space_crosses_algos_envs_seeds_and_labels_structured_values(tmp_path):
    from train.sweeps.overrides import trial_overrides
    from train.sweeps.tune import param_space
    sw = load_sweep(write(tmp_path, {**BASE, "algo": ["ppo"], "seeds": [0, 1], "fixed": {"n_envs": 2},
                                     "grid": {"gamma": [0.98, 0.99],
                                              "policy_kwargs.net_arch": [[64, 64], [32, 32]]}}))
    space, labels = param_space(sw)
    assert space["seed"] == {"grid_search": [0, 1]} and space["gamma"] == {"grid_search": [0.98, 0.99]}
    assert space["policy_kwargs.net_arch"] == {"grid_search": ["v0", "v1"]}
    trial = {"algo": "ppo", "env_id": PEN, "seed": 1, "gamma": 0.99, "policy_kwargs.net_arch": "v1",
             "__fixed__": space["__fixed__"], "__labels__": labels}
    assert trial_overrides(trial) == {"n_envs": 2, "gamma": 0.99, "policy_kwargs.net_arch": [32, 32]}


def _tiny_sweep(tmp_path) -> Path:
    """agents/sweeps/ppo-dip.yml cut down: 1024 steps, 2 trials one at a time, small rollouts, 50 Hz."""
    doc = yaml.safe_load((ROOT / "agents" / "sweeps" / "ppo-dip.yml").read_text())
    fixed = {"n_envs": 2, "n_steps": 256, "batch_size": 128, "n_epochs": 2, "env_kwargs.control_hz": 50.0}
    for k in fixed:
        doc["search"].pop(k, None)
    doc.update(name="tiny", timesteps=1024, num_samples=2, max_concurrent=1, eval_freq=512, eval_episodes=1,
               fixed=fixed, scheduler={"type": "asha", "grace_period": 512, "reduction_factor": 2})
    return write(tmp_path, doc, "tiny.yml")


def _sweep_cmd(sweep, out, *extra, ray=("--num-cpus", "2")):
    """``python -m train.sweep`` on a local 2-CPU Ray of its own, or on the Ray that ``ray`` names."""
    return [sys.executable, "-m", "train.sweep", str(sweep), "--out", str(out), *ray, *extra]


@pytest.fixture
def ray_2cpu():
    """The address of a 2-CPU Ray on this machine (one node), started for one test: the two commands of
    the interrupted sweep attach to it in turn, so Ray starts once, not once per command."""
    from ray.cluster_utils import Cluster
    c = Cluster(initialize_head=True, head_node_args={"num_cpus": 2, "include_dashboard": False})
    yield c.address
    c.shutdown()


@pytest.mark.slow
@pytest.mark.ray
def test_tiny_sweep_interrupted_resumes_and_exports(tmp_path, ray_2cpu):
    """Interrupted (SIGINT) after its first trial, resumed by a second command on the same Ray."""
    sweep, out = _tiny_sweep(tmp_path), tmp_path / "sweep"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    env.pop("RAY_ADDRESS", None)
    on = ("--ray-address", ray_2cpu)
    log = open(tmp_path / "log1", "w")
    proc = subprocess.Popen(_sweep_cmd(sweep, out, ray=on), cwd=ROOT, env=env, stdout=log, stderr=subprocess.STDOUT)
    first, deadline = None, time.time() + 400
    while first is None and time.time() < deadline and proc.poll() is None:
        for f in glob.glob(str(out / "trials" / "*" / "run.json")):
            if json.loads(Path(f).read_text()).get("status") == "finished":
                first = Path(f).parent
        time.sleep(0.2)
    assert first is not None, (tmp_path / "log1").read_text()[-3000:]
    # the tables are rewritten as each trial ends: the first trial's row is there before the sweep stops
    live = []
    while time.time() < deadline and proc.poll() is None and not any(r["status"] == "finished" for r in live):
        if (out / "results.csv").is_file():
            live = list(__import__("csv").DictReader(open(out / "results.csv")))
        time.sleep(0.1)
    assert [r["trial_id"] for r in live if r["status"] == "finished"] == [first.name], live
    assert float(next(r for r in live if r["status"] == "finished")["metric"]) <= 1.0
    assert all(r["status"] in ("finished", "unfinished") for r in live), live
    assert (out / "best.yml").is_file()
    proc.send_signal(signal.SIGINT)  # Tune saves the experiment state and returns
    assert proc.wait(timeout=240) == 130, (tmp_path / "log1").read_text()[-3000:]
    rows = list(__import__("csv").DictReader(open(out / "results.csv")))
    assert [r["status"] for r in rows].count("finished") == 1, rows

    # the folder lost (a new checkout has only the table): a new folder continues from the table, training only
    # the trial that did not end there (num_samples 2, one ended), the ended one told to Optuna, not retrained
    import shutil
    table = tmp_path / "committed"
    table.mkdir()
    for f in ("results.csv", "results.md"):
        shutil.copy(out / f, table / f)
    out2 = tmp_path / "continued"
    p = subprocess.run(_sweep_cmd(sweep, out2, "--continue-from", str(table), "--quiet", ray=on), cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=400)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    rows2 = {r["trial_id"]: r for r in __import__("csv").DictReader(open(out2 / "results.csv"))}
    (new_id,) = [t for t in rows2 if t != first.name]
    assert len(rows2) == 2 and rows2[first.name]["status"] == "finished", rows2
    assert [p.name for p in (out2 / "trials").iterdir()] == [new_id]
    assert json.loads((out2 / "sweep.json").read_text())["continues"]["ended_trials"] == [first.name]
    # ASHA's rung at 512 steps held the prior trial's value (its scores column): the new trial went on past it
    # only if it was not below (reduction factor 2: the cutoff is the one recorded value)
    at = {t: {int(k): v for k, v in json.loads(rows2[t]["scores"] or "{}").items()} for t in rows2}
    assert min(at[first.name]) == min(at[new_id]) >= 512, at
    below = at[new_id][min(at[new_id])] < at[first.name][min(at[first.name])]
    assert rows2[new_id]["status"] == ("pruned" if below else "finished"), (rows2[new_id], at)

    stopped = {r["trial_id"]: r for r in rows}
    p = subprocess.run(_sweep_cmd(sweep, out, "--resume", ray=on), cwd=ROOT, env=env, capture_output=True,
                       text=True, timeout=400)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    rows = list(__import__("csv").DictReader(open(out / "results.csv")))
    by_id = {r["trial_id"]: r for r in rows}
    (other,) = [t for t in by_id if t != first.name]
    assert len(rows) == 2 and by_id[first.name]["status"] == "finished", rows
    # Tune rebuilt ASHA with empty rungs; resume_asha gave it the first trial's value at its 512-step rung, so the
    # other trial went on past 512 only if it had passed the rung before the stop or is not below that value
    at = {t: {int(k): v for k, v in json.loads(by_id[t]["scores"] or "{}").items()} for t in by_id}
    before = {int(k) for k in json.loads((stopped.get(other) or {}).get("scores") or "{}")}
    if any(k >= 512 for k in before):
        assert by_id[other]["status"] == "finished", (by_id[other], at)
    else:
        below = at[other][min(at[other])] < at[first.name][min(at[first.name])]
        assert by_id[other]["status"] == ("pruned" if below else "finished"), (by_id[other], at)
    done = [r for r in rows if r["status"] == "finished"]
    assert sorted(int(r["rank"]) for r in done) == list(range(1, len(done) + 1))
    for r in rows:
        assert 0.0 <= float(r["balanced_fraction"]) <= 1.0 and float(r["rms_theta1_deg"]) > 0
        assert float(r["metric"]) == pytest.approx(float(r["balanced_fraction"]) - float(r["rms_theta1_deg"]) / 100)
        assert int(r["timesteps"]) >= (1024 if r["status"] == "finished" else 512)
        assert r["status"] != "finished" or float(r["wall_time_s"]) > 0
        assert json.loads(r["policy_kwargs.net_arch"]) in ([64, 64], [128, 128], [256, 256])  # a labelled choice, mapped
    # the trial that finished before the interruption was not retrained
    info = json.loads((first / "run.json").read_text())
    assert len(info["sessions"]) == 1 and len((first / "command.txt").read_text().splitlines()) == 1
    assert (out / "results.md").read_text().count("| finished |") == len(done)

    # best.yml: agents/hyperparams' conventions (env kwargs inside the env-id section)
    hp, ekw = cfgmod.load_hyperparams("ppo", PEN, out / "best.yml")
    assert ekw["control_hz"] == 50.0 and cfgmod.resolve("ppo", hp, 1)["n_timesteps"] == 1024
    # each trial's recorded python -m train command rebuilds its exact configuration
    from train.__main__ import parse_args
    from train.run import make_config
    for r in rows:
        run = Path(r["run_dir"])
        cmd = shlex.split((run / "command.txt").read_text().splitlines()[0])
        args = parse_args(cmd[3:])
        args.out = str(tmp_path / "rebuild" / run.name)
        cfg, _ = make_config(args)
        saved = yaml.safe_load((run / "config.yml").read_text())
        assert cfg["hyperparams"] == saved["hyperparams"] and cfg["env_kwargs"] == saved["env_kwargs"]

    # export the best trial into a user manifest: added to the committed agents, in its own group
    user = tmp_path / "user" / "manifest.json"
    from train.export import ExportArgs, ExportError, export
    with pytest.raises(ExportError, match="committed group"):
        export(ExportArgs(run_dir=None, name="ppo-s0", sweep=str(out), trial="best", manifest=str(user)))
    assert not user.exists()
    e = export(ExportArgs(run_dir=None, name="tiny-ppo-dip-s0", sweep=str(out), trial="best", manifest=str(user),
                          no_score=True))  # the score itself is agents.score's, tested in test_agents
    assert e["group"] == "tiny-ppo-dip" and e["sweep"]["trial_id"] == rows[0]["trial_id"]
    both = [agents.MANIFEST, user]
    assert "tiny-ppo-dip-s0" in agents.names(manifest=both) and "tiny-ppo-dip-s0" not in agents.names()
    assert agents.groups(PEN, manifest=both)["ppo"] == agents.groups(PEN)["ppo"]
    pol = agents.load("tiny-ppo-dip-s0", manifest=both)
    assert pol.env_kwargs == {"control_hz": 50.0}
    assert "score" not in e and agents.entry("tiny-ppo-dip-s0", manifest=both)["files"] == e["files"]
    with pytest.raises(ExportError, match="already in"):
        export(ExportArgs(run_dir=None, name="tiny-ppo-dip-s0", sweep=str(out), trial="best", manifest=str(user)))


def test_manifest_lists_refuse_a_name_defined_twice(tmp_path):
    name = agents.names()[0]
    dup = tmp_path / "m.json"
    dup.write_text(json.dumps({"agents": {name: agents.entry(name)}}))
    with pytest.raises(ValueError, match=f"'{name}' is defined twice: in .*manifest.json and in .*m.json"):
        agents.names(manifest=[agents.MANIFEST, dup])
    # a single path is that manifest alone (files relative to it: missing here)
    assert agents.names(manifest=dup) == [name]
    with pytest.raises(ValueError, match="missing"):
        agents.verify(name, manifest=dup)


def test_saved_state_decides_unfinished_vs_pruned(tmp_path):
    """After Ctrl-C Tune's in-memory trials read TERMINATED; the saved state (what --resume continues) decides."""
    from train.sweeps.tables import saved_trial_status
    tune_dir = tmp_path / "tune"
    tune_dir.mkdir()
    assert saved_trial_status(tune_dir) == {}
    trials = [[json.dumps({"trial_id": "a", "status": "RUNNING"}), "{}"],
              [json.dumps({"trial_id": "b", "status": "TERMINATED"}), "{}"]]
    (tune_dir / "experiment_state-2026-01-01_00-00-00.json").write_text(json.dumps({"trial_data": trials}))
    assert saved_trial_status(tune_dir) == {"a": "RUNNING", "b": "TERMINATED"}
    (tune_dir / "experiment_state-2026-01-01_00-00-01.json").write_text("{not json")
    assert saved_trial_status(tune_dir) == {}   # unreadable newest state: fall back to Tune's own statuses


def test_tables_after_ctrl_c_take_the_ended_trials_over_a_stale_saved_state(tmp_path):
    """The case a real Ctrl-C produced: Tune's saved state, a few minutes old, lists as RUNNING a trial the
    scheduler pruned since and lacks a trial started since; the in-memory trials all read TERMINATED.  The
    trials the live callback saw end decide: pruned stays pruned, the one running at Ctrl-C is unfinished (with
    the steps it reported, although one seed never wrote run.json)."""
    from types import SimpleNamespace as NS

    from train.sweeps.tables import ENDED_FILE, ended_trials, write_live_results, write_results
    doc = dict(BASE, seeds=[20, 21], timesteps=300, num_samples=3, metric="score", mode="max", eval_freq=100,
               scheduler={"type": "asha", "grace_period": 100, "reduction_factor": 3},
               search={"learning_rate": {"loguniform": [1e-4, 1e-3]}})
    sw, out = load_sweep(write(tmp_path, doc)), tmp_path / "sweep"
    (out / "tune").mkdir(parents=True)
    cfg = {"algo": "ppo", "env_id": PEN, "seeds": [20, 21], "learning_rate": 3e-4}

    def trial(tid, steps, status="RUNNING"):
        return NS(trial_id=tid, config=cfg, status=status, metric_analysis={},
                  last_result={"score": 0.5, "timesteps": steps, "balanced_fraction": 0.5})

    for tid, steps in (("done", 300), ("pruned", 100), ("running", 200)):
        for seed in (20, 21):
            d = out / "trials" / tid / f"seed-{seed}"
            d.mkdir(parents=True)
            if tid != "running" or seed == 20:  # seed 21 of the running trial was stopped before its run.json
                st = "finished" if tid == "done" else "interrupted"
                (d / "run.json").write_text(json.dumps({"status": st, "num_timesteps": steps}))
    live = [trial("done", 300), trial("pruned", 100), trial("running", 200)]
    write_live_results(sw, out, live, ended=live[1])      # ASHA stops "pruned" at 100 steps
    live[1].status = "TERMINATED"
    write_live_results(sw, out, live, ended=live[0])      # "done" completes
    assert ended_trials(out) == {"done": "TERMINATED", "pruned": "TERMINATED"}
    stale = [[json.dumps({"trial_id": "pruned", "status": "RUNNING"}), "{}"]]
    (out / "tune" / "experiment_state-2026-01-01_00-00-00.json").write_text(json.dumps({"trial_data": stale}))
    after_ctrl_c = [trial(t, n, "TERMINATED") for t, n in (("done", 300), ("pruned", 100), ("running", 200))]
    grid = NS(_experiment_analysis=NS(trials=after_ctrl_c))
    rows = {r["trial_id"]: r for r in write_results(sw, out, grid)}
    assert rows["done"]["status"] == "finished" and rows["done"]["rank"] == 1
    assert rows["pruned"]["status"] == "pruned" and rows["pruned"]["timesteps"] == 100
    assert rows["running"]["status"] == "unfinished" and rows["running"]["timesteps"] == 200
    # a folder whose ended.json started after some trials ended: those take the saved state's TERMINATED
    (out / ENDED_FILE).write_text('{"done": "TERMINATED"}')
    older = [[json.dumps({"trial_id": "pruned", "status": "TERMINATED"}), "{}"]]
    newer = out / "tune" / "experiment_state-2026-01-01_00-00-01.json"
    newer.write_text(json.dumps({"trial_data": older}))
    rows = {r["trial_id"]: r for r in write_results(sw, out, grid)}
    assert [rows[t]["status"] for t in ("done", "pruned", "running")] == ["finished", "pruned", "unfinished"]
    newer.unlink()
    # without ended.json (a folder from before it) the saved state decides: the stale RUNNING reads unfinished
    (out / ENDED_FILE).unlink()
    rows = {r["trial_id"]: r for r in write_results(sw, out, grid)}
    assert rows["pruned"]["status"] == "unfinished"
    (out / ENDED_FILE).write_text('{"done": "FINISHED"}')
    with pytest.raises(ValueError, match="ended.json is not a"):
        write_results(sw, out, grid)


@pytest.mark.slow
@pytest.mark.ray
def test_tiny_search_over_two_tuning_seeds_reports_their_mean(tmp_path):
    """agents/sweeps/ppo-res-rand-dip.yml cut down to one trial of 512 steps a seed on a local 2-CPU Ray: each
    seed trains in its own folder, evaluated on the randomized task, and the trial's metric is their mean."""
    doc = yaml.safe_load((ROOT / "agents" / "sweeps" / "ppo-res-rand-dip.yml").read_text())
    fixed = {"n_envs": 1, "n_steps": 256, "batch_size": 128, "n_epochs": 2, "env_kwargs.control_hz": 50.0}
    search = {k: v for k, v in doc["search"].items() if k not in fixed}
    doc.update(name="tiny-seeds", timesteps=512, num_samples=1, max_concurrent=1, eval_freq=256, eval_episodes=1,
               fixed=fixed, search=search, scheduler={"type": "asha", "grace_period": 256, "reduction_factor": 2})
    sweep, out = write(tmp_path, doc, "tiny-seeds.yml"), tmp_path / "sweep"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    env.pop("RAY_ADDRESS", None)
    p = subprocess.run(_sweep_cmd(sweep, out, "--quiet"), cwd=ROOT, env=env, capture_output=True, text=True,
                       timeout=600)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    (row,) = list(__import__("csv").DictReader(open(out / "results.csv")))
    assert row["status"] == "finished" and json.loads(row["seed"]) == [20, 21] and int(row["timesteps"]) == 512
    trial = Path(row["run_dir"])
    state = json.loads((trial / "seeds.json").read_text())
    assert state["reported"] == 512 and sorted(state["history"]) == ["20", "21"]
    finals = [state["history"][s]["512"] for s in ("20", "21")]
    scores = [m["balanced_fraction"] - m["rms_theta1_deg"] / 100 for m in finals]
    assert float(row["metric"]) == pytest.approx(sum(scores) / 2)
    for s in (20, 21):
        cfg = yaml.safe_load((trial / f"seed-{s}" / "config.yml").read_text())
        assert cfg["seed"] == s and cfg["eval_randomize"] is True and cfg["eval_env_seed"] == 500000 + s
        assert cfg["eval_env_kwargs"]["randomize"] == cfg["env_kwargs"]["randomize"]
        assert "--eval-randomize" in (trial / f"seed-{s}" / "command.txt").read_text()


ARM_SEARCH = ROOT / "agents" / "sweeps" / "ppo-hist-mix25-arm.yml"
#: the arm search's table as committed at 15 of its 24 trials (3 finished, 10 pruned, 2 unfinished), with the
#: version of the sweep file that wrote it (before a comment edit): the fixture of --continue-from
ARM_TABLE = ROOT / "tests" / "data" / "sweep-table-15"


def test_continue_from_the_committed_table_tells_optuna_its_ended_trials(tmp_path):
    """The arm's headline search continued from its table at 15 trials (3 finished, 10 pruned, 2 unfinished;
    written by the sweep file before a comment edit, whose copy is beside the table): the 13 that
    ended count and are told to Optuna with their metrics, labels mapped back; the 2 unfinished are drawn again;
    the new folder's tables hold the 13 ranked with its own trials, and its best.yml is the table's best."""
    from ray.tune.search.optuna import OptunaSearch  # noqa: F401 (imported as the sweep does; no Ray started)

    from train.sweeps.prior import PRIOR_FILE, load_prior, searcher_points
    from train.sweeps.tables import write_tables
    from train.sweeps.tune import n_trials, optuna_search, param_space, prepare_folder
    sw = load_sweep(ARM_SEARCH)
    prior = load_prior(sw, ARM_TABLE)
    assert len(prior.rows) == 13 and sorted(prior.dropped) == ["17b24b3a", "f3f496d7"]
    assert [r["status"] for r in prior.rows].count("finished") == 3 and n_trials(sw, len(prior.rows)) == 11
    points, rewards = searcher_points(sw, prior.rows)
    best = points[rewards.index(max(rewards))]
    assert max(rewards) == pytest.approx(-0.5610396109387961)
    assert best["learning_rate"] == "lin_5e-4" and best["policy_kwargs.net_arch"] == "medium"
    assert best["env_wrapper.ObsActionHistory.action_steps"] == 8 and best["gamma"] == 0.98
    searcher = optuna_search(sw, prior)
    space, _ = param_space(sw)
    assert searcher.set_search_properties(sw.metric, sw.mode, space)
    told = searcher._ot_study.trials
    assert len(told) == 13 and max(t.value for t in told) == pytest.approx(max(rewards))
    cfg = searcher.suggest("new-1")       # TPE's first draw after them: a point of the space
    assert 0.1 <= cfg["env_wrapper.RandomizationCurriculum.nominal_share"] <= 0.5 and cfg["gamma"] in (0.98, 0.99)

    out = tmp_path / "continued"
    prepare_folder(sw, out, False, prior=prior)
    meta = json.loads((out / "sweep.json").read_text())
    assert meta["continues"]["ended_trials"] == [r["trial_id"] for r in prior.rows]
    assert (out / PRIOR_FILE).read_bytes() == (ARM_TABLE / "results.csv").read_bytes()
    rows = write_tables(sw, out, [], {})
    assert len(rows) == 13 and rows[0]["trial_id"] == "346ece94" and rows[0]["rank"] == 1
    assert [r.get("rank") for r in rows[:3]] == [1, 2, 3]
    assert "Continued from the table" in (out / "results.md").read_text()
    assert (out / "best.yml").read_text().splitlines()[0].endswith("best trial 346ece94: score = -0.561")
    hp, ekw = cfgmod.load_hyperparams("ppo", ARM, out / "best.yml")
    assert hp["gae_lambda"] == 0.95 and ekw["control_hz"] == 200.0
    with pytest.raises(SweepError, match="already holds a sweep; continue it with --resume"):
        prepare_folder(sw, out, False, prior=prior)
    with pytest.raises(SweepError, match="--continue-from starts a new sweep folder"):
        run_sweep(SweepArgs(sweep_file=str(ARM_SEARCH), out=str(out), resume=True, continue_from=str(ARM_TABLE)))
    # a prior trial ran in the folder the table came from: export says so instead of a missing run folder
    from train.export import ExportArgs, ExportError, export
    with pytest.raises(ExportError, match="trial 346ece94 ran in the search this folder continues"):
        export(ExportArgs(run_dir=None, name="x-s0", sweep=str(out), trial="best", manifest=str(tmp_path / "m.json")))


def test_continue_from_refuses_a_table_of_another_search(tmp_path):
    """Another search's table, another version of the file, a row outside the space or with another fixed
    value, a table already at num_samples: each refused, naming what differs."""
    from train.sweeps.prior import load_prior
    sw = load_sweep(ARM_SEARCH)
    with pytest.raises(SweepError, match="table of sweep 'sac-hist-1f-dip-optuna', not of 'ppo-hist-mix25-arm-optuna'"):
        load_prior(sw, ROOT / "agents" / "sweeps" / "results" / "sac-hist-1f-dip")
    with pytest.raises(SweepError, match="does not exist"):
        load_prior(sw, tmp_path)

    def copy(name, csv_text=None, md=None, sweep_yml=True):
        d = tmp_path / name
        d.mkdir()
        (d / "results.csv").write_text(csv_text or (ARM_TABLE / "results.csv").read_text())
        (d / "results.md").write_text(md or (ARM_TABLE / "results.md").read_text())
        if sweep_yml is True:
            (d / "sweep.yml").write_bytes((ARM_TABLE / "sweep.yml").read_bytes())
        elif sweep_yml:
            (d / "sweep.yml").write_text(sweep_yml)
        return d

    with pytest.raises(SweepError, match="holds no sweep.yml to compare"):
        load_prior(sw, copy("no-copy", sweep_yml=False))
    other = (ARM_TABLE / "sweep.yml").read_text().replace("num_samples: 24", "num_samples: 30")
    with pytest.raises(SweepError, match="not the sha256 6372f240821a"):
        load_prior(sw, copy("edited", sweep_yml=other))
    csv_text = (ARM_TABLE / "results.csv").read_text()
    with pytest.raises(SweepError, match=r"row 2 \(trial 346ece94\): gamma = 0.95 is none of the search's choices"):
        load_prior(sw, copy("gamma", csv_text.replace('""gamma"": 0.98', '""gamma"": 0.95', 1)))
    with pytest.raises(SweepError, match=r"nominal_share = 0.6\d* is outside the search's uniform range \[0.1, 0.5\]"):
        load_prior(sw, copy("share", csv_text.replace('nominal_share"": 0.33', 'nominal_share"": 0.63', 1)))
    with pytest.raises(SweepError, match="fixed vec_env = 'dummy', the search fixes 'batched'"):
        load_prior(sw, copy("fixed", csv_text.replace('""vec_env"": ""batched""', '""vec_env"": ""dummy""', 1)))
    lines = csv_text.splitlines()
    with pytest.raises(SweepError, match="the trial id is listed twice"):
        load_prior(sw, copy("twice", "\n".join(lines[:2] + lines[1:]) + "\n"))
    few = tmp_path / "few.yml"
    few.write_text(ARM_SEARCH.read_text().replace("num_samples: 24", "num_samples: 13"))
    md = (ARM_TABLE / "results.md").read_text().replace("6372f240821a", load_sweep(few).sha256[:12])
    with pytest.raises(SweepError, match="already holds 13 ended trials of the search's num_samples 13"):
        load_prior(load_sweep(few), copy("full", md=md, sweep_yml=False))
    with pytest.raises(SweepError, match="already holds 24 ended trials of the search's num_samples 24"):
        load_prior(sw, ROOT / "agents" / "sweeps" / "results" / "ppo-hist-mix25-arm")   # the committed table: complete
    grid = write(tmp_path, dict(BASE, grid={"gamma": [0.98, 0.99]}), "grid.yml")
    with pytest.raises(SweepError, match="a grid sweep has no searcher"):
        load_prior(load_sweep(grid), ARM_TABLE)


def test_score_history_and_asha_rungs_preloaded_from_a_table(tmp_path):
    """A table keeps each trial's reported values (``scores``: the tuning seeds' means up to the last reported step;
    a one-seed trial's evaluation log); continuing from it records them in ASHA's rungs as ASHA would (the first
    value at or past each milestone), so a new trial worse than the prior ones is stopped at its first rung."""
    from types import SimpleNamespace as NS

    from ray.tune.schedulers import ASHAScheduler

    from train.sweeps.prior import preload_asha, prior_scores
    from train.sweeps.tables import score_history
    doc = dict(BASE, env_id=ARM, seeds=[20, 21], timesteps=1000, num_samples=4, eval_freq=200,
               scheduler={"type": "asha", "grace_period": 200, "reduction_factor": 3},
               search={"learning_rate": {"loguniform": [1e-4, 1e-3]}})
    sw = load_sweep(write(tmp_path, doc))
    run = tmp_path / "trial"
    run.mkdir()
    hist = {str(s): {str(t): {"timesteps": t, "rms_deg": r * s / 20, "episodes": 2}
                     for t, r in ((200, 4.0), (400, 2.0), (600, 1.0))} for s in (20, 21)}
    (run / "seeds.json").write_text(json.dumps({"seeds": [20, 21], "reported": 400, "history": hist}))
    cfg = {"algo": "ppo", "env_id": ARM, "seeds": [20, 21]}
    got = score_history(sw, run, cfg)
    assert list(got) == [200, 400]                       # 600 evaluated, not yet reported
    assert got[200] == pytest.approx(-4.0 * 41 / 40) and got[400] == pytest.approx(-2.0 * 41 / 40)
    one = tmp_path / "one"
    one.mkdir()
    (one / "task_evals.jsonl").write_text("".join(json.dumps({"timesteps": t, "rms_deg": r}) + "\n"
                                                  for t, r in ((200, 3.0), (400, 1.5))) + '{"cut')
    assert score_history(sw, one, {"algo": "ppo", "env_id": ARM, "seed": 0}) == {200: -3.0, 400: -1.5}

    rows = [{"trial_id": "good", "scores": json.dumps({"208": -0.5, "608": -0.4, "1000": -0.3})},
            {"trial_id": "fair", "scores": json.dumps({"208": -1.0, "608": -0.9, "1000": -0.8})},
            {"trial_id": "bad", "scores": json.dumps({"208": -9.0})},
            {"trial_id": "old", "scores": ""}]       # a table written before the column: nothing to record
    assert sorted(prior_scores(rows)) == ["bad", "fair", "good"]
    sched = ASHAScheduler(time_attr="timesteps", max_t=1000, grace_period=200, reduction_factor=3)
    assert preload_asha(sched, sw, rows) == 5
    (bracket,) = sched._brackets
    rungs = dict(bracket._rungs)
    assert rungs[200] == {"good": -0.5, "fair": -1.0, "bad": -9.0} and rungs[600] == {"good": -0.4, "fair": -0.9}
    new = NS(trial_id="new")
    assert bracket.on_result(new, 208, -2.0) == "STOP"   # below the prior trials' top third at 200
    assert bracket.on_result(NS(trial_id="new2"), 208, -0.45) == "CONTINUE"


def test_resume_gives_asha_the_rungs_of_the_earlier_sessions(tmp_path):
    """``--resume``: Tune rebuilds the scheduler from tuner.pkl with empty rungs (it does not save it); resume_asha
    records every value the folder's trials reported to Tune (their result.json, over every session) and a
    continued folder's prior values, so a trial that passed a rung is not judged there again and a new one is
    judged against all of them, as in an uninterrupted search."""
    import warnings
    from types import SimpleNamespace as NS

    from ray.tune.schedulers import ASHAScheduler

    from train.sweeps.prior import PRIOR_FILE, reported_scores, resume_asha
    doc = dict(BASE, env_id=ARM, seeds=[20, 21], timesteps=1000, num_samples=6, eval_freq=200,
               scheduler={"type": "asha", "grace_period": 200, "reduction_factor": 3},
               search={"learning_rate": {"loguniform": [1e-4, 1e-3]}})
    sw = load_sweep(write(tmp_path, doc))
    out = tmp_path / "sweep"

    def results(tid, pairs, tail=""):
        d = out / "tune" / f"trial_{tid}"
        d.mkdir(parents=True)
        (d / "result.json").write_text("".join(json.dumps({"trial_id": tid, "timesteps": t, "score": v, "done": False})
                                               + "\n" for t, v in pairs) + tail)
    results("good", [(200, -0.5), (400, -0.45), (600, -0.4), (1000, -0.3)])
    results("bad", [(200, -9.0)])
    # running at the stop: reported 208 (and, resumed once from its checkpoint, 208 again with another value);
    # the last line was cut by the kill
    results("slow", [(208, -3.0), (208, -2.5), (400, -2.8)], tail='{"trial_id": "slow", "timest')
    results("none", [])                       # started, nothing reported
    (out / PRIOR_FILE).write_text("trial_id,status,scores\n"
                                  'old,finished,"{""200"": -0.6, ""600"": -0.55}"\n'
                                  'gone,unfinished,"{""200"": -0.1}"\n')   # unfinished there: drawn again here
    assert reported_scores(out / "tune", "score") == {"good": {200: -0.5, 400: -0.45, 600: -0.4, 1000: -0.3},
                                                      "bad": {200: -9.0}, "slow": {208: -3.0, 400: -2.8}}
    sched = ASHAScheduler(time_attr="timesteps", max_t=1000, grace_period=200, reduction_factor=3)
    tuner = NS(_local_tuner=NS(_tune_config=NS(scheduler=sched)))
    assert resume_asha(tuner, sw, out) == 6
    (bracket,) = sched._brackets
    rungs = dict(bracket._rungs)
    assert rungs[200] == {"good": -0.5, "bad": -9.0, "slow": -3.0, "old": -0.6}
    assert rungs[600] == {"good": -0.4, "old": -0.55}
    # slow passed 200 before the stop: not judged there again, though it is now below the rung's cutoff
    assert bracket.on_result(NS(trial_id="slow"), 600, -2.0) == "STOP"      # ... but at the next rung, as before
    assert bracket.on_result(NS(trial_id="new"), 208, -2.0) == "STOP"       # a new trial: judged against all four
    assert bracket.on_result(NS(trial_id="new2"), 208, -0.55) == "CONTINUE"
    rungs[600].pop("slow")
    assert bracket.on_result(NS(trial_id="slow"), 400, -2.0) == "CONTINUE"  # not before its next milestone
    # a Ray whose restored Tuner holds the scheduler elsewhere: a warning, nothing recorded
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        assert resume_asha(NS(), sw, out) == 0
    assert "empty rungs" in str(w[0].message)
