"""The pendulum's plant errors against the paper's gain (eval.tools.plant_margins, baselines.design).

Numbers measured with ``python -m eval.tools.plant_margins`` (docs/pure-agents.md, "Why lengths"): the paper's
gain has its four poles at -7.5 on the nominal plant and loses stability on the four link-1 and link-2 length
errors (+1.41 to +17.88 1/s); no static gain in ± 10 × the paper's holds the nominal plant with both of link
1's or of link 2's length errors (the search's best +2.03 and +1.11), while one holds the nominal plant with
one of them (-1.93 with the test's budget, the group search's: maxiter 60, popsize 10).
"""
import numpy as np
import pytest

from baselines.design import common_gain_search, pendulum_linearization, pendulum_sfc_gain, spectral_abscissa
from eval.tools import plant_margins as pm
from tests.cli import run_here


@pytest.fixture(scope="module")
def lengths():
    conds = {c["name"]: c for c in pm.conditions(["lengths"])}
    lin, K0 = {}, None
    for name, c in conds.items():
        env = pm.make_env(pm.PENDULUM_ID, dict(c["kwargs"], engine="analytic"))      # as pm's own _params
        u = env.unwrapped
        lin[name] = pendulum_linearization(u.plant_params, 0.0)
        if name == "nominal":
            K0 = pendulum_sfc_gain(u.nominal_params, 0.0).ravel()
        env.close()
    return conds, lin, K0


@pytest.fixture(scope="module")
def link1_groups():
    """:func:`eval.tools.plant_margins.group_search` over the nominal plant and link 1's two length errors
    (maxiter 60, popsize 10), shared by the two tests below: its row of the nominal plant with link 1 x 1.25
    (-1.93) is the certificate test_one_gain_holds_one_length_error_but_not_both searched for on its own
    before (the same plants and box, maxiter 100 and popsize 15: -2.14)."""
    conds = [c for c in pm.conditions(["lengths"]) if c["name"] in ("nominal", "length1-x0.75", "length1-x1.25")]
    return pm.group_search(conds, maxiter=60, popsize=10)


def test_the_conditions_are_the_suites(lengths):
    conds, _, _ = lengths
    assert list(conds) == ["nominal", "length1-x0.75", "length1-x1.25", "length2-x0.75", "length2-x1.25",
                           "length3-x0.75", "length3-x1.25"]
    assert conds["length1-x1.25"]["kwargs"]["plant_error"] == {"l1": 1.25, "lc1": 1.25, "I1": 1.5625}
    assert conds["nominal"]["kwargs"]["start"] == "random"     # the scenario's base is merged in


def test_paper_gain_margins_on_the_length_errors(lengths):
    conds, _, _ = lengths
    m = {n: pm.margins(c) for n, c in conds.items()}
    # four poles at -lambda (a 4-fold pole: numerically perturbed by about eps ** (1/4))
    assert m["nominal"]["paper_gain"] == pytest.approx(-7.5, abs=0.02)
    assert all(r["plant_gain"] == pytest.approx(-7.5, abs=0.02) for r in m.values())
    for n in ("length1-x0.75", "length1-x1.25", "length2-x0.75", "length2-x1.25"):
        assert m[n]["paper_gain"] > 1.0, n               # measured +2.53, +16.28, +17.88, +1.41
    assert m["length1-x1.25"]["paper_gain"] == pytest.approx(16.28, abs=0.05)
    for n in ("length3-x0.75", "length3-x1.25"):
        assert m[n]["paper_gain"] < -2.0, n              # measured -2.20, -2.33


def test_one_gain_holds_one_length_error_but_not_both(lengths, link1_groups):
    _, lin, K0 = lengths
    box = [(-10 * abs(k), 10 * abs(k)) for k in K0]
    one = next(r for r in link1_groups if r["set"] == "all but length1-x0.75")     # the box above, ± 10 x |K0|
    assert one["plants"] == ["nominal", "length1-x1.25"]
    K, worst = np.array(one["gain"]), one["worst_abscissa"]
    assert worst < -1.0                                  # measured -1.93: a certificate, checked directly
    assert max(spectral_abscissa(*lin[n], K) for n in ("nominal", "length1-x1.25")) == pytest.approx(worst)
    _, worst = common_gain_search([lin["nominal"], lin["length2-x0.75"], lin["length2-x1.25"]], box,
                                  maxiter=100, popsize=15)
    assert worst > 0.8                                   # measured +1.11 (link 1's: the next test)


