"""Aggregates across scenarios and conditions as the RL community reports them (Agarwal et al. 2021).

:func:`compute` takes a results doc (what ``python -m eval`` writes to
results.json, with every record's ``per_episode`` values) and returns, per
robot (task):

* the **normalized score matrix** of every controller unit: rows = *runs*
  (an agent group's training seeds; one row for a baseline, which is one
  deterministic controller), columns = *tasks* (every scenario × condition of
  that robot in the suite), each entry the mean over the evaluation episodes
  of the episode's normalized score;
* the **interquartile mean** (IQM, rliable's ``aggregate_iqm``) with a 95 %
  stratified-bootstrap interval (as rliable's ``get_interval_estimates`` with
  ``task_bootstrap=True``: runs resampled within each task *and* the tasks
  resampled, so a baseline's single run still gets the interval of its spread
  over tasks; 2000 resamples, seeded);
* the **probability of improvement** P(X > Y) of every agent group X over every
  baseline Y (rliable's ``probability_of_improvement``: the Mann-Whitney
  statistic per task, averaged over tasks) with its stratified-bootstrap
  interval (runs resampled independently for X and Y);
* **performance profiles** (as rliable's ``create_performance_profile``): the
  fraction of (run, task) scores above τ, with bootstrap bands.

Normalization (:data:`NORMALIZATION`)
    Pendulum: the success fraction itself (balanced, SPEC section 2), in [0, 1].
    Arm: baseline-relative, R_ref / R_c with R_c the episode's RMS tracking
    error and R_ref the mean RMS error of the reference baseline
    (:data:`ARM_REFERENCE`, the paper's multivariable controller ``arm-mvc``,
    else the first baseline evaluated) in the same task: 1 = as good as the
    paper's controller, 2 = half its error, 0.01 = a hundred times its error.
    The two robots are aggregated separately (their scores are not on one scale).

:mod:`eval.report.aggregates_section` draws them (one row per robot: IQM,
probability of improvement, performance profile) and writes their report section.
The bootstrap is rliable's algorithm re-implemented here (:func:`stratified_bootstrap`,
:func:`independent_bootstrap`, :func:`performance_profile`) with a seeded
generator: ``rliable.library`` imports ``arch``, whose 7.2 release fails to import
under the pinned pandas 3; ``rliable.metrics``' IQM is used as is, its
probability of improvement in an exact form (:func:`probability_of_improvement_rliable`: the same numbers
without scipy's per-task call).  The same doc gives the same intervals.  The bootstraps' draws are kept per
process, seed and shape (:func:`eval.stats.metrics.kept`), and the performance profile's and the probability
of improvement's resamples are counted (how often each run is drawn) rather than gathered: the same floats,
bit for bit (tests/test_metrics.py).
"""
from __future__ import annotations

from typing import Any

import numpy as np

from .metrics import compact_indices, criterion_intervals, draw_counts, kept, take_compact

ARM_ID = "TwoLinkArmTracking-v0"
PENDULUM_ID = "DoublePendulumBalance-v0"
ARM_REFERENCE = "arm-mvc"
NORMALIZATION = {
    PENDULUM_ID: "success fraction (balanced, SPEC section 2)",
    ARM_ID: "baseline-relative: R_ref / R_c, R_ref = mean RMS error of {ref} in the same task",
}
REPS = 2000
SEED = 0
TAU = {PENDULUM_ID: np.linspace(0.0, 1.0, 41), ARM_ID: np.logspace(-2, 2, 41)}

__all__ = ["compute", "attach", "robustness_intervals", "iqm", "probability_of_improvement",
           "probability_of_improvement_rliable", "stratified_bootstrap",
           "independent_bootstrap", "improvement", "performance_profile", "score_matrices", "AggregateError"]


class AggregateError(ValueError):
    """A results doc without what the aggregates need (per-episode values)."""


def _ci(point, interval) -> dict[str, float]:
    lo, hi = np.asarray(interval, dtype=float).reshape(2)
    return {"mean": float(point), "ci_low": float(min(lo, point)), "ci_high": float(max(hi, point))}


