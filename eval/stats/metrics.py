"""Cross-episode statistics: interval estimates of a metric over episodes (and training seeds).

The per-episode metrics and the judged window are defined once, in
:mod:`envs.scoring` (re-exported here for the evaluation's convenience); this
module turns the per-episode values of one record (a controller on one
scenario and condition) into a mean and a 95 % interval.

Which interval (:func:`metric_interval`)
    *Success fractions* (the pendulum's balanced, the arm's relative success)
    are proportions of binary outcomes.  For a single controller (a baseline,
    one agent: one row of episodes) the interval is Wilson's score interval
    (:func:`wilson_ci`): it keeps close to its nominal coverage at the sample
    sizes used here (10-30 episodes) and, unlike a percentile bootstrap, is not
    degenerate at 0/n or n/n (30/30 successes give [0.886, 1], a bootstrap
    would give [1, 1]).  For an agent group (rows = training seeds) the
    outcomes are not independent draws of one proportion (training runs
    differ), so the interval is the hull of the two-stage bootstrap (below) and
    the Wilson interval of the pooled episodes: the first carries the spread
    between training runs, the second keeps the binomial floor.
    *Every other metric* (RMS errors, times, fractions of a window) uses the
    bootstrap of the mean (:func:`bootstrap_ci`).

Bootstrap (:func:`bootstrap_ci`)
    Percentile bootstrap of the mean, seeded, 2000 resamples, 95 %.  The data
    of one record is a matrix *training seeds × episodes* (one row for a
    baseline).  Each resample draws the rows (training seeds) with
    replacement and then, within each drawn row, the episodes with
    replacement (a two-stage / hierarchical bootstrap), so the interval of an
    agent reflects both the spread between training runs and the spread
    between evaluation episodes; with one row it is the ordinary bootstrap
    over episodes.  ``stratified=True`` instead resamples the training seeds
    independently for each evaluation episode (rliable's stratified
    bootstrap, Agarwal et al. 2021, episodes as strata).  With the same
    evaluation seeds for every training run the stratified interval averages
    a run's offset away over the episodes and comes out about as narrow as
    pooling all episodes (tests/test_metrics.py measures it), which is why the
    two-stage bootstrap is the default.

Criteria and the overall score (:func:`criterion_intervals`)
    The robustness suite's success fraction per criterion pools the episodes of
    the criterion's conditions; the overall score is the mean over criteria.
    Their intervals: Wilson / hull as above for a criterion; for the overall
    score a bootstrap that resamples, per resample, the training seeds (once,
    shared by all conditions) and within every condition its episodes, then
    recomputes every criterion and their mean.

The draws, kept (:func:`kept`)
    Every bootstrap here starts a generator from its seed, so one seed and one data shape always draw the
    same indices, and a leaderboard rebuild asks for the same few shapes hundreds of times (every
    controller of a scenario has the same conditions, 3 training seeds × 10 episodes each).  The draws are
    therefore made once per process, seed and shape and kept (up to :data:`KEPT_BYTES`, the least recently
    used dropped first), in one of two forms: for 0/1 data (success) how often each value is drawn in each
    resample (a float32 matrix), so that a resample's mean is that matrix times the data -- a count of
    successes, exact in any order of summation -- divided by the number of values, which is the float
    ``mean`` gives; for other data the flat indices themselves (compact integers), gathered with one
    ``take``: the same array as ``x[rows, cols]``, so the same ``mean``.  Either way the same intervals, bit
    for bit (tests/test_metrics.py compares them with the direct resampling).  The overall score's draws run
    on from one generator, condition after condition: they are kept per prefix of the conditions' widths
    with the generator's state after it, so a call whose conditions begin as a kept call's (the held-out
    side of a split, a smaller scenario) draws only the rest.  Measured on the 252 calls of a leaderboard
    check (the README's two results files and the test file): 7.3-8.7 CPU s before, 1.3-1.9 after, about
    50 MB kept.
"""
from __future__ import annotations

import math
import threading
from collections import OrderedDict
from typing import Callable, Hashable, Mapping, Sequence

import numpy as np

# the per-episode definitions (one place: envs.scoring), re-exported
from envs.scoring import (ARM_METRICS, PENDULUM_METRICS, WINDOW_S, arm_metrics,  # noqa: F401
                          episode_metrics, pendulum_metrics, rms, sinusoid_amplitude, wrap_deg)

__all__ = ["ARM_METRICS", "PENDULUM_METRICS", "WINDOW_S", "arm_metrics", "pendulum_metrics", "episode_metrics",
           "PROPORTIONS", "BOOT", "bootstrap_ci", "wilson_ci", "proportion_ci", "metric_interval",
           "criterion_intervals", "kept", "KEPT_BYTES", "compact_indices", "draw_counts", "take_compact"]