def test_knowing_the_plant_restores_the_balance_near_upright(lengths):
    """dip-sfc on link 1 x 1.25 from near upright, the first 4 evaluation seeds, in 5 s episodes (the suite's
    are 20 s; with 5 s the judged window is the whole episode): the verdicts are those of 20 s episodes, seed
    for seed (measured on the first ten seeds: 0/10 and 7/10 either way).  On 20 s the nominal model's
    episodes leave the balance (the stop or a fall) within 0.25 s, the plant model's three failures within
    0.14 s, and its held episodes never come near the stop nor fall in the 20 s.  The two rollouts: about 6
    CPU s on 20 s, 1.3 on 5 s."""
    conds, _, _ = lengths
    c = conds["length1-x1.25"]
    r = pm.episodes(dict(c, kwargs=dict(c["kwargs"], episode_s=5.0)), 4, start_deg=(1.0, 2.0))
    assert r["nominal_model"] == 0                       # the loop is unstable (+16.3 1/s): no episode holds
    assert r["plant_model"] >= 2                         # measured 2/4 (7/10 on the first ten seeds)


def test_bad_arguments_are_refused_by_name():
    with pytest.raises(ValueError, match="B needs 4 rows"):
        spectral_abscissa(np.eye(4), np.ones(3), np.ones(4))
    with pytest.raises(ValueError, match="bounds: 4 intervals"):
        common_gain_search([(np.eye(4), np.ones(4))], [(-1, 1)] * 3)
    with pytest.raises(ValueError, match="at least one"):
        common_gain_search([], [(-1, 1)] * 4)
    with pytest.raises(pm.PlantMarginsError, match="'friction'"):
        pm.conditions(["friction"])
    r = run_here("eval.tools.plant_margins", "--episodes", "-1")
    assert r.returncode == 2 and "--episodes must be in [0, 100]" in r.stderr
    r = run_here("eval.tools.plant_margins", "--criteria", "noise", "--episodes", "0")
    assert r.returncode == 2 and "not plant-error criteria" in r.stderr


def test_every_controller_of_the_leaderboard_fails_link_1_and_2_lengths():
    """The claim of docs/pure-agents.md ("Why lengths"), read from the committed leaderboard run: every
    controller that does not identify the plant fails all four; the one that does (dip-hybrid-adaptive,
    "Identifying the plant") holds link 2 × 1.25 in every episode and link 1 × 0.75 in none, and the residuals
    over it ("Over the adaptive baseline": agents whose BaselinePrior is dip-hybrid-adaptive, its switching design
    or, in ppo-res-hist-1f-id, the gain designed on its identified candidate) hold part of every one of the four,
    link 1 × 0.75 included; ppo-res-hist-1f-id-floor (the same prior, the network keeping a share near upright)
    holds three of them, link 2 × 0.75 in no episode.  sac-hist-1f-id, whose input holds the identified plant but
    which has no prior, fails all four like the agents that do not identify it ("The identified plant as a pure
    agent's input")."""
    import agents
    from agents.policy import baseline_prior   # a spec's BaselinePrior kwargs, its defaults filled in (or None)

    names = [c["name"] for c in pm.conditions(["lengths"])]
    table = pm.results_table("docs/data/leaderboard-robustness.json", names)
    assert len(table) >= 10 and "dip-hybrid-predicted" in table
    over_adaptive = {g for g, members in agents.groups().items()
                     if (baseline_prior(agents.entry(members[0])["env_wrapper"]) or {}).get("controller")
                     == "dip-hybrid-adaptive"}
    assert {"ppo-res-adaptive-1f-mix", "ppo-res-adaptive-1f-50hz", "ppo-res-hist-1f-id", "ppo-res-hist-1f-id-floor"} \
        <= over_adaptive and "sac-hist-1f-id" not in over_adaptive
    four = ("length1-x0.75", "length1-x1.25", "length2-x0.75", "length2-x1.25")
    all_four = {"ppo-res-adaptive-1f-mix", "ppo-res-adaptive-1f-50hz", "ppo-res-hist-1f-id"}
    for ctrl, row in table.items():
        if ctrl in all_four:
            assert all(row[n] > 0.0 for n in four), ctrl
        elif ctrl in over_adaptive:
            assert sum(row[n] > 0.0 for n in four) >= 3, ctrl
        elif ctrl != "dip-hybrid-adaptive":
            assert all(row[n] == 0.0 for n in four), ctrl
    ada = table["dip-hybrid-adaptive"]
    assert ada["length2-x1.25"] == 1.0 and ada["length1-x0.75"] == 0.0 and 0 < ada["length1-x1.25"] < 0.5
    assert max(row["length3-x0.75"] for row in table.values()) == 1.0
    with pytest.raises(pm.PlantMarginsError, match="no pendulum record"):
        pm.results_table("docs/data/leaderboard-robustness.json", ["no-such-condition"])
    r = run_here("eval.tools.plant_margins", "--episodes", "0", "--results", "/nonexistent.json")
    assert r.returncode == 2 and "not a readable results.json" in r.stderr


