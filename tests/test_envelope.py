"""eval.tools.envelope: the best success fraction any controller reached per condition, scored as the leaderboard
scores a controller, on a hand-made results doc and on the committed robustness leaderboard."""
from __future__ import annotations

import json

import numpy as np
import pytest

from eval.report.leaderboard import tables
from eval.stats.metrics import criterion_intervals
from eval.tools import envelope as ENV

PENDULUM = "DoublePendulumBalance-v0"
COMMITTED = "docs/data/leaderboard-robustness.json"


# ------------------------------------------------------------------ a hand-made doc
def _rec(ctrl: str, name: str, criteria: list, success: list, inside=None, grid=None) -> dict:
    cond = {"name": name, "criteria": criteria, "grid": grid or [], "kwargs": {"engine": "analytic"}}
    if inside is not None:
        cond["inside"] = inside
    m = np.atleast_2d(success)
    return {"task": PENDULUM, "scenario": "pendulum-s", "controller": ctrl, "kind": "baseline", "condition": cond,
            "episodes": int(m.shape[1]), "members": [ctrl], "eval_seeds": list(range(m.shape[1])),
            "metrics": {"success_rate": {"mean": float(m.mean())}}, "per_episode": {"success": m.tolist()}}


def _doc() -> dict:
    """Two baselines: A 4 episodes per condition, B 6.  Conditions: ``both`` (criteria x and y, inside),
    ``hard`` (y, held out), ``cell`` (a grid cell, no criteria)."""
    recs = []
    for ctrl, both, hard, cell in (("A", [1, 1, 1, 1], [1, 0, 0, 0], [1, 1, 0, 0]),
                                   ("B", [1, 1, 1, 1, 1, 0], [1, 1, 1, 0, 0, 0], [1, 0, 1, 0, 1, 0])):
        recs += [_rec(ctrl, "both", ["x", "y"], both, inside=True), _rec(ctrl, "hard", ["y"], hard, inside=False),
                 _rec(ctrl, "cell", [], cell, grid=[[1.0, 2.0]])]
    return {"suite": "robustness", "records": recs, "generalization": {PENDULUM: "split"},
            "controllers": {PENDULUM: [{"key": c, "kind": "baseline", "members": [c]} for c in "AB"]}}


@pytest.fixture
def synthetic(tmp_path):
    path = tmp_path / "results.json"
    path.write_text(json.dumps(_doc()))
    return path


def test_synthetic_envelope_by_hand(synthetic):
    rep = ENV.report(ENV.read([synthetic]))
    (e,) = rep["suites"][0]["tasks"]
    conds = {c["name"]: c for c in e["conditions"]}
    # per condition: the best fraction, who holds it (ties: both), how many ran it
    assert conds["both"]["best"] == 1.0 and conds["both"]["held_by"] == ["A"]
    assert conds["hard"]["best"] == 0.5 and conds["hard"]["held_by"] == ["B"]
    assert conds["cell"]["best"] == 0.5 and conds["cell"]["held_by"] == ["A", "B"]   # 2/4 and 3/6: a tie
    assert all(c["controllers"] == 2 for c in conds.values())
    assert (conds["both"]["side"], conds["hard"]["side"], conds["cell"]["side"]) == ("inside", "held out", None)
    # by hand: x = {both} = 1; y = {both, hard}, each condition weighing the same = (1 + 0.5) / 2 = 0.75
    # (pooling the winners' episodes would give (4 + 3) / 10 = 0.7); the grid cell counts in no criterion
    env = e["envelope"]
    assert env["criteria"] == {"x": 1.0, "y": 0.75}
    assert env["overall"] == pytest.approx(0.875, abs=1e-12)
    assert env["inside"] == 1.0 and env["held_out"] == 0.5
    # the best single controller: A (x 1, y (4 + 1) / 8 = 0.625: 0.8125), as the leaderboard's own function gives
    b = e["best"]
    assert b["controller"] == "A" and b["family"] == "classical"
    mine = [{"criteria": r["condition"]["criteria"], "success": r["per_episode"]["success"]}
            for r in _doc()["records"] if r["controller"] == "A" and r["condition"]["criteria"]]
    assert b["overall"] == criterion_intervals(mine)["overall"]["mean"] == pytest.approx(0.8125, abs=1e-12)
    assert b["held_out"] == 0.25 and b["inside"] == 1.0
    assert env["overall"] > b["overall"]
    # below 0.5 nothing; below 0.6 the two conditions at 0.5
    assert e["unheld"] == []
    assert ENV.report(ENV.read([synthetic]), below=0.6)["suites"][0]["tasks"][0]["unheld"] == ["hard", "cell"]


