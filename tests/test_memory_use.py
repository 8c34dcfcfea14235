"""eval.tools.memory_use: how much an agent with a long memory reads it.

The withholding itself (each long entry replaced by the oldest dense one, the dense entries and the actions kept),
the measured reliance of the shipped long-memory agent on the nominal task, and the refusals (the arm's path is
in tests/test_history.py, on the long-memory agent it trains).  Nothing here is timed.
"""
from __future__ import annotations

import numpy as np
import pytest

import agents
from agents.wrappers.history import check_history_kwargs
from eval.tools import memory_use as mu
from tests.cli import run_here

LONG = "sac-hist-1f-long-300k-dip-s0"


def test_withheld_replaces_the_long_entries_by_the_oldest_dense_one():
    layout = check_history_kwargs(obs_steps=1, action_steps=2, long_steps=3, long_stride=4)
    obs_prev = np.arange(2 * 12 * 3, dtype=np.float32).reshape(2, 12, 3)
    act_prev = np.ones((2, 2, 1), np.float32)
    out, acts = mu.withheld((obs_prev, act_prev), layout)
    assert out.shape == obs_prev.shape and acts is act_prev
    assert np.array_equal(out[:, 0], obs_prev[:, 0])                  # the dense entry o_{t-1} kept
    assert np.array_equal(out[:, 1:], np.repeat(obs_prev[:, :1], 11, axis=1))
    assert not np.array_equal(out, obs_prev) and np.array_equal(obs_prev[0, 5], [15, 16, 17])   # input untouched
    none = check_history_kwargs(obs_steps=0, action_steps=2, long_steps=3, long_stride=4)
    out0, _ = mu.withheld((obs_prev, act_prev), none)                 # k = 0: o_{t-1} stands in
    assert np.array_equal(out0, np.repeat(obs_prev[:, :1], 12, axis=1))


def test_the_long_memory_agent_leans_on_its_memory():
    """sac-hist-1f-long-300k-dip-s0 on the nominal task, one episode from tuning seed 3000: withholding its long
    memory moves its action by more than the action's own size (measured |Δa| 0.079 against |a| 0.032, the mean of
    two episodes); the episode is its own (balanced, as measured)."""
    r = mu.condition_use(agents.load(LONG), {}, 1)
    assert r["outcome"] == 1.0
    assert r["delta"] > 0.02 and r["ratio"] > 1.0


def test_refusals():
    with pytest.raises(mu.MemoryUseError, match="sac-hist-1f-all-dip-s0 has no long memory"):
        mu.condition_use(agents.load("sac-hist-1f-all-dip-s0"), {}, 1)
    r = run_here("eval.tools.memory_use", "sac-hist-1f-all-dip-s0", "--episodes", "1")
    assert r.returncode == 2 and "has no long memory" in r.stderr
    r = run_here("eval.tools.memory_use", LONG, "--episodes", "0")
    assert r.returncode == 2 and "--episodes must be >= 1" in r.stderr
    r = run_here("eval.tools.memory_use", "no-such-agent")
    assert r.returncode == 2 and "unknown agent(s) ['no-such-agent']" in r.stderr
    r = run_here("eval.tools.memory_use", LONG, "--criteria", "colour")
    assert r.returncode == 2 and "--criteria" in r.stderr
