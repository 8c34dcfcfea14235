"""Progress bars of the long commands: one rule for "show a bar?", one way to draw it.

A bar is shown only when both stdout and stderr are terminals (:func:`on_terminal`; a bar
written to a log file or a pipe is noise) and the command was not asked to be quiet.  It is
one tqdm line on stderr: done / total, rate and the time left.  Used by ``python -m train``,
``python -m train.sweep``, ``python -m eval`` and the tools of ``eval/tools/``.
"""
from __future__ import annotations

import sys

__all__ = ["on_terminal", "progress_bar"]


def on_terminal() -> bool:
    """True when both stdout and stderr are terminals (a bar would not land in a log file)."""
    return all(getattr(f, "isatty", lambda: False)() for f in (sys.stdout, sys.stderr))


def progress_bar(total: int, desc: str, unit: str = "it", quiet: bool = False, **kwargs):
    """A tqdm bar of ``total`` steps on stderr, disabled when ``quiet`` or not :func:`on_terminal`.

    Parameters
    ----------
    total : int
        The number of steps (episodes, env steps, trials, ...).
    desc : str
        The bar's label (the command's short name).
    unit : str
        What one step is ("episode", "step", "trial").
    quiet : bool
        True: no bar (a command's ``--quiet``).
    **kwargs
        Passed to ``tqdm`` (e.g. ``initial``, ``unit_scale``, ``leave``).
    """
    from tqdm import tqdm
    kwargs.setdefault("smoothing", 0.1)
    return tqdm(total=int(total), desc=desc, unit=unit, file=sys.stderr, disable=quiet or not on_terminal(),
                **kwargs)