#: metrics that are proportions of binary per-episode outcomes (Wilson-based intervals)
PROPORTIONS = ("success",)
BOOT = {"n_boot": 2000, "confidence": 0.95, "seed": 0}
#: bytes of resampling indices kept between calls in one process (:func:`kept`)
KEPT_BYTES = 64 * 2**20


# ------------------------------------------------------------------ the draws, kept
_KEPT: "OrderedDict[Hashable, tuple]" = OrderedDict()
_kept_bytes = 0
_kept_lock = threading.Lock()
_local = threading.local()   # a per-thread scratch buffer of indices (:func:`take_compact`)


def _nbytes(value: tuple) -> int:
    return sum(v.nbytes if isinstance(v, np.ndarray) else 1024 for v in value)   # 1 kB for anything else (a state)


def kept(key: Hashable, make: Callable[[], tuple]) -> tuple:
    """``make()`` (a tuple), computed once per ``key`` in this process and kept (its arrays read-only), up to
    :data:`KEPT_BYTES` bytes in all, the least recently used dropped first; a value larger than that is
    returned and not kept.  The key names everything the value depends on (the seed, the shapes)."""
    global _kept_bytes
    with _kept_lock:
        hit = _KEPT.get(key)
        if hit is not None:
            _KEPT.move_to_end(key)
            return hit
    value = tuple(make())
    size = _nbytes(value)
    if size <= KEPT_BYTES:
        for v in value:
            if isinstance(v, np.ndarray):
                v.flags.writeable = False
        with _kept_lock:
            if key not in _KEPT:
                _KEPT[key] = value
                _kept_bytes += size
            while _kept_bytes > KEPT_BYTES:
                _kept_bytes -= _nbytes(_KEPT.popitem(last=False)[1])
    return value


def compact_indices(idx: np.ndarray, high: int) -> np.ndarray:
    """The integers ``idx`` (all in ``[0, high)``) in the smallest unsigned dtype that holds them."""
    for dt in (np.uint8, np.uint16, np.uint32):
        if high <= np.iinfo(dt).max + 1:
            return idx.astype(dt)
    return idx.astype(np.intp)


def draw_counts(flat: np.ndarray, high: int) -> np.ndarray:
    """How often each value is drawn in each resample: ``flat`` (n, ...) holds flat indices in ``[0, high)``,
    the result is the (n, high) float32 matrix of their counts per row (exact small integers)."""
    n = flat.shape[0]
    c = np.bincount((np.arange(n)[:, None] * high + flat.reshape(n, -1)).ravel(), minlength=n * high)
    return c.reshape(n, high).astype(np.float32)


def _form(flat: np.ndarray, high: int, counts: bool) -> np.ndarray:
    """What a resampling keeps of its flat indices ``flat`` (n, S, E) into an S × E matrix (``high`` = S E):
    for 0/1 data (``counts``) their counts (:func:`draw_counts`), else the indices themselves, compact
    (:func:`compact_indices`)."""
    return draw_counts(flat, high) if counts else compact_indices(flat, high)


