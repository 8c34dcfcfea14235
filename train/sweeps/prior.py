"""Continuing a search from its committed table (``python -m train.sweep FILE --continue-from DIR``).

``--resume`` continues a search from its sweep folder (Tune's saved state, the trials' run folders), which lives
in ``runs/`` and so on one machine.  A 24-trial search can outlast a working day on 2 cores,
and a new checkout has only what is committed: the table ``results.csv`` (``agents/sweeps/results/<name>/``,
one row per trial with its overrides and its last reported metric).  :func:`load_prior` reads that table back,
checks it is this search's, and gives:

* the trials that ended (``finished``, ``pruned``, ``error``): they count towards ``num_samples``, so the new
  folder runs only the rest (``num_samples`` minus them);
* their points for Optuna (:func:`searcher_points`): each ``finished`` or ``pruned`` trial's parameters with its
  last reported metric, told to the TPE sampler before it suggests anything (Ray's ``OptunaSearch``
  ``points_to_evaluate`` + ``evaluated_rewards``).  This is what the searcher was told in the first place:
  Ray's ``OptunaSearch`` reports a trial the ASHA scheduler stopped as complete with its last result.  An
  ``error`` row has no metric and is not told;
* the ASHA scheduler's rung records (:func:`preload_asha`): a table keeps every trial's reported values (its
  ``scores`` column, :func:`train.sweeps.tables.score_history`), and each rung is given the value a trial
  reported first at or past its milestone, as ASHA recorded it.  A table without that column (written
  before it) leaves the rungs empty: the continued scheduler prunes only against the trials it runs itself, more
  leniently at first (more compute, the same rule).

``unfinished`` rows (running when the search stopped) are dropped: their trials are drawn again.  What is not
carried over: Optuna's random state, so the continued search draws with seed
``optuna_seed + len(prior)`` (:func:`continued_seed`), a function of the table, so continuing the same table
twice draws the same trials.  The tables of the new folder hold the prior rows
as they were (their ``run_dir`` in the folder that ran them) beside its own trials, ranked together
(:func:`train.sweeps.tables.write_tables`).

Which table belongs to which search: the table's ``results.md`` names the search (``# Sweep <name>``) and the
sha256 of its sweep file (12 hex digits).  It must be the sweep file's, or the table's folder must hold a copy
``sweep.yml`` with that sha256 whose YAML document is the sweep file's (the file was edited in its comments
since).  Every row must then be a point of the search space (its algorithm, env id and tuning seeds, each
searched value inside its distribution, the ``fixed`` values equal): a table of another space is refused, naming
the row and the value.
"""
from __future__ import annotations

import csv
import hashlib
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

from .load import same_document
from .spec import Sweep, SweepError

__all__ = ["PRIOR_FILE", "ENDED_STATUSES", "Prior", "load_prior", "prior_rows", "searcher_points", "continued_seed",
           "prior_scores", "preload_asha", "reported_scores", "resume_asha"]

#: the prior table's copy in a continued sweep folder (what its tables and ``--resume`` read)
PRIOR_FILE = "prior.csv"
#: the statuses of a trial that ended (counted towards ``num_samples``); ``unfinished`` rows are drawn again
ENDED_STATUSES = ("finished", "pruned", "error")

_HEADER = re.compile(r"^# Sweep (?P<name>.+)$")
_SHA = re.compile(r"\(sha256 (?P<sha>[0-9a-f]{12})\)")


@dataclass
class Prior:
    """A search's ended trials read back from its table."""

    source: Path          # the results.csv read
    csv_sha256: str
    rows: list[dict]      # the ended rows, as in the csv (strings), in its order
    dropped: list[str]    # trial ids of the unfinished rows left out


