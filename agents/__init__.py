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

**Security**: loading a stable-baselines3 zip or a VecNormalize pickle executes
pickled code.  :func:`load` first checks every file's sha256 against the
manifest and refuses (ValueError) on an unknown name, a missing file or a
mismatch, before unpickling anything.  Only load files you trust.

This package imports ``envs`` and, for the residual agents' priors, ``baselines`` (never ``train`` or ``eval``).
"""
from __future__ import annotations

import json
from pathlib import Path

from .policy import INTERFACE_KEYS, Policy, build_policy, load_run, sha256_of  # noqa: F401

TRAINED_DIR = Path(__file__).resolve().parent / "trained"
MANIFEST = TRAINED_DIR / "manifest.json"
ENV_SHORT = {"DoublePendulumBalance-v0": "dip", "TwoLinkArmTracking-v0": "arm"}


def read_manifest(manifest: str | Path | None = None) -> dict:
    """The manifest as a dict (``{"agents": {name: entry}, "eval_seeds": {...}}``)."""
    path = Path(manifest) if manifest is not None else MANIFEST
    if not path.is_file():
        return {"agents": {}}
    try:
        with open(path) as f:
            doc = json.load(f)
    except (OSError, json.JSONDecodeError) as e:
        raise ValueError(f"cannot read agent manifest {path}: {e}") from e
    if not isinstance(doc, dict) or not isinstance(doc.get("agents"), dict):
        raise ValueError(f"agent manifest {path} has no 'agents' mapping")
    return doc


def names(env_id: str | None = None, manifest: str | Path | None = None) -> list[str]:
    """Names of the committed agents (e.g. ``"ppo-dip-s0"``), optionally for one env id."""
    agents = read_manifest(manifest)["agents"]
    return sorted(n for n, e in agents.items() if env_id is None or e["env_id"] == env_id)


def groups(env_id: str | None = None, manifest: str | Path | None = None) -> dict[str, list[str]]:
    """Agents grouped by family, one entry per training seed: ``{"ppo": [...], "ppo-res": [...], "sac": [...]}``.

    A family is the manifest entry's ``group``: the algorithm for plain agents,
    ``<algo>-res`` for residual agents whose policy adds to a model-based prior
    (:class:`agents.wrappers.ArmComputedTorque`, :class:`agents.wrappers.PendulumStateFeedback`).

    With ``env_id=None`` the groups span both envs; pass an env id to compare on one task.
    """
    agents = read_manifest(manifest)["agents"]
    out: dict[str, list[str]] = {}
    for n in names(env_id, manifest):
        out.setdefault(agents[n].get("group", agents[n]["algo"]), []).append(n)
    return {k: sorted(v, key=lambda n: agents[n]["seed"]) for k, v in sorted(out.items())}


def entry(name: str, manifest: str | Path | None = None) -> dict:
    """The manifest entry of one agent (ValueError for an unknown name)."""
    agents = read_manifest(manifest)["agents"]
    if name not in agents:
        raise ValueError(f"unknown agent {name!r}; committed agents: {sorted(agents)}")
    return agents[name]


def verify(name: str, manifest: str | Path | None = None) -> dict[str, Path]:
    """Check an agent's files against the manifest; return ``{role: path}``.

    Raises
    ------
    ValueError
        Unknown name, a file missing, or a sha256 that differs from the manifest's.
    """
    e = entry(name, manifest)
    base = (Path(manifest) if manifest is not None else MANIFEST).parent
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


def load(name: str, env=None, manifest: str | Path | None = None) -> Policy:
    """Load committed agent ``name`` after checking its files' sha256 against the manifest.

    Parameters
    ----------
    name : an entry of :func:`names`.
    env : optional env; if given, checked to be the agent's task at its control rate.
    manifest : path of an alternative manifest (tests); files are relative to its folder.
    """
    paths = verify(name, manifest)  # before anything is unpickled
    e = entry(name, manifest)
    pol = build_policy(paths["model"], paths.get("vecnormalize"), name=name, algo=e["algo"], seed=e["seed"],
                       env_id=e["env_id"], env_kwargs=e.get("env_kwargs", {}),
                       train_env_kwargs=e.get("train_env_kwargs", {}), wrapper=e.get("env_wrapper"), meta=e)
    if env is not None:
        pol.check_env(env)
    return pol
