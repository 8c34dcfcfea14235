"""train.export.put_entry and agents.score --update-manifest: writers running at the same time keep each other's manifest entries.

An export reads the manifest, scores its agent for about a minute, then writes; two seeds of a group exported
side by side once lost the first one's entry to the second's write.  The entry is now put under a lock on a
re-read file: entries written by other processes meanwhile are kept, and the file is whole at every moment.
"""
import json
import multiprocessing as mp

from train.export import put_entry


def _writer(path, prefix, n):
    for i in range(n):
        put_entry(path, f"{prefix}-{i}", {"algo": "ppo", "seed": i}, {"note": "x"})


def test_an_entry_written_meanwhile_is_kept(tmp_path):
    path = tmp_path / "manifest.json"
    put_entry(path, "a", {"algo": "ppo"}, {"note": "first"})
    # another export writes "b" after this one read the file (here: between two put_entry calls)
    doc = json.loads(path.read_text())
    doc["agents"]["b"] = {"algo": "sac"}
    path.write_text(json.dumps(doc))
    put_entry(path, "c", {"algo": "td3"}, {"note": "second"})
    got = json.loads(path.read_text())
    assert sorted(got["agents"]) == ["a", "b", "c"] and got["note"] == "second"


def test_processes_writing_at_once_lose_nothing(tmp_path):
    path = tmp_path / "manifest.json"
    ctx = mp.get_context("spawn")
    procs = [ctx.Process(target=_writer, args=(str(path), p, 25)) for p in ("x", "y", "z")]
    for p in procs:
        p.start()
    for p in procs:
        p.join(60)
        assert p.exitcode == 0
    got = json.loads(path.read_text())
    assert sorted(got["agents"]) == sorted(f"{p}-{i}" for p in "xyz" for i in range(25))


def test_a_rescore_keeps_an_export_written_meanwhile(tmp_path, monkeypatch):
    """agents.score --update-manifest re-reads the manifest under the same lock: an entry exported while an agent
    was being re-scored (here: written from inside the re-score) is kept, and the re-scored entry gets its new
    check and nothing else changes; an agent removed meanwhile is an error that names it."""
    import pytest

    import agents
    from agents import score as S
    path = tmp_path / "manifest.json"
    put_entry(path, "a", {"algo": "ppo", "check": {"old": 1}, "seed": 0})

    def fake_check(pol):
        put_entry(path, "b", {"algo": "sac"})     # an export finishing while "a" is re-scored
        return {"new": 2}
    monkeypatch.setattr(agents, "load", lambda name, manifest=None: object())
    monkeypatch.setattr(S, "check", fake_check)
    assert S.update_manifest(["a"], manifest=path, checks_only=True) == 0
    got = json.loads(path.read_text())["agents"]
    assert sorted(got) == ["a", "b"] and got["a"] == {"algo": "ppo", "check": {"new": 2}, "seed": 0}

    def removing_check(pol):
        doc = json.loads(path.read_text())
        del doc["agents"]["a"]
        path.write_text(json.dumps(doc))
        return {"new": 3}
    monkeypatch.setattr(S, "check", removing_check)
    with pytest.raises(ValueError, match="agent 'a' was removed"):
        S.update_manifest(["a"], manifest=path, checks_only=True)
    assert sorted(json.loads(path.read_text())["agents"]) == ["b"]
