"""What ``python -m eval`` checks before anything runs: its arguments (:class:`EvalArgs`) and
:func:`prepare` (the suite, the controllers, every env's kwargs, then the jobs)."""
from __future__ import annotations

import argparse
import dataclasses
import os

from . import suites as S
from .controllers import EvalError, check_controllers, manifest_arg, resolve_controllers
from .plan import apply_engine, apply_user_condition, check_env_kwargs, plan
from .rollout import DEFAULT_ENGINE, ENGINES

__all__ = ["EvalArgs", "prepare"]


@dataclasses.dataclass
class EvalArgs:
    """The arguments of ``python -m eval`` (see the module docstring)."""

    suite: str | None = None
    out: str | None = None
    show_list: bool = False        # --list
    controllers: list[str] | None = None
    workers: int = dataclasses.field(default_factory=lambda: os.cpu_count() or 1)
    condition: list[str] | None = None
    episodes: int | None = None
    seed_offset: int = 0           # --seed-offset: the first committed evaluation seed used
    bootstrap: str = "two-stage"
    agents_manifest: list[str] | None = None
    no_plots: bool = False
    quiet: bool = False
    executor: str = "local"
    ray_address: str | None = None
    retries: int = 3
    engine: str | None = None      # None: eval.run.rollout.DEFAULT_ENGINE

    @classmethod
    def from_namespace(cls, ns: argparse.Namespace) -> "EvalArgs":
        names = {"show_list": "list"}
        return cls(**{f.name: getattr(ns, names.get(f.name, f.name)) for f in dataclasses.fields(cls)})


def prepare(args: EvalArgs, notes: list[str]):
    """Everything that can fail, before anything runs: returns ``(suite, units, jobs, slots)``; raises
    :class:`~eval.run.controllers.EvalError` naming the bad argument."""
    try:
        suite = S.get_suite(args.suite)
    except ValueError as e:
        raise EvalError(str(e)) from e
    if args.workers < 1:
        raise EvalError(f"--workers must be >= 1, got {args.workers}")
    if args.retries < 0:
        raise EvalError(f"--retries must be >= 0, got {args.retries}")
    if args.ray_address and args.executor != "ray":
        raise EvalError("--ray-address needs --executor ray")
    if args.episodes is not None and not 1 <= args.episodes <= len(S.eval_seeds()):
        raise EvalError(f"--episodes must be in 1..{len(S.eval_seeds())} (the committed seeds), got {args.episodes}")
    if isinstance(args.seed_offset, bool) or not isinstance(args.seed_offset, int) or not \
            0 <= args.seed_offset < len(S.eval_seeds()):
        raise EvalError(f"--seed-offset must be an integer in 0..{len(S.eval_seeds()) - 1} (an index into the "
                        f"committed seeds), got {args.seed_offset!r}")
    engine = DEFAULT_ENGINE if args.engine is None else args.engine
    if engine not in ENGINES:
        raise EvalError(f"--engine {engine!r}: valid engines are {list(ENGINES)}")
    apply_engine(suite, engine)
    if args.condition:
        try:
            user_kw = S.parse_conditions(args.condition)
        except ValueError as e:
            raise EvalError(str(e)) from e
        if args.engine is not None and user_kw.get("engine", args.engine) != args.engine:
            raise EvalError(f"--engine {args.engine} and --condition engine={user_kw['engine']} disagree: "
                            "give one of them")
        apply_user_condition(suite, user_kw, notes)
    # the seeds the episodes need, checked before any controller is loaded
    most = max((int(args.episodes if args.episodes is not None else sc["episodes"]) for sc in suite["scenarios"]),
               default=0)
    if args.seed_offset + most > len(S.eval_seeds()):
        raise EvalError(f"--seed-offset {args.seed_offset} with {most} episodes per condition needs seeds "
                        f"{args.seed_offset}..{args.seed_offset + most - 1} of the {len(S.eval_seeds())} committed "
                        f"ones (eval/seeds.json): lower --seed-offset or --episodes")
    manifest = manifest_arg(args.agents_manifest)
    env_ids = sorted({sc["env_id"] for sc in suite["scenarios"]})
    units = resolve_controllers(args.controllers, env_ids, suite["name"], manifest, notes)
    agent_kwargs = check_controllers(units, manifest, notes)
    if not any(units.values()):
        raise EvalError("no controller to evaluate (" + "; ".join(notes) + ")")
    check_env_kwargs(suite, agent_kwargs, units)
    seeds = S.eval_seeds()[args.seed_offset:]
    jobs, slots = plan(suite, units, agent_kwargs, seeds, args.episodes, manifest)
    return suite, units, jobs, slots