def test_group_search_reports_the_largest_held_subsets(link1_groups):
    rows = link1_groups
    got = {r["set"]: r["worst_abscissa"] for r in rows}
    assert list(got) == ["length1, both errors", "all", "all but length1-x0.75", "all but length1-x1.25"]
    assert got["all"] > 1.0 and got["all but length1-x0.75"] < 0 and got["all but length1-x1.25"] < 0
    assert rows[-1]["plants"] == ["nominal", "length1-x0.75"]


def test_where_the_paper_gain_holds_one_link():
    """Walked out from 1 in steps of 0.01: link 1's length within x 0.91-1.07 (measured; the shipped ranges
    draw [0.7, 1.1]), link 1's mass within x 0.80-1.26 (so x 0.75 is outside, as its +0.57 1/s says)."""
    assert pm.stable_interval("lengths", 1) == (0.91, 1.07)
    assert pm.stable_interval("masses", 1) == (0.80, 1.26)
    assert pm.stable_interval("lengths", 3, step=0.1) == (0.7, 1.5)     # link 3: stable to the walk's end


def test_pendulum_plant_error_scales_as_the_module_docstring_says():
    from envs.params import PendulumParams
    from eval.run.suites import pendulum_plant_error
    p = PendulumParams()
    assert pendulum_plant_error("lengths", 2, 1.25) == {"l2": 1.25, "lc2": 1.25, "I2": 1.5625}
    assert pendulum_plant_error("masses", 3, 0.75) == {"m3": 0.75, "I3": 0.75}
    f = pendulum_plant_error("inertias", 1, 0.75)["I1"]        # the inertia about the CoM scaled by 0.75
    assert p.I1 * f - p.m1 * p.lc1**2 == pytest.approx(0.75 * (p.I1 - p.m1 * p.lc1**2), rel=1e-9)
    for bad, match in ((("friction", 1, 1.0), "criterion 'friction'"), (("masses", 4, 1.0), "link 4"),
                       (("masses", 1, 0.0), "factor 0.0")):
        with pytest.raises(ValueError, match=match):
            pendulum_plant_error(*bad)


def test_no_static_gain_holds_link_1_over_the_recipes_length_range():
    """:func:`eval.tools.plant_margins.range_search`: over the shipped recipes' whole training range of link 1's
    length, × 0.7-1.1 in steps of 0.05 (nine plants and the nominal), the search finds no gain (measured +1.50
    1/s at maxiter 200, popsize 20; +1.52 at this test's 60 and 10); for the nominal plant with × 0.75 alone it
    finds one (−1.34 here, −1.93 at 200 and 20), checked here plant by plant.  So a memoryless policy cannot hold every plant the recipes train
    on near upright, and × 0.75, one of the suite's inside conditions, only with a gain made for it."""
    assert pm.range_factors(0.7, 1.1, 0.05) == [0.7, 0.75, 0.8, 0.85, 0.9, 0.95, 1.0, 1.05, 1.1]
    assert pm.range_factors(0.75, 0.9, 0.1) == [0.75, 0.85]          # 1 added only when the range holds it
    assert pm.range_factors(0.8, 1.2, 0.15) == [0.8, 0.95, 1.0, 1.1]
    whole, = pm.range_search(["lengths"], 0.7, 1.1, 0.05, maxiter=60, popsize=10, links=(1,))
    assert whole["worst_abscissa"] > 1.0 and len(whole["factors"]) == 9
    pair, = pm.range_search(["lengths"], 0.75, 1.0, 0.25, maxiter=60, popsize=10, links=(1,))
    assert pair["factors"] == [0.75, 1.0] and pair["worst_abscissa"] < -1.0
    K = np.asarray(pair["gain"])
    for f in (1.0, 0.75):
        plant = pm._params({"plant_error": pm.pendulum_plant_error("lengths", 1, f)})[0]
        assert spectral_abscissa(*pendulum_linearization(plant, 0.0), K) < 0
    with pytest.raises(pm.PlantMarginsError, match="need 0 < LOW < HIGH"):
        pm.range_search(["lengths"], 1.1, 0.7)
    r = run_here("eval.tools.plant_margins", "--range", "1.1", "0.7", "--episodes", "0")
    assert r.returncode == 2 and "--range must be LOW HIGH with 0 < LOW < HIGH" in r.stderr
