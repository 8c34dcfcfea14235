"""The project's commands run in the test's own process: ``python -m MODULE ARGS`` without a new interpreter.

A ``python -m eval ...`` run through :mod:`subprocess` pays the interpreter's start and the imports again
(eval with numpy, scipy and matplotlib; torch and stable-baselines3 when agents are involved: 2-5 CPU s a
run), although the test's process has imported all of it already.  :func:`run_here` calls the command's own
entry, ``main(argv)`` of ``MODULE/__main__.py`` (a package) or of ``MODULE.py``, as ``python -m`` would run it,
and returns what :func:`subprocess.run` with ``capture_output=True, text=True`` returns: a
:class:`subprocess.CompletedProcess` with ``returncode``, ``stdout`` and ``stderr``.

As the interpreter would:

* the exit status is ``main``'s return value, or the code of a ``SystemExit`` it raises (argparse's errors:
  2; a ``SystemExit("message")``: the message on stderr, status 1); an uncaught exception prints its
  traceback on stderr and gives status 1;
* ``sys.stdout`` and ``sys.stderr`` are captured (``contextlib.redirect_*``, which works in a
  session-scoped fixture and on a pytest-xdist worker alike, where ``capsys`` does not); what the command's
  own worker processes (eval's spawned pool) print goes to the test process's streams, as it is not
  asserted;
* the working directory is the project root (the subprocess runs had ``cwd=ROOT``).

Restored after the run, so that nothing of it reaches another test: the working directory, ``os.environ``
(``env`` sets variables for the run only), ``sys.path``, the signal handlers (``python -m train`` installs
its Ctrl-C handler), the warnings filters, the random generators of ``random``, numpy and torch, torch's
thread count, and matplotlib's figures (those the run left open are closed).

Commands whose process boundary is what a test asserts stay real subprocesses: Ray (starting or attaching
to a cluster), the kill and interrupt tests, and what a fresh process imports or loads.
"""
from __future__ import annotations

import contextlib
import importlib
import importlib.util
import io
import os
import random
import signal
import sys
import traceback
import warnings
from pathlib import Path
from subprocess import CompletedProcess

import numpy as np

__all__ = ["ROOT", "run_here", "eval_here", "train_here"]

ROOT = Path(__file__).resolve().parent.parent


def _entry(module: str):
    """``main`` of what ``python -m module`` runs: ``module/__main__.py`` for a package, else ``module.py``."""
    spec = importlib.util.find_spec(module)
    if spec is None:
        raise ModuleNotFoundError(f"no module {module!r} (python -m {module})")
    target = f"{module}.__main__" if spec.submodule_search_locations is not None else module
    return importlib.import_module(target).main


def _exit_status(code) -> int:
    """The process's exit status for ``sys.exit(code)`` (a non-int is printed to stderr, status 1)."""
    if code is None:
        return 0
    if isinstance(code, int):
        return code
    print(code, file=sys.stderr)
    return 1


def _handlers() -> dict:
    out = {}
    for s in signal.valid_signals():
        try:
            h = signal.getsignal(s)
        except (OSError, ValueError):
            continue
        if h is not None:       # None: a handler not installed from Python, which Python cannot put back
            out[s] = h
    return out


@contextlib.contextmanager
def _restored(env: dict | None):
    """The process state a command may change, put back on exit (see the module docstring)."""
    cwd, environ, path, handlers = os.getcwd(), dict(os.environ), list(sys.path), _handlers()
    py_rng, np_rng = random.getstate(), np.random.get_state()
    torch = sys.modules.get("torch")
    torch_state = (torch.get_rng_state(), torch.get_num_threads()) if torch is not None else None
    figs = set(sys.modules["matplotlib.pyplot"].get_fignums()) if "matplotlib.pyplot" in sys.modules else set()
    try:
        os.environ.update({k: str(v) for k, v in (env or {}).items()})
        os.chdir(ROOT)
        with warnings.catch_warnings():
            yield
    finally:
        os.chdir(cwd)
        for k in set(os.environ) - set(environ):
            del os.environ[k]
        for k, v in environ.items():
            if os.environ.get(k) != v:
                os.environ[k] = v
        sys.path[:] = path
        for s, h in handlers.items():
            if signal.getsignal(s) is not h:
                signal.signal(s, h)
        random.setstate(py_rng)
        np.random.set_state(np_rng)
        if torch_state is not None:
            torch.set_rng_state(torch_state[0])
            torch.set_num_threads(torch_state[1])
        plt = sys.modules.get("matplotlib.pyplot")
        if plt is not None:
            for n in set(plt.get_fignums()) - figs:
                plt.close(n)


def run_here(module: str, *args, env: dict | None = None) -> CompletedProcess:
    """``python -m module ARGS`` from the project root, in this process; its output captured.

    Parameters
    ----------
    module : str
        What ``python -m`` is given: ``"eval"``, ``"train"``, ``"agents.score"``, ``"eval.tools.NAME"``.
    *args
        The command's arguments (each passed through ``str``, as the subprocess calls did).
    env : dict, optional
        Environment variables set for the run only.

    Returns
    -------
    subprocess.CompletedProcess
        ``args`` (the command line it stands for), ``returncode``, ``stdout``, ``stderr`` (str).
    """
    argv = [str(a) for a in args]
    main = _entry(module)   # imported before the state is saved: what a module sets on import stays
    out, err = io.StringIO(), io.StringIO()
    with _restored(env), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = _exit_status(main(argv))
        except SystemExit as e:
            rc = _exit_status(e.code)
        except Exception:   # what the interpreter does with an uncaught exception
            traceback.print_exc()
            rc = 1
    return CompletedProcess([sys.executable, "-m", module, *argv], rc, out.getvalue(), err.getvalue())


def eval_here(*args, env: dict | None = None) -> CompletedProcess:
    """``python -m eval ARGS`` in this process (:func:`run_here`)."""
    return run_here("eval", *args, env=env)


def train_here(*args, env: dict | None = None) -> CompletedProcess:
    """``python -m train ARGS`` in this process (:func:`run_here`): its Ctrl-C handler put back after."""
    return run_here("train", *args, env=env)
