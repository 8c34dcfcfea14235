"""The evaluation pipeline through the real command (``python -m eval``: its own entry, in this process,
:func:`tests.cli.eval_here`): schema, sane numbers,
determinism, workers=1 vs workers=2, and failing fast on bad input.

The agent path is exercised with throw-away agents (untrained PPO models saved by this
test in a temporary folder with their own manifest, ``--agents-manifest``; their own group
``fake-ppo`` and names, so that they neither clash with nor depend on the committed agents
whether a user manifest replaces the committed one or is added to it).
"""
import json
import re
from pathlib import Path

import numpy as np
import pytest

from eval.run import suites as S
from eval.run.rollout import ARM_ID, PENDULUM_ID, make_env
from tests.cli import eval_here
from tests.smoke_runs import SMOKE_CONTROLLERS, sha256_of as _sha

ROOT = Path(__file__).resolve().parent.parent
CONTROLLERS = SMOKE_CONTROLLERS


def _strip(doc):
    """Everything but the timing, host and executor fields -- and the git state: the other helpers of
    this shared tree commit between two runs (seen: HEAD moved between run a and run b)."""
    d = dict(doc)
    for k in ("timing", "git", "host", "executor"):
        d.pop(k)
    return d


def test_schema(smoke):
    doc = smoke["a"]
    for key in ("suite", "records", "seeds", "versions", "git", "timing"):
        assert key in doc
    assert doc["suite"] == "smoke"
    assert re.fullmatch(r"[0-9a-f]{40}", doc["git"]["commit"])
    assert all(s >= 1000 for s in doc["seeds"]) and set(doc["seeds"]) <= set(S.eval_seeds())
    assert {"numpy", "torch", "gymnasium", "stable_baselines3", "pybullet"} <= set(doc["versions"])
    recs = doc["records"]
    seen = {(r["task"], r["controller"]) for r in recs}
    assert seen == {(PENDULUM_ID, "dip-hybrid"), (PENDULUM_ID, "zero"), (PENDULUM_ID, "fake-ppo"),
                    (ARM_ID, "arm-mvc"), (ARM_ID, "zero"), (ARM_ID, "fake-ppo")}
    for r in recs:
        for key in ("task", "controller", "kind", "condition", "episodes", "metrics"):
            assert key in r
        assert r["kind"] == ("agent" if r["controller"] == "fake-ppo" else "baseline")
        need = {"torque_rms", "success_rate" if r["task"] == PENDULUM_ID else "rms_error_deg"}
        assert need <= set(r["metrics"])
        for name, v in r["metrics"].items():
            assert set(v) == {"mean", "ci_low", "ci_high"}, name
            assert v["ci_low"] <= v["mean"] <= v["ci_high"], (name, v)
    ppo_dip = next(r for r in recs if r["task"] == PENDULUM_ID and r["controller"] == "fake-ppo")
    assert ppo_dip["members"] == ["fake-ppo-dip-s0", "fake-ppo-dip-s1"] and ppo_dip["episodes"] == 2
    assert ppo_dip["train_seeds"] == [0, 1]
    out = smoke["dir"] / "a"
    lines = (out / "results.csv").read_text().strip().splitlines()
    assert len(lines) == 1 + len(recs) and "rms_error_deg_mean" in lines[0]
    report = (out / "report.md").read_text()
    for png in ("plots/pendulum-paper-start_trajectories.png", "plots/arm-cosine_bars.png"):
        assert png in report and (out / png).stat().st_size > 10_000
    for c in ("dip-hybrid", "zero", "fake-ppo"):
        gif = out / "gifs" / f"pendulum-paper-start_{c}.gif"
        assert gif.is_file() and f"gifs/pendulum-paper-start_{c}.gif" in report
    assert not list(out.rglob(".*tmp")), "a temporary file was left behind"
    import os
    mask = os.umask(0)
    os.umask(mask)
    for f in ("results.json", "report.md", "plots/arm-cosine_bars.png", "gifs/pendulum-paper-start_zero.gif"):
        assert (out / f).stat().st_mode & 0o777 == 0o666 & ~mask, f  # not mkstemp's 0600


