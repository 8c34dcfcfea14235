"""How the suite runs on several cores (``make test``: ``pytest -n <cores> --dist loadgroup``).

pytest-xdist hands tests to worker processes one at a time, except tests of one ``xdist_group``,
which go to one worker together.  The rules, set here:

* **A module-scoped fixture is computed once.**  Every test that uses a module- or session-scoped
  fixture of this folder (the smoke suites of ``tests/test_eval.py``, the Ray cluster of
  ``tests/test_executors.py``, the episodes of ``tests/test_outputs.py``, ...) is put in one group
  per module, so that the fixture runs on one worker and not on each.
* **Ray runs one cluster at a time.**  Tests marked ``ray`` start a Ray cluster or a local Ray
  (``ray.cluster_utils.Cluster``, ``python -m train.sweep``); they share the group ``ray``, so that no
  two clusters compete for this machine's ports and CPUs.
* **One thread per process.**  ``OMP_NUM_THREADS``, ``MKL_NUM_THREADS`` and ``OPENBLAS_NUM_THREADS`` are
  1 (unless set), as in eval's workers (``eval.run.executors.THREAD_VARS``) and in training
  (``train --threads``): with a worker per core, torch's second thread only spins (measured: scoring
  sac-tuned-arm-s0 on 3 episodes took 12.4 CPU s with two torch threads, 1.7 with one, the same numbers).
* **The longest tests start first.**  Grouped tests and tests marked ``slow`` are moved to the front
  of the run (in their collected order otherwise): started last, a two-minute training would leave
  the other cores idle at the end.

No rule changes what a test asserts, and no test depends on another's order or process: the suite
passes on one process (``pytest -n 0``) as on several.
"""
from __future__ import annotations

import os
from pathlib import Path

# before anything imports torch or numpy: the workers pytest-xdist starts, and every command a test
# runs, inherit these
THREAD_VARS = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
for _k, _v in THREAD_VARS.items():
    os.environ.setdefault(_k, _v)

import pytest  # noqa: E402

HERE = Path(__file__).resolve().parent
RAY_GROUP = "ray"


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


@pytest.hookimpl(tryfirst=True)   # before xdist reads the groups into the test ids
def pytest_collection_modifyitems(config, items):
    first, rest = [], []
    for item in items:
        group = _group(item)
        if group is not None and item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(group))
        (first if group is not None or item.get_closest_marker("slow") is not None else rest).append(item)
    items[:] = first + rest
