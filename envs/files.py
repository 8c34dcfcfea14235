"""Atomic file writes: a file appears whole or not at all, for every package of the project.

Each write goes to a temporary file in the target's own folder (same file system, so the final
``os.replace`` is an atomic rename), named ``.<name>.<random>.tmp<suffix>``: hidden, unique per
writer (two processes writing the same file never share a temporary name), and ending in the
target's suffix, so writers that pick a format from the file name (matplotlib's ``savefig``,
``numpy.savez``) see the right one.  Before the rename the temporary file is given the permissions a
plain ``open(path, "w")`` would have made (``0o666`` less the umask; ``tempfile.mkstemp`` makes ``0o600``).

The guarantee is against an interrupted or failing process (Ctrl-C, a crash, a full disk), the case a
resumable run meets: the target is the old file or the new one, whole.  It is not a guarantee against a
power loss or a kernel crash: the temporary file is not fsynced before the rename (on ext4 a power loss
right after it can leave the new name on an empty file).  fsync was measured and left out: it cost
5.7 s of the 36 s of `tests/test_sweep.py`'s two-seed search (a search rewrites its tables and
``sweep.json`` at every reported result; the test timed with and without it).

On any failure (including ``KeyboardInterrupt``) the temporary file is removed and the old file, if
there was one, is left as it was.  Missing parent folders are created.

:func:`atomic_write` writes text or bytes, :func:`atomic_path` hands a temporary path to writers that
need a file name, :func:`write_json_atomic` writes one JSON document (``json.dumps`` and a final
newline), :func:`update_json_locked` re-reads, changes and rewrites one JSON document under an exclusive lock
(writers running at the same time keep each other's changes), and :func:`json_default` turns numpy scalars and
arrays into JSON numbers and lists.
"""
from __future__ import annotations

import contextlib
import json
import os
import tempfile
from pathlib import Path
from typing import Any, Iterator

__all__ = ["atomic_write", "atomic_path", "write_json_atomic", "update_json_locked", "json_default", "umask"]

#: the mode bits a new file gets before the umask, as ``open()`` makes them (rw for user, group, others)
_NEW_FILE_MODE = 0o666


def umask() -> int:
    """The process's umask, read without changing it where the system allows.

    Returns
    -------
    int
        The umask bits (e.g. ``0o022``).

    Notes
    -----
    Linux reports it in ``/proc/self/status`` (``Umask:``, kernel 4.7 and later); elsewhere it is read
    with ``os.umask`` set and set back, which another thread creating a file at that instant would see.
    """
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o077)
    os.umask(mask)
    return mask


def _target(path) -> Path:
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"path must be a str or os.PathLike, not {type(path).__name__}")
    path = Path(path)
    if not path.name or path.name in (".", ".."):
        raise ValueError(f"path names no file: {str(path)!r}")
    return path


def _publish(tmp: str, path: Path) -> None:
    """Give ``tmp`` a new file's permissions and rename it to ``path`` (no fsync: the module's notes)."""
    os.chmod(tmp, _NEW_FILE_MODE & ~umask())
    os.replace(tmp, path)


