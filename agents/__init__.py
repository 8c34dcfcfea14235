"""Trained reinforcement-learning agents (stable-baselines3) as controllers.

``load(name)`` gives a :class:`agents.policy.Policy` with the baselines' interface
``predict(obs, state=None, episode_start=None, deterministic=True) -> (action, state)``
(deterministic actions, the observation wrapper and the frozen VecNormalize
statistics applied), and the attributes ``name``, ``kind = "agent"``, ``algo``,
``seed``, ``env_id`` and ``env_kwargs`` -- the env kwargs the agent was trained
with that an evaluation MUST also use (e.g. ``control_hz``); merge the
evaluation's condition on top of them.

Committed agents live in ``agents/trained/`` with ``manifest.json`` (per agent:
files and their sha256, the command that reproduces it, wall time, timesteps,
steps/s, hardware, versions, its recorded score).

Manifests: the committed one (``agents/trained/manifest.json``) and, added to it,
user manifests (default ``agents/user/manifest.json``, gitignored, written by
``python -m train.export``).  Every function taking ``manifest=`` accepts ``None``
(the committed manifest plus the default user manifest when it exists), one path
(that manifest alone) or a list of paths (committed first, user ones added); a
name defined in two of them is an error naming both files.  Each agent's files are
relative to the folder of the manifest that lists it.  Schema: ``docs/manifest.md``.

**Security**: loading a stable-baselines3 zip or a VecNormalize pickle executes
pickled code.  :func:`load` first checks every file's sha256 against the
manifest and refuses (ValueError) on an unknown name, a missing file or a
mismatch, before unpickling anything.  Only load files you trust.

This package imports ``envs`` and, for the residual agents' priors, ``baselines`` (never ``train`` or ``eval``).
"""
from __future__ import annotations

import copy
import functools
import json
from pathlib import Path

from .policy import INTERFACE_KEYS, Policy, build_policy, load_run, sha256_of  # noqa: F401

TRAINED_DIR = Path(__file__).resolve().parent / "trained"
MANIFEST = TRAINED_DIR / "manifest.json"
USER_DIR = Path(__file__).resolve().parent / "user"
USER_MANIFEST = USER_DIR / "manifest.json"
ENV_SHORT = {"DoublePendulumBalance-v0": "dip", "TwoLinkArmTracking-v0": "arm"}


def manifest_paths(manifest=None) -> list[Path]:
    """The manifests ``manifest=`` stands for, committed first.

    ``None``: the committed manifest, plus :data:`USER_MANIFEST` if it exists; a str or
    Path: that one; a list or tuple: those, in order.
    """
    if manifest is None:
        return [MANIFEST] + ([USER_MANIFEST] if USER_MANIFEST.is_file() else [])
    if isinstance(manifest, (list, tuple)):
        if not manifest:
            raise ValueError("manifest=[]: give at least one manifest path")
        return [Path(m) for m in manifest]
    return [Path(manifest)]


def read_manifest(manifest: str | Path | None = None) -> dict:
    """One manifest file as a dict (``{"agents": {name: entry}, "eval_seeds": {...}}``); {} agents if absent."""
    path = Path(manifest) if manifest is not None else MANIFEST
    if not path.is_file():
        return {"agents": {}}
    try:
        with open(path) as f:
            doc = json.load(f)
    except (OSError, json.JSONDecodeError) as e:
        raise ValueError(f"cannot read agent manifest {path}: {e}") from e
    return _checked(doc, path)


def _checked(doc, path) -> dict:
    if not isinstance(doc, dict) or not isinstance(doc.get("agents"), dict):
        raise ValueError(f"agent manifest {path} has no 'agents' mapping")
    return doc


def _read_cached(path: Path) -> dict:
    """:func:`read_manifest` of ``path``, parsed once per content of the file (the committed manifest is ~650 kB of
    JSON, ~20 ms a parse, and entry(), names() and groups() each read it); read-only to its callers."""
    try:
        raw = path.read_bytes()
    except OSError:
        return read_manifest(path)
    return _parse_manifest(str(path), raw)


@functools.lru_cache(maxsize=16)
def _parse_manifest(path: str, raw: bytes) -> dict:
    """The manifest document of ``raw``, the bytes read from ``path``; checked as :func:`read_manifest` checks it."""
    try:
        doc = json.loads(raw)
    except json.JSONDecodeError as e:
        raise ValueError(f"cannot read agent manifest {path}: {e}") from e
    return _checked(doc, path)