def score_matrices(doc: dict, task: str) -> tuple[dict[str, np.ndarray], list[str], dict[str, str], str]:
    """(``{unit: runs × tasks}``, task labels, ``{unit: kind}``, normalization text) for one robot."""
    recs = [r for r in doc["records"] if r["task"] == task]
    if not recs:
        return {}, [], {}, ""
    if any("per_episode" not in r for r in recs):
        raise AggregateError("records lack per_episode values (results.json from an older eval?)")
    cols = list(dict.fromkeys((r["scenario"], r["condition"]["name"]) for r in recs))
    units = list(dict.fromkeys(r["controller"] for r in recs))
    kind = {r["controller"]: r["kind"] for r in recs}
    by = {(r["controller"], r["scenario"], r["condition"]["name"]): r for r in recs}
    norm = NORMALIZATION[task]
    ref = None
    if task == ARM_ID:
        bases = [u for u in units if kind[u] == "baseline" and u != "zero"]
        ref = ARM_REFERENCE if ARM_REFERENCE in units else (bases[0] if bases else None)
        if ref is None:
            return {}, [], {}, "no baseline to normalize the arm's scores by"
        norm = norm.format(ref=ref)
    out = {}
    for u in units:
        mats = []
        for (sc, cn) in cols:
            r = by.get((u, sc, cn))
            if r is None:
                break
            pe = r["per_episode"]
            if task == PENDULUM_ID:
                m = np.asarray(pe["success"], dtype=float)
            else:
                rref = float(np.mean(by[(ref, sc, cn)]["per_episode"]["rms_error_deg"]))
                m = rref / np.maximum(np.asarray(pe["rms_error_deg"], dtype=float), 1e-9)
            mats.append(m.mean(axis=1))
        else:
            out[u] = np.stack(mats, axis=1)
    return out, [f"{sc}/{cn}" for sc, cn in cols], kind, norm


def iqm(scores: np.ndarray, axis=None) -> np.ndarray:
    """Interquartile mean: rliable's ``aggregate_iqm`` (scipy's 25 % trimmed mean) over runs and tasks.

    With ``axis`` the trailing axes are pooled per leading index (a stack of resamples at once).
    """
    import scipy.stats
    x = np.asarray(scores, dtype=float)
    if axis is None:
        return scipy.stats.trim_mean(x, proportiontocut=0.25, axis=None)
    return scipy.stats.trim_mean(x.reshape(x.shape[0], -1), proportiontocut=0.25, axis=1)