def test_sane_numbers(smoke):
    m = {(r["task"], r["controller"]): r["metrics"] for r in smoke["a"]["records"]}
    # the switching baseline recovers from the paper start under the default disturbance (measured:
    # balanced, RMS θ1 − 90° = 2.7° over the last 10 s); zero torque falls onto the stop (RMS 10.0°)
    assert m[(PENDULUM_ID, "dip-hybrid")]["success_rate"]["mean"] == 1.0
    assert m[(PENDULUM_ID, "dip-hybrid")]["rms_theta1_deg"]["mean"] < 5.0
    assert m[(PENDULUM_ID, "zero")]["success_rate"]["mean"] == 0.0
    assert m[(PENDULUM_ID, "zero")]["torque_rms"]["mean"] == 0.0
    # the arm baseline tracks (measured 0.31° RMS over the smoke's 2 s); zero torque drops the arm (94°)
    assert m[(ARM_ID, "arm-mvc")]["rms_error_deg"]["mean"] < 1.0
    assert m[(ARM_ID, "zero")]["rms_error_deg"]["mean"] > 30.0


def test_reported_interval_recomputes_from_stored_episodes(smoke):
    """results.json keeps every record's per-episode values and every figure's seeds; the reported
    intervals follow from them (eval.stats.metrics.metric_interval, the same resampling seed)."""
    from eval.stats.metrics import BOOT, metric_interval   # eval's resampling settings (seeded)
    doc = smoke["a"]
    for r in doc["records"]:
        pe = r["per_episode"]
        assert all(np.shape(v) == (len(r["members"]), len(r["eval_seeds"])) for v in pe.values())
        for k, v in pe.items():
            name = "success_rate" if k == "success" else k
            assert metric_interval(k, v, **BOOT) == r["metrics"][name], (r["controller"], k)
    figs = doc["figures"]
    assert "plots/aggregates.png" in figs and "plots/arm-cosine_bars.png" in figs
    assert all(set(f["seeds"]) <= set(doc["seeds"]) and f["seeds"] for f in figs.values())
    agg = doc["aggregates"]["tasks"]
    assert agg[PENDULUM_ID]["iqm"]["dip-hybrid"]["mean"] == 1.0 and agg[PENDULUM_ID]["iqm"]["zero"]["mean"] == 0.0
    assert agg[ARM_ID]["iqm"]["arm-mvc"]["mean"] == pytest.approx(1.0)   # the arm's normalization reference


def test_episode_counts_and_seeds():
    """paper: >= 30 seeded episodes per stochastic condition (deterministic ones: 1); robustness >= 10."""
    need = {"paper": 30, "robustness": 10, "robustness-fresh": 10}
    assert S.robustness_suites() == ("robustness", "robustness-fresh")   # the suites whose conditions have criteria
    for name, n in need.items():
        for sc in S.get_suite(name)["scenarios"]:
            assert sc["episodes"] >= (n if sc["stochastic"] else 1), (name, sc["name"])
            if not sc["stochastic"]:   # deterministic: no random start, no random phase
                kw = S.merge_kwargs(sc["base"], *[c["kwargs"] for c in sc["conditions"]])
                assert kw.get("start") == "paper" or kw.get("start_noise_deg") == 0.0, sc["name"]
    assert len(S.eval_seeds()) >= max(sc["episodes"] for n in S.SUITE_NAMES for sc in S.get_suite(n)["scenarios"])


def test_deterministic_whatever_the_workers(smoke):
    """Runs a (2 workers, plots) and b (1 worker, no plots) agree on everything but timing, host and figures."""
    a, b = _strip(smoke["a"]), _strip(smoke["b"])
    fig_a, fig_b = a.pop("figures", None), b.pop("figures", None)
    assert fig_a and any(k.endswith(".png") for k in fig_a) and not fig_b   # plots in run a only
    assert a == b


