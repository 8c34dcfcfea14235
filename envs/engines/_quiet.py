"""Silence an engine's own banner lines, printed from C, at the file-descriptor level.

PyBullet prints ``pybullet build time: ...`` on import and ``argv[0]=`` on every
connect, straight from C (``printf``), so ``contextlib.redirect_stdout`` cannot
catch them: hundreds of lines in a run of many envs.  :func:`quiet_fds` points
fds 1 and 2 at temporary files for the duration, then writes back every line
that does not match one of the given banner prefixes, so real errors still show.
"""
from __future__ import annotations

import contextlib
import os
import sys
import tempfile

__all__ = ["quiet_fds"]


@contextlib.contextmanager
def quiet_fds(prefixes: tuple[str, ...]):
    """Run the block with C-level stdout/stderr captured; re-emit all lines but the banners."""
    for s in (sys.stdout, sys.stderr):
        try:
            s.flush()
        except Exception:  # a closed or odd stream: nothing to flush
            pass
    saved, tmps = {}, {}
    try:
        for fd in (1, 2):
            try:
                saved[fd] = os.dup(fd)
            except OSError:  # fd not open: nothing to silence
                continue
            tmps[fd] = tempfile.TemporaryFile(mode="w+b")
            os.dup2(tmps[fd].fileno(), fd)
        yield
    finally:
        for fd, old in saved.items():
            os.dup2(old, fd)
            os.close(old)
            tmp = tmps[fd]
            tmp.seek(0)
            keep = [ln for ln in tmp.read().splitlines(keepends=True)
                    if not ln.decode(errors="replace").startswith(prefixes)]
            tmp.close()
            if keep:
                os.write(fd, b"".join(keep))
