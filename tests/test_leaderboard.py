"""The robustness leaderboard (eval.report.leaderboard, python -m eval.tools.leaderboard).

Its input is a committed results file, tests/data/leaderboard_results.json: the leaderboard's part
(eval.report.leaderboard.inputs) of a real run,

    python -m eval --suite robustness --episodes 1 --controllers arm-mvc arm-ecc dip-sfc dip-hybrid ppo-res sac \\
        ppo-rand --out runs/rob1 --workers 2 --no-plots
    python -m eval.tools.leaderboard runs/rob1 --save-inputs tests/data/leaderboard_results.json

Its numbers are checked against sums done here from the per-episode outcomes, the README's block
against the file it names, and a changed number must be caught.
"""
import json
import re
from pathlib import Path

import numpy as np
import pytest

from eval.report import leaderboard as L
from eval.stats import aggregates as A
from eval.tools import leaderboard as tool

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data" / "leaderboard_results.json"


@pytest.fixture(scope="module")
def doc():
    return json.loads(DATA.read_text())


@pytest.fixture(scope="module")
def tabs(doc):
    return {t["task"]: t for t in L.tables(doc)}


def _pooled(doc, task, controller, criterion):
    out = [np.ravel(r["per_episode"]["success"]) for r in doc["records"]
           if r["task"] == task and r["controller"] == controller and criterion in r["condition"]["criteria"]]
    return np.concatenate(out)


def test_committed_inputs_are_small_and_complete(doc):
    assert DATA.stat().st_size < 200_000
    units = {e: len(us) for e, us in doc["controllers"].items()}
    assert units == {A.ARM_ID: 5, A.PENDULUM_ID: 4}
    assert doc["suite"] == "robustness" and len(doc["records"]) == 5 * 33 + 4 * 58


def test_cells_are_the_pooled_success_fractions(doc, tabs):
    for task, t in tabs.items():
        for x in t["rows"]:
            crit = {c: _pooled(doc, task, x["controller"], c) for c in t["criteria"]}
            for c, v in crit.items():
                assert x["criteria"][c]["mean"] == pytest.approx(v.mean(), abs=1e-12), (x["controller"], c)
                assert x["criteria"][c]["episodes"] == v.size
                assert x["criteria"][c]["ci_low"] <= v.mean() <= x["criteria"][c]["ci_high"]
            assert x["overall"]["mean"] == pytest.approx(np.mean([v.mean() for v in crit.values()]), abs=1e-12)


def test_families_order_and_best_classical(tabs):
    pen, arm = tabs[A.PENDULUM_ID], tabs[A.ARM_ID]
    fam = {x["controller"]: x["family"] for x in pen["rows"] + arm["rows"]}
    assert fam == {"dip-hybrid": "classical", "dip-sfc": "classical", "arm-mvc": "classical",
                   "arm-ecc": "classical", "ppo-res": "residual", "sac": "pure", "ppo-rand": "pure randomized"}
    for t in (pen, arm):
        overall = [x["overall"]["mean"] for x in t["rows"]]
        assert overall == sorted(overall, reverse=True)
    assert pen["best_classical"] == "dip-hybrid" and arm["best_classical"] == "arm-mvc"
    assert pen["engine"] == arm["engine"] == "pybullet"


def test_probability_of_improvement_over_the_best_classical(doc, tabs):
    """P(ppo-res > dip-hybrid) by hand: per task the fraction of (seed, baseline) pairs won (ties count half)."""
    pen = tabs[A.PENDULUM_ID]
    row = next(x for x in pen["rows"] if x["controller"] == "ppo-res")
    by = {(r["controller"], r["condition"]["name"]): np.asarray(r["per_episode"]["success"], float).mean(axis=1)
          for r in doc["records"] if r["task"] == A.PENDULUM_ID}
    conds = [c for (u, c) in by if u == "dip-hybrid"]
    p = np.mean([np.mean([(a > by[("dip-hybrid", c)][0]) + 0.5 * (a == by[("dip-hybrid", c)][0])
                          for a in by[("ppo-res", c)]]) for c in conds])
    assert row["improvement"]["mean"] == pytest.approx(p, abs=1e-12)
    assert row["improvement"]["resampled"] == "runs"
    assert row["improvement"]["ci_low"] < p < row["improvement"]["ci_high"]


def test_degenerate_intervals_are_named(tabs):
    """One episode per condition and one run: the overall interval is not estimated and says so; two
    baselines (one run each): the P(improvement) interval resamples the tasks and has width."""
    pen = {x["controller"]: x for x in tabs[A.PENDULUM_ID]["rows"]}
    assert pen["dip-hybrid"]["overall_note"] == "one episode per condition"
    assert pen["ppo-res"]["overall_note"] is None            # three seeds: resampled, an interval with width
    sfc = pen["dip-sfc"]["improvement"]
    assert sfc["resampled"] == "tasks" and sfc["ci_high"] - sfc["ci_low"] > 0.02
    text = L.markdown(list(tabs.values()))
    assert "0.30** (interval n/a: one episode per condition)" in text and "\n†: one run on each side" in text
    x, y = np.array([[0.2, 0.9]]), np.array([[0.5, 0.1]])
    assert A.improvement(x[:, :1], y[:, :1])["ci_low"] is None      # one run each, one task: nothing to resample