def test_workers_do_not_change_numbers(smoke):
    assert smoke["a"]["records"] == smoke["b"]["records"]
    assert smoke["a"]["timing"]["workers"] == 2 and smoke["b"]["timing"]["workers"] == 1


def test_user_condition(tmp_path):
    p = eval_here("--suite", "smoke", "--out", tmp_path, "--workers", 1, "--controllers", "arm-mvc", "zero",
                  "--condition", "episode_s=1.0", "disturbance.frequency_hz=1.5", "--no-plots", "--quiet")
    assert p.returncode == 0, p.stderr[-2000:]
    doc = json.loads((tmp_path / "results.json").read_text())
    for r in doc["records"]:
        kw = r["condition"]["kwargs"]
        assert kw["disturbance"] == {"frequency_hz": 1.5} and kw["episode_s"] == 1.0
        assert r["condition"]["name"].startswith("custom:")
    assert {r["task"] for r in doc["records"]} == {ARM_ID, PENDULUM_ID}


def test_seed_offset_runs_the_later_committed_seeds(tmp_path):
    """--seed-offset K: each condition's episodes on seeds K.. of eval/seeds.json (a confirmation run), and
    the arm's episode on seed 1007 differs from the one on 1000 (the payload's random phase)."""
    from eval.run.suites import eval_seeds
    docs = {}
    for k in (0, 7):
        p = eval_here("--suite", "smoke", "--out", tmp_path / str(k), "--controllers", "arm-mvc", "--episodes", 2,
                      "--seed-offset", k, "--no-plots", "--quiet")
        assert p.returncode == 0, p.stderr[-2000:]
        docs[k] = json.loads((tmp_path / str(k) / "results.json").read_text())
    (r0,), (r7,) = docs[0]["records"], docs[7]["records"]
    assert r0["eval_seeds"] == eval_seeds()[:2] and r7["eval_seeds"] == eval_seeds()[7:9] == docs[7]["seeds"]
    assert r0["per_episode"]["rms_error_deg"] != r7["per_episode"]["rms_error_deg"]


@pytest.mark.parametrize("args, message", [
    (["--suite", "nope"], "unknown suite 'nope'; valid suites: ['paper', 'paper-quick', 'robustness', 'robustness-fresh', 'smoke']"),
    (["--suite", "smoke", "--controllers", "dip-hybird"], "unknown controller 'dip-hybird'"),
    (["--suite", "smoke", "--condition", "no_such_knob=1"], "no environment of suite 'smoke' accepts it"),
    (["--suite", "smoke", "--condition", "obs_noise=-1"], "obs_noise"),
    (["--suite", "smoke", "--condition", "justtext"], "--condition expects KEY=VALUE"),
    (["--suite", "smoke", "--workers", "0"], "--workers must be >= 1"),
    (["--suite", "smoke", "--controllers", "agents", "--agents-manifest", "/nonexistent/manifest.json"],
     "--agents-manifest /nonexistent/manifest.json: no such file"),
    (["--suite", "smoke", "--controllers", "nocolon.py"], "unknown controller 'nocolon.py'"),
    (["--suite", "smoke", "--controllers", "no_such_module_xyz:make"], "module 'no_such_module_xyz' not found"),
    (["--suite", "smoke", "--controllers", "eval.run.rollout:nothing_here"], "has no attribute 'nothing_here'"),
    (["--suite", "smoke", "--controllers", "eval.run.rollout:ARM_ID"], "is a str, not callable"),
    (["--suite", "smoke", "--controllers", "os.path:join"], "join(env) raised TypeError"),
    (["--suite", "smoke", "--controllers", "builtins:repr"], "str has no predict("),
    (["--suite", "smoke", "--controllers", "/nonexistent/ctrl.py:make"], "no such file '/nonexistent/ctrl.py'"),
    (["--suite", "smoke", "--executor", "local", "--ray-address", "127.0.0.1:1"], "--ray-address needs --executor ray"),
    (["--suite", "smoke", "--seed-offset", "-1"], "--seed-offset must be an integer in 0..99"),
    (["--suite", "smoke", "--seed-offset", "100"], "--seed-offset must be an integer in 0..99"),
    (["--suite", "robustness", "--seed-offset", "95"], "--seed-offset 95 with 10 episodes per condition needs seeds 95..104"),
])
def test_bad_input_fails_before_running(tmp_path, args, message):
    out = tmp_path / "out"
    p = eval_here(*args, "--out", out, "--controllers", "zero") if "--controllers" not in args else \
        eval_here(*args, "--out", out)
    assert p.returncode == 2
    assert message in p.stderr, p.stderr[-2000:]
    assert not out.exists()


