"""Hyperparameter sweeps by job: :mod:`~train.sweeps.spec` (what a sweep is), :mod:`~train.sweeps.load`
(the sweep file checked), :mod:`~train.sweeps.overrides`, :mod:`~train.sweeps.tune` (Ray Tune + Optuna),
:mod:`~train.sweeps.tables` (results.csv / .md, best.yml).  ``python -m train.sweep`` is the CLI (docs/layout.md)."""
