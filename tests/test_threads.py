"""eval.run.threads: ``python -m eval`` runs one BLAS thread per process unless the user set otherwise, set before
numpy is imported (fresh interpreters import eval's CLI module and report the environment they run with)."""
from __future__ import annotations

import json
import os
import subprocess
import sys

from eval.run.threads import THREAD_VARS

_PROBE = ("import json, os, sys; import eval.__main__; "
          "print(json.dumps({'env': {k: os.environ.get(k) for k in %r}}))" % (tuple(THREAD_VARS),))


def _probe(env_extra: dict) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in THREAD_VARS}
    env.update(env_extra)
    out = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_eval_sets_one_thread_first_and_keeps_a_users_setting():
    got = _probe({})
    assert got["env"] == THREAD_VARS == {k: "1" for k in THREAD_VARS}
    got = _probe({"OPENBLAS_NUM_THREADS": "2"})
    assert got["env"]["OPENBLAS_NUM_THREADS"] == "2" and got["env"]["OMP_NUM_THREADS"] == "1"


def test_the_settings_come_before_numpy():
    # eval.run.threads imports nothing, and eval/__main__.py calls it before its first import of the project
    code = "import sys; import eval.run.threads; print('numpy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
    src = open(os.path.join(os.path.dirname(__file__), "..", "eval", "__main__.py"), encoding="utf-8").read()
    body = src[src.index("from __future__ import annotations"):]
    assert body.index("one_thread_per_process()") < body.index("import argparse") < body.index("from .report")