def test_tampered_or_unreadable_model_stops(tmp_path, fake_agents):
    doc = json.loads((fake_agents / "manifest.json").read_text())
    bad = tmp_path / "tampered"
    bad.mkdir()
    for name, e in doc["agents"].items():
        (bad / e["files"]["model"]["path"]).write_bytes((fake_agents / e["files"]["model"]["path"]).read_bytes())
    doc["agents"]["fake-ppo-dip-s1"]["files"]["model"]["sha256"] = "0" * 64
    (bad / "manifest.json").write_text(json.dumps(doc))
    p = eval_here("--suite", "smoke", "--out", tmp_path / "o1", "--controllers", "fake-ppo", "--agents-manifest",
                  bad / "manifest.json")
    assert p.returncode == 2 and "fake-ppo-dip-s1" in p.stderr and "sha256" in p.stderr, p.stderr[-2000:]
    assert not (tmp_path / "o1").exists()
    # a file whose sha256 matches the manifest but that is not a model
    (bad / "fake-ppo-dip-s1.zip").write_bytes(b"not a zip")
    doc["agents"]["fake-ppo-dip-s1"]["files"]["model"]["sha256"] = _sha(bad / "fake-ppo-dip-s1.zip")
    (bad / "manifest.json").write_text(json.dumps(doc))
    p = eval_here("--suite", "smoke", "--out", tmp_path / "o2", "--controllers", "fake-ppo", "--agents-manifest",
                  bad / "manifest.json")
    assert p.returncode == 2 and "cannot load model" in p.stderr, p.stderr[-2000:]
    assert not (tmp_path / "o2").exists()


def test_a_later_run_in_one_process_loads_its_own_agents(tmp_path, fake_agents):
    """Two evaluations in one process (one local worker each): the second loads the agent its manifest names,
    not the same-named agent the first one loaded (eval.run.rollout keeps a process's loaded agents by name
    only until its run's jobs are done)."""
    doc = json.loads((fake_agents / "manifest.json").read_text())
    other = tmp_path / "other"
    other.mkdir()
    e = dict(doc["agents"]["fake-ppo-dip-s1"])        # the name fake-ppo-dip-s0 for the seed-1 network
    (other / e["files"]["model"]["path"]).write_bytes((fake_agents / e["files"]["model"]["path"]).read_bytes())
    (other / "manifest.json").write_text(json.dumps({"agents": {"fake-ppo-dip-s0": e}}))
    args = ["--suite", "smoke", "--workers", 1, "--condition", "episode_s=0.5", "--no-plots", "--quiet"]
    metrics = {}
    for key, man, names in (("first", fake_agents, ["fake-ppo-dip-s0", "fake-ppo-dip-s1"]),
                            ("second", other, ["fake-ppo-dip-s0"])):
        p = eval_here(*args, "--out", tmp_path / key, "--controllers", *names, "--agents-manifest",
                      man / "manifest.json")
        assert p.returncode == 0, p.stderr[-2000:]
        recs = json.loads((tmp_path / key / "results.json").read_text())["records"]
        metrics[key] = {r["controller"]: r["metrics"] for r in recs}
    # the two untrained networks act differently (else this test could not tell them apart) ...
    assert metrics["first"]["fake-ppo-dip-s0"] != metrics["first"]["fake-ppo-dip-s1"]
    # ... and the second run scored the seed-1 network it was given
    assert metrics["second"]["fake-ppo-dip-s0"] == metrics["first"]["fake-ppo-dip-s1"]


