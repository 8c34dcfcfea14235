"""eval.tools.identified_inputs on a shipped agent: the claim of docs/pure-agents.md ("The identified plant as a pure
agent's input") that sac-hist-1f-id's network learned on appended scales whose normalization std is about 0.01-0.02,
so one 0.1 step of the candidates' grid enters as 4-11 stds, and that under the suite's smallest measurement noise
the identification leaves the nominal candidate on part of the steps and the agent does not balance, where on the
nominal task it does (measured on seeds 0-2 with 5 episodes each: stds 0.009-0.023; nominal 0.00 off-nominal and
5/5 balanced; noise 0.22-0.50 off-nominal and 0/5)."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np

import agents
from eval.tools import identified_inputs as ii

ROOT = Path(__file__).resolve().parent.parent


def test_seed_1_inputs_and_episodes():
    pol = agents.load("sac-hist-1f-id-dip-s1")
    std = ii.feature_scales(pol)
    assert std.shape == (4,) and np.all((0.005 < std) & (std < 0.03)), std
    off, balanced = ii.episode_stats(pol, {}, 1)
    assert off == 0.0 and balanced == 1
    off, balanced = ii.episode_stats(pol, {"obs_noise": (0.001, 0.01)}, 1)
    assert off > 0.1 and balanced == 0, (off, balanced)


def test_cli_refusals():
    def run(*args):
        return subprocess.run([sys.executable, "-m", "eval.tools.identified_inputs", *args], cwd=ROOT,
                              capture_output=True, text=True)
    r = run("sac-hist-1f-mix-dip-s0", "--episodes", "1")
    assert r.returncode == 2 and "has no agents.wrappers.IdentifiedPlant" in r.stderr and "Traceback" not in r.stderr
    r = run("sac-hist-1f-id-dip-s0", "--episodes", "0")
    assert r.returncode == 2 and "--episodes must be >= 1" in r.stderr
    r = run("no-such-agent")
    assert r.returncode == 2 and "unknown agent" in r.stderr
    r = run("sac-hist-1f-id-dip-s0", "--episodes", "1", "--criteria", "no-such-criterion")
    assert r.returncode == 2 and "no-such-criterion" in r.stderr and "Traceback" not in r.stderr


def test_plant_error_conditions_of_the_encoded_agent():
    """docs/pure-agents.md (sac-hist-1f-id-enc): on a mass error of link 1 the identification under the agent's own
    control stays mostly on the nominal candidate, rarely on the true one, and the agent does not balance (measured
    on seed 0, 2 episodes: on nominal 0.72, on the true candidate 0.03, 0/2); on link 3, off the candidates' scales,
    the true candidate is the nominal one."""
    from eval.tools.adaptive_fit import conditions
    pol = agents.load("sac-hist-1f-id-enc-dip-s0")
    assert np.allclose(ii.feature_scales(pol), 0.1)        # encoding_std 0.1, pinned at variance 1
    kw = {c["name"]: c["kwargs"] for c in conditions(["masses"])}
    st = ii.condition_stats(pol, kw["mass1-x0.75"], 1)
    assert st["on_nominal"] > 0.5 and st["on_truth"] < 0.2 and st["balanced"] == 0, st
    st = ii.condition_stats(pol, kw["mass3-x1.25"], 1)
    assert st["on_truth"] == st["on_nominal"], st
