"""Merged leaderboards (eval.report.merge, ``python -m eval.tools.leaderboard A B --save-inputs F``).

The claim that makes a merge worth having: a controller's records do not depend on which other
controllers ran beside it, so the leaderboard of two runs merged equals that of one run of all their
controllers, number for number.  Checked on real robustness runs (one episode per condition, the arm:
two baselines and a committed agent, run apart and together), then on the committed leaderboard test
file split in two; and every disagreement a merge must refuse is refused by name.
"""
import copy
import json

import pytest

from eval.report import leaderboard as L
from eval.report.merge import MergeError, merge
from tests.cli import ROOT, eval_here, run_here

DATA = ROOT / "tests" / "data" / "leaderboard_results.json"
AGENT = "ppo-tuned-arm-s0"


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Robustness runs, one episode per condition: arm-mvc alone, arm-ecc and an agent, and all three."""
    d = tmp_path_factory.mktemp("merge")
    out = {}
    for key, ctrls in (("a", ["arm-mvc"]), ("b", ["arm-ecc", AGENT]), ("joint", ["arm-mvc", "arm-ecc", AGENT])):
        p = eval_here("--suite", "robustness", "--episodes", 1, "--controllers", *ctrls, "--out", d / key,
                      "--workers", 1, "--no-plots", "--quiet")
        assert p.returncode == 0, p.stderr[-3000:]
        out[key] = d / key / "results.json"
    out["dir"] = d
    return out


def _part(doc, keep):
    o = copy.deepcopy(doc)
    o["records"] = [r for r in o["records"] if r["controller"] in keep]
    o["controllers"] = {t: [u for u in us if u["key"] in keep] for t, us in o["controllers"].items()}
    return o


@pytest.mark.full   # three real robustness runs (their fixture about 20 s); the merge itself: the committed file's tests below
def test_two_runs_merged_give_the_joint_runs_leaderboard(runs):
    docs = {k: json.loads(runs[k].read_text()) for k in ("a", "b", "joint")}
    m = merge([("a", docs["a"]), ("b", docs["b"])])
    assert L.markdown(L.tables(m)) == L.markdown(L.tables(docs["joint"]))
    # the records themselves, not only the tables: per-episode values equal to the inputs' 6 digits
    joint = L.inputs(docs["joint"])["records"]
    assert sorted(json.dumps(r, sort_keys=True) for r in m["records"]) == sorted(json.dumps(r, sort_keys=True) for r in joint)
    assert [s["controllers"] for s in m["merged_from"]] == [{"TwoLinkArmTracking-v0": ["arm-mvc"]},
                                                              {"TwoLinkArmTracking-v0": ["arm-ecc", AGENT]}]
    assert "git" not in m and "timing" not in m
    tab = L.tables(m)[0]
    assert tab["best_classical"] in ("arm-mvc", "arm-ecc")
    assert {x["controller"] for x in tab["rows"]} == {"arm-mvc", "arm-ecc", AGENT}


@pytest.mark.full   # three real robustness runs (their fixture about 20 s); the merge itself: the committed file's tests below
def test_the_tool_merges_and_check_reads_the_merged_file(runs, tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text("# x\n\n<!-- leaderboard:begin results=none -->\n<!-- leaderboard:end -->\n")
    saved = tmp_path / "merged.json"
    p = run_here("eval.tools.leaderboard", runs["a"], runs["b"], "--save-inputs", saved, "--readme", readme,
                 "--docs", tmp_path / "lb.md")
    assert p.returncode == 0, p.stderr
    text = readme.read_text()
    assert "merged from 2 runs: started" in text and "(arm-mvc)" in text and f"(arm-ecc, {AGENT})" in text
    assert "merged from 2 runs" in (tmp_path / "lb.md").read_text()
    path, bad = L.check_block(text, lambda q: json.loads(open(q).read()))
    assert bad is None and path == str(saved)
    # without --save-inputs there is no one file for the README to name
    p = run_here("eval.tools.leaderboard", runs["a"], runs["b"], "--readme", readme, "--docs", tmp_path / "lb.md")
    assert p.returncode == 2 and "needs --save-inputs" in p.stderr
    # the same run twice: its controller would come from two runs
    p = run_here("eval.tools.leaderboard", runs["a"], runs["a"], "--save-inputs", tmp_path / "m2.json",
                 "--readme", readme, "--docs", tmp_path / "lb.md")
    assert p.returncode == 2 and "'arm-mvc'" in p.stderr and "is in both" in p.stderr
    assert not (tmp_path / "m2.json").exists()


@pytest.fixture(scope="module")
def committed():
    return json.loads(DATA.read_text())


def test_the_committed_file_split_and_merged_gives_its_leaderboard(committed):
    a, b = {"arm-mvc", "arm-ecc", "dip-sfc", "dip-hybrid"}, {"ppo-res", "sac", "ppo-rand"}
    m = merge([("a", _part(committed, a)), ("b", _part(committed, b))])
    assert L.markdown(L.tables(m)) == L.markdown(L.tables(committed))
    # merging a merge: three runs, in any grouping, give the same tables
    m3 = merge([("ab", merge([("a", _part(committed, {"arm-mvc", "dip-sfc"})),
                              ("b", _part(committed, {"arm-ecc", "dip-hybrid"}))])),
                ("c", _part(committed, b))])
    assert L.markdown(L.tables(m3)) == L.markdown(L.tables(committed))
    assert len(m3["merged_from"]) == 3
    assert L.provenance(m3).startswith("merged from 3 runs: started 2026-12-18T03:33:57+00:00, commit `9ed270f21111` "
                                       "(dip-sfc, arm-mvc)")


@pytest.mark.parametrize("spoil, message", [
    (lambda d: d.update(versions=dict(d["versions"], numpy="1.0")), "versions (numpy"),
    (lambda d: d.update(suite="paper"), "differ in suite"),
    (lambda d: d.update(arm_success=dict(d["arm_success"], factor=3.0)), "differ in arm_success"),
    (lambda d: d.update(generalization=dict(d["generalization"], **{"TwoLinkArmTracking-v0": "no split: x"})),
     "split TwoLinkArmTracking-v0 differently"),
    (lambda d: [r.update(eval_seeds=[7]) for r in d["records"] if r["condition"]["name"] == "amp-2x"],
     "condition 'amp-2x' (eval_seeds)"),
    (lambda d: [r["condition"].update(inside=not r["condition"]["inside"]) for r in d["records"]
                if r["condition"]["name"] == "nominal"], "condition 'nominal' (inside)"),
    (lambda d: d.update(records=[r for r in d["records"] if r["condition"]["name"] != "nominal"]),
     "conditions only in base: ['nominal']"),
])
def test_runs_that_disagree_are_refused_by_name(committed, spoil, message):
    base = _part(committed, {"arm-mvc", "arm-ecc", "dip-sfc", "dip-hybrid"})
    add = _part(committed, {"ppo-res", "sac", "ppo-rand"})
    spoil(add)
    with pytest.raises(MergeError) as e:
        merge([("base", base), ("added", add)])
    assert message in str(e.value), str(e.value)


def test_a_controller_in_two_runs_and_a_single_run_are_refused(committed):
    base = _part(committed, {"arm-mvc", "dip-sfc"})
    with pytest.raises(MergeError, match="'arm-mvc' .* is in both base and added"):
        merge([("base", base), ("added", _part(committed, {"arm-mvc", "sac"}))])
    with pytest.raises(MergeError, match="at least two runs"):
        merge([("base", base)])
