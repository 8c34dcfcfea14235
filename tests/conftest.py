"""How the suite runs on several cores (``make test``: ``pytest -n <cores>``).

pytest-xdist hands tests to worker processes one at a time, except tests of one group, which go to
one worker together (the scheduler below).  The rules, set here:

* **A module-scoped fixture is computed once.**  Every test that uses a module-scoped fixture of this
  folder (the Ray cluster of ``tests/test_executors.py``, the episodes of ``tests/test_outputs.py``,
  ...) is put in one group per module, and every test that uses a session-scoped one (the smoke-suite
  runs below, shared by ``tests/test_eval.py``, ``tests/test_report_html.py`` and
  ``tests/test_diverged.py``) in one group, so that the fixture runs on one worker and not on each.
* **Ray runs one cluster at a time.**  Tests marked ``ray`` start a Ray cluster or a local Ray
  (``ray.cluster_utils.Cluster``, ``python -m train.sweep``); they share the group ``ray``, so that no
  two clusters compete for this machine's ports and CPUs.
* **One thread per process.**  ``OMP_NUM_THREADS``, ``MKL_NUM_THREADS`` and ``OPENBLAS_NUM_THREADS`` are
  1 (unless set), as in ``python -m eval`` and its workers (:mod:`eval.run.threads`) and in training
  (``train --threads``): with a worker per core, torch's second thread only spins (measured: scoring
  sac-tuned-arm-s0 on 3 episodes took 12.4 CPU s with two torch threads, 1.7 with one, the same numbers).
* **Ray's workers at the suite's priority.**  ``RAY_worker_niceness`` is 0 (unless set): Ray starts its
  task and actor processes at niceness 15 by default, so beside the other worker's tests (niceness 0)
  the ``ray`` group's jobs and trials, the suite's critical path, got only the CPU left over (seen:
  ``ps -o ni`` of ``ray::_worker_run`` reads 15 without it, 0 with it; nothing else changes).
* **The longest tests start first.**  Grouped tests and tests marked ``slow`` are moved to the front
  of the run (in their collected order otherwise): started last, a two-minute training would leave
  the other cores idle at the end.

No rule changes what a test asserts, and no test depends on another's order or process: on two
workers each takes whichever test comes next, so the share of each differs from run to run, and the
suite passes (docs/testing.md has the figures).
"""
from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

# before anything imports torch or numpy: the workers pytest-xdist starts, and every command a test
# runs, inherit these
from eval.run.threads import one_thread_per_process  # noqa: E402  (eval.run.threads imports nothing)

one_thread_per_process()
# Ray's task / trial processes at the priority of the rest of the suite (Ray's default: niceness 15); the
# raylets that every Ray of a test starts read it from their environment
os.environ.setdefault("RAY_worker_niceness", "0")

import pytest  # noqa: E402

from tests.smoke_runs import make_fake_agents, run_smoke  # noqa: E402

HERE = Path(__file__).resolve().parent
RAY_GROUP = "ray"
GROUPS_FILE = "test_groups_file"


def pytest_addoption(parser):
    parser.addoption("--all-agents", action="store_true", default=False,
                     help="re-score every committed agent (tests/test_agents.py); without it, one agent of each code path "
                          "(tests/test_agents.py's code_path) is re-scored and every agent's files are checked against their sha256 "
                          "(make test-agents passes it)")


@pytest.fixture(scope="session")
def fake_agents(tmp_path_factory):
    """A manifest with untrained PPO agents (:func:`tests.smoke_runs.make_fake_agents`)."""
    return make_fake_agents(tmp_path_factory.mktemp("agents"))


@pytest.fixture(scope="session")
def smoke(tmp_path_factory, fake_agents):
    """The smoke suite's runs, once per test session (:func:`tests.smoke_runs.run_smoke`)."""
    return run_smoke(tmp_path_factory.mktemp("smoke"), fake_agents / "manifest.json")


def _shared_fixture_scope(item) -> str | None:
    """``"module"`` or ``"session"`` if ``item`` uses such a fixture defined in this folder, else None."""
    info = getattr(item, "_fixtureinfo", None)
    if info is None:
        return None
    scopes = set()
    for defs in info.name2fixturedefs.values():
        for d in defs:
            src = getattr(d.func, "__code__", None)
            if src is not None and Path(src.co_filename).resolve().is_relative_to(HERE) \
                    and d.scope in ("module", "session", "package"):
                scopes.add(d.scope)
    return "session" if scopes - {"module"} else ("module" if scopes else None)


def _group(item) -> str | None:
    """The group ``item`` runs in (the rules above), or None: any worker."""
    if item.get_closest_marker("ray") is not None:
        return RAY_GROUP
    mark = item.get_closest_marker("xdist_group")
    if mark is not None:
        return mark.args[0] if mark.args else mark.kwargs.get("name")
    scope = _shared_fixture_scope(item)
    if scope == "session":
        return "session-fixtures"
    if scope == "module":
        return item.module.__name__
    return None


def pytest_collection_modifyitems(config, items):
    """Grouped and slow tests first; on an xdist worker, the groups written for the controller."""
    first, rest, groups = [], [], {}
    for item in items:
        group = _group(item)
        if group is not None:
            groups[item.nodeid] = group
        (first if group is not None or item.get_closest_marker("slow") is not None else rest).append(item)
    items[:] = first + rest
    path = getattr(config, "workerinput", {}).get(GROUPS_FILE)
    if path:   # an xdist worker: tell the controller's scheduler (every worker collects the same tests)
        from envs.files import atomic_write  # not at the top: envs imports numpy, after THREAD_VARS
        atomic_write(path, json.dumps(groups))


# ------------------------------------------------------------------ the controller's side (pytest -n N)
def pytest_configure_node(node):
    """Give each worker the file its collection writes the groups to."""
    config = node.config
    if not hasattr(config, "_test_groups_dir"):
        config._test_groups_dir = tempfile.mkdtemp(prefix="pytest-groups-")
    node.workerinput[GROUPS_FILE] = os.path.join(config._test_groups_dir, "groups.json")


def pytest_xdist_make_scheduler(config, log):
    """pytest-xdist's scope scheduler with this file's groups as the scopes (each other test its own),
    in the collected order (slow and grouped tests first).

    Done here, not by ``--dist loadgroup``: that mode rewrites ``item._nodeid``, which pytest 9's items
    no longer read, so its groups had no effect (tests of one module fixture ran on both workers).
    """
    if config.getvalue("dist") != "load":   # another --dist asked for by name
        return None
    from xdist.scheduler import LoadScopeScheduling

    class GroupScheduling(LoadScopeScheduling):
        _groups: dict | None = None

        def _split_scope(self, nodeid: str) -> str:
            if self._groups is None:   # the workers have collected by the time scheduling starts
                path = Path(config._test_groups_dir, "groups.json")
                self._groups = json.loads(path.read_text()) if path.is_file() else {}
            return self._groups.get(nodeid, nodeid)

    config.option.loadscopereorder = False
    return GroupScheduling(config, log)


def pytest_unconfigure(config):
    d = getattr(config, "_test_groups_dir", None)
    if d:
        shutil.rmtree(d, ignore_errors=True)
