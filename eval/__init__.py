"""Evaluation: rollouts, metrics, suites, reports and the papers' figures."""