def test_arm_error_ratio_is_against_the_nominal_error(doc, tabs):
    arm = next(x for x in tabs[A.ARM_ID]["rows"] if x["controller"] == "arm-mvc")
    recs = [r for r in doc["records"] if r["task"] == A.ARM_ID and r["controller"] == "arm-mvc"]
    nominal = np.mean(next(r for r in recs if r["condition"]["name"] == "nominal")["per_episode"]["rms_error_deg"])
    lag = np.concatenate([np.ravel(r["per_episode"]["rms_error_deg"]) for r in recs
                          if "torque lag" in r["condition"]["criteria"]])
    assert arm["error_ratio"]["torque lag"] == pytest.approx(lag.mean() / nominal, rel=1e-12)
    assert arm["error_ratio"]["torque lag"] > 10     # a lagging torque loop costs arm-mvc its accuracy


def test_randomized_and_residual_families(monkeypatch):
    import agents
    entries = {"r-s0": {"train_env_kwargs": {"randomize": {"plant": {}}}, "env_wrapper": []},
               "rr-s0": {"env_kwargs": {}, "train_env_kwargs": {"randomize": {}},
                         "env_wrapper": [{"agents.wrappers.ArmComputedTorque": {"scale": 0.1}}]},
               "p-s0": {"env_wrapper": ["agents.wrappers.ArmTrackingError"]}}
    monkeypatch.setattr(agents, "entry", lambda name, manifest=None: entries[name])
    fam = {n: L.family({"key": n, "kind": "agent", "members": [n]}) for n in entries}
    assert fam == {"r-s0": "pure randomized", "rr-s0": "residual randomized", "p-s0": "pure"}


def test_generalization_columns_when_records_carry_the_split(doc):
    d = json.loads(json.dumps(doc))
    for r in d["records"]:
        r["condition"]["inside"] = r["condition"]["name"] == "nominal" or "mass" in r["condition"]["name"]
    t = {x["task"]: x for x in L.tables(d)}[A.PENDULUM_ID]
    x = next(r for r in t["rows"] if r["controller"] == "ppo-res")
    assert t["split"] and x["split"]["gap"] == pytest.approx(x["split"]["inside"] - x["split"]["held_out"])
    assert "| inside | held out | gap |" in L.markdown([t])