def test_synthetic_command_json(synthetic, tmp_path, capsys):
    out = tmp_path / "env.json"
    assert ENV.main([str(synthetic), "--families", "classical", "--task", "pendulum", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "| envelope (best of 2 per condition) | **0.88** | 1.00 | 0.50 | 0.50 |" in text
    assert "CPU s" in text.splitlines()[-1] and "wall" in text.splitlines()[-1]
    doc = json.loads(out.read_text())
    e = doc["suites"][0]["tasks"][0]
    assert e["envelope"]["overall"] == pytest.approx(0.875) and e["best"]["overall"] == pytest.approx(0.8125)
    assert doc["families"] == ["classical"]


# ------------------------------------------------------------------ the committed leaderboard
@pytest.fixture(scope="module")
def committed():
    (doc,) = ENV.read([COMMITTED])
    table = next(t for t in tables(doc) if t["task"] == PENDULUM)
    return doc, table


def _independent(doc, controllers=None, reached=False):
    """The envelope overall from the records, apart from the module: per condition the best mean of
    per_episode.success (``reached``: 1 where it is above 0), per criterion the mean over its conditions, overall
    the mean over criteria."""
    best, crit = {}, {}
    for r in doc["records"]:
        if r["task"] != PENDULUM or (controllers is not None and r["controller"] not in controllers):
            continue
        n = r["condition"]["name"]
        best[n] = max(best.get(n, 0.0), float(np.mean(r["per_episode"]["success"])))
        crit[n] = r["condition"]["criteria"]
    per = {}
    for n, v in best.items():
        v = float(v > 0) if reached else v
        for c in crit[n]:
            per.setdefault(c, []).append(v)
    return float(np.mean([np.mean(v) for v in per.values()])), {c: float(np.mean(v)) for c, v in per.items()}


def test_committed_pendulum_envelope(committed):
    doc, table = committed
    e = ENV.task_envelope(doc["records"], table)
    env = e["envelope"]
    assert all(env["overall"] >= x["overall"]["mean"] for x in table["rows"])
    n = len(table["rows"])
    assert len(e["controllers"]) == n >= 31
    overall, per = _independent(doc)
    assert env["overall"] == pytest.approx(overall, abs=1e-12)
    assert env["criteria"] == pytest.approx(per, abs=1e-12)
    # measured on the 31 controllers of 25 Dec 2026; a controller merged later can only raise an envelope
    assert env["overall"] >= 0.8626 - 5e-5
    floor = {"disturbance amplitude": 1.00, "disturbance frequency": 0.72, "masses": 1.00, "lengths": 0.73,
             "friction": 1.00, "measurement noise": 0.75, "action delay": 0.75, "torque lag": 0.99,
             "torque pulse": 0.68, "inertias": 1.00}
    assert all(env["criteria"][c] >= v - 0.005 for c, v in floor.items()), env["criteria"]
    # every condition anyone balanced once, held: 0.91 while the four nobody holds stay so (5/6, 3/4 × 3)
    assert env["reached"]["overall"] == pytest.approx(_independent(doc, reached=True)[0], abs=1e-12)
    assert env["reached"]["overall"] >= env["overall"] and env["reached"]["inside"] == 1.0
    assert e["best"]["overall"] == max(x["overall"]["mean"] for x in table["rows"]) >= 0.7748 - 5e-5
    conds = {c["name"]: c for c in e["conditions"]}
    unheld = [c["name"] for c in e["conditions"] if c["best"] < 0.5]
    for name in ("amp-1x-freq-4Hz", "delay-40ms"):
        assert name in unheld and conds[name]["best"] == 0.0 and conds[name]["held_by"] == []
        assert conds[name]["side"] == "held out" and conds[name]["controllers"] == n
    if all(conds[k]["best"] == 0.0 for k in ("amp-1x-freq-4Hz", "noise-0.01-0.1", "delay-40ms", "pulse-0.2Nm")):
        assert env["reached"]["overall"] == pytest.approx((6 + 5 / 6 + 3 * 0.75) / 10, abs=1e-12)
    assert conds["delay-40ms"]["criteria"] == ["action delay"]


def test_committed_one_controller_is_its_leaderboard_row(committed):
    """The envelope of one controller alone is that controller: its overall, inside and held-out scores are the
    leaderboard's, bit for bit (the same definition), for a baseline, a 3-seed and a 2-seed group."""
    doc, table = committed
    rows = {x["controller"]: x for x in table["rows"]}
    for name in ("dip-hybrid-predicted", "ppo-res-hist-1f-id", "sac-rand"):
        env = ENV.task_envelope(doc["records"], table, controllers={name})["envelope"]
        assert env["overall"] == rows[name]["overall"]["mean"]
        assert env["criteria"] == {c: v["mean"] for c, v in rows[name]["criteria"].items()}
        assert (env["inside"], env["held_out"]) == (rows[name]["split"]["inside"], rows[name]["split"]["held_out"])


def test_committed_family_subset(committed):
    doc, table = committed
    e = ENV.task_envelope(doc["records"], table, families={"pure randomized"})
    mine = [x for x in table["rows"] if x["family"] == "pure randomized"]
    assert e["controllers"] == [x["controller"] for x in mine] and e["families"] == ["pure randomized"]
    assert e["best"]["controller"] == mine[0]["controller"]
    assert all(e["envelope"]["overall"] >= x["overall"]["mean"] for x in mine)
    assert e["envelope"]["overall"] == pytest.approx(_independent(doc, {x["controller"] for x in mine})[0], abs=1e-12)
    assert e["envelope"]["overall"] < ENV.task_envelope(doc["records"], table)["envelope"]["overall"]


# ------------------------------------------------------------------ refusals
def test_unknown_family(synthetic, capsys):
    assert ENV.main([str(synthetic), "--families", "pure", "gardening"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: unknown family 'gardening'") and "'pure randomized'" in err
    with pytest.raises(ENV.EnvelopeError, match="unknown family 'gardening'"):
        ENV.report(ENV.read([synthetic]), families=["gardening"])


def test_missing_file(tmp_path, capsys):
    missing = tmp_path / "nothing-here.json"
    assert ENV.main([str(missing)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "nothing-here.json: no results.json there" in err
    (tmp_path / "run").mkdir()
    with pytest.raises(ENV.EnvelopeError, match="no results.json there"):
        ENV.read([tmp_path / "run"])


def test_no_records_and_unknown_task(synthetic, tmp_path, capsys):
    empty = tmp_path / "empty.json"
    empty.write_text(json.dumps({"suite": "robustness", "records": []}))
    assert ENV.main([str(empty)]) == 2
    assert "empty.json: the results hold no records" in capsys.readouterr().err
    assert ENV.main([str(synthetic), "--task", "crane"]) == 2
    err = capsys.readouterr().err
    assert "unknown task 'crane'" in err and PENDULUM in err
    assert ENV.main([str(synthetic), "--below", "2"]) == 2
    assert "--below" in capsys.readouterr().err