def take_compact(flat: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """``flat.take(idx)`` (a new array of idx's shape) with compact ``idx``, converted to intp in a scratch
    buffer of this thread (numpy's own conversion inside ``take`` costs about five times as much)."""
    if idx.dtype == np.intp:
        return flat.take(idx)
    buf = getattr(_local, "buf", None)
    if buf is None or buf.size < idx.size:
        buf = _local.buf = np.empty(max(idx.size, 1 << 16), dtype=np.intp)
    ix = buf[:idx.size].reshape(idx.shape)
    np.copyto(ix, idx, casting="unsafe")
    return flat.take(ix)


def _binary(x: np.ndarray) -> bool:
    return bool(np.all((x == 0) | (x == 1)))


def _resample_means(x: np.ndarray, kept_form: np.ndarray, counts: bool) -> np.ndarray:
    """Per resample the mean of the values it draws from ``x`` (S × E), from what :func:`_form` kept of its
    draws: the same floats as ``x[rows, cols].mean(axis=(1, 2))``.  Indices: the gathered array is
    ``x[rows, cols]`` itself (a ``take`` of the flattened data), so its ``mean`` is the same.  Counts (0/1 data):
    the count of ones each resample drew (a float32 matrix-vector product of small integers, exact in any
    order) divided by the number of values drawn, which is what ``mean`` computes for zeros and ones (their sum
    is exact in any order, then divided by the count)."""
    flat = np.ascontiguousarray(x, dtype=np.float64).reshape(-1)
    if counts:
        return (kept_form @ flat.astype(np.float32)).astype(np.float64) / flat.size
    return take_compact(flat, kept_form).mean(axis=(1, 2))


def _boot_draws(seed: int, n_boot: int, S: int, E: int, stratified: bool, counts: bool) -> np.ndarray:
    """What :func:`bootstrap_ci` gathers by (:func:`_form` of its flat indices into the S × E matrix), drawn
    from ``default_rng(seed)`` in the order it always drew them: two-stage, the rows, then the episodes within
    each; stratified, a row per episode."""
    def make():
        rng = np.random.default_rng(seed)
        if stratified:
            flat = rng.integers(0, S, size=(n_boot, S, E)) * E + np.arange(E)
        else:
            rows = rng.integers(0, S, size=(n_boot, S))
            flat = rows[:, :, None] * E + rng.integers(0, E, size=(n_boot, S, E))
        return (_form(flat, S * E, counts),)
    return kept(("bootstrap_ci", seed, n_boot, S, E, bool(stratified), counts), make)[0]


def _overall_draws(seed: int, n_boot: int, S: int, widths: Sequence[int], counts: bool) -> list[np.ndarray]:
    """What :func:`criterion_intervals`' overall bootstrap gathers by, one array per condition (an S × E_k
    matrix each, ``widths`` the E_k): one generator from ``seed``, the training seeds first (shared by all
    conditions), then each condition's episodes in turn.  Kept per prefix of ``widths``, with the
    generator's state after it, so that a call whose conditions begin as a kept call's do reuses their draws."""
    def first():
        rng = np.random.default_rng(seed)
        return rng.integers(0, S, size=(n_boot, S)), rng.bit_generator.state
    rows, state = kept(("overall", seed, n_boot, S, ()), first)
    out = []
    for k, E in enumerate(widths):
        def make(state=state, E=E):
            rng = np.random.default_rng(seed)
            rng.bit_generator.state = state   # where the previous condition's draws left the generator
            flat = rows[:, :, None] * E + rng.integers(0, E, size=(n_boot, S, E))
            return _form(flat, S * E, counts), rng.bit_generator.state
        arr, state = kept(("overall", seed, n_boot, S, tuple(widths[:k + 1]), counts), make)
        out.append(arr)
    return out


# ------------------------------------------------------------------ intervals
def bootstrap_ci(data, n_boot: int = 2000, confidence: float = 0.95, seed: int = 0,
                 stratified: bool = False) -> dict[str, float]:
    """Mean and percentile-bootstrap interval of ``data``.

    Parameters
    ----------
    data : array_like, shape (n_episodes,) or (n_seeds, n_episodes)
        One value per episode; rows are training seeds (one row for a baseline).
        NaNs are not allowed (metrics are defined for every episode).
    n_boot : int
        Number of resamples.
    confidence : float
        Coverage of the interval (0.95: the 2.5th and 97.5th percentiles).
    seed : int
        Seed of the resampling generator (same data, same seed -> same interval; the draws are made
        once per process and shape, see "The draws, kept" above).
    stratified : bool
        False (default): two-stage bootstrap, rows then episodes within each row.
        True: rliable-style stratified bootstrap, rows resampled independently
        per episode (column).

    Returns
    -------
    dict with ``mean``, ``ci_low``, ``ci_high`` (floats).
    """
    x = np.asarray(data, dtype=np.float64)
    if x.ndim == 1:
        x = x[None, :]
    if x.ndim != 2 or x.size == 0:
        raise ValueError(f"data must be a non-empty 1-D or 2-D array, got shape {np.shape(data)}")
    if not np.all(np.isfinite(x)):
        raise ValueError("data contains NaN or infinity")
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    mean = float(np.mean(x))
    S, E = x.shape
    if x.size == 1 or np.all(x == x.flat[0]):
        return {"mean": mean, "ci_low": mean, "ci_high": mean}
    # the means of x[rows, cols] for the seeded draws (kept: :func:`kept`, :func:`_boot_draws`)
    counts = _binary(x)
    means = _resample_means(x, _boot_draws(seed, n_boot, S, E, stratified, counts), counts)
    alpha = (1 - confidence) / 2
    lo, hi = np.percentile(means, [100 * alpha, 100 * (1 - alpha)])
    return {"mean": mean, "ci_low": float(min(lo, mean)), "ci_high": float(max(hi, mean))}


def wilson_ci(successes: float, n: int, confidence: float = 0.95) -> dict[str, float]:
    """Wilson's score interval of a proportion ``successes / n``.

    Parameters
    ----------
    successes : number of successes (0 <= successes <= n; a float is allowed for
        pooled fractions, e.g. 0.5-valued outcomes never occur here but do no harm)
    n : number of trials (> 0)
    confidence : coverage (0.95: z = 1.95996)

    Returns
    -------
    dict with ``mean`` (successes / n), ``ci_low``, ``ci_high``.
    """
    n = int(n)
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")
    if not 0 <= successes <= n:
        raise ValueError(f"successes must be in [0, n={n}], got {successes}")
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    from statistics import NormalDist
    z = NormalDist().inv_cdf(0.5 + confidence / 2)
    p = successes / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    lo = 0.0 if successes == 0 else max(0.0, centre - half)   # exact ends (no rounding residue at 0/n, n/n)
    hi = 1.0 if successes == n else min(1.0, centre + half)
    return {"mean": float(p), "ci_low": float(lo), "ci_high": float(hi)}


def proportion_ci(data, stratified: bool = False, **boot) -> dict[str, float]:
    """Interval of a success fraction: Wilson for one row, hull of bootstrap and Wilson for several rows."""
    x = np.asarray(data, dtype=np.float64)
    if x.ndim == 1:
        x = x[None, :]
    if x.size == 0 or not np.all((x == 0) | (x == 1)):
        raise ValueError("a success fraction needs per-episode outcomes 0 or 1")
    conf = boot.get("confidence", 0.95)
    w = wilson_ci(float(x.sum()), x.size, conf)
    if x.shape[0] == 1:
        return w
    b = bootstrap_ci(x, stratified=stratified, **boot)
    return {"mean": b["mean"], "ci_low": min(w["ci_low"], b["ci_low"]), "ci_high": max(w["ci_high"], b["ci_high"])}


def metric_interval(name: str, data, stratified: bool = False, **boot) -> dict[str, float]:
    """The interval of metric ``name`` over a (training seeds × episodes) matrix (see the module docstring)."""
    if name in PROPORTIONS:
        return proportion_ci(data, stratified=stratified, **boot)
    return bootstrap_ci(data, stratified=stratified, **boot)


def criterion_intervals(conditions: Sequence[Mapping], criteria: Sequence[str] | None = None,
                        n_boot: int = 2000, confidence: float = 0.95, seed: int = 0) -> dict:
    """Success fraction with a 95 % interval per criterion, and the overall score (mean over criteria).

    Parameters
    ----------
    conditions : list of ``{"criteria": [names], "success": matrix (training seeds × episodes) of 0/1}``
        One entry per condition of one controller on one scenario; every matrix
        has the same rows (the controller's training seeds; one row for a
        baseline).
    criteria : the criteria to report (default: every one named, in order of appearance).

    Returns
    -------
    ``{"criteria": {name: {"mean", "ci_low", "ci_high", "episodes", "conditions"}},
    "overall": {"mean", "ci_low", "ci_high"}}``.

    The overall bootstrap's draws are kept per prefix of the conditions' widths (:func:`_overall_draws`).
    """
    mats = [np.asarray(c["success"], dtype=np.float64) for c in conditions]
    mats = [m[None, :] if m.ndim == 1 else m for m in mats]
    if not mats:
        raise ValueError("no conditions")
    rows = {m.shape[0] for m in mats}
    if len(rows) != 1:
        raise ValueError(f"every condition needs the same training seeds (rows), got {sorted(rows)}")
    S = rows.pop()
    names = list(criteria) if criteria is not None else list(dict.fromkeys(c for x in conditions
                                                                            for c in x["criteria"]))
    names = [c for c in names if c != "custom"]
    member = {c: [i for i, x in enumerate(conditions) if c in x["criteria"]] for c in names}
    names = [c for c in names if member[c]]
    out = {"criteria": {}, "overall": None}
    boot = {"n_boot": n_boot, "confidence": confidence, "seed": seed}
    for c in names:
        pooled = np.concatenate([mats[i] for i in member[c]], axis=1)
        ci = proportion_ci(pooled, **boot)
        out["criteria"][c] = dict(ci, episodes=int(pooled.size), conditions=len(member[c]))
    if not names:
        return out
    point = float(np.mean([out["criteria"][c]["mean"] for c in names]))
    # resample training seeds once per resample (shared by all conditions), episodes within each condition:
    # one generator, the rows, then each condition's columns (the draws kept: :func:`_overall_draws`)
    counts = all(_binary(m) for m in mats)
    draws = _overall_draws(seed, n_boot, S, [m.shape[1] for m in mats], counts)
    cond_means = np.empty((n_boot, len(mats)))
    cond_n = np.array([m.size for m in mats], dtype=np.float64)
    for k, m in enumerate(mats):
        cond_means[:, k] = _resample_means(m, draws[k], counts)
    crit = np.stack([(cond_means[:, member[c]] * cond_n[member[c]]).sum(1) / cond_n[member[c]].sum()
                     for c in names], axis=1)
    overall = crit.mean(axis=1)
    alpha = (1 - confidence) / 2
    lo, hi = np.percentile(overall, [100 * alpha, 100 * (1 - alpha)])
    out["overall"] = {"mean": point, "ci_low": float(min(lo, point)), "ci_high": float(max(hi, point))}
    return out
