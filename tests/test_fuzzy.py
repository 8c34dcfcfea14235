"""Nam & Yi's fuzzy reference generator (section 2.2.2, Table 2; SPEC section 2)."""
import math
import pathlib
import re

import numpy as np
import pytest

from baselines.fuzzy import TABLE2, TABLE2_ORDER, FuzzyReference, TriangularSets, rule_table

# Table 2 as SPEC section 2 prints it, transcribed independently of baselines.fuzzy:
# rows θ2 = PL, PM, PS, ZO, NS, NM, NL; columns θ1 = PL, PM, PS, ZO, NS, NM, NL.
SPEC_TABLE = """
PL | NS NS NM NL NL NS ZO
PM | NS NS NM NM NS ZO PS
PS | NM NM NM NS ZO PS PM
ZO | NM NM NS ZO PS PM PM
NS | NM NS ZO PS PS PM PM
NM | NS ZO PS PM PM PS PS
NL | ZO PS PL PL PM PS PS
"""
ORDER = ["PL", "PM", "PS", "ZO", "NS", "NM", "NL"]
SPEC_MD = pathlib.Path(__file__).resolve().parents[1] / "docs" / "SPEC.md"


def _parse(text):
    rules = {}
    for line in text.strip().splitlines():
        t2, outs = line.split("|")
        for t1, o in zip(ORDER, outs.split()):
            rules[(t1, t2.strip())] = o
    return rules


def test_rule_table_is_spec_table2():
    rules = rule_table()
    assert len(rules) == 49
    assert rules == _parse(SPEC_TABLE)
    assert list(TABLE2_ORDER) == ORDER and len(TABLE2) == 7


def test_rule_table_matches_spec_markdown():
    """Read the table straight from SPEC.md's markdown as well."""
    text = SPEC_MD.read_text(encoding="utf-8")
    rows = re.findall(r"^\s*\|\s*(PL|PM|PS|ZO|NS|NM|NL)\s*\|((?:\s*(?:PL|PM|PS|ZO|NS|NM|NL)\s*\|){7})\s*$",
                      text, flags=re.M)
    assert len(rows) == 7
    parsed = {}
    for t2, rest in rows:
        for t1, o in zip(ORDER, [c.strip() for c in rest.split("|") if c.strip()]):
            parsed[(t1, t2)] = o
    assert parsed == rule_table()


def test_table_odd_symmetry_has_one_exception():
    """Table 2 is odd, (θ1, θ2) -> −(−θ1, −θ2), except one pair: (PS, PS) -> NM but (NS, NS) -> PS.

    A transcription check: a mistyped entry would break the symmetry elsewhere.
    The exception is the paper's (SPEC keeps it); it makes the surface not exactly odd.
    """
    neg = {"NL": "PL", "NM": "PM", "NS": "PS", "ZO": "ZO", "PS": "NS", "PM": "NM", "PL": "NL"}
    rules = rule_table()
    broken = sorted({tuple(sorted([(a, b), (neg[a], neg[b])])) for (a, b), o in rules.items()
                     if rules[(neg[a], neg[b])] != neg[o]})
    assert broken == [(("NS", "NS"), ("PS", "PS"))]
    f = FuzzyReference()
    rng = np.random.default_rng(0)
    # where neither (PS, PS) nor (NS, NS) fires, the surface is odd
    for a, b in rng.uniform(-1, 1, size=(200, 2)) * np.radians([12.0, 30.0]):
        fired = {(r[0], r[1]) for r in f.fired(a, b)} | {(r[0], r[1]) for r in f.fired(-a, -b)}
        if not fired & {("PS", "PS"), ("NS", "NS")}:
            assert f(-a, -b) == pytest.approx(-f(a, b), abs=1e-12)


