"""Which controllers an evaluation runs: resolution of ``--controllers`` and checks before anything runs.

A *unit* is what a report row is about: a baseline, ``zero``, an agent group
(its members: the training seeds), a single agent, a training run folder, or a
user's plug-in.  :func:`resolve_controllers` turns the ``--controllers`` tokens
into units per env id; :func:`check_controllers` builds/loads each once in this
(the parent) process so that a bad name, a tampered model or a broken plug-in
fails before the first episode.

Tokens
------
* a baseline name (``baselines.names()``), ``zero``, an agent group (``ppo``),
  an agent name (``ppo-dip-s0``), ``all``, ``baselines``, ``agents``;
* a plug-in spec ``package.module:function`` or ``path/to/file.py:function``:
  ``function(env) -> controller`` (see :func:`load_factory`, docs/controllers.md);
* a training run folder of ``python -m train`` (holds ``config.yml``, ``run.json``
  and ``model.zip``): loaded with ``agents.load_run`` (no sha256 check).
"""
from __future__ import annotations

import hashlib
import importlib
import importlib.util
import os
import sys
from pathlib import Path
from typing import Any, Callable

import numpy as np

from envs.controller import ControllerError, check_controller
from envs.episode import make_env

from . import suites as S

__all__ = ["EvalError", "resolve_controllers", "check_controllers", "is_plugin_spec", "absolute_spec",
           "load_factory", "build_plugin", "spec_name", "check_plugin", "is_run_folder", "manifest_arg"]


class EvalError(Exception):
    """A problem found before anything runs (bad suite, controller, condition, model), or jobs that failed."""


# ------------------------------------------------------------------ plug-ins
def is_plugin_spec(token: str) -> bool:
    """``module:function`` or ``file.py:function`` (a colon, and not a folder)."""
    return ":" in token and not os.path.isdir(token)


def _split(spec: str) -> tuple[str, str]:
    target, sep, func = spec.rpartition(":")
    if not sep or not target or not func:
        raise EvalError(f"controller spec {spec!r}: expected 'package.module:function' or "
                        "'path/to/file.py:function'")
    if not func.isidentifier():
        raise EvalError(f"controller spec {spec!r}: {func!r} is not a function name")
    return target, func


def _is_file_target(target: str) -> bool:
    return target.endswith(".py") or os.sep in target or "/" in target


def absolute_spec(spec: str) -> str:
    """The spec with a file path made absolute (done in the parent: workers may have another cwd)."""
    target, func = _split(spec)
    if _is_file_target(target):
        p = Path(target).expanduser()
        if not p.is_file():
            raise EvalError(f"controller spec {spec!r}: no such file {str(p)!r}")
        return f"{p.resolve()}:{func}"
    return spec


def load_factory(spec: str) -> Callable:
    """Import the factory of ``spec`` (``module:function`` or ``/abs/file.py:function``).

    A file that does not exist on this machine (a worker on another node) is
    imported by its stem instead: the Ray executor ships it as a module
    (runtime_env ``py_modules``).
    """
    target, func = _split(spec)
    if _is_file_target(target):
        p = Path(target)
        # one module per file (its absolute path's digest in the name): two plug-in files of one name, in one
        # evaluation or in one process, are two modules, not the first one imported
        modname = f"eval_plugin_{p.stem}_{hashlib.sha256(str(p).encode()).hexdigest()[:12]}"
        if modname in sys.modules:
            mod = sys.modules[modname]
        elif p.is_file():
            try:
                sp = importlib.util.spec_from_file_location(modname, p)
                mod = importlib.util.module_from_spec(sp)
                sys.modules[modname] = mod
                sp.loader.exec_module(mod)
            except Exception as e:
                sys.modules.pop(modname, None)
                raise EvalError(f"controller spec {spec!r}: importing {str(p)!r} failed: "
                                f"{type(e).__name__}: {e}") from e
        else:
            try:
                mod = importlib.import_module(p.stem)
            except ModuleNotFoundError as e:
                raise EvalError(f"controller spec {spec!r}: no such file {str(p)!r}") from e
    else:
        try:
            mod = importlib.import_module(target)
        except ModuleNotFoundError as e:
            raise EvalError(f"controller spec {spec!r}: module {target!r} not found ({e})") from e
        except Exception as e:
            raise EvalError(f"controller spec {spec!r}: importing module {target!r} failed: "
                            f"{type(e).__name__}: {e}") from e
    if not hasattr(mod, func):
        raise EvalError(f"controller spec {spec!r}: module {target!r} has no attribute {func!r}")
    factory = getattr(mod, func)
    if not callable(factory):
        raise EvalError(f"controller spec {spec!r}: {func!r} is a {type(factory).__name__}, not callable")
    return factory