def test_writes_the_docs_and_the_readme_block(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text("# x\n\nbefore\n\n<!-- leaderboard:begin results=old -->\nstale 0.99\n<!-- leaderboard:end -->\n"
                      "\nafter\n")
    docs = tmp_path / "leaderboard.md"
    assert tool.main([str(DATA), "--docs", str(docs), "--readme", str(readme)]) == 0
    text = readme.read_text()
    assert text.startswith("# x\n\nbefore\n\n") and text.endswith("\n\nafter\n") and "stale" not in text
    assert "results=tests/data/leaderboard_results.json -->" in text
    assert "| residual | ppo-res (3 seeds) |" in text and "| residual | ppo-res (3 seeds) |" in docs.read_text()
    assert tool.main(["--check", "--readme", str(readme)]) == 0


def test_check_passes_on_the_readme_and_catches_a_changed_number(tmp_path, capsys):
    assert tool.main(["--check"]) == 0        # the README's own block, against the file it names
    # a changed number is caught: a README block written from the small test file (one rebuild of it, not a
    # second one of the README's results files: `python -m eval.tools.leaderboard --check` takes 5.6 CPU s, 13.1-13.7
    # before eval.stats kept its resampling draws), one overall score changed
    readme = tmp_path / "README.md"
    readme.write_text("# x\n\n<!-- leaderboard:begin results=none -->\n<!-- leaderboard:end -->\n")
    assert tool.main([str(DATA), "--docs", str(tmp_path / "lb.md"), "--readme", str(readme)]) == 0
    text = readme.read_text()
    i = text.index("| classical | dip-hybrid |")
    line = text[i:text.index("\n", i)]
    m = re.search(r"\*\*(\d\.\d\d)", line)            # its overall score
    good = m.group(1)
    wrong = f"{float(good) + 0.01:.2f}"
    bad = line[:m.start(1)] + wrong + line[m.end(1):]
    readme.write_text(text.replace(line, bad))
    capsys.readouterr()
    assert tool.main(["--check", "--readme", str(readme)]) == 1
    err = capsys.readouterr().err
    named = re.search(r"leaderboard:begin results=(\S+) -->", text).group(1)
    assert named == "tests/data/leaderboard_results.json"
    assert "'dip-hybrid'" in err and f"{wrong} where {named} gives {good}" in err


def test_bad_input_is_refused_by_name(tmp_path, capsys):
    smoke = tmp_path / "results.json"
    smoke.write_text(json.dumps({"suite": "smoke", "records": [{"condition": {"criteria": []}}]}))
    assert tool.main([str(tmp_path), "--docs", str(tmp_path / "x.md"), "--readme", str(tmp_path / "none")]) == 2
    assert "has no robustness criteria" in capsys.readouterr().err
    assert tool.main([str(tmp_path / "missing")]) == 2
    assert "no results.json there" in capsys.readouterr().err


def test_split_is_the_generalization_protocol(doc, tabs):
    """The committed inside flags are eval.stats.generalization.split of the suite's own conditions, and the
    inside / held-out scores are the criterion means over each side's pooled episodes."""
    from eval.run.suites import get_suite
    from eval.stats.generalization import split
    for sc in get_suite("robustness")["scenarios"]:
        conds = [c for c in sc["conditions"] if c["criteria"]]     # the heat map's grid-only cells count for none
        want = split(sc["env_id"], conds, sc["base"])
        got = {r["condition"]["name"]: r["condition"]["inside"] for r in doc["records"]
               if r["task"] == sc["env_id"] and r["condition"]["criteria"]}
        assert got == want and 0 < sum(want.values()) < len(want), sc["name"]
    x = next(r for r in tabs[A.ARM_ID]["rows"] if r["controller"] == "arm-mvc")
    recs = [r for r in doc["records"] if r["task"] == A.ARM_ID and r["controller"] == "arm-mvc"]
    for side, flag in (("inside", True), ("held_out", False)):
        per = {}
        for r in recs:
            if r["condition"]["inside"] == flag:
                for c in r["condition"]["criteria"]:
                    per.setdefault(c, []).extend(np.ravel(r["per_episode"]["success"]))
        assert x["split"][side] == pytest.approx(np.mean([np.mean(v) for v in per.values()]), abs=1e-12)
    assert x["split"]["gap"] == pytest.approx(x["split"]["inside"] - x["split"]["held_out"], abs=1e-12)


def test_diverged_episodes_are_counted_per_controller(doc, tabs):
    arm = {x["controller"]: x for x in tabs[A.ARM_ID]["rows"]}
    for name, x in arm.items():
        recs = [r for r in doc["records"] if r["task"] == A.ARM_ID and r["controller"] == name]
        assert x["diverged"]["episodes"] == sum(r["diverged_episodes"] for r in recs)
        assert x["diverged"]["of"] == sum(r["episodes"] for r in recs)
    # arm-mvc's loop goes unstable under the longest action delay: joint rates past envs.base.DIVERGED_RATE
    assert "delay-40ms" in arm["arm-mvc"]["diverged"]["conditions"]
    assert "Diverged episodes" in L.markdown(list(tabs.values()))


def test_inside_and_held_out_intervals_and_improvement(doc, tabs):
    """Each side's interval is the overall score's own bootstrap on that side's conditions, it holds the
    side's point score, and P(> best classical) per side is rliable's P(X > Y) on the success fractions per
    condition and training seed of that side alone (computed here from the per-episode outcomes)."""
    from eval.stats.metrics import criterion_intervals
    t = tabs[A.ARM_ID]
    rows = {x["controller"]: x for x in t["rows"]}
    best = t["best_classical"]
    x = rows["ppo-rand"]
    for side, flag in (("inside", True), ("held_out", False)):
        def recs(c):
            return [r for r in doc["records"] if r["task"] == A.ARM_ID and r["controller"] == c
                    and r["condition"]["criteria"] and r["condition"]["inside"] == flag]
        ci = x["split_ci"][side]
        want = criterion_intervals([{"criteria": r["condition"]["criteria"], "success": r["per_episode"]["success"]}
                                    for r in recs("ppo-rand")])["overall"]
        assert ci == want and ci["ci_low"] <= x["split"][side] + 1e-12 <= ci["ci_high"] + 2e-12
        mx = np.stack([np.mean(r["per_episode"]["success"], axis=1) for r in recs("ppo-rand")], axis=1)
        my = np.stack([np.atleast_2d(r["per_episode"]["success"]).mean(axis=1) for r in recs(best)], axis=1)
        assert mx.shape[0] == 3 and my.shape[0] == 1 and mx.shape[1] == my.shape[1] > 0
        d = mx[:, None, :] - my[None, :, :]
        poi = ((d > 0).mean(axis=(0, 1)) + 0.5 * (d == 0).mean(axis=(0, 1))).mean()
        got = x["split_improvement"][side]
        assert got["mean"] == pytest.approx(poi, abs=1e-12) and got["ci_low"] <= got["mean"] <= got["ci_high"]
    assert rows[best]["split_improvement"] is None
    md = L.markdown([t])
    assert f"| family | controller | inside | P(> {best}) inside | held out | P(> {best}) held out | gap |" in md
    s = L.generalization_sentence(t)
    assert s is not None and s.startswith("On the arm")
