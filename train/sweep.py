"""Hyperparameter sweeps on Ray Tune (+ Optuna): ``python -m train.sweep SWEEP.yml``.

Usage::

    python -m train.sweep SWEEP.yml [--out DIR] [--resume | --continue-from TABLE_DIR] [--ray-address ADDR] [--num-cpus N]

A sweep file (format: docs/sweeps.md, :data:`SWEEP_KEYS`) names the algorithm(s),
env id(s), seeds and timesteps, and either a ``grid`` of overrides or an Optuna
``search`` space (Ray Tune's ``OptunaSearch``, an ASHA pruning scheduler on the
periodic evaluation, ``num_samples`` trials, ``max_concurrent`` at once).
Overrides reach hyperparameters (``learning_rate``), ``policy_kwargs.<key>``,
``env_kwargs.<key>`` (``control_hz`` ...) and ``env_wrapper.<Wrapper>.<key>``
(reward shaping terms of :mod:`agents.wrappers`).  The modules: :mod:`train.sweeps`.

Each trial runs exactly :func:`train.run.train` in its own run folder
``DIR/trials/<trial_id>`` (absolute paths), reports every periodic seeded
evaluation (pendulum: balanced fraction and RMS θ1 − 90°; arm: RMS error) to
Tune with ``ray.tune.report`` plus a checkpoint naming its run folder, and
resumes from it (``ray.tune.get_checkpoint``) when Tune restarts it.  An
interrupted sweep continues with ``--resume`` (``Tuner.restore``): finished
trials are not retrained.  Results: ``DIR/results.csv``, ``DIR/results.md`` (one
row per trial: parameters, metric, steps, wall time), ``DIR/best.yml`` (the best
configuration in agents/hyperparams' conventions); ``python -m train.export
--sweep DIR --trial ID`` turns a trial into an agent.

A search over several tuning seeds (``seeds: [20, 21]``) trains each trial on every seed side by side in
``DIR/trials/<trial_id>/seed-<s>`` and reports the mean over the seeds (:mod:`train.sweeps.seeds`);
``eval_randomize: true`` evaluates on the recipe's ``randomize`` spec (``python -m train --eval-randomize``).

Seeds: a trial's training envs are seeded ``16·seed + i`` and its periodic
evaluation ``500000 + seed`` (:mod:`train.run`), apart from eval/seeds.json
(1000-1099) and agents.score (900000-900019); :func:`train.run.check_seed` refuses overlaps.
"""
from __future__ import annotations

import argparse
import sys

from .sweeps.spec import SweepArgs, SweepError
from .sweeps.tune import run_sweep

__all__ = ["main"]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m train.sweep", description=__doc__.split("\n\n")[0])
    p.add_argument("sweep_file")
    p.add_argument("--out", default=None, help="sweep folder (default runs/sweeps/<name>)")
    p.add_argument("--resume", action="store_true", help="continue an interrupted sweep in --out (Tuner.restore)")
    p.add_argument("--continue-from", default=None, metavar="TABLE_DIR",
                   help="start --out as the continuation of this search's table (results.csv and results.md, e.g. "
                        "agents/sweeps/results/<name>): its ended trials count towards num_samples and are told to "
                        "Optuna before it draws (train.sweeps.prior)")
    p.add_argument("--ray-address", default=None,
                   help="Ray cluster address as for ray.init(address=...) (default: $RAY_ADDRESS, else a local Ray)")
    p.add_argument("--num-cpus", type=int, default=None, help="logical CPUs of a local Ray (default: all)")
    p.add_argument("--ray-timeout", type=float, default=5.0, help="seconds to wait for --ray-address (default 5)")
    p.add_argument("--report", action="store_true",
                   help="rewrite results.csv / results.md / best.yml of the sweep in --out from its saved state, "
                        "without training (e.g. of an interrupted sweep)")
    p.add_argument("--quiet", action="store_true", help="no progress bar of trials")
    a = p.parse_args(argv)
    if a.report and a.resume:
        p.error("--report and --resume exclude each other")
    if a.continue_from and (a.resume or a.report):
        p.error("--continue-from starts a new sweep folder; --resume and --report read a folder's own copy of the table")
    try:
        _, rows = run_sweep(SweepArgs(sweep_file=a.sweep_file, out=a.out, resume=a.resume,
                                      ray_address=a.ray_address, num_cpus=a.num_cpus, ray_timeout_s=a.ray_timeout,
                                      report=a.report, quiet=a.quiet,
                                      continue_from=a.continue_from))
    except SweepError as e:
        raise SystemExit(f"python -m train.sweep: {e}") from None
    return 130 if any(r["status"] == "unfinished" for r in rows) else 0


if __name__ == "__main__":
    sys.exit(main())
