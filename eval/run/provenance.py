"""What produced a results.json: package versions, the git commit, the host and the executor."""
from __future__ import annotations

import os
import platform
import socket
import subprocess
from pathlib import Path
from typing import Any

__all__ = ["versions", "git_info", "host_info"]


def versions() -> dict[str, str]:
    """Python's and the installed distributions' versions (read from metadata, nothing imported)."""
    from importlib import metadata
    out = {"python": platform.python_version()}
    for dist in ("numpy", "gymnasium", "stable-baselines3", "torch", "pybullet", "scipy", "control",
                 "matplotlib", "imageio", "ray"):
        try:
            out[dist.replace("-", "_")] = metadata.version(dist)
        except metadata.PackageNotFoundError:  # pragma: no cover
            out[dist.replace("-", "_")] = "missing"
    return out


def git_info() -> dict[str, Any]:
    """The repository's HEAD commit and whether tracked files differ from it."""
    root = Path(__file__).resolve().parents[2]
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True,
                                timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root,
                               capture_output=True, text=True, timeout=10).stdout.strip() != ""
        return {"commit": commit or None, "dirty": dirty}
    except Exception:  # pragma: no cover
        return {"commit": None, "dirty": None}


def host_info() -> dict[str, Any]:
    """The machine the command ran on (the driver's, for a Ray cluster)."""
    return {"hostname": socket.gethostname(), "platform": platform.platform(), "cpus": os.cpu_count()}
