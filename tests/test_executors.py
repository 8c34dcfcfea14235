"""The executors (eval.run.executors) through the real command: the same numbers on the local pool and on a
two-node Ray cluster, lost workers retried, jobs that keep dying reported with no results written, and an
unreachable cluster refused before any job starts.

The cluster is ``ray.cluster_utils.Cluster`` with two nodes of one CPU each on this machine (so the
jobs really spread over two raylets, and the driver attaches to it as to a remote cluster: the
project's packages are shipped as runtime_env py_modules); it is started once for the module.

The runs on the local executor without a killed worker (the reference numbers) call the command's entry in
this process (:func:`tests.cli.eval_here`); what starts or attaches to Ray, and the runs whose worker the
test hook kills, stay real ``python -m eval`` processes.
"""
import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.cli import eval_here

ROOT = Path(__file__).resolve().parent.parent
# the smoke suite's two scenarios and its condition (the default disturbance) with 2 s episodes on both tasks
# (the pendulum's default: 10 s): the same two jobs and numbers to compare, a fifth of the pendulum's steps
SMOKE = ["--suite", "smoke", "--controllers", "dip-hybrid", "arm-mvc", "--condition", "disturbance=default",
         "episode_s=2.0", "--no-plots", "--quiet"]
# a short variant for the failure tests: 0.5 s episodes, 4 jobs (0-1 arm: zero, arm-mvc; 2-3 pendulum)
SHORT = ["--suite", "smoke", "--controllers", "zero", "arm-mvc", "dip-hybrid", "--condition", "episode_s=0.5",
         "--no-plots", "--quiet"]


def run_eval(*args, env=None, timeout=300):
    """``python -m eval ARGS`` as a process of its own (Ray, killed workers)."""
    import os
    e = dict(os.environ, **(env or {}))
    return subprocess.run([sys.executable, "-m", "eval", *map(str, args)], cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout, env=e)


def records(out):
    return json.loads((Path(out) / "results.json").read_text())["records"]


@pytest.fixture(scope="module")
def cluster():
    from ray.cluster_utils import Cluster
    c = Cluster(initialize_head=True, head_node_args={"num_cpus": 1, "include_dashboard": False})
    c.add_node(num_cpus=1)
    c.wait_for_nodes()
    yield c.address
    c.shutdown()


@pytest.fixture(scope="module")
def local_smoke(tmp_path_factory):
    out = tmp_path_factory.mktemp("local")
    p = eval_here(*SMOKE, "--out", out, "--workers", 2)
    assert p.returncode == 0, p.stderr[-3000:]
    return json.loads((out / "results.json").read_text())


@pytest.mark.ray
def test_two_node_cluster_gives_the_local_numbers_despite_a_killed_worker(cluster, local_smoke, tmp_path):
    """The smoke suite on the two-node cluster, job 0's worker killed on its first attempt."""
    marker = tmp_path / "marker"
    p = run_eval(*SMOKE, "--out", tmp_path / "out", "--executor", "ray", "--ray-address", cluster,
                 env={"EVAL_TEST_KILL_JOB": f"0:once:{marker}"})
    assert p.returncode == 0, p.stderr[-3000:]
    assert (marker / "job0.killed").is_file(), "the hook did not kill the worker"
    doc = json.loads((tmp_path / "out" / "results.json").read_text())
    assert doc["executor"]["name"] == "ray" and doc["executor"]["nodes"] == 2
    assert doc["executor"]["cluster_cpus"] == 2.0
    assert doc["records"] == local_smoke["records"]
    strip = lambda d: {k: v for k, v in d.items() if k not in ("timing", "git", "host", "executor")}  # noqa: E731
    assert strip(doc) == strip(local_smoke)


def test_killed_local_worker_is_retried(tmp_path):
    ref = eval_here(*SHORT, "--out", tmp_path / "ref", "--workers", 1)
    assert ref.returncode == 0, ref.stderr[-3000:]
    marker = tmp_path / "marker"
    p = run_eval(*SHORT, "--out", tmp_path / "out", "--workers", 2, env={"EVAL_TEST_KILL_JOB": f"1:once:{marker}"})
    assert p.returncode == 0, p.stderr[-3000:]
    assert (marker / "job1.killed").is_file(), "the hook did not kill the worker"
    assert "a worker process died" in p.stderr
    assert records(tmp_path / "out") == records(tmp_path / "ref")


@pytest.mark.ray
def test_job_that_always_dies_fails_and_writes_nothing(cluster, tmp_path):
    p = run_eval(*SHORT, "--out", tmp_path / "out", "--executor", "ray", "--ray-address", cluster,
                 "--retries", 1, env={"EVAL_TEST_KILL_JOB": f"2:always:{tmp_path / 'marker'}"})
    assert p.returncode == 3, p.stderr[-3000:]
    assert "1 job(s) failed" in p.stderr and "results.json was not written" in p.stderr, p.stderr[-3000:]
    # the job is named by scenario, controller and seeds (job 2: the pendulum's zero)
    assert "job 2 (pendulum-paper-start × zero, seeds [1000])" in p.stderr, p.stderr[-3000:]
    assert "its worker died on each of 2 attempt(s)" in p.stderr, p.stderr[-3000:]
    # no results and no report; the other jobs are kept for a rerun (eval.run.journal, tests/test_journal.py)
    assert sorted(q.name for q in (tmp_path / "out").iterdir()) == ["partial"]
    kept = list((tmp_path / "out" / "partial").glob("job-*.pkl"))
    assert len(kept) == 3 and f"3 of 4 jobs finished and are kept in" in p.stderr, p.stderr[-3000:]


def test_unreachable_cluster_is_an_error_before_any_job(tmp_path):
    p = run_eval(*SHORT, "--out", tmp_path / "out", "--executor", "ray", "--ray-address", "127.0.0.1:1",
                 timeout=120)
    assert p.returncode == 2, p.stderr[-3000:]
    assert "Ray cluster at '127.0.0.1:1' is unreachable" in p.stderr, p.stderr[-3000:]
    assert not (tmp_path / "out").exists()


@pytest.mark.ray
def test_missing_token_is_a_clear_error(cluster, tmp_path):
    p = run_eval(*SHORT, "--out", tmp_path / "out", "--executor", "ray", "--ray-address", cluster,
                 env={"RAY_AUTH_MODE": "token", "RAY_AUTH_TOKEN_PATH": str(tmp_path / "none"), "HOME": str(tmp_path)})
    assert p.returncode == 2, p.stderr[-3000:]
    assert "no token" in p.stderr and "ray get-auth-token" in p.stderr, p.stderr[-3000:]
    assert not (tmp_path / "out").exists()
