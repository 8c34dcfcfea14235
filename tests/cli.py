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
* the working directory is the project root (the subprocess runs had ``cwd=ROOT``);
* a run that does not finish within ``timeout`` seconds (600 by default, the longest the subprocess calls
  allowed) is stopped there and :class:`subprocess.TimeoutExpired` raised, as ``subprocess.run(timeout=...)``
  does: a real-time timer (``SIGALRM``) raises an exception that no ``except Exception`` of the command can
  swallow, in the main thread (where pytest and its xdist workers run tests; elsewhere no timer is set).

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
import threading
import traceback
import warnings
from pathlib import Path
from subprocess import CompletedProcess, TimeoutExpired

import numpy as np

__all__ = ["ROOT", "run_here", "eval_here", "train_here"]

ROOT = Path(__file__).resolve().parent.parent
#: seconds a command run in process may take (the subprocess calls' longest timeout)
TIMEOUT_S = 600.0


class _Timeout(BaseException):
    """Raised in the command by the timer: a BaseException, so that the command's own ``except Exception``
    (eval's and train's error reporting) cannot turn it into an exit status."""


@contextlib.contextmanager
def _deadline(seconds: float | None):
    """A real-time timer that raises :class:`_Timeout` after ``seconds`` (main thread only; None: none)."""
    if seconds is None or threading.current_thread() is not threading.main_thread():
        yield
        return

    def fire(signum, frame):
        raise _Timeout

    old = signal.signal(signal.SIGALRM, fire)
    signal.setitimer(signal.ITIMER_REAL, float(seconds))
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, old)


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


def run_here(module: str, *args, env: dict | None = None, timeout: float | None = TIMEOUT_S) -> CompletedProcess:
    """``python -m module ARGS`` from the project root, in this process; its output captured.

    Parameters
    ----------
    module : str
        What ``python -m`` is given: ``"eval"``, ``"train"``, ``"agents.score"``, ``"eval.tools.NAME"``.
    *args
        The command's arguments (each passed through ``str``, as the subprocess calls did).
    env : dict, optional
        Environment variables set for the run only.
    timeout : float or None
        Seconds the run may take (:data:`TIMEOUT_S`); None: no limit.

    Returns
    -------
    subprocess.CompletedProcess
        ``args`` (the command line it stands for), ``returncode``, ``stdout``, ``stderr`` (str).

    Raises
    ------
    subprocess.TimeoutExpired
        The run took longer than ``timeout`` (its output so far attached).
    """
    argv = [str(a) for a in args]
    cmd = [sys.executable, "-m", module, *argv]
    main = _entry(module)   # imported before the state is saved: what a module sets on import stays
    out, err = io.StringIO(), io.StringIO()
    try:
        with _restored(env), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), _deadline(timeout):
            try:
                rc = _exit_status(main(argv))
            except SystemExit as e:
                rc = _exit_status(e.code)
            except Exception:   # what the interpreter does with an uncaught exception
                traceback.print_exc()
                rc = 1
    except _Timeout:
        raise TimeoutExpired(cmd, timeout, output=out.getvalue(), stderr=err.getvalue()) from None
    return CompletedProcess(cmd, rc, out.getvalue(), err.getvalue())


def eval_here(*args, env: dict | None = None) -> CompletedProcess:
    """``python -m eval ARGS`` in this process (:func:`run_here`)."""
    return run_here("eval", *args, env=env)


def train_here(*args, env: dict | None = None) -> CompletedProcess:
    """``python -m train ARGS`` in this process (:func:`run_here`): its Ctrl-C handler put back after."""
    return run_here("train", *args, env=env)
