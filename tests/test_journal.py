"""An interrupted ``python -m eval`` resumes (eval.run.journal).

A run whose jobs partly fail keeps the finished ones in ``--out``/partial; the same command again runs
only the others and gives the records of an uninterrupted run; a kept file that fails its sha256 is
run again, never unpickled; the folder goes once results.json is written.  What decides reuse (the
fingerprint) is checked on its own: another seed, other kwargs, other code or another user manifest
each give another fingerprint.
"""
import json
import shutil

import pytest

from eval.run.journal import PARTIAL_DIR, Journal, code_digest, job_fingerprint
from tests.cli import ROOT, eval_here

ARGS = ["--suite", "smoke", "--controllers", "zero", "arm-mvc", "dip-hybrid", "--condition", "episode_s=0.5",
        "--no-plots", "--quiet"]


@pytest.fixture(scope="module")
def interrupted(tmp_path_factory):
    """A run in which job 1's worker dies every time (no retries): exit 3, the finished jobs kept."""
    d = tmp_path_factory.mktemp("journal")
    p = eval_here(*ARGS, "--out", d / "run", "--workers", 2, "--retries", 0,
                  env={"EVAL_TEST_KILL_JOB": f"1:always:{d / 'marker'}"})
    kept = sorted((d / "run" / PARTIAL_DIR).glob("job-*.pkl"))
    clean = eval_here(*ARGS, "--out", d / "clean", "--workers", 1)
    assert clean.returncode == 0, clean.stderr[-3000:]
    return {"dir": d, "p": p, "kept": kept, "clean": json.loads((d / "clean" / "results.json").read_text())}


def test_a_failed_run_keeps_its_finished_jobs(interrupted):
    p = interrupted["p"]
    assert p.returncode == 3, p.stderr[-3000:]
    assert not (interrupted["dir"] / "run" / "results.json").exists()
    # job 1 died; the pool it broke may take other unfinished jobs with it, but at least one job finished
    n = len(interrupted["kept"])
    assert 1 <= n <= 3 and f"{n} of 4 jobs finished and are kept in" in p.stderr, p.stderr[-3000:]
    assert not list((interrupted["dir"] / "run" / PARTIAL_DIR).glob(".*tmp*"))   # whole files only


def test_the_same_command_resumes_with_the_same_numbers(interrupted):
    run = interrupted["dir"] / "run"
    kept = interrupted["kept"]
    # a torn file: its digest no longer matches, so its job runs again rather than being unpickled
    torn = kept[0]
    torn.write_bytes(torn.read_bytes()[:-7] + b"garbage")
    p = eval_here(*ARGS, "--out", run, "--workers", 2)
    assert p.returncode == 0, p.stderr[-3000:]
    assert "its sha256 does not match its contents; the job runs again" in p.stderr
    resumed = len(kept) - 1
    if resumed:
        assert f"resuming: {resumed} of 4 jobs" in p.stderr, p.stderr
    doc = json.loads((run / "results.json").read_text())
    assert doc["records"] == interrupted["clean"]["records"]
    assert doc["timing"].get("resumed_jobs", 0) == resumed
    assert not (run / PARTIAL_DIR).exists()   # removed once results.json is written


def _job(**kw):
    ep = {"scenario": "s", "condition_index": 0, "member": "arm-mvc", "seed": 1000, "kwargs": {"episode_s": 0.5},
          "showcase": False}
    j = {"kind": "baseline", "controller": "arm-mvc", "env_id": "TwoLinkArmTracking-v0", "manifest": None,
         "episodes": [ep], "id": 0}
    j.update(kw)
    return j


def test_what_changes_the_fingerprint(tmp_path):
    base = job_fingerprint(_job(), "c")
    assert job_fingerprint(_job(id=5), "c") == base                      # the job's place in the plan: not
    assert job_fingerprint(_job(_test_kill={"mode": "once"}), "c") == base
    ep = dict(_job()["episodes"][0])
    assert job_fingerprint(_job(episodes=[dict(ep, seed=1001)]), "c") != base
    assert job_fingerprint(_job(episodes=[dict(ep, kwargs={"episode_s": 0.6})]), "c") != base
    assert job_fingerprint(_job(controller="arm-ecc"), "c") != base
    assert job_fingerprint(_job(), "d") != base                           # other code
    man = tmp_path / "m.json"
    man.write_text("{}")
    f1 = job_fingerprint(_job(manifest=[str(man)]), "c")
    man.write_text('{"agents": {}}')
    assert job_fingerprint(_job(manifest=[str(man)]), "c") != f1          # a user manifest's bytes
    plug = tmp_path / "plug.py"
    plug.write_text("def make(env):\n    return None\n")
    f2 = job_fingerprint(_job(controller=f"{plug}:make"), "c")
    plug.write_text("def make(env):\n    return 1\n")
    assert job_fingerprint(_job(controller=f"{plug}:make"), "c") != f2    # a plug-in's source


def test_the_code_digest_follows_the_evaluation_code(tmp_path):
    root = tmp_path / "p"
    for pkg in ("envs", "baselines", "eval", "agents"):
        shutil.copytree(ROOT / pkg, root / pkg, ignore=shutil.ignore_patterns("__pycache__", "trained", "sweeps",
                                                                               "hyperparams"))
    (root / "agents" / "trained").mkdir()
    (root / "agents" / "trained" / "manifest.json").write_text("{}")
    d0 = code_digest(root)
    (root / "agents" / "hyperparams").mkdir()
    (root / "agents" / "hyperparams" / "x.yml").write_text("a: 1\n")    # not read by the evaluation
    assert code_digest(root) == d0
    (root / "baselines" / "arm.py").write_text((root / "baselines" / "arm.py").read_text() + "\n# edited\n")
    assert code_digest(root) != d0
    d1 = code_digest(root)
    (root / "agents" / "trained" / "manifest.json").write_text('{"agents": {}}')
    assert code_digest(root) != d1


def test_a_journal_of_other_jobs_resumes_nothing(tmp_path):
    j = Journal(tmp_path, [_job()], code="c")
    j.save(_job(), [{"seed": 1000}], 1.5)
    assert Journal(tmp_path, [_job()], code="c").load() == {0: ([{"seed": 1000}], 1.5)}
    assert Journal(tmp_path, [_job()], code="other").load() == {}
    j.clear()
    assert not (tmp_path / PARTIAL_DIR).exists()