def test_suites_are_valid_env_kwargs():
    """Every condition of every suite makes its env (what the command checks before running)."""
    for name in S.SUITE_NAMES:
        suite = S.get_suite(name)
        names = [(sc["name"], c["name"]) for sc in suite["scenarios"] for c in sc["conditions"]]
        assert len(set(names)) == len(names), f"{name}: duplicate condition names"
        for sc in suite["scenarios"]:
            assert sc["showcase"] is None or sc["showcase"] in [c["name"] for c in sc["conditions"]]
            for c in sc["conditions"]:
                make_env(sc["env_id"], S.merge_kwargs(sc["base"], c["kwargs"])).close()


def test_robustness_suite_content():
    suite = S.get_suite("robustness")
    pend = next(sc for sc in suite["scenarios"] if sc["env_id"] == PENDULUM_ID)
    crit = {c for cond in pend["conditions"] for c in cond["criteria"]}
    assert crit == {"disturbance amplitude", "disturbance frequency", "masses", "lengths", "inertias", "friction",
                    "measurement noise", "action delay", "torque lag", "torque pulse"}
    cells = [tuple(g) for cond in pend["conditions"] for g in cond["grid"]]
    assert len(cells) == len(set(cells)) == len(S.AMP_SCALES) * len(S.FREQS)   # a full heat-map grid
    # plant errors change the plant, not the controllers' nominal model; inertias ±25 % about the CoM
    env = make_env(PENDULUM_ID, {"plant_error": next(c for c in pend["conditions"]
                                                     if c["name"] == "inertia1-x0.75")["kwargs"]["plant_error"]})
    u = env.unwrapped
    i_com = lambda p: p.I1 - p.m1 * p.lc1**2  # noqa: E731
    assert i_com(u.plant_params) == pytest.approx(0.75 * i_com(u.nominal_params))
    assert u.nominal_params.I1 == 0.0132
    env.close()


def test_kwargs_merge_and_parse():
    assert S.merge_kwargs({"disturbance": {"phase": "random"}}, {"disturbance": {"amplitude": 0.0}}) == \
        {"disturbance": {"phase": "random", "amplitude": 0.0}}
    assert S.merge_kwargs({"disturbance": {"phase": "random"}}, {"disturbance": None}) == {"disturbance": None}
    assert S.parse_conditions(["disturbance.frequency_hz=1.5", "obs_noise=[0.01, 0.1]", "start=paper",
                               "disturbance={\"amplitude\": 10}"]) == \
        {"disturbance": {"frequency_hz": 1.5, "amplitude": 10}, "obs_noise": [0.01, 0.1], "start": "paper"}
    assert S.parse_conditions(["disturbance=None"]) == {"disturbance": None}
    assert S.arm_threshold(0.1) == 1.0 and S.arm_threshold(1.5) == 3.0 and S.arm_threshold(4.0) == 5.0
    assert np.isfinite(S.arm_threshold(float("nan")))


def test_baseline_records_equal_the_committed_smoke_records(smoke):
    """The baselines' records of the smoke suite on PyBullet equal, number for number, those of the committed
    run (tests/data/smoke_baseline_records.json, made before eval/ was laid out by job and before the engine
    was named in every record; docs/layout.md): a refactoring of eval/ leaves the results bit-identical.  A
    deliberate change of a baseline, an env or a metric changes them: then regenerate the file with the
    command it names."""
    want = json.loads((ROOT / "tests" / "data" / "smoke_baseline_records.json").read_text())["records"]
    def key(r):
        return r["scenario"], r["controller"], r["condition"]["name"]

    def unnamed(r):   # the record without the engine it names (pybullet: the committed run's, unnamed)
        assert r.pop("engine") == "pybullet" and r["condition"]["kwargs"].pop("engine") == "pybullet"
        return r

    got = {key(r): unnamed(r) for r in smoke["pybullet"]["records"]}
    want = {key(r): r for r in want}
    assert sorted(got) == sorted(want)
    for k in want:
        assert got[k].pop("diverged_episodes") == 0, k   # counted since; none of these episodes diverges
        assert got[k] == want[k], k
