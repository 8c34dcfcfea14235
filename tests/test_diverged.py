"""A diverging simulation is a counted, flagged result of its run (results.json and report.md), not a log file.

A 10⁶ N·m torque pulse for 0.1 s at t = 0.5 s throws both robots' joints past envs.base.DIVERGED_RATE
(200 rad/s) within a step; the nominal smoke run beside it diverges nowhere.
"""
import json

import pytest

from tests.cli import eval_here

PULSE = 'torque_pulse={"time_s": 0.5, "duration_s": 0.1, "torque": [1e6, 1e6]}'


def _run(out, *extra):
    p = eval_here("--suite", "smoke", "--controllers", "arm-mvc", "dip-hybrid", "--out", out, "--workers", 1,
                  "--no-plots", "--quiet", *extra)
    assert p.returncode == 0, p.stderr[-3000:]
    return json.loads((out / "results.json").read_text()), (out / "report.md").read_text()


# the run blows the simulation up on purpose: numpy's overflow warning in the diverging steps is expected
@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
def test_diverged_episodes_are_counted_and_reported(tmp_path):
    doc, report = _run(tmp_path / "pulse", "--condition", PULSE)
    recs = {r["controller"]: r for r in doc["records"]}
    assert set(recs) == {"arm-mvc", "dip-hybrid"}
    assert all(r["diverged_episodes"] == r["episodes"] == 1 for r in recs.values())
    assert doc["diverged"]["episodes"] == doc["diverged"]["of"] == 2
    assert {w["controller"] for w in doc["diverged"]["records"]} == {"arm-mvc", "dip-hybrid"}
    assert recs["dip-hybrid"]["metrics"]["success_rate"]["mean"] == 0.0
    assert "**diverged episodes: 2 of 2**" in report


def test_a_nominal_run_diverges_nowhere(smoke):
    """The nominal smoke run (tests/smoke_runs.py) flags no episode and says so."""
    doc = smoke["b"]
    n = sum(r["episodes"] for r in doc["records"])
    assert n >= 6 and doc["diverged"] == {"episodes": 0, "of": n, "records": []}
    assert all(r["diverged_episodes"] == 0 for r in doc["records"])
    assert f"- diverged episodes: none of {n}" in (smoke["dir"] / "b" / "report.md").read_text()