def _merged(manifest=None) -> tuple[dict[str, dict], dict[str, Path]]:
    """({name: entry}, {name: manifest path}) over the manifests ``manifest=`` stands for (the entries are the
    cache's: :func:`entry` hands out copies)."""
    agents_, source = {}, {}
    for path in manifest_paths(manifest):
        for name, e in _read_cached(path)["agents"].items():
            if name in agents_:
                raise ValueError(f"agent {name!r} is defined twice: in {source[name]} and in {path}")
            agents_[name], source[name] = e, path
    return agents_, source


def source(name: str, manifest=None) -> Path:
    """The manifest file that defines agent ``name``."""
    agents_, src = _merged(manifest)
    if name not in agents_:
        raise ValueError(f"unknown agent {name!r}; agents: {sorted(agents_)}")
    return src[name]


def names(env_id: str | None = None, manifest=None) -> list[str]:
    """Names of the agents (e.g. ``"ppo-dip-s0"``), optionally for one env id."""
    agents_ = _merged(manifest)[0]
    return sorted(n for n, e in agents_.items() if env_id is None or e["env_id"] == env_id)


def groups(env_id: str | None = None, manifest=None) -> dict[str, list[str]]:
    """Agents grouped by family, one entry per training seed: ``{"ppo": [...], "ppo-res": [...], "sac": [...]}``.

    A family is the manifest entry's ``group``: the algorithm for plain agents,
    ``<algo>-res`` for residual agents whose policy adds to a prior (a wrapper whose class says ``is_prior``:
    :func:`agents.wrappers.has_prior`).

    With ``env_id=None`` the groups span both envs; pass an env id to compare on one task.
    """
    agents_ = _merged(manifest)[0]
    out: dict[str, list[str]] = {}
    for n in names(env_id, manifest):
        out.setdefault(agents_[n].get("group", agents_[n]["algo"]), []).append(n)
    return {k: sorted(v, key=lambda n: agents_[n]["seed"]) for k, v in sorted(out.items())}


def expand(names_or_groups, manifest=None) -> list[str]:
    """Agent names from names and group names (a group: its members, in seed order), in the order given.

    Raises
    ------
    ValueError
        Names that are neither an agent nor a group (``unknown agent(s) [...]``).
    """
    gs = groups(manifest=manifest)
    out = [m for a in names_or_groups for m in (gs[a] if a in gs else [a])]
    unknown = [n for n in out if n not in _merged(manifest)[0]]
    if unknown:
        raise ValueError(f"unknown agent(s) {unknown}")
    return out


def entry(name: str, manifest=None) -> dict:
    """The manifest entry of one agent (ValueError for an unknown name)."""
    agents_ = _merged(manifest)[0]
    if name not in agents_:
        raise ValueError(f"unknown agent {name!r}; agents: {sorted(agents_)}")
    return copy.deepcopy(agents_[name])


def verify(name: str, manifest=None) -> dict[str, Path]:
    """Check an agent's files against its manifest; return ``{role: path}``.

    Raises
    ------
    ValueError
        Unknown name, a name defined twice, a file missing, or a sha256 that differs from the manifest's.
    """
    e = entry(name, manifest)
    base = source(name, manifest).parent
    paths = {}
    for role, info in e["files"].items():
        p = base / info["path"]
        if not p.is_file():
            raise ValueError(f"agent {name!r}: {role} file {p} is missing")
        digest = sha256_of(p)
        if digest != info["sha256"]:
            raise ValueError(f"agent {name!r}: {role} file {p} has sha256 {digest}, the manifest says "
                             f"{info['sha256']}: refusing to load it (loading executes pickled code)")
        paths[role] = p
    if "model" not in paths:
        raise ValueError(f"agent {name!r}: the manifest lists no model file")
    return paths


def load(name: str, env=None, manifest=None, *, full: bool = False) -> Policy:
    """Load agent ``name`` after checking its files' sha256 against its manifest.

    Parameters
    ----------
    name : an entry of :func:`names`.
    env : optional env; if given, checked to be the agent's task at its control rate.
    manifest : None, a manifest path or a list of them (see the module docstring); files are
        relative to the folder of the manifest that lists the agent.
    full : build the whole stable-baselines3 model, optimizers included (to train or save it); by default
        only what acts is built, the same weights and actions without the optimizers'
        cost (:func:`agents.inference.load_model`).
    """
    paths = verify(name, manifest)  # before anything is unpickled
    e = entry(name, manifest)
    pol = build_policy(paths["model"], paths.get("vecnormalize"), name=name, algo=e["algo"], seed=e["seed"],
                       env_id=e["env_id"], env_kwargs=e.get("env_kwargs", {}),
                       train_env_kwargs=e.get("train_env_kwargs", {}), wrapper=e.get("env_wrapper"), meta=e,
                       full=full)
    if env is not None:
        pol.check_env(env)
    return pol
