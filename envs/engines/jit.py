"""The project's numba kernels compiled once per machine: numba's on-disk cache, keyed by every source compiled in.

:func:`cached_njit` is ``numba.njit(cache=True)`` with two differences:

* the cache's index is keyed also by the contents of every file numba compiles into the kernel
  (:func:`compiled_sources`: the kernel's own file and those of the functions it calls, recursively),
  where numba keys it by the kernel's own file alone -- a kernel calling a function of another file
  would otherwise load stale code after an edit of that file;
* where numba finds no writable cache directory (its locators: ``NUMBA_CACHE_DIR``, ``__pycache__``
  beside the source, the user's cache directory), the kernel is compiled in every process, as without a
  cache, where ``njit(cache=True)`` raises ``RuntimeError`` when it is defined.

Where the cache lives is numba's rule (``__pycache__`` beside the source, else the user-wide cache
directory, or ``NUMBA_CACHE_DIR``); numba writes it whatever ``PYTHONDONTWRITEBYTECODE`` says.  numba is
imported when a kernel is made, not with this module.
"""
from __future__ import annotations

import hashlib
import inspect
import os
import types
from pathlib import Path

__all__ = ["cached_njit", "compiled_sources"]


def compiled_sources(fn) -> list[str]:
    """The source files numba compiles into a kernel of ``fn`` (a Python function or a numba dispatcher):
    ``fn``'s and, recursively, those of every Python function or numba dispatcher it reads by a global
    name.  Sorted paths.  (An intrinsic or overload called by it is not followed.)"""
    from numba.core.dispatcher import Dispatcher
    files, seen, todo = set(), set(), [fn]
    while todo:
        f = todo.pop()
        f = f.py_func if isinstance(f, Dispatcher) else f
        if id(f) in seen:
            continue
        seen.add(id(f))
        files.add(inspect.getsourcefile(f))
        todo += [v for v in map(f.__globals__.get, f.__code__.co_names)
                 if isinstance(v, (Dispatcher, types.FunctionType))]
    return sorted(files)


def _sources_cache(py_func):
    """numba's cache of ``py_func`` (what ``njit(cache=True)`` makes) with its index keyed also by the files
    of :func:`compiled_sources` (read at the first look-up, when every global the kernel calls is defined);
    None where numba finds no writable cache directory."""
    from numba.core.caching import FunctionCache

    class SourcesCache(FunctionCache):
        _stamp = None

        def _index_key(self, sig, codegen):
            if self._stamp is None:
                self._stamp = tuple((os.path.basename(f), hashlib.sha256(Path(f).read_bytes()).hexdigest())
                                    for f in compiled_sources(py_func))
            return super()._index_key(sig, codegen) + (self._stamp,)
    try:
        return SourcesCache(py_func)
    except RuntimeError:   # numba: "cannot cache function ...: no locator available for file ..."
        return None


def cached_njit(fn=None, **options):
    """``numba.njit(fn, **options)`` cached on disk (the module docstring); a decorator with or without
    options (``@cached_njit``, ``@cached_njit(error_model="numpy")``).  ``cache`` is not an option here."""
    if "cache" in options:
        raise TypeError("cached_njit: 'cache' is not an option (the kernel is always cached where numba can)")
    if fn is None:
        return lambda f: cached_njit(f, **options)
    from numba import njit
    kernel = njit(fn, **options)
    cache = _sources_cache(kernel.py_func)
    if cache is not None:
        kernel._cache = cache   # what njit(cache=True) sets (Dispatcher.enable_caching), with the sources' key
    return kernel