@contextlib.contextmanager
def atomic_path(path) -> Iterator[Path]:
    """A temporary path beside ``path``, renamed to ``path`` when the block exits without error.

    Parameters
    ----------
    path : str or os.PathLike
        The file to write.  Its parent folders are created.

    Yields
    ------
    pathlib.Path
        An existing, empty temporary file in ``path``'s folder, ending in ``path``'s suffix; write it
        under this name (``fig.savefig(tmp)``, ``image.save(tmp)``, ``numpy.savez(tmp, ...)``).

    Raises
    ------
    TypeError
        ``path`` is not a str or path-like.
    ValueError
        ``path`` names no file (empty, ``.`` or ``..``).

    Notes
    -----
    If the block raises, the temporary file is removed, ``path`` is left as it was and the exception
    propagates.  On success the file is chmodded to ``0o666`` less the umask and renamed.

    Examples
    --------
    >>> with atomic_path("runs/x/figure.png") as tmp:   # doctest: +SKIP
    ...     fig.savefig(tmp, dpi=110)
    """
    path = _target(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp" + path.suffix)
    os.close(fd)
    try:
        yield Path(tmp)
        _publish(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def atomic_write(path, data: str | bytes, *, encoding: str = "utf-8", newline: str = "") -> Path:
    """Write ``data`` to ``path`` atomically (see the module's notes); return ``path``.

    Parameters
    ----------
    path : str or os.PathLike
        The file to write.  Its parent folders are created.
    data : str or bytes
        Text (encoded with ``encoding``) or bytes (``bytes``, ``bytearray`` or ``memoryview``, written
        as they are).
    encoding : str, optional
        Text encoding (default UTF-8); unused for bytes.
    newline : str, optional
        ``open()``'s ``newline`` for text: ``""`` (default) writes line endings exactly as they are in
        ``data``; ``None`` translates ``"\\n"`` to ``os.linesep``.  Unused for bytes.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    TypeError
        ``data`` is neither text nor bytes (the message names its type), or ``path`` is not path-like.
    ValueError
        ``path`` names no file.
    """
    if isinstance(data, str):
        mode, kwargs = "w", {"encoding": encoding, "newline": newline}
    elif isinstance(data, (bytes, bytearray, memoryview)):
        mode, kwargs = "wb", {}
    else:
        raise TypeError(f"atomic_write: data must be str or bytes, not {type(data).__name__}")
    with atomic_path(path) as tmp:
        with open(tmp, mode, **kwargs) as f:
            f.write(data)
    return Path(path)


def json_default(o):
    """``json``'s ``default=`` for numpy: scalars as Python numbers, arrays as lists, tuples as lists.

    Raises
    ------
    TypeError
        ``o`` is none of these (the message names its type), as ``json`` itself would.
    """
    import numpy as np
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, tuple):
        return list(o)
    raise TypeError(f"not JSON serializable: {type(o).__name__}")


def write_json_atomic(path, doc: Any, **json_kwargs) -> Path:
    """``json.dumps(doc, **json_kwargs)`` and a final newline, written with :func:`atomic_write`; return ``path``.

    Parameters
    ----------
    path : str or os.PathLike
        The file to write.
    doc : object
        The JSON document.
    **json_kwargs
        Passed to :func:`json.dumps` (``indent``, ``sort_keys``, ``default``, ``allow_nan``, ...); an
        unknown name is refused by ``json.dumps`` with a ``TypeError`` naming it.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    return atomic_write(path, json.dumps(doc, **json_kwargs) + "\n")


def update_json_locked(path, change, default: Any = None, **json_kwargs) -> Any:
    """Read the JSON document at ``path``, apply ``change`` to it and write it back, under an exclusive lock.

    The lock (``fcntl.flock`` on ``<path>.lock`` beside it) is held from the read to the atomic write
    (:func:`write_json_atomic`), so that writers running at the same time (the seeds of a group exported side
    by side, a re-score beside an export) each apply their change to the others' result instead of the last
    one to finish dropping the others'.  Do the slow work (scoring, training) before the call, not in ``change``.

    Parameters
    ----------
    path : str or os.PathLike
        The JSON file.  Its parent folders are created.
    change : callable
        ``change(doc)`` changes ``doc`` in place, or returns a new document (anything but ``None``).
    default : object, optional
        The document when ``path`` does not exist yet (a fresh copy is made of it: ``json`` round trip);
        ``None`` (default): a missing file is an error.
    **json_kwargs
        Passed to :func:`json.dumps` (``indent``, ``sort_keys``, ...).

    Returns
    -------
    object
        The document written.

    Raises
    ------
    FileNotFoundError
        ``path`` does not exist and no ``default`` is given.
    ValueError
        ``path`` is not a JSON document (the file is left as it is).
    """
    import fcntl
    path = _target(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path.with_name(path.name + ".lock"), "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            if path.is_file():
                try:
                    doc = json.loads(path.read_text())
                except json.JSONDecodeError as e:
                    raise ValueError(f"{path}: not a JSON document ({e}); left as it is") from e
            elif default is not None:
                doc = json.loads(json.dumps(default))
            else:
                raise FileNotFoundError(f"{path}: no such JSON file to update")
            out = change(doc)
            doc = doc if out is None else out
            write_json_atomic(path, doc, **json_kwargs)
            return doc
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)
