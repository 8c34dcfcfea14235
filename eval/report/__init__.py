"""What a reader sees: results files (:mod:`eval.report.files`), report.md (:mod:`eval.report.report_md`),
plots, animations and the aggregates section.  Imports :mod:`eval.stats` and :mod:`eval.run` (docs/layout.md)."""
