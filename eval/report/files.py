"""Results files, written atomically (:mod:`envs.files`: a temporary file in the same folder, then ``os.replace``)."""
from __future__ import annotations

import csv
import io
import json
from pathlib import Path
from typing import Any

from envs.files import atomic_write, json_default, write_json_atomic

__all__ = ["write_text", "write_json", "json_default", "csv_text"]


# ------------------------------------------------------------------ atomic writes

def write_text(path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (:func:`envs.files.atomic_write`, UTF-8, line endings as given)."""
    return atomic_write(path, text)


def write_json(path, doc: Any) -> Path:
    """``doc`` as indented JSON (numpy scalars and arrays as numbers and lists; NaN refused), atomically."""
    return write_json_atomic(path, doc, indent=1, default=json_default, allow_nan=False)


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