def build_plugin(spec: str, env) -> Any:
    """``factory(env)`` of ``spec``, checked against :class:`envs.controller.Controller`."""
    factory = load_factory(spec)
    try:
        ctrl = factory(env)
    except Exception as e:
        raise EvalError(f"controller spec {spec!r}: {getattr(factory, '__name__', 'factory')}(env) raised "
                        f"{type(e).__name__}: {e}") from e
    _refuse_bare_model(spec, ctrl)
    if callable(getattr(ctrl, "predict", None)) and getattr(ctrl, "name", None) is None:
        try:
            ctrl.name = spec_name(spec)  # a controller that acts but has no name is named after its spec
        except AttributeError as e:
            raise EvalError(f"controller spec {spec!r}: {type(ctrl).__name__} has no 'name' and none can be set "
                            f"on it ({e}); give it a str attribute 'name'") from e
    try:
        return check_controller(ctrl, where=f"controller spec {spec!r}")
    except ControllerError as e:
        raise EvalError(str(e)) from e


def spec_name(spec: str) -> str:
    """The name a plug-in without a ``name`` gets: its module's (or file's) last part and the function,
    ``my_pkg.ctrl:make`` -> ``ctrl.make``, ``path/to/mine.py:make`` -> ``mine.make``."""
    target, func = _split(spec)
    stem = Path(target).stem if _is_file_target(target) else target.rpartition(".")[2]
    return f"{stem}.{func}"


def _refuse_bare_model(spec: str, ctrl) -> None:
    """A stable-baselines3 model returned as is would act on raw observations at the env's own rate, without
    the VecNormalize statistics, wrappers and ``control_hz`` it was trained with: refused, with the ways to wrap it."""
    if not any(c.__module__.startswith("stable_baselines3") and c.__name__ == "BaseAlgorithm"
               for c in type(ctrl).__mro__):
        return
    raise EvalError(
        f"controller spec {spec!r}: the factory returned a bare stable-baselines3 {type(ctrl).__name__} model. "
        "Run as is it would see raw observations at the env's control rate, without the VecNormalize statistics, "
        "observation wrappers and control_hz it was trained with, and score for the wrong reason. Return an "
        "agents.Policy instead: agents.policy.load_run('RUN_DIR') for a python -m train run folder, "
        "agents.load('NAME') for a manifest agent (e.g. 'ppo-dip-s0'), or agents.policy.build_policy(model.zip, "
        "vecnormalize.pkl, name=..., algo=..., seed=..., env_id=..., env_kwargs=...); or pass the run folder "
        "itself to --controllers, or export it first (python -m train.export RUN_DIR --name NAME)")


def check_plugin(spec: str, env_ids: list[str], notes: list[str]) -> dict[str, str]:
    """Build the plug-in on each env it supports; ``{env_id: its name}``.

    The env ids it supports: the factory's attribute ``env_ids`` (a list of ids)
    if it has one, else every env of the suite on which ``factory(env)`` does
    not raise.  Each built controller must also act: one ``predict`` on a reset
    observation must give a finite action of the env's action shape.
    """
    factory = load_factory(spec)
    declared = getattr(factory, "env_ids", None)
    if declared is not None:
        if isinstance(declared, str) or not all(isinstance(e, str) for e in declared):
            raise EvalError(f"controller spec {spec!r}: env_ids must be a list of env ids, got {declared!r}")
        targets = [e for e in env_ids if e in declared]
        if not targets:
            raise EvalError(f"controller spec {spec!r} declares env_ids {list(declared)}, none of which this "
                            f"suite evaluates ({env_ids})")
    else:
        targets = list(env_ids)
    out, errors = {}, []
    for env_id in targets:
        env = make_env(env_id)
        try:
            try:
                ctrl = build_plugin(spec, env)
            except EvalError as e:
                if declared is not None or not isinstance(e.__cause__, Exception) or \
                        isinstance(e.__cause__, ControllerError):
                    raise
                errors.append(f"{env_id}: {e}")
                continue
            obs, _ = env.reset(seed=0)
            try:
                a, _ = ctrl.predict(obs, state=None, episode_start=np.array([True]), deterministic=True)
            except Exception as e:
                raise EvalError(f"controller spec {spec!r}: predict on a {env_id} observation raised "
                                f"{type(e).__name__}: {e}") from e
            a = np.asarray(a, dtype=np.float64)
            if a.shape != env.action_space.shape or not np.all(np.isfinite(a)):
                raise EvalError(f"controller spec {spec!r}: predict on {env_id} returned an action of shape "
                                f"{a.shape} (finite: {bool(np.all(np.isfinite(a)))}); the env needs "
                                f"{env.action_space.shape}, finite, in [-1, 1]")
            out[env_id] = ctrl.name
        finally:
            env.close()
    if not out:
        raise EvalError(f"controller spec {spec!r} supports none of {env_ids}: " + "; ".join(errors))
    for e in errors:
        notes.append(f"plug-in not run on {e.split(':', 1)[0]} (the factory raised there)")
    return out


