"""Running a suite: the suites, what ``--controllers`` means, the plan (jobs), the executors, the rollout jobs,
the checks before anything runs (:mod:`eval.run.prepare`) and the provenance of a run.  Imports only envs,
baselines and agents (docs/layout.md)."""
