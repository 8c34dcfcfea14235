"""Train a stable-baselines3 agent on one of the testbed's envs.

Usage::

    python -m train --algo {ppo,sac,td3,tqc,crossq,ppo-lstm,sbx-sac,sbx-tqc,sbx-crossq} --env <id> --seed N [--timesteps T]
        [--env-kwargs key:value ...] [--hyperparams key:value ...] [--out DIR] [--resume]
        [--engine {pybullet,mujoco,analytic}] [--vec {batched,single}] [--eval-randomize]

Hyperparameters come from ``agents/hyperparams/<algo>.yml`` (rl-baselines3-zoo's
conventions, see :mod:`train.config`), the env kwargs from the ``env_kwargs`` key of the
file's env-id section (where rl_zoo3 reads them too) with ``--env-kwargs`` on top.  This
CLI builds a :class:`train.run.TrainArgs` and calls :func:`train.run.train`, the one code
path that ``python -m train.sweep``'s trials run too.  The run folder (default
``runs/train/<algo>-<env>-s<seed>``) receives:

* ``model.zip`` and ``vecnormalize.pkl`` (the final model and its observation statistics),
  ``best_model.zip`` / ``best_vecnormalize.pkl`` (best in-training evaluation),
* ``config.yml`` (resolved configuration), ``command.txt``, ``run.json`` (seed,
  versions of torch / stable-baselines3 / gymnasium / pybullet, hardware, wall
  time, env steps/s, per session),
* ``progress.csv`` and ``tb/`` (TensorBoard), ``evaluations.npz`` (EvalCallback), ``task_evals.jsonl``
  (each periodic evaluation: its task metric, CPU and wall seconds),
* ``checkpoints/`` (periodic: model, VecNormalize stats, replay buffer for SAC/TD3).

The periodic evaluation (5 seeded episodes every T/20 steps for long runs) is scaled
down for short runs so that it costs at most ~15 % of the run's env steps
(:func:`train.run.default_eval_schedule`); it logs the task metric too
(``eval/balanced_fraction``, ``eval/rms_theta1_deg``, ``eval/rms_deg``).  ``--eval-randomize`` (a recipe with an
``env_kwargs.randomize`` block) evaluates on the randomized task instead: the evaluation env draws its
episodes from the same ranges, seeded ``500000 + seed`` as always, so every evaluation sees the same draws
(``config.yml``: ``eval_randomize``, ``eval_env_kwargs``).  A finished run
prints the command that evaluates its folder with the evaluation pipeline beside the
task's baselines.

``--algo`` is one of :data:`agents.algos.ALGOS`: ppo, sac, td3 (stable-baselines3), tqc, crossq, ppo-lstm
(sb3-contrib; ppo-lstm: RecurrentPPO, policy ``MlpLstmPolicy``) and
``sbx-sac``, ``sbx-tqc``, ``sbx-crossq`` (SBX's SAC, TQC and CrossQ in JAX, an optional package: ``make
setup-sbx``; without it the run stops before writing anything, naming the package).

``--engine`` sets the env kwarg ``engine`` of training and of the periodic evaluation (an agent is trained and
evaluated on the same physics).  ``--vec`` (else the recipe's ``vec_env``) chooses the training VecEnv:
``single`` -- ``n_envs`` single envs in a ``DummyVecEnv``; ``batched`` -- one vector env of ``n_envs`` on the
analytic engine (:mod:`envs.vector`, the recipe's wrappers in batched form, :mod:`train.vec_env`), the same
episodes for the same seeds and actions, several times cheaper per step (``python -m train.bench``).  Neither
given: batched on ``--engine analytic``, single otherwise (:data:`train.run.DEFAULT_VEC`); ``batched`` on no
engine runs on the analytic engine; a recipe whose wrappers cannot be batched trains on single envs, with a
``note:`` line saying why.  Both are recorded in ``config.yml`` (``vec_env``, ``engine``, ``vec_env_note``).

``--resume`` continues from the newest checkpoint (its VecNormalize stats and
replay buffer included) up to the run's total timesteps; Ctrl-C (or SIGTERM)
saves a checkpoint before exiting.  A step count the algorithm rounds up (PPO collects
``n_steps × n_envs`` steps a rollout: 2,000 asked may run 4,096) is said in a ``note:``
line at the start and in ``config.yml`` (``n_timesteps_run``, ``n_timesteps_note``).
On a terminal a one-line progress bar shows the time left (``--quiet``: none).  Each run uses one core
(``torch.set_num_threads(1)``, ``--threads`` for more, DummyVecEnv: on 2 shared cores subprocess envs
cost more in IPC than they gain).  Same seed -> same run (an uninterrupted run;
a resumed run continues with fresh env episodes, so it is not bit-identical).
"""
from __future__ import annotations

