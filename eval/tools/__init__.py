"""Stand-alone commands: the papers' figures, the pendulum figures, learning curves, the cross-engine comparison,
the two benchmarks and the cost estimate (``python -m eval.tools.NAME``).  May import every other part of
eval/ except ``eval/__main__.py`` (docs/layout.md)."""
