"""eval.tools.learning_curves: the plotted points are the logged evaluations (committed logs and a synthetic set)."""
from __future__ import annotations

import csv
import math

import numpy as np
import pytest
from scipy.stats import t as student_t

from eval.tools import learning_curves as lc

FIELDS = lc.CURVE_FIELDS


def _write(path, rows):
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS)
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k, "") for k in FIELDS})


def _raw(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _check_drawn(logs_dir, layout=True):
    """Every family's drawn mean / interval / baselines equal what the CSVs say, recomputed here (``layout``:
    passed to ``lc.draw``; its tight_layout places the axes and changes no drawn point)."""
    rows, base = lc.load_logs(logs_dir)
    curves = lc.aggregate(rows)
    assert curves
    raw = [r for p in sorted(logs_dir.glob("*/curve.csv")) for r in _raw(p)]
    import matplotlib.pyplot as plt
    raw_base = _raw(logs_dir / lc.BASELINES_CSV) if (logs_dir / lc.BASELINES_CSV).is_file() else []
    for c in curves:
        col = lc.MEASURE[c.env_id][0]
        mine = [r for r in raw if r["env_id"] == c.env_id and r["group"] == c.group]
        names = sorted({r["name"] for r in mine})
        steps = sorted(set.intersection(*({int(r["steps"]) for r in mine if r["name"] == n} for n in names)))
        y = np.array([[float(next(r[col] for r in mine if r["name"] == n and int(r["steps"]) == s)) for s in steps]
                      for n in names])
        fig, data = lc.draw(c, base, layout=layout)
        plt.close(fig)   # the report closes its figures; so does the test
        x_drawn, y_drawn = data["mean"]
        np.testing.assert_array_equal(x_drawn, steps)
        np.testing.assert_allclose(y_drawn, y.mean(axis=0), rtol=1e-12)
        if len(names) > 1:
            half = student_t.ppf(0.975, len(names) - 1) * y.std(axis=0, ddof=1) / math.sqrt(len(names))
            np.testing.assert_allclose(data["lo"][1], y.mean(axis=0) - half, rtol=1e-9, atol=1e-12)
            np.testing.assert_allclose(data["hi"][1], y.mean(axis=0) + half, rtol=1e-9, atol=1e-12)
        else:
            assert "lo" not in data
        if len(names) > 1:  # every logged point of every seed is drawn, at its own steps
            for n in names:
                pts = sorted((int(r["steps"]), float(r[col])) for r in mine if r["name"] == n)
                np.testing.assert_array_equal(data[f"seed:{n}"][0], [p[0] for p in pts])
                np.testing.assert_allclose(data[f"seed:{n}"][1], [p[1] for p in pts], rtol=1e-12)
        for b in raw_base:
            if b["env_id"] == c.env_id:
                assert data[b["name"]][1][0] == pytest.approx(float(b[col]), rel=1e-12)


def test_committed_curves_plot_the_logged_evaluations():
    if not any(lc.LOGS_DIR.glob("*/curve.csv")):
        pytest.fail(f"no committed learning-curve logs under {lc.LOGS_DIR}")
    # the 30 committed families without tight_layout (8.4 of its 11.7 CPU s, cProfile); the synthetic test below
    # draws with it, as report() does
    _check_drawn(lc.LOGS_DIR, layout=False)


def test_synthetic_curves_mean_interval_and_report(tmp_path):
    arm = lc.ARM
    ys = {"a-s0": [1.0, 0.5, 0.2], "a-s1": [2.0, 0.7, 0.1], "a-s2": [3.0, 0.9, 0.3]}
    for i, (n, y) in enumerate(ys.items()):
        _write(tmp_path / n / "curve.csv", [dict(name=n, group="a", env_id=arm, seed=i, steps=s, n_seeds=2, rms_deg=v)
                                           for s, v in zip((100, 200, 300), y)])
    # a one-seed family with an extra checkpoint: no interval
    _write(tmp_path / "b-s0" / "curve.csv", [dict(name="b-s0", group="b", env_id=lc.PEN, seed=0, steps=s, n_seeds=2,
                                                  random_balanced=v, paper_balanced=1) for s, v in ((50, 0.0), (99, 0.5))])
    _write(tmp_path / lc.BASELINES_CSV, [dict(name="arm-x", group="baseline", env_id=arm, seed=0, steps=0, n_seeds=2,
                                              rms_deg=0.04)])
    curves = {c.group: c for c in lc.aggregate(lc.load_logs(tmp_path)[0])}
    np.testing.assert_allclose(curves["a"].mean, [2.0, 0.7, 0.2])
    # mean 2, s = 1, n = 3: half width t(0.975, 2) / sqrt(3) = 4.303 / 1.732 = 2.484
    assert curves["a"].hi[0] - 2.0 == pytest.approx(2.4841, abs=1e-3)
    assert np.all(np.isnan(curves["b"].lo))
    _check_drawn(tmp_path)
    md = lc.report(tmp_path / "out", tmp_path)
    text = md.read_text()
    assert "| 300 | 0.2 |" in text and "arm-x 0.04" in text
    assert (tmp_path / "out" / "TwoLinkArmTracking_a.png").stat().st_size > 1000


def test_mixed_seed_counts_refused(tmp_path):
    _write(tmp_path / "a-s0" / "curve.csv", [dict(name="a-s0", group="a", env_id=lc.ARM, seed=0, steps=1, n_seeds=2,
                                                  rms_deg=1.0)])
    _write(tmp_path / lc.BASELINES_CSV, [dict(name="x", group="baseline", env_id=lc.ARM, seed=0, steps=0, n_seeds=5,
                                              rms_deg=1.0)])
    with pytest.raises(lc.CurveError, match="different numbers of seeds"):
        lc.report(tmp_path / "out", tmp_path)


def test_compare_two_families(tmp_path):
    """compare: both families drawn, every shared checkpoint tabled, each run's final value, Welch's test as
    scipy's ttest_ind(equal_var=False) gives it."""
    from scipy.stats import ttest_ind
    ys = {"a": {"a-s0": [3.0, 1.0], "a-s1": [2.0, 2.0], "a-s2": [4.0, 3.0]},
          "b": {"b-s0": [3.5, 2.0], "b-s1": [2.5, 3.0], "b-s2": [3.0, 4.0]}}
    for g, members in ys.items():
        for i, (n, y) in enumerate(members.items()):
            _write(tmp_path / n / "curve.csv", [dict(name=n, group=g, env_id=lc.ARM, seed=i, steps=s, n_seeds=2,
                                                     rms_deg=v) for s, v in zip((100, 200), y)])
    md = lc.compare(["a", "b"], tmp_path / "out", logs_dir=tmp_path).read_text()
    import re
    assert re.search(r"\| 200 \| 2 \[[^]]+\] \| 3 \[[^]]+\] \|", md) and "| b | b-s2 | 200 | 4 |" in md
    ref = ttest_ind([2.0, 3.0, 4.0], [1.0, 2.0, 3.0], equal_var=False)
    w = lc.welch([1.0, 2.0, 3.0], [2.0, 3.0, 4.0])
    assert w["diff"] == pytest.approx(1.0) and w["p"] == pytest.approx(ref.pvalue, rel=1e-9)
    assert w["dof"] == pytest.approx(4.0) and w["lo"] < 0 < w["hi"]
    assert f"p = {w['p']:.2g}" in md
    assert (tmp_path / "out" / "TwoLinkArmTracking_a_vs_b.png").stat().st_size > 1000
    with pytest.raises(lc.CurveError, match=r"no logged family \['c'\]"):
        lc.compare(["a", "c"], tmp_path / "out", logs_dir=tmp_path)