# ------------------------------------------------------------------ run folders
def is_run_folder(token: str) -> bool:
    """A folder written by ``python -m train`` (it holds ``config.yml``)."""
    return os.path.isdir(token) and os.path.isfile(os.path.join(token, "config.yml"))


# ------------------------------------------------------------------ agents
def agents_module():
    try:
        return importlib.import_module("agents")
    except ModuleNotFoundError as e:
        if e.name == "agents":
            return None
        raise


def manifest_arg(paths: list[str] | None):
    """What eval passes to ``agents.*(manifest=...)`` for the ``--agents-manifest`` paths.

    ``--agents-manifest`` ADDS manifests: the committed manifest (and the user
    manifest ``agents/user/manifest.json`` if it exists) come first, then the given
    paths in order (``agents.manifest_paths``); a name defined twice is an error
    naming both files.  None without ``--agents-manifest``.  Every path must be an
    existing file.
    """
    if not paths:
        return None
    import agents
    for p in paths:
        if not Path(p).is_file():
            raise EvalError(f"--agents-manifest {p}: no such file")
    base = [Path(m).resolve() for m in agents.manifest_paths(None)]
    extra = [Path(p).resolve() for p in paths if Path(p).resolve() not in base]
    return [str(m) for m in base + extra]


def resolve_controllers(tokens: list[str] | None, env_ids: list[str], suite_name: str,
                        manifest, notes: list[str]) -> dict[str, list[dict]]:
    """Controller units per env id: ``{env_id: [{"key", "kind", "members", "algo", ...}]}``.

    A unit is a baseline, ``zero``, an agent group (its members: the training
    seeds), a single agent, a run folder (``"run"``: its path) or a plug-in
    (``"spec"``).  Raises EvalError for an unknown or unavailable name the user
    asked for; unavailable ones in the defaults are skipped with a note.
    """
    import baselines
    agents = agents_module()
    groups = {}
    if agents is not None:
        try:
            groups = {e: agents.groups(e, manifest=manifest) for e in env_ids}
        except (ValueError, TypeError, OSError) as e:
            raise EvalError(f"agents manifest {manifest}: {e}") from e
    all_agents = {n: e for e in env_ids for g in groups.get(e, {}).values() for n in g}
    explicit = tokens is not None and len(tokens) > 0
    if not explicit:
        tokens = ["baselines", "agents"] + ([] if suite_name in S.robustness_suites() else ["zero"])
    units: dict[str, list[dict]] = {e: [] for e in env_ids}
    seen = set()

    def add(env_id, unit):
        if (env_id, unit["key"]) not in seen:
            seen.add((env_id, unit["key"]))
            units[env_id].append(unit)

    valid = sorted(set(baselines.names()) | {"zero", "all", "baselines", "agents"}
                   | {g for e in groups.values() for g in e} | set(all_agents))
    for tok in tokens:
        if tok in ("all", "baselines"):
            for e in env_ids:
                for b in baselines.names(e):
                    add(e, {"key": b, "kind": "baseline", "members": [b], "requested": explicit and tok != "all"})
        if tok in ("all", "agents"):
            any_agent = False
            for e in env_ids:
                for algo, members in groups.get(e, {}).items():
                    any_agent = True
                    add(e, {"key": algo, "kind": "agent", "algo": algo, "members": list(members)})
            if any_agent:
                for e in env_ids:
                    if not groups.get(e):
                        notes.append(f"no trained agents for {e}: only baselines there")
            if not any_agent:
                msg = ("no trained agents available (agents/trained/manifest.json lists none"
                       + ("" if agents is not None else "; the agents package is missing") + ")")
                if explicit and tok == "agents":
                    raise EvalError(msg)
                notes.append(msg + ": agents skipped")
        if tok in ("all", "zero"):
            for e in env_ids:
                add(e, {"key": "zero", "kind": "baseline", "members": ["zero"]})
        if tok in ("all", "baselines", "agents", "zero"):
            continue
        if tok in baselines.names():
            e = baselines.env_id_of(tok)
            if e not in units:
                raise EvalError(f"controller {tok!r} runs on {e}, which this suite/condition does not evaluate")
            add(e, {"key": tok, "kind": "baseline", "members": [tok], "requested": True})
        elif any(tok in g for g in groups.values()):
            for e in env_ids:
                if tok in groups.get(e, {}):
                    add(e, {"key": tok, "kind": "agent", "algo": tok, "members": list(groups[e][tok])})
                else:
                    notes.append(f"no {tok} agents for {e}")
        elif tok in all_agents:
            e = all_agents[tok]
            add(e, {"key": tok, "kind": "agent", "algo": None, "members": [tok]})
        elif is_run_folder(tok):
            _add_run(tok, env_ids, units, add, notes)
        elif is_plugin_spec(tok):
            spec = absolute_spec(tok)
            for e, name in check_plugin(spec, env_ids, notes).items():
                _check_key_free(units, e, name, tok)
                add(e, {"key": name, "kind": "plugin", "members": [name], "spec": spec, "requested": True})
        elif os.path.isdir(tok):
            raise EvalError(f"controller {tok!r} is a folder but not a training run folder (no config.yml)")
        else:
            raise EvalError(f"unknown controller {tok!r}; valid: {valid}, a training run folder, or a plug-in "
                            "'package.module:function' / 'file.py:function'"
                            + ("" if all_agents else " (no trained agents are committed yet)"))
    return units


