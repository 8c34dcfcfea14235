"""Hyperparameter sweeps by job: :mod:`~train.sweeps.spec` (what a sweep is), :mod:`~train.sweeps.load`
(the sweep file checked), :mod:`~train.sweeps.overrides`, :mod:`~train.sweeps.tune` (Ray Tune + Optuna),
:mod:`~train.sweeps.tables` (results.csv / .md, best.yml), :mod:`~train.sweeps.seeds` (a trial over several tuning seeds).  ``python -m train.sweep`` is the CLI (docs/layout.md)."""
