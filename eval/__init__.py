"""Evaluation by job: eval.run (what runs), eval.stats (what it means), eval.report (what a reader sees),
eval.tools (stand-alone commands); ``python -m eval`` is the CLI (docs/layout.md)."""
