"""One BLAS / OpenMP thread per process, for the processes of ``python -m eval`` and its workers.

numpy's BLAS (OpenBLAS here) starts a thread per core by default.  An evaluation already runs one worker per
core, and its matrix products are small (a batch of at most a few hundred rows), so the extra threads only
contend.  ``python -m eval.tools.bench_threads`` (``dip-hybrid-adaptive``, the suite's controller with the largest
products, on a batch of 130 five-second episodes) measured 33.4 CPU s and 22.2 s of wall time with the default
threads against 12.9 and 13.1 with one, the torques equal bit for bit (beside two trainings on this 2-core
machine); ``--controller dip-hybrid-predicted`` measured no difference (7.6 against 7.8 CPU s).  Torch's own
threads are set apart (:func:`eval.run.rollout.set_threads`).  The variables must be set
before numpy is first imported in a process: ``python -m eval`` sets them first thing, and the local
executor's 'spawn' workers and Ray's inherit them.  A value already in the environment is kept.

This module imports nothing (it runs before numpy).
"""
import os

__all__ = ["THREAD_VARS", "one_thread_per_process"]

THREAD_VARS = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}


def one_thread_per_process() -> dict:
    """Set :data:`THREAD_VARS` where the environment does not set them already; returns what is in effect."""
    for k, v in THREAD_VARS.items():
        os.environ.setdefault(k, v)
    return {k: os.environ[k] for k in THREAD_VARS}