def _table_sha_prefix(md: Path, sw: Sweep) -> str:
    if not md.is_file():
        raise SweepError(f"--continue-from: {md.parent} has no results.md (which names the search and its sweep "
                         f"file's sha256)")
    lines = md.read_text().splitlines()
    m = _HEADER.match(lines[0]) if lines else None
    if m is None:
        raise SweepError(f"--continue-from: {md} does not start with '# Sweep <name>': not a sweep table")
    if m.group("name") != sw.name:
        raise SweepError(f"--continue-from: {md} is the table of sweep {m.group('name')!r}, not of {sw.name!r}")
    s = _SHA.search("\n".join(lines[:4]))
    if s is None:
        raise SweepError(f"--continue-from: {md} names no sweep-file sha256")
    return s.group("sha")


def _check_same_sweep(folder: Path, sw: Sweep) -> None:
    sha = _table_sha_prefix(folder / "results.md", sw)
    if sw.sha256.startswith(sha):
        return
    copy = folder / "sweep.yml"
    if not copy.is_file():
        raise SweepError(f"--continue-from: {folder}'s table was written by a sweep file of sha256 {sha}..., "
                         f"{sw.path.name} has {sw.sha256[:12]}..., and the folder holds no sweep.yml to compare")
    if not hashlib.sha256(copy.read_bytes()).hexdigest().startswith(sha):
        raise SweepError(f"--continue-from: {copy} has not the sha256 {sha}... that its results.md names")
    if not same_document(copy, sw.path):
        raise SweepError(f"--continue-from: {folder}'s table is of another version of {sw.path.name} ({copy} differs "
                         f"in its YAML document, not only in comments)")


def _in_space(key: str, spec: dict, value, where: str):
    """The Optuna point value of a searched parameter (a choice's label where it has labels), or SweepError."""
    (dist, args), = spec.items()
    if dist == "choice":
        if isinstance(args, dict):
            for label, v in args.items():
                if v == value:
                    return label
            raise SweepError(f"{where}: {key} = {value!r} is none of the search's choices {list(args.values())}")
        for v in args:
            if v == value and type(v) is type(value):
                return v
        raise SweepError(f"{where}: {key} = {value!r} is none of the search's choices {list(args)}")
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
        raise SweepError(f"{where}: {key} = {value!r} is not a number of the search's {dist} range")
    lo, hi = float(args[0]), float(args[1])
    if not lo <= value <= hi:
        raise SweepError(f"{where}: {key} = {value!r} is outside the search's {dist} range [{lo:g}, {hi:g}]")
    if dist == "randint":
        if int(value) != value:
            raise SweepError(f"{where}: {key} = {value!r} is not an integer (randint)")
        return int(value)
    return float(value)


