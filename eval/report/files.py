"""Results files, written atomically: a temporary file in the same folder, then ``os.replace``."""
from __future__ import annotations

import csv
import io
import json
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["publish", "write_text", "write_json", "json_default", "csv_text"]


# ------------------------------------------------------------------ atomic writes

def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def publish(tmp: str, path) -> None:
    """chmod the temporary file to what a plain open() would have made (mkstemp makes 0600), then os.replace."""
    os.chmod(tmp, 0o666 & ~_umask())
    os.replace(tmp, path)


def write_text(path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (temporary file in the same folder, then os.replace)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix="." + path.name, suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as f:
            f.write(text)
        publish(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    return path


def json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, tuple):
        return list(o)
    raise TypeError(f"not JSON serializable: {type(o).__name__}")


def write_json(path, doc: Any) -> Path:
    """``doc`` as indented JSON (numpy scalars and arrays as numbers and lists; NaN refused), atomically."""
    return write_text(path, json.dumps(doc, indent=1, default=json_default, allow_nan=False) + "\n")


# ------------------------------------------------------------------ CSV
def csv_text(records: list[dict]) -> str:
    """One row per record; per metric three columns (mean, ci_low, ci_high)."""
    metric_names: list[str] = []
    for r in records:
        for k in r["metrics"]:
            if k not in metric_names:
                metric_names.append(k)
    head = ["task", "scenario", "controller", "kind", "condition", "condition_kwargs", "episodes", "members", "engine",
            "training_engine"]
    cols = head + [f"{m}_{s}" for m in metric_names for s in ("mean", "ci_low", "ci_high")]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in records:
        row = [r["task"], r["scenario"], r["controller"], r["kind"], r["condition"]["name"],
               json.dumps(r["condition"]["kwargs"], sort_keys=True, default=json_default), r["episodes"],
               " ".join(r["members"]), r.get("engine", "pybullet"), " ".join(r.get("training_engine", []))]
        for m in metric_names:
            v = r["metrics"].get(m)
            row += ["" if v is None else repr(float(v[s])) for s in ("mean", "ci_low", "ci_high")]
        w.writerow(row)
    return buf.getvalue()