def _check_key_free(units, env_id, key, tok):
    if any(u["key"] == key for u in units[env_id]):
        raise EvalError(f"controller {tok!r} is named {key!r} on {env_id}, as another controller of this "
                        "evaluation: rename it")


def _add_run(tok, env_ids, units, add, notes):
    agents = agents_module()
    if agents is None:
        raise EvalError(f"run folder {tok!r}: the agents package is missing")
    path = str(Path(tok).resolve())
    print(f"warning: {tok}: loading a training run folder: its model.zip and vecnormalize.pkl are unpickled "
          "WITHOUT a sha256 check (unpickling executes code): load only runs you made yourself",
          file=sys.stderr)
    try:
        pol = agents.load_run(path)
    except Exception as e:
        raise EvalError(f"run folder {tok!r} cannot be loaded: {type(e).__name__}: {e}") from e
    if pol.env_id not in units:
        raise EvalError(f"run folder {tok!r} was trained on {pol.env_id}, which this suite/condition does not "
                        "evaluate")
    _check_key_free(units, pol.env_id, pol.name, tok)
    add(pol.env_id, {"key": pol.name, "kind": "agent", "algo": pol.algo, "members": [pol.name],
                     "run": {pol.name: path}, "requested": True})
    notes.append(f"{pol.name}: training run folder {path} (not sha256-checked)")


def check_controllers(units: dict[str, list[dict]], manifest, notes: list[str]) -> dict[str, Any]:
    """Build every baseline once and load every agent (sha256 checked) before anything runs.

    Returns ``{agent name: interface env kwargs}``.  Unavailable baselines that
    were not requested by name are dropped with a note; others raise EvalError.
    Plug-ins were checked by :func:`resolve_controllers`.
    """
    import baselines

    agent_kwargs: dict[str, Any] = {}
    agents = agents_module()
    for us in units.values():  # every agent file's sha256 first, before anything is unpickled
        for u in us:
            for name in (u["members"] if u["kind"] == "agent" and "run" not in u else []):
                try:
                    agents.verify(name, manifest=manifest)
                except Exception as e:
                    raise EvalError(f"agent {name!r} cannot be loaded: {type(e).__name__}: {e}") from e
    for env_id, us in units.items():
        keep = []
        env = None
        for u in us:
            if u["kind"] == "baseline" and u["key"] != "zero":
                env = env or make_env(env_id)
                try:
                    baselines.make(u["key"], env)
                except ModuleNotFoundError as e:
                    msg = f"baseline {u['key']!r} is not available ({e})"
                    if u.get("requested"):
                        raise EvalError(msg) from e
                    notes.append(msg + ": skipped")
                    continue
                except Exception as e:  # a broken baseline is an error, not a skip
                    raise EvalError(f"baseline {u['key']!r} cannot be built: {type(e).__name__}: {e}") from e
            elif u["kind"] == "agent":
                seeds, engines = [], []
                for name in u["members"]:
                    try:
                        pol = (agents.load_run(u["run"][name]) if "run" in u
                               else agents.load(name, manifest=manifest))
                    except Exception as e:
                        raise EvalError(f"agent {name!r} cannot be loaded: {type(e).__name__}: {e}") from e
                    agent_kwargs[name] = dict(pol.env_kwargs)
                    seeds.append(int(pol.seed))
                    engines.append(pol.training_engine)
                u["train_seeds"] = seeds
                u["training_engine"] = sorted(set(engines))   # the engines its members were trained on
            keep.append(u)
        if env is not None:
            env.close()
        units[env_id] = keep
    return agent_kwargs