def prior_rows(path: Path) -> list[dict]:
    """The rows of a prior table copy (``PRIOR_FILE``), or [] where there is none."""
    path = Path(path)
    if not path.is_file():
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def load_prior(sw: Sweep, source: str | Path) -> Prior:
    """The ended trials of ``sw``'s table in ``source`` (a folder holding results.csv and results.md, or the csv
    itself), checked to be this search's; SweepError otherwise."""
    if not sw.search:
        raise SweepError("--continue-from continues an Optuna search; a grid sweep has no searcher to tell")
    src = Path(source)
    folder, table = (src.parent, src) if src.suffix == ".csv" else (src, src / "results.csv")
    if not table.is_file():
        raise SweepError(f"--continue-from: {table} does not exist (a search's table: agents/sweeps/results/<name>/)")
    _check_same_sweep(folder, sw)
    data = table.read_bytes()
    try:
        rows = list(csv.DictReader(data.decode().splitlines()))
    except (UnicodeDecodeError, csv.Error) as e:
        raise SweepError(f"--continue-from: {table} is not a sweep table ({e})") from None
    need = {"trial_id", "status", "algo", "env_id", "seed", "metric", "overrides"}
    if not rows or not need <= set(rows[0]):
        raise SweepError(f"--continue-from: {table} has no trial rows with the columns {sorted(need)}")
    ended, dropped, ids = [], [], set()
    for i, r in enumerate(rows):
        where = f"--continue-from: {table} row {i + 2} (trial {r['trial_id']})"
        if r["trial_id"] in ids:
            raise SweepError(f"{where}: the trial id is listed twice")
        ids.add(r["trial_id"])
        if r["status"] == "unfinished":
            dropped.append(r["trial_id"])
            continue
        if r["status"] not in ENDED_STATUSES:
            raise SweepError(f"{where}: status {r['status']!r} is not one of {ENDED_STATUSES + ('unfinished',)}")
        if r["algo"] != sw.algos[0] or r["env_id"] != sw.env_ids[0]:
            raise SweepError(f"{where}: {r['algo']} on {r['env_id']}, the search trains {sw.algos[0]} on "
                             f"{sw.env_ids[0]}")
        seeds = json.loads(r["seed"]) if r["seed"].startswith("[") else [int(r["seed"])]
        if [int(s) for s in seeds] != ([int(s) for s in sw.seeds] if sw.multi_seed else [int(sw.seeds[0])]):
            raise SweepError(f"{where}: tuning seeds {seeds}, the search's are {sw.seeds}")
        try:
            ov = json.loads(r["overrides"])
        except ValueError:
            raise SweepError(f"{where}: its overrides are not JSON") from None
        for k, v in sw.fixed.items():
            if ov.get(k) != v:
                raise SweepError(f"{where}: fixed {k} = {ov.get(k)!r}, the search fixes {v!r}")
        extra = set(ov) - set(sw.fixed) - set(sw.search)
        if extra:
            raise SweepError(f"{where}: overrides {sorted(extra)} are not in the search")
        for k, spec in sw.search.items():
            if k not in ov:
                raise SweepError(f"{where}: no value of the searched {k}")
            _in_space(k, spec, ov[k], where)
        try:
            prior_scores_of(r)
        except ValueError as e:
            raise SweepError(f"{where}: {e}") from None
        if r["status"] != "error":
            try:
                metric = float(r["metric"])
            except ValueError:
                raise SweepError(f"{where}: a {r['status']} trial without a metric ({r['metric']!r})") from None
            if not math.isfinite(metric):
                raise SweepError(f"{where}: metric {r['metric']!r} is not finite")
        ended.append(r)
    if len(ended) >= sw.num_samples:
        raise SweepError(f"--continue-from: {table} already holds {len(ended)} ended trials of the search's "
                         f"num_samples {sw.num_samples}: nothing to continue")
    return Prior(source=table, csv_sha256=hashlib.sha256(data).hexdigest(), rows=ended, dropped=dropped)


def searcher_points(sw: Sweep, rows: list[dict]) -> tuple[list[dict], list[float]]:
    """(points, rewards) for Ray's ``OptunaSearch(points_to_evaluate=..., evaluated_rewards=...)``: every
    finished or pruned row's searched values (choice labels where the search has them) and its metric."""
    points, rewards = [], []
    for r in rows:
        if r["status"] == "error":
            continue
        ov = json.loads(r["overrides"])
        where = f"prior trial {r['trial_id']}"
        points.append({k: _in_space(k, spec, ov[k], where) for k, spec in sw.search.items()})
        rewards.append(float(r["metric"]))
    return points, rewards


def continued_seed(sw: Sweep, n_prior: int) -> int:
    """The Optuna sampler's seed of a search continued after ``n_prior`` ended trials."""
    return int(sw.optuna_seed) + int(n_prior)


def prior_scores_of(row: dict) -> dict[int, float]:
    """``{timesteps: metric}`` of a table row's ``scores`` cell ({} where the table has none)."""
    cell = row.get("scores") or ""
    if not cell:
        return {}
    try:
        doc = json.loads(cell)
        return {int(k): float(v) for k, v in doc.items()}
    except (ValueError, TypeError, AttributeError):
        raise ValueError(f"its scores {cell[:60]!r} are not a {{timesteps: metric}} map") from None


def prior_scores(rows: list[dict]) -> dict[str, dict[int, float]]:
    """Each prior trial's reported values, by trial id (only the rows that have them)."""
    return {r["trial_id"]: sc for r in rows if (sc := prior_scores_of(r))}