def probability_of_improvement(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """P(X > Y) averaged over tasks, rliable's ``probability_of_improvement`` in closed form, vectorized.

    ``x`` (..., runs_x, tasks), ``y`` (..., runs_y, tasks): per task the Mann-Whitney U / (n_x n_y), i.e.
    the mean over run pairs of [x > y] + ½ [x = y] (rliable calls scipy's ``mannwhitneyu`` per task and
    returns 0.5 for identical columns, which the formula gives too).
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    d = x[..., :, None, :] - y[..., None, :, :]
    p = (d > 0).mean(axis=(-3, -2)) + 0.5 * (d == 0).mean(axis=(-3, -2))
    return p.mean(axis=-1)


def probability_of_improvement_rliable(x: np.ndarray, y: np.ndarray) -> float:
    """rliable's ``probability_of_improvement(x, y)`` (runs × tasks each), bit for bit, without scipy's per-task call.

    rliable takes per task scipy's Mann-Whitney ``U`` of x over y (``alternative="greater"``; 0.5 where the two
    columns are equal), divides it by ``n_x n_y`` and averages over tasks (``np.mean`` of the list).  ``U`` is
    here the count of pairs with x > y plus half the pairs with x = y: an integer or half-integer, exact in
    float64, as scipy's rank-sum form ``R_1 − n_x (n_x + 1) / 2`` is (its average ranks are halves, their sums
    exact), so the division and the mean see the same numbers (tests/test_metrics.py compares the two).  Scores
    that are not all finite go to rliable itself (scipy's NaN handling).  About half the CPU time of a
    leaderboard rebuild was scipy's ``mannwhitneyu`` (cProfile of ``python -m eval.tools.leaderboard --check``).
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        from rliable import metrics as rm
        return rm.probability_of_improvement(x, y)
    nx, ny = x.shape[0], y.shape[0]
    probs = []
    for task in range(x.shape[1]):
        a, b = x[:, task], y[:, task]
        if np.array_equal(a, b):
            probs.append(0.5)
            continue
        d = a[:, None] - b[None, :]
        u = float(np.count_nonzero(d > 0)) + 0.5 * float(np.count_nonzero(d == 0))
        probs.append(np.float64(u) / (nx * ny))
    return np.mean(probs)


def _pct(stats, confidence):
    """The percentile interval of ``stats`` along axis 0.  Where resampled statistics are infinite (an infinite score
    in the IQM's middle half), an end interpolated between two infinities is NaN (inf − inf), without numpy's
    warning; the other ends are as numpy gives them."""
    a = (1 - confidence) / 2
    with np.errstate(invalid="ignore"):
        lo, hi = np.percentile(stats, [100 * a, 100 * (1 - a)], axis=0)
    return lo, hi


def _resample_runs(rng, x: np.ndarray, reps: int) -> np.ndarray:
    """``reps`` stratified resamples of ``x`` (runs × tasks): runs drawn with replacement within each task."""
    n, m = x.shape
    return x[rng.integers(0, n, size=(reps, n, m)), np.arange(m)[None, None, :]]


# The bootstraps below draw from a generator started at their seed, so a shape and a seed always draw the
# same runs: the draws are kept per process (eval.stats.metrics.kept) and each resample gathered from them --
# the same array as _resample_runs' (a take of the flattened scores), or, where the statistic counts (the
# performance profile's fractions above τ, the probability of improvement's pairs), the counts of each run
# drawn, so that the statistic's sums of ones become exact float32 products of small integers: the same
# floats, bit for bit (tests/test_metrics.py; docs/testing.md has the CPU time).
def _runs_flat(rng, n: int, m: int, reps: int) -> np.ndarray:
    """The flat indices (reps, n, m) into an n × m matrix of :func:`_resample_runs`' draws from ``rng``."""
    return rng.integers(0, n, size=(reps, n, m)) * m + np.arange(m)


def _run_counts(rng, n: int, m: int, reps: int) -> np.ndarray:
    """(tasks, reps, runs) float32: how often each run is drawn for each task in each of :func:`_resample_runs`'
    resamples from ``rng``."""
    a = rng.integers(0, n, size=(reps, n, m))
    key = (np.arange(m)[None, None, :] * reps + np.arange(reps)[:, None, None]) * n + a
    return np.bincount(key.ravel(), minlength=m * reps * n).reshape(m, reps, n).astype(np.float32)


def _improvement_resampled(x: np.ndarray, y: np.ndarray, cx: np.ndarray, cy: np.ndarray) -> np.ndarray:
    """:func:`probability_of_improvement` of the resamples whose run counts are ``cx``, ``cy`` (:func:`_run_counts`):
    per resample and task the pairs with x − y > 0 and = 0, the same differences of the same floats as the
    resampled pairs', counted (exact: float32 sums of small integers), then the same float operations."""
    d = x.T[:, :, None] - y.T[:, None, :]                      # (tasks, runs_x, runs_y)
    nxy = x.shape[0] * y.shape[0]
    def pairs(hit):   # (reps, tasks): the resampled pairs with hit
        return np.ascontiguousarray(((cx @ hit.astype(np.float32)) * cy).sum(axis=2).T, dtype=np.float64)
    p = pairs(d > 0) / nxy + 0.5 * (pairs(d == 0) / nxy)
    return p.mean(axis=-1)


def stratified_bootstrap(scores: np.ndarray, func=None, reps: int = REPS, seed: int = SEED,
                         task_bootstrap: bool = False, confidence: float = 0.95) -> tuple[float, tuple[float, float]]:
    """rliable's ``StratifiedBootstrap`` percentile interval of the IQM of ``scores`` (runs × tasks).

    Each resample draws, for every task independently, the runs with replacement;
    with ``task_bootstrap`` also the tasks with replacement.  The same algorithm as
    ``rliable.library.get_interval_estimates`` (which cannot be imported in this
    environment: its ``arch`` 7.2 dependency fails under pandas 3), vectorized, with
    a seeded ``numpy.random.Generator``.  ``func`` (default :func:`iqm`) takes a
    stack (reps, runs, tasks) with ``axis=0`` semantics.
    """
    func = func or iqm
    x = np.asarray(scores, dtype=float)
    n, m = x.shape

    def draws():   # the runs within each task, then the tasks: one generator from the seed
        rng = np.random.default_rng(seed)
        flat = _runs_flat(rng, n, m, reps)
        if task_bootstrap:
            flat = np.take_along_axis(flat, rng.integers(0, m, size=(reps, 1, m)).repeat(n, axis=1), axis=2)
        return (compact_indices(flat, n * m),)
    idx = kept(("stratified_bootstrap", seed, reps, n, m, bool(task_bootstrap)), draws)[0]
    xb = take_compact(np.ascontiguousarray(x).reshape(-1), idx)   # the resamples, as _resample_runs (+ the tasks') gave them
    stats = func(xb, axis=0)
    return float(func(x)), tuple(float(v) for v in _pct(stats, confidence))


def independent_bootstrap(x: np.ndarray, y: np.ndarray, reps: int = REPS, seed: int = SEED,
                          confidence: float = 0.95) -> tuple[float, tuple[float, float]]:
    """rliable's ``StratifiedIndependentBootstrap`` of P(X > Y): runs of x and of y resampled independently."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    (nx, m), ny = x.shape, y.shape[0]

    def draws():   # x's runs, then y's, from one generator
        rng = np.random.default_rng(seed)
        return _run_counts(rng, nx, m, reps), _run_counts(rng, ny, m, reps)
    cx, cy = kept(("independent_bootstrap", seed, reps, nx, ny, m), draws)
    stats = _improvement_resampled(x, y, cx, cy)
    return float(probability_of_improvement(x, y)), tuple(float(v) for v in _pct(stats, confidence))


def improvement(x: np.ndarray, y: np.ndarray, reps: int = REPS, seed: int = SEED,
                confidence: float = 0.95) -> dict[str, Any]:
    """P(X > Y) with the 95 % interval its data support, and which units the interval resampled.

    With several runs on either side the interval is :func:`independent_bootstrap`'s (rliable's:
    runs resampled within each task).  With **one run on each side** (two baselines, or a baseline
    and a single agent) resampling runs redraws the same run every time and the percentile
    interval collapses onto the point (0.62 [0.62, 0.62]: no uncertainty measured, not none
    present); the interval then resamples the *tasks* instead (the same draw of task columns for
    ``x`` and ``y``, as the IQM's task bootstrap does), i.e. it says how much the average over
    tasks depends on which tasks the suite holds.  With one run each and a single task there is
    nothing to resample: ``ci_low``/``ci_high`` are None.

    Returns
    -------
    ``{"mean", "ci_low", "ci_high", "resampled": "runs" | "tasks" | "none"}``.
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if x.shape[0] > 1 or y.shape[0] > 1:
        point, ci = independent_bootstrap(x, y, reps, seed, confidence)
        return dict(_ci(point, ci), resampled="runs")
    point = float(probability_of_improvement(x, y))
    m = x.shape[1]
    if m < 2:
        return {"mean": point, "ci_low": None, "ci_high": None, "resampled": "none"}
    cols = kept(("improvement-tasks", seed, reps, m),
                lambda: (compact_indices(np.random.default_rng(seed).integers(0, m, size=(reps, m)), m),))[0]
    stats = probability_of_improvement(x[:, cols].transpose(1, 0, 2), y[:, cols].transpose(1, 0, 2))
    return dict(_ci(point, _pct(stats, confidence)), resampled="tasks")


def performance_profile(scores: np.ndarray, tau: np.ndarray, reps: int = REPS, seed: int = SEED,
                        confidence: float = 0.95) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """rliable's score-distribution profile: fraction of (run, task) scores > τ, with stratified-bootstrap bands."""
    x = np.asarray(scores, dtype=float)
    prof = (x.reshape(-1)[None, :] > tau[:, None]).mean(axis=1)
    n, m = x.shape
    # the fraction above τ of each resample (_resample_runs): how often it drew each score (kept) times
    # [score > τ], summed, over the n m values (exact: float32 sums of small integers), as mean() of the
    # comparisons gives it
    counts = kept(("performance_profile", seed, reps, n, m),
                  lambda: (draw_counts(_runs_flat(np.random.default_rng(seed), n, m, reps), n * m),))[0]
    above = (np.ascontiguousarray(x).reshape(-1)[:, None] > np.asarray(tau)[None, :]).astype(np.float32)
    boots = (counts @ above).astype(np.float64) / (n * m)
    lo, hi = _pct(boots, confidence)
    return prof, lo, hi


def compute(doc: dict, reps: int = REPS, seed: int = SEED) -> dict[str, Any]:
    """The aggregates of ``doc`` per robot (see the module docstring); JSON-ready."""
    from rliable import metrics as rm

    out: dict[str, Any] = {"method": "IQM and probability of improvement from rliable 1.2 (rliable.metrics; "
                                     "Agarwal et al. 2021); stratified bootstrap as rliable's, "
                                     f"{reps} resamples, seed {seed}, 95 %", "tasks": {}}
    for task in (PENDULUM_ID, ARM_ID):
        scores, labels, kind, norm = score_matrices(doc, task)
        if not scores:
            continue
        res: dict[str, Any] = {"normalization": norm, "task_labels": labels,
                               "scores": {u: m.tolist() for u, m in scores.items()}, "kind": kind}
        # point estimates rliable's (the probability of improvement bit for bit in its exact form); intervals from the vectorized bootstrap (same statistic,
        # tests/test_metrics.py checks they agree)
        res["iqm"] = {u: _ci(rm.aggregate_iqm(m), stratified_bootstrap(m, None, reps, seed, task_bootstrap=True)[1])
                      for u, m in scores.items()}
        agents_ = [u for u in scores if kind[u] == "agent"]
        bases = [u for u in scores if kind[u] == "baseline" and u != "zero"]
        res["probability_of_improvement"] = {
            f"{a} > {b}": dict(improvement(scores[a], scores[b], reps, seed),
                               mean=float(probability_of_improvement_rliable(scores[a], scores[b])))
            for a in agents_ for b in bases}
        tau = TAU[task]
        profiles = {}
        for u, m in scores.items():
            prof, lo, hi = performance_profile(m, tau, reps, seed)
            profiles[u] = {"fraction": prof.tolist(), "ci_low": lo.tolist(), "ci_high": hi.tolist()}
        res["performance_profile"] = {"tau": tau.tolist(), "profiles": profiles}
        res["eval_seeds"] = sorted({s for r in doc["records"] if r["task"] == task for s in r["eval_seeds"]})
        out["tasks"][task] = res
    return out


def robustness_intervals(doc: dict) -> None:
    """Add ``criteria_ci`` and ``overall_ci`` (95 %, :func:`eval.stats.metrics.criterion_intervals`) to every
    robustness row of ``doc`` (in place), from the records' per-episode success values."""
    for row in doc.get("robustness") or []:
        conds = [{"criteria": r["condition"]["criteria"], "success": r["per_episode"]["success"]}
                 for r in doc["records"]
                 if (r["task"], r["scenario"], r["controller"]) == (row["task"], row["scenario"], row["controller"])
                 and "success" in r.get("per_episode", {}) and r["condition"]["criteria"]]
        if not conds:
            continue
        ci = criterion_intervals(conds, list(row["criteria"]))
        row["criteria_ci"] = ci["criteria"]
        row["overall_ci"] = ci["overall"]


def attach(doc: dict) -> dict:
    """Everything this module adds to a results doc, in place: robustness intervals and ``aggregates``."""
    robustness_intervals(doc)
    try:
        doc["aggregates"] = compute(doc)
    except AggregateError as e:
        doc.setdefault("notes", []).append(f"aggregates skipped: {e}")
    return doc
