"""Finished jobs kept on disk while a run lasts, so that an interrupted ``python -m eval`` resumes.

``python -m eval`` writes each job's episode results to ``OUT/partial/`` the moment the job ends
(:meth:`Journal.save`, atomically).  If the run stops before results.json is written (Ctrl-C, a
killed process, a job that failed after its retries, a machine that went down), the same command
again finds those files (:meth:`Journal.load`) and runs only the jobs that are missing; the numbers
are the same as an uninterrupted run's, since every job is self-contained and seeded.  Once
results.json and the report are written the folder is removed (:meth:`Journal.clear`).

A saved job is reused only when its **fingerprint** matches: the job itself (controller, env id,
every episode's seed and env kwargs, the agent manifests named), the project's code and data
(every file of ``envs/``, ``baselines/`` and ``eval/``, the ``.py`` files of ``agents/`` and the
committed agent manifest, :func:`code_digest`), the user manifests' bytes, and what a controller
string names outside the project (a plug-in's file, a training run folder's files by size and
modification time).  A changed argument, a changed controller or an edit to the code therefore
runs the job again; a file that fails its own sha256 (a torn or foreign file) is ignored with a note.

Each file is ``<sha256 of the payload, hex>\\n<payload>``, the payload a pickle of
``{"fingerprint", "results", "seconds"}``: the digest is checked before anything is unpickled.
"""
from __future__ import annotations

import hashlib
import json
import pickle
import shutil
import sys
from pathlib import Path
from typing import Iterable, Sequence

from envs.files import atomic_write

__all__ = ["Journal", "PARTIAL_DIR", "code_digest", "job_fingerprint"]

#: the folder of ``--out`` holding an unfinished run's finished jobs
PARTIAL_DIR = "partial"
ROOT = Path(__file__).resolve().parents[2]
_SKIP = ("__pycache__",)


def _files(root: Path, pattern: str) -> Iterable[Path]:
    return (p for p in sorted(root.rglob(pattern)) if p.is_file() and not any(s in p.parts for s in _SKIP))


def code_digest(root: Path = ROOT) -> str:
    """sha256 over the project's evaluation code and data: every file of envs/, baselines/, eval/ (but
    bytecode), the ``.py`` files of agents/ and the committed manifest (its sha256s cover the agents' files)."""
    h = hashlib.sha256()
    paths = [p for pkg in ("envs", "baselines", "eval") for p in _files(root / pkg, "*")]
    paths += list(_files(root / "agents", "*.py")) + [root / "agents" / "trained" / "manifest.json"]
    for p in paths:
        if p.is_file():
            h.update(str(p.relative_to(root)).encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()


def _outside(controller: str) -> list:
    """What a controller string names outside the project, as something to hash: a plug-in's source file
    (``file.py:function`` or a module imported from outside the checkout), a run folder's files by
    (name, size, mtime)."""
    target = controller.rpartition(":")[0] if ":" in controller else controller
    p = Path(target)
    if p.is_dir():
        return [[str(q.relative_to(p)), q.stat().st_size, q.stat().st_mtime_ns] for q in _files(p, "*")]
    if target.endswith(".py") and p.is_file():
        return [hashlib.sha256(p.read_bytes()).hexdigest()]
    mod = sys.modules.get(target)
    f = getattr(mod, "__file__", None)
    if f and ROOT not in Path(f).resolve().parents:
        return [hashlib.sha256(Path(f).read_bytes()).hexdigest()]
    return []


def job_fingerprint(job: dict, code: str) -> str:
    """The sha256 that decides whether a saved job stands for ``job`` (see the module docstring)."""
    spec = {k: v for k, v in job.items() if k not in ("id", "_test_kill")}
    mans = job.get("manifest") or []
    mans = [mans] if isinstance(mans, (str, Path)) else list(mans)
    doc = {"job": spec, "code": code, "outside": _outside(str(job["controller"])),
           "manifests": [hashlib.sha256(Path(m).read_bytes()).hexdigest() if Path(m).is_file() else str(m)
                         for m in mans]}
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()


class Journal:
    """The finished jobs of one run in ``out/partial`` (see the module docstring).

    Parameters
    ----------
    out : the run's ``--out`` folder.
    jobs : the run's jobs (:func:`eval.run.plan.plan`); their fingerprints are computed here.
    """

    def __init__(self, out, jobs: Sequence[dict], code: str | None = None):
        self.dir = Path(out) / PARTIAL_DIR
        code = code_digest() if code is None else code
        self.fingerprints = {j["id"]: job_fingerprint(j, code) for j in jobs}
        self.notes: list[str] = []

    def _path(self, jid: int) -> Path:
        return self.dir / f"job-{self.fingerprints[jid][:32]}.pkl"

    def load(self) -> dict[int, tuple[list[dict], float]]:
        """``{job id: (results, seconds)}`` of the jobs a former run of the same jobs finished."""
        out = {}
        if not self.dir.is_dir():
            return out
        for jid, fp in self.fingerprints.items():
            p = self._path(jid)
            if not p.is_file():
                continue
            raw = p.read_bytes()
            head, _, payload = raw.partition(b"\n")
            if hashlib.sha256(payload).hexdigest().encode() != head:
                self.notes.append(f"{p}: its sha256 does not match its contents; the job runs again")
                continue
            doc = pickle.loads(payload)
            if doc.get("fingerprint") != fp:
                continue
            out[jid] = (doc["results"], float(doc["seconds"]))
        return out

    def save(self, job: dict, results: list[dict], seconds: float) -> None:
        """Keep one finished job (atomically: a file is whole or absent)."""
        payload = pickle.dumps({"fingerprint": self.fingerprints[job["id"]], "results": results,
                                "seconds": float(seconds)}, protocol=pickle.HIGHEST_PROTOCOL)
        atomic_write(self._path(job["id"]), hashlib.sha256(payload).hexdigest().encode() + b"\n" + payload)

    def clear(self) -> None:
        """Remove the folder (the run's results.json now holds everything)."""
        shutil.rmtree(self.dir, ignore_errors=True)
