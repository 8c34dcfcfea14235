"""envs.files: atomic writes appear whole or not at all, with a plain file's permissions."""
from __future__ import annotations

import json
import os
import stat

import numpy as np
import pytest

from envs.files import atomic_path, atomic_write, json_default, umask, update_json_locked, write_json_atomic


def _mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


def _leftovers(folder, keep: set[str]) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name not in keep)


@pytest.fixture
def mask_027():
    """Run under umask 027 (not the usual 022, so that a hard-coded 0o644 would fail)."""
    old = os.umask(0o027)
    try:
        yield 0o027
    finally:
        os.umask(old)


def test_text_and_bytes_are_written_exactly(tmp_path):
    text = "a,b\r\nθ1 = 2°\n"              # CRLF kept as is, non-ASCII as UTF-8
    p = atomic_write(tmp_path / "t.csv", text)
    assert p == tmp_path / "t.csv"
    assert p.read_bytes() == text.encode("utf-8")
    blob = bytes(range(256)) * 3
    atomic_write(tmp_path / "b.bin", blob)
    assert (tmp_path / "b.bin").read_bytes() == blob
    atomic_write(tmp_path / "ba.bin", bytearray(b"xy"))
    assert (tmp_path / "ba.bin").read_bytes() == b"xy"
    atomic_write(tmp_path / "l1.txt", "é", encoding="latin-1")
    assert (tmp_path / "l1.txt").read_bytes() == b"\xe9"
    assert _leftovers(tmp_path, {"t.csv", "b.bin", "ba.bin", "l1.txt"}) == []


def test_overwrite_replaces_whole_file(tmp_path):
    p = tmp_path / "f.txt"
    atomic_write(p, "x" * 10_000)
    atomic_write(str(p), "short")              # str paths too; no tail of the old content survives
    assert p.read_text() == "short"
    assert _leftovers(tmp_path, {"f.txt"}) == []


def test_missing_parents_are_created(tmp_path):
    p = tmp_path / "a" / "b" / "c" / "out.json"
    write_json_atomic(p, {"k": 1})
    assert p.read_text() == '{"k": 1}\n'


def test_permissions_follow_the_umask_not_mkstemp(tmp_path, mask_027):
    assert umask() == 0o027
    atomic_write(tmp_path / "t.txt", "x")
    with atomic_path(tmp_path / "p.bin") as tmp:
        assert _mode(tmp) == 0o600                 # what mkstemp made; published with open()'s mode
        tmp.write_bytes(b"x")
    # 0o666 & ~0o027 = 0o640: neither mkstemp's 0o600 nor a fixed 0o644
    assert _mode(tmp_path / "t.txt") == 0o640
    assert _mode(tmp_path / "p.bin") == 0o640
    assert umask() == 0o027                        # reading it left it unchanged


class _Boom(RuntimeError):
    pass


def test_failure_inside_atomic_path_keeps_old_content_and_leaves_no_temp(tmp_path):
    p = tmp_path / "results.json"
    atomic_write(p, "old\n")
    seen = []
    with pytest.raises(_Boom):
        with atomic_path(p) as tmp:
            seen.append(tmp)
            assert tmp.parent == tmp_path and tmp.name.startswith(".results.json.") and tmp.suffix == ".json"
            with open(tmp, "w") as f:
                f.write("new, half wr")            # half a file ...
            raise _Boom("writer died")             # ... then the writer fails
    assert p.read_text() == "old\n"
    assert not seen[0].exists()
    assert _leftovers(tmp_path, {"results.json"}) == []


def test_failure_when_nothing_existed_leaves_nothing(tmp_path):
    with pytest.raises(KeyboardInterrupt):
        with atomic_path(tmp_path / "fig.png") as tmp:
            tmp.write_bytes(b"\x89PNG")
            raise KeyboardInterrupt
    assert _leftovers(tmp_path, set()) == []


def test_failure_while_encoding_keeps_old_content(tmp_path):
    p = tmp_path / "a.txt"
    atomic_write(p, "old")
    with pytest.raises(UnicodeEncodeError):
        atomic_write(p, "θ", encoding="ascii")
    assert p.read_text() == "old"
    assert _leftovers(tmp_path, {"a.txt"}) == []