def preload_asha(scheduler, sw: Sweep, rows: list[dict]) -> int:
    """Record the prior trials' values in an ASHA scheduler's rungs, as ASHA would have: at each rung the first
    value a trial reported at or past its milestone (times ``+1`` for ``mode: max``, ``-1`` for min, ASHA's sign).
    Returns the number of values recorded.  Every bracket gets them: :func:`train.sweeps.tune.run_sweep` builds ASHA
    with its one default bracket.  Reads Ray's ASHA bookkeeping (``_brackets``, ``_rungs``; Ray 2.61):
    where that is not there, nothing is recorded and a warning says so."""
    return _record_rungs(scheduler, sw, prior_scores(rows), "the continued search's")


def reported_scores(tune_dir: Path, metric: str, time_attr: str = "timesteps") -> dict[str, dict[int, float]]:
    """``{trial_id: {timesteps: metric}}``: every value each trial of a sweep folder reported to Tune, read from
    Tune's own record of them (``tune/trial_<id>/result.json``, one JSON object a result, appended as results
    arrive, over every session of the search).  A line cut short by a kill, or without the metric, is skipped."""
    out: dict[str, dict[int, float]] = {}
    for f in sorted(Path(tune_dir).glob("*/result.json")):
        for line in f.read_text().splitlines():
            try:
                doc = json.loads(line)
                tid, t, v = str(doc["trial_id"]), int(doc[time_attr]), float(doc[metric])
            except (ValueError, TypeError, KeyError):
                continue
            if math.isfinite(v):
                out.setdefault(tid, {}).setdefault(t, v)   # the first report of a step (a resumed trial may repeat it)
    return out


def resume_asha(tuner, sw: Sweep, out: Path) -> int:
    """``--resume``: give a restored search's ASHA scheduler the rung records its earlier sessions made.

    Ray Tune does not save the scheduler with the experiment: ``Tuner.restore`` rebuilds it from ``tuner.pkl``,
    written when the search started, so its rungs start empty and the resumed search prunes its next trials against
    its own new results alone (more leniently; a trial that reports 0.0 balanced at the first rung goes on).  Here
    every value the folder's trials reported to Tune (:func:`reported_scores`) and the prior table's values of a
    continued folder (``prior.csv``) are recorded as ASHA records them (:func:`preload_asha`): a trial that passed a
    rung before the stop is not judged there again, a new one is judged against all of them.  Reads the restored
    Tuner's configuration (``_local_tuner._tune_config.scheduler``; Ray 2.61): where that is not there, nothing is
    recorded and a warning says so.  Returns the number of values recorded."""
    scheduler = getattr(getattr(getattr(tuner, "_local_tuner", None), "_tune_config", None), "scheduler", None)
    if scheduler is None:
        import warnings
        warnings.warn("this Ray's restored Tuner keeps its scheduler elsewhere: the resumed search's ASHA starts "
                      "with empty rungs")
        return 0
    scores = {r["trial_id"]: sc for r in prior_rows(Path(out) / PRIOR_FILE)
              if r.get("status") in ENDED_STATUSES and (sc := prior_scores_of(r))}
    scores.update(reported_scores(Path(out) / "tune", sw.metric))
    return _record_rungs(scheduler, sw, scores, "the resumed search's")


def _record_rungs(scheduler, sw: Sweep, scores: dict[str, dict[int, float]], whose: str) -> int:
    """Record ``{trial_id: {timesteps: metric}}`` in every bracket's rungs (:func:`preload_asha`); the count."""
    brackets = getattr(scheduler, "_brackets", None)
    if not isinstance(brackets, list) or not all(isinstance(getattr(b, "_rungs", None), list) for b in brackets):
        import warnings
        warnings.warn(f"this Ray's ASHA keeps its rungs elsewhere: {whose} scheduler starts empty")
        return 0
    sign = 1.0 if sw.mode == "max" else -1.0
    n = 0
    for tid, reported in scores.items():
        for b in brackets:
            for milestone, recorded in b._rungs:
                past = [t for t in sorted(reported) if t >= milestone]
                if past:
                    recorded[tid] = sign * reported[past[0]]
                    n += 1
    return n
