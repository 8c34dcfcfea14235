"""What a sweep is: the keys of a sweep file (docs/sweeps.md), the validated :class:`Sweep`, the arguments of
``python -m train.sweep`` and its one error type."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["SweepError", "SweepArgs", "Sweep", "SWEEP_KEYS", "DISTRIBUTIONS", "SCHEDULER_KEYS", "REPORTED",
           "PROJECT_ROOT", "PEN", "ARM", "objective"]

PROJECT_ROOT = Path(__file__).resolve().parents[2]
PEN, ARM = "DoublePendulumBalance-v0", "TwoLinkArmTracking-v0"

#: every key a sweep file may hold, with its meaning (docs/sweeps.md repeats this)
SWEEP_KEYS = {
    "name": "sweep name (default: the file's stem)",
    "algo": "ppo | sac | td3 | tqc | crossq | ppo-lstm, or a list (grid sweeps)",
    "env_id": "env id, or a list (grid sweeps)",
    "seeds": "training seeds (list of distinct seeds): a grid sweep runs each as its own trial; a search sweep "
             "trains every trial on each and reports the mean over them",
    "timesteps": "env steps per trial",
    "conf_file": "base hyperparameter yml (default agents/hyperparams/<algo>.yml)",
    "fixed": "overrides applied to every trial (same keys as grid/search)",
    "grid": "{override: [values]}: every combination is a trial",
    "search": "{override: {distribution: args}}: an Optuna search space",
    "num_samples": "search: number of trials; grid: repeats of the grid (default 1)",
    "max_concurrent": "trials running at once (default 2)",
    "metric": "reported metric to optimize (default score)",
    "mode": "max | min (default max)",
    "scheduler": "{type: asha | none, grace_period, reduction_factor}",
    "optuna_seed": "seed of Optuna's TPE sampler (default 0)",
    "eval_freq": "env steps between periodic evaluations (default timesteps/10)",
    "eval_episodes": "episodes per evaluation (default 5)",
    "eval_randomize": "true: the periodic evaluation runs on the recipe's randomize spec (the randomized task); "
                      "default false (the nominal task)",
    "threads": "torch threads per trial, also its CPU request (default 1)",
}
#: Optuna-samplable distributions of a ``search`` entry
DISTRIBUTIONS = {
    "uniform": "[low, high]", "loguniform": "[low, high], low > 0", "quniform": "[low, high, q]",
    "randint": "[low, high] (high inclusive)", "choice": "[values] of str/int/float/bool/null, or {label: value}",
}
SCHEDULER_KEYS = ("type", "grace_period", "reduction_factor")
REPORTED = ("score", "mean_reward", "balanced_fraction", "rms_theta1_deg", "rms_deg", "timesteps")


class SweepError(ValueError):
    """A sweep that cannot start (bad file, unreachable Ray, a folder of another sweep); nothing was written."""


@dataclass
class SweepArgs:
    """Arguments of ``python -m train.sweep``."""

    sweep_file: str
    out: str | None = None
    resume: bool = False
    ray_address: str | None = None
    num_cpus: int | None = None
    ray_timeout_s: float = 5.0
    report: bool = False       # rewrite the result tables from the saved state, train nothing
    quiet: bool = False        # no progress bar (there is none off a terminal either)
    continue_from: str | None = None   # a search's committed table whose ended trials this new folder continues


@dataclass
class Sweep:
    """A validated sweep file."""

    path: Path
    sha256: str
    name: str
    algos: list[str]
    env_ids: list[str]
    seeds: list[int]
    timesteps: int
    conf_file: str | None
    fixed: dict
    grid: dict
    search: dict
    num_samples: int
    max_concurrent: int
    metric: str
    mode: str
    scheduler: dict
    optuna_seed: int
    eval_freq: int
    eval_episodes: int
    threads: int
    eval_randomize: bool = False
    raw: dict = field(default_factory=dict)

    @property
    def kind(self) -> str:
        return "search" if self.search else "grid"

    @property
    def multi_seed(self) -> bool:
        """A search whose every trial trains on several tuning seeds (:mod:`train.sweeps.seeds`)."""
        return bool(self.search) and len(self.seeds) > 1


def objective(env_id: str, m: dict) -> float:
    """The default ``score`` (higher is better): pendulum ``balanced_fraction − rms_theta1_deg / 100``
    (balanced first, then lower RMS); arm ``−rms_deg``."""
    if env_id == PEN and "balanced_fraction" in m:
        return float(m["balanced_fraction"] - m["rms_theta1_deg"] / 100.0)
    if env_id == ARM and "rms_deg" in m:
        return float(-m["rms_deg"])
    return float(m.get("mean_reward", -math.inf))
