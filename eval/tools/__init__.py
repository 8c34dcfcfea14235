"""Stand-alone commands: the papers' figures, the pendulum figures, learning curves, the cross-engine comparison,
the benchmarks and the cost estimate (``python -m eval.tools.NAME``).  May import every other part of
eval/ except ``eval/__main__.py`` (docs/layout.md).

Importing the package sets one BLAS thread per process (:mod:`eval.run.threads`, unless the environment sets
otherwise), before any tool imports numpy, as ``python -m eval`` does."""
from ..run.threads import one_thread_per_process

one_thread_per_process()