def test_two_writers_of_one_file_get_different_temporaries(tmp_path):
    p = tmp_path / "same.txt"
    with atomic_path(p) as t1, atomic_path(p) as t2:
        assert t1 != t2
        t1.write_text("one")
        t2.write_text("two")
    assert p.read_text() == "one"                  # t1's block exits last: its file is published last
    assert _leftovers(tmp_path, {"same.txt"}) == []


@pytest.mark.parametrize("bad", [{"a": 1}, 3, None, ["x"]])
def test_bad_data_type_is_refused_by_name(tmp_path, bad):
    with pytest.raises(TypeError, match=f"not {type(bad).__name__}$"):
        atomic_write(tmp_path / "x", bad)
    assert _leftovers(tmp_path, set()) == []


def test_bad_path_is_refused(tmp_path):
    with pytest.raises(TypeError, match="not int"):
        atomic_write(3, "x")
    with pytest.raises(ValueError, match="names no file"):
        atomic_write("", "x")
    with pytest.raises(TypeError, match="sort_key"):       # json.dumps refuses the misspelt name
        write_json_atomic(tmp_path / "j.json", {}, sort_key=True)
    assert _leftovers(tmp_path, set()) == []


def test_write_json_atomic_is_json_dumps_plus_newline(tmp_path):
    doc = {"b": [1.5, 2], "a": {"z": None, "y": "θ"}}
    p = write_json_atomic(tmp_path / "d.json", doc, indent=1, sort_keys=True)
    assert p.read_text(encoding="utf-8") == json.dumps(doc, indent=1, sort_keys=True) + "\n"


def test_json_default_numpy_and_refusals(tmp_path):
    doc = {"i": np.int64(3), "f": np.float32(0.5), "a": np.arange(3), "t": (1, 2)}
    p = write_json_atomic(tmp_path / "n.json", doc, default=json_default)
    assert json.loads(p.read_text()) == {"i": 3, "f": 0.5, "a": [0, 1, 2], "t": [1, 2]}
    with pytest.raises(TypeError, match="not JSON serializable: set"):
        write_json_atomic(tmp_path / "s.json", {"s": {1}}, default=json_default)
    with pytest.raises(ValueError, match="Out of range float"):
        write_json_atomic(tmp_path / "nan.json", {"x": float("nan")}, allow_nan=False)
    assert _leftovers(tmp_path, {"n.json"}) == []


def test_atomic_path_serves_writers_that_need_a_file_name(tmp_path):
    """matplotlib picks the format from the temporary name's suffix; numpy.savez keeps it."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig = plt.figure(figsize=(1, 1))
    try:
        with atomic_path(tmp_path / "fig.png") as tmp:
            fig.savefig(tmp)
    finally:
        plt.close(fig)
    assert (tmp_path / "fig.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with atomic_path(tmp_path / "arr.npz") as tmp:
        np.savez(tmp, x=np.arange(4))
    assert np.load(tmp_path / "arr.npz")["x"].tolist() == [0, 1, 2, 3]
    assert _leftovers(tmp_path, {"fig.png", "arr.npz"}) == []


def test_update_json_locked_changes_and_refuses_by_name(tmp_path):
    """update_json_locked: applies the change to the file as it is (in place or by return), creates the file from
    a copy of ``default``, and refuses a missing file without one and a file that is not JSON, leaving it as it was."""
    p = tmp_path / "d" / "m.json"
    default = {"agents": {}}
    doc = update_json_locked(p, lambda d: d["agents"].update(a=1), default=default, sort_keys=True)
    assert doc == {"agents": {"a": 1}} and default == {"agents": {}} and json.loads(p.read_text()) == doc
    assert update_json_locked(p, lambda d: {"replaced": d["agents"]["a"] + 1}) == {"replaced": 2}
    assert json.loads(p.read_text()) == {"replaced": 2}
    with pytest.raises(FileNotFoundError, match="no such JSON file"):
        update_json_locked(tmp_path / "absent.json", lambda d: None)
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ValueError, match="bad.json: not a JSON document"):
        update_json_locked(bad, lambda d: None, default={})
    assert bad.read_text() == "{not json"