@pytest.mark.parametrize("defuzz", ["centroid", "weighted"])
def test_output_bounded_and_at_most_four_rules(defuzz):
    f = FuzzyReference(defuzz=defuzz)
    lim = math.radians(25.0)  # the output universe half-width (default)
    rng = np.random.default_rng(1)
    pts = rng.uniform(-1.5, 1.5, size=(3000, 2)) * np.radians([10.0, 25.0])  # beyond the universes too
    outs = np.array([f(a, b) for a, b in pts])
    assert np.all(np.abs(outs) <= lim + 1e-12)
    # the surface reaches its bound: (ZO, PL) -> NL alone at θ1 = 0, θ2 = +25° (an isosceles NL set)
    # (centroid on an 801-point grid 0.075° apart: measured error 2.2e-6 rad)
    assert f(0.0, math.radians(25.0)) == pytest.approx(-lim, abs=1e-4)
    counts = [len(f.fired(a, b)) for a, b in pts[:1000]]
    assert 1 <= min(counts) and max(counts) <= 4
    assert max(counts) == 4  # generic points fire exactly four rules
    assert len(f.fired(0.0, 0.0)) == 1  # a set centre fires one rule
    assert sum(w for *_, w in f.fired(0.03, -0.1)) > 0


@pytest.mark.parametrize("defuzz", ["centroid", "weighted"])
def test_output_continuous(defuzz):
    """Dense sweeps along both inputs: the largest step shrinks with the sweep step (no jumps).

    Measured (centroid, 2001 points): largest jump 0.39° (θ2 swept in 0.025° steps
    near the universe edge, where an outer set's clipped area grows from zero:
    a slope of about 16°/°); 0.16° for θ1 in 0.01° steps.  Bound 0.5°; with twice
    the points the largest jump halves (measured ratio 0.50-0.51).  The sweeps go through
    :meth:`FuzzyReference.rows`, first asserted equal to the scalar call bit for bit on 101 points.
    """
    f = FuzzyReference(defuzz=defuzz)
    a, b = np.radians(np.linspace(-10.0, 10.0, 101)), np.radians(np.linspace(25.0, -25.0, 101))
    assert np.array_equal(f.rows(a, b), [f(x, y) for x, y in zip(a, b)])   # the batch form is the scalar call
    jumps = {}
    for n in (2001, 4001):
        worst = 0.0
        for fixed in np.radians([-20.0, -7.0, 0.0, 3.3, 16.0]):
            x = np.linspace(-math.radians(10.0), math.radians(10.0), n)
            y = np.degrees(f.rows(x, np.full(n, fixed)))
            worst = max(worst, np.max(np.abs(np.diff(y))))
        for fixed in np.radians([-8.0, -2.5, 0.0, 4.0, 9.0]):
            x = np.linspace(-math.radians(25.0), math.radians(25.0), n)
            y = np.degrees(f.rows(np.full(n, fixed), x))
            worst = max(worst, np.max(np.abs(np.diff(y))))
        jumps[n] = worst
    assert jumps[2001] < 0.5
    assert jumps[4001] < 0.65 * jumps[2001]  # halving the step about halves the largest jump


def test_sets_partition_of_unity_and_denser_at_sides():
    s = TriangularSets(1.0)
    x = np.linspace(-1, 1, 1001)
    mu = s.membership(x)
    assert np.allclose(mu.sum(axis=1), 1.0)
    spacing = np.diff(s.centres)
    assert spacing[0] < spacing[1] < spacing[2]  # NL-NM < NM-NS < NS-ZO: denser towards the sides


def test_bad_arguments():
    with pytest.raises(ValueError, match="defuzz"):
        FuzzyReference(defuzz="max")
    with pytest.raises(ValueError, match="theta2_range_deg"):
        FuzzyReference(theta2_range_deg=-1)
    with pytest.raises(ValueError, match="half_centres"):
        TriangularSets(1.0, (0.8, 0.5, 1.0))


def test_paper_start_is_pl_nl():
    """The paper calls its start (θ1 = 100°, θ2 = −25°) "(PL, NL)": the default universes put it there."""
    f = FuzzyReference()
    fired = f.fired(math.radians(10.0), math.radians(-25.0))
    assert [(a, b, o) for a, b, o, _ in fired] == [("PL", "NL", "ZO")]
    assert fired[0][3] == pytest.approx(1.0)
    assert f(math.radians(10.0), math.radians(-25.0)) == pytest.approx(0.0, abs=1e-12)