import argparse
import shlex
import sys

from envs.engines import ENGINES, RUN_ENGINE

from . import config as cfgmod
from .run import TrainArgs, TrainError, train

# re-exported for callers of the old module layout
from .run import ENV_SHORT, EVAL_ENV_SEED_OFFSET, TRAIN_SEED_STRIDE, latest_checkpoint  # noqa: F401


def parse_args(argv=None) -> TrainArgs:
    p = argparse.ArgumentParser(prog="python -m train", description=__doc__.split("\n\n")[0])
    p.add_argument("--algo", required=True, choices=cfgmod.ALGOS)
    p.add_argument("--env", required=True, help="env id, e.g. DoublePendulumBalance-v0")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--timesteps", type=float, default=None, help="total env steps (default: the yml's n_timesteps)")
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY:VALUE",
                   help="env kwargs on top of the yml's env_kwargs (values in YAML: 50, true, {phase: random})")
    p.add_argument("--hyperparams", "-params", nargs="*", default=[], metavar="KEY:VALUE",
                   help="override hyperparameters (zoo syntax), e.g. n_envs:4 gamma:0.98")
    p.add_argument("--conf-file", default=None, help="hyperparameter yml (default agents/hyperparams/<algo>.yml)")
    p.add_argument("--out", default=None, help="run folder (default runs/train/<algo>-<env>-s<seed>)")
    p.add_argument("--resume", action="store_true", help="continue the run in --out from its last checkpoint")
    p.add_argument("--eval-freq", type=int, default=None,
                   help="env steps between evaluations (default: T/20, fewer for short runs)")
    p.add_argument("--eval-episodes", type=int, default=None, help="episodes per evaluation (default 5, fewer "
                   "for short runs)")
    p.add_argument("--eval-randomize", action="store_true", default=None,
                   help="periodic evaluation on the randomized task: its env gets the recipe's randomize spec too "
                        "(same seed 500000 + seed; default: the nominal task; recorded in config.yml)")
    p.add_argument("--save-freq", type=int, default=None, help="env steps between checkpoints (default T/10)")
    p.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    p.add_argument("--engine", default=None, choices=ENGINES,
                   help=f"the physics of training and periodic evaluation (default {RUN_ENGINE}; recorded in the "
                        f"run's config.yml env_kwargs)")
    p.add_argument("--vec", default=None, choices=cfgmod.VEC_ENVS,
                   help="training VecEnv: batched (envs.vector, engine analytic) or single envs (default: the "
                        "recipe's vec_env, else batched on engine analytic and single otherwise)")
    p.add_argument("--quiet", "--no-progress-bar", dest="quiet", action="store_true",
                   help="no progress bar (there is none either when stdout or stderr is not a terminal)")
    p.add_argument("--verbose", type=int, default=0)
    a = p.parse_args(argv)
    argv_list = list(sys.argv[1:] if argv is None else argv)
    try:
        hyperparams = cfgmod.parse_key_values(a.hyperparams, "--hyperparams")
        env_kwargs = cfgmod.parse_key_values(a.env_kwargs, "--env-kwargs")
    except ValueError as e:
        p.error(str(e))
    return TrainArgs(algo=a.algo, env=a.env, seed=a.seed, timesteps=None if a.timesteps is None else int(a.timesteps),
                     env_kwargs=env_kwargs, hyperparams=hyperparams, conf_file=a.conf_file, out=a.out,
                     resume=a.resume, eval_freq=a.eval_freq, eval_episodes=a.eval_episodes, save_freq=a.save_freq,
                     progress_bar=not a.quiet, verbose=a.verbose, threads=a.threads,
                     vec=a.vec, engine=a.engine, eval_randomize=a.eval_randomize,
                     command="python -m train " + " ".join(shlex.quote(x) for x in argv_list))


def main(argv=None) -> int:
    args = parse_args(argv)
    try:
        return train(args).exit_code
    except TrainError as e:
        raise SystemExit(str(e)) from None


if __name__ == "__main__":
    sys.exit(main())
