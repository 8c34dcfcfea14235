"""What the episodes mean: per-episode metrics and their intervals (:mod:`eval.stats.metrics`), records from
episodes (:mod:`eval.stats.records`), aggregates across tasks: IQM and friends (:mod:`eval.stats.aggregates`).
Imports :mod:`eval.run` and below, never the report (docs/layout.md)."""
