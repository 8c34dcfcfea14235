"""The MuJoCo engine against the analytic models, PyBullet, the API checkers and the papers' scenarios.

Every figure in the comments is measured by the test next to it (run with ``-s`` to see
the printed ones); docs/engines.md collects them.
"""
import math
import sys

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import baselines
import envs
from envs import mjcf
from envs.engines import EngineError
from envs.models import virtual_link
from envs.episode import rollout
from envs.scoring import pendulum_metrics
from tests.test_envs import _rollout as _pybullet_or_mujoco_rollout
from tests.test_models import engine_vs_rk4

MJ = {"engine": "mujoco"}
CASES = [
    ("TwoLinkArmTracking-v0", {"disturbance": None}),
    ("TwoLinkArmTracking-v0", {}),
    ("DoublePendulumBalance-v0", {}),
]


@pytest.mark.parametrize("env_id,kw", CASES)
def test_mass_matrix_and_bias_forces_equal_the_analytic_model(env_id, kw):
    """mj_fullM and qfrc_bias = N + G at random states: measured max relative error 5.6e-16 (arm), 1.3e-15 (pendulum); 1e-9 asserted."""
    env = gym.make(env_id, **MJ, **kw).unwrapped
    env.reset(seed=0)
    chain, w = env.plant_chain, env.world
    rng = np.random.default_rng(2)
    worst = 0.0
    for _ in range(25):
        q, qd = rng.uniform(-3, 3, chain.n), rng.uniform(-4, 4, chain.n)
        if env_id.startswith("Double"):  # inside the ankle stop: no limit force in the way
            q[0] = math.pi / 2 + rng.uniform(-0.15, 0.15)
        w.reset_state(q, qd)
        M, bias = w.mass_matrix(), np.array(w.data.qfrc_bias)
        M_ref, bias_ref = chain.mass_matrix(q), chain.coriolis(q, qd) + chain.gravity(q)
        eM = np.max(np.abs(M - M_ref)) / np.max(np.abs(M_ref))
        eb = np.max(np.abs(bias - bias_ref)) / np.max(np.abs(bias_ref))
        worst = max(worst, eM, eb)
        # the link centres of mass (xipos) are the chain's
        for i in range(chain.n):
            np.testing.assert_allclose(w.com(i), chain.com_positions(q)[i], atol=1e-12)
    assert worst < 1e-9, worst
    env.close()


def test_virtual_link_equals_mujocos_subtree_centre_of_mass():
    env = gym.make("DoublePendulumBalance-v0", **MJ).unwrapped
    env.reset(seed=0)
    p, w = env.nominal_params, env.world
    rng = np.random.default_rng(5)
    for _ in range(20):
        q = np.array([rng.uniform(1.4, 1.75), rng.uniform(-1, 1), rng.uniform(-1.2, 1.2)])
        w.reset_state(q, np.zeros(3))
        c = w.data.subtree_com[2]                 # body 2 = link 2: the CoM of links 2 and 3
        d = np.array([c[0], c[2]]) - env.plant_chain.joint_positions(q)[1]
        v = virtual_link(p, q[2])
        assert abs(np.hypot(*d) - v.l2n) < 1e-12
        ang = math.atan2(d[1], d[0]) - (q[0] + q[1])
        assert abs(math.remainder(ang - v.theta2n, 2 * math.pi)) < 1e-12
    env.close()


def _mujoco_vs_rk4(integrator, physics_hz, torques, q0, friction):
    return engine_vs_rk4(physics_hz, torques, q0, friction, engine="mujoco", integrator=integrator)


# Measured (max angle error after 0.1 s from (0.5, −0.3) rad; 1 / 2 / 4 kHz):
#   RK4    torque-free 6.8e-12 / 4.3e-13 / 2.6e-14 (ratios 15.9, 16.5); random torque 6.7e-11 (16.2);
#          friction (2, 1) N·m·s/rad 1.6e-10 (16.1)
#   Euler  torque-free 1.26e-3 / 6.3e-4 / 3.2e-4 (ratios 2.00): PyBullet's error (tests/test_models.py);
#          random torque 8.0e-4; friction 1.9e-3
@pytest.mark.parametrize("kind", ["torque-free", "random-torque", "friction"])
def test_trajectories_converge_to_the_analytic_model(kind):
    q0 = [0.5, -0.3]
    rng = np.random.default_rng(3)
    torques = [np.zeros(2)] * 10 if kind == "torque-free" else [rng.uniform(-60, 60, 2) for _ in range(10)]
    friction = (2.0, 1.0) if kind == "friction" else (0.0, 0.0)
    e1, e2 = (_mujoco_vs_rk4("RK4", hz, torques, q0, friction) for hz in (1000.0, 2000.0))
    assert e1 < 1e-9, e1                       # fourth order: 1e-11..1e-10 rad at 1 kHz
    assert 12 < e1 / e2 < 20, (e1, e2)         # the error falls 16-fold when the rate doubles
    u1, u2 = (_mujoco_vs_rk4("Euler", hz, torques, q0, friction) for hz in (1000.0, 2000.0))
    assert 2e-4 < u1 < 5e-3, u1                # first order, as PyBullet
    assert 1.8 < u1 / u2 < 2.2, (u1, u2)


@pytest.mark.parametrize("env_id,kw", [(i, {}) for i in envs.ENV_IDS] + [("TwoLinkArmTracking-v0", {"disturbance": None})])
def test_gymnasium_and_sb3_checkers_pass(env_id, kw):
    env = gym.make(env_id, **MJ, **kw)
    gym_check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(env.unwrapped, warn=True)
    env.close()


def _rollout(env_id, seed, n=100, **kw):
    return _pybullet_or_mujoco_rollout(env_id, seed, n=n, **MJ, **kw)


@pytest.mark.parametrize("env_id", envs.ENV_IDS)
def test_same_seed_bit_identical(env_id):
    kw = {"disturbance": {"phase": "random"}}
    a, b = _rollout(env_id, 7, **kw), _rollout(env_id, 7, **kw)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, _rollout(env_id, 8, **kw))
    # a reset in the middle of an episode gives the same episode as a fresh env
    env, fresh = gym.make(env_id, **MJ, **kw), gym.make(env_id, **MJ, **kw)
    env.reset(seed=3)
    for _ in range(50):
        env.step(env.action_space.sample())
    assert np.array_equal(env.reset(seed=7)[0], fresh.reset(seed=7)[0])
    for _ in range(30):
        act = np.full(env.action_space.shape, 0.3, np.float32)
        assert np.array_equal(env.step(act)[0], fresh.step(act)[0])


def _overshoot_deg(**kw):
    """Full-torque impact on the ankle stop: from upright at rest, τ2 = +2 N·m held for 0.5 s;
    the most |θ1 − 90°| goes past the 10° stop, deg."""
    env = gym.make("DoublePendulumBalance-v0", disturbance=None, **kw).unwrapped
    env.reset(seed=0, options={"qpos": [math.pi / 2, 0.0], "qvel": [0.0, 0.0]})
    worst = max(abs(env.step(np.ones(1, np.float32))[4]["qpos"][0] - math.pi / 2) for _ in range(100))
    env.close()
    return math.degrees(worst) - 10.0


def test_ankle_stop_overshoot_matches_pybullet():
    """Measured: PyBullet 0.383°, MuJoCo RK4 0.447°, MuJoCo Euler 0.316° (link 1 hits at 13.6 rad/s).

    MuJoCo's limit is a soft constraint: solref time constant 2 ms (two physics steps, the
    stiffest MuJoCo allows safely; below it the Euler loop blows up), critical damping.
    """
    pb, rk4, eul = _overshoot_deg(), _overshoot_deg(**MJ), _overshoot_deg(**MJ, integrator="Euler")
    print(f"\nankle-stop overshoot on a full-torque impact: PyBullet {pb:.3f}°, MuJoCo RK4 {rk4:.3f}°, "
          f"MuJoCo Euler {eul:.3f}°")
    assert 0.2 < pb < 0.6 and 0.2 < rk4 < 0.6 and 0.2 < eul < 0.6
    assert abs(rk4 - pb) < 0.1 and abs(eul - pb) < 0.1


def test_dip_hybrid_balances_from_the_paper_start_in_mujoco():
    """The paper's scenario (start (100°, −25°), the ±24° disturbance), judged over the last 10 s.

    Measured (MuJoCo RK4): RMS(θ1 − 90°) 2.72° over the window, max |θ1 − 90°| 3.80°, max |θv|
    9.96° (PyBullet: 2.75°, 3.81°, 9.99°).  A knife edge, as in PyBullet (tests/test_baselines_pendulum.py):
    MuJoCo's Euler integrator does not balance from this start (max |θ1 − 90°| 10.1°).
    """
    env = gym.make("DoublePendulumBalance-v0", start="paper", **MJ)
    ctrl = baselines.make("dip-hybrid", env)
    trace, _ = rollout(env, ctrl, seed=0)          # the one episode loop and the one metric definition
    m = pendulum_metrics(trace)
    assert m["success"] == 1.0, m
    assert m["rms_theta1_deg"] < 3.5
    env.close()


def _ecc_rms(**kw):
    env = gym.make("TwoLinkArmTracking-v0", reference="cosine", **kw)
    ctrl = baselines.make("arm-ecc", env)
    obs, _ = env.reset(seed=0)
    errs = []
    for k in range(env.unwrapped.max_steps):
        a, _ = ctrl.predict(obs, episode_start=(k == 0))
        obs, _, term, trunc, info = env.step(a)
        errs.append(info["error"])
        assert not info["diverged"]
    env.close()
    return np.sqrt(np.mean(np.degrees(np.array(errs)) ** 2, axis=0))


def test_arm_ecc_tracking_error_in_mujoco():
    """arm-ecc, cosine reference, payload on, seed 0 (8 s).  Measured RMS error, joint 1 / 2, deg:
    PyBullet 0.0201 / 0.0457, MuJoCo RK4 0.0204 / 0.0460, MuJoCo Euler 0.0201 / 0.0457.

    Bounds: the PyBullet test's (< 0.08°, tests/test_baselines_arm.py), and the engines within
    5 % of each other (measured 1.5 %): the error is the start transient and the compensation
    lag, physics both engines share; what differs is PyBullet's first-order integrator (MuJoCo's
    Euler reproduces PyBullet to 4 digits), worth ~0.0003° here.
    """
    mj, pb = _ecc_rms(**MJ), _ecc_rms()
    print(f"\narm-ecc RMS error (deg): MuJoCo {mj.round(4)}, PyBullet {pb.round(4)}")
    assert np.all(mj < 0.08), mj
    assert np.all(np.abs(mj - pb) < 0.05 * pb), (mj, pb)


def test_engine_choice_errors_are_clear(monkeypatch):
    with pytest.raises(ValueError, match=r"unknown engine 'bullet'; valid: \['pybullet', 'mujoco', 'analytic'\]"):
        gym.make("DoublePendulumBalance-v0", engine="bullet")
    with pytest.raises(ValueError, match=r"unknown MuJoCo integrator 'rk45'; valid: \['RK4', 'Euler', 'implicitfast'\]"):
        gym.make("TwoLinkArmTracking-v0", engine="mujoco", integrator="rk45")
    with pytest.raises(ValueError, match="integrator= is a MuJoCo option"):
        gym.make("TwoLinkArmTracking-v0", integrator="RK4")
    # MuJoCo not installed: a clear error at make time, naming the package
    monkeypatch.setitem(sys.modules, "mujoco", None)
    monkeypatch.delitem(sys.modules, "envs.engines.mujoco", raising=False)
    with pytest.raises(EngineError, match="needs the mujoco package"):
        gym.make("TwoLinkArmTracking-v0", engine="mujoco")


def test_render_draws_the_robot_or_says_why_not():
    env = gym.make("DoublePendulumBalance-v0", render_mode="rgb_array", **MJ)
    env.reset(seed=0)
    try:
        img = env.render()
    except EngineError as exc:  # no OpenGL on this machine: rendering only is refused, by name
        assert "OpenGL" in str(exc)
    else:
        assert img.shape == (240, 320, 3) and img.dtype == np.uint8
        assert img.std() > 5
    env.close()


def test_committed_mjcf_files_are_what_the_generator_writes():
    for name, text in mjcf.default_files().items():
        assert (mjcf.ASSETS / name).read_text() == text, f"regenerate with python -m envs.mjcf ({name})"


# ------------------------------------------------------------ eval.tools.cross_engine
def _rec(task, ctrl, kind, engine, metrics, scenario="s"):
    return {"task": task, "scenario": scenario, "controller": ctrl, "kind": kind, "episodes": 3,
            "condition": {"name": f"custom:engine={engine}", "kwargs": {"engine": engine, "start": "paper"}},
            "metrics": {k: {"mean": m, "ci_low": lo, "ci_high": hi} for k, (m, lo, hi) in metrics.items()}}


def test_cross_engine_pairs_differences_and_flips(tmp_path):
    import json

    from eval.tools import cross_engine as ce
    P, A = "DoublePendulumBalance-v0", "TwoLinkArmTracking-v0"
    pb = {"suite": "paper", "records": [
        _rec(P, "dip-hybrid", "baseline", "pybullet", {"success_rate": (1.0, 1.0, 1.0), "rms_theta1_deg": (2.7, 2.7, 2.7)}),
        _rec(P, "ppo", "agent", "pybullet", {"success_rate": (0.0, 0.0, 0.0), "rms_theta1_deg": (3.2, 3.0, 3.4)}),
        _rec(A, "arm-ecc", "baseline", "pybullet", {"rms_error_deg": (0.020, 0.019, 0.021)}),
        _rec(A, "sac-res", "agent", "pybullet", {"rms_error_deg": (0.013, 0.012, 0.014)})]}
    mj = {"suite": "paper", "records": [
        _rec(P, "dip-hybrid", "baseline", "mujoco", {"success_rate": (0.0, 0.0, 0.0), "rms_theta1_deg": (6.8, 6.8, 6.8)}),
        _rec(P, "ppo", "agent", "mujoco", {"success_rate": (0.0, 0.0, 0.0), "rms_theta1_deg": (3.1, 2.9, 3.3)}),
        _rec(A, "arm-ecc", "baseline", "mujoco", {"rms_error_deg": (0.020, 0.019, 0.021)}),
        _rec(A, "sac-res", "agent", "mujoco", {"rms_error_deg": (0.030, 0.028, 0.032)})]}
    res = ce.compare(pb, mj)
    flips = {f["controller"]: f["flip"] for f in res["flips"]}
    assert set(flips) == {"dip-hybrid", "sac-res"}
    assert "success yes → no" in flips["dip-hybrid"]
    assert flips["sac-res"] == "beats best baseline → does not beat best baseline"
    # the interval of the difference from the two intervals: 0.017 ± hypot(0.002, 0.001)
    row = next(r for r in res["rows"] if r["controller"] == "sac-res")
    assert row["diff"] == pytest.approx(0.017)
    assert row["diff_ci_low"] == pytest.approx(0.017 - math.hypot(0.002, 0.001))
    assert row["interval_excludes_zero"]
    assert {r["diff_method"] for r in res["rows"]} == {"intervals"}   # no per_episode: the fallback
    for name, doc in (("pb", pb), ("mj", mj)):
        (tmp_path / name).mkdir()
        (tmp_path / name / "results.json").write_text(json.dumps(doc))
    ce.main([str(tmp_path / "pb"), str(tmp_path / "mj"), "--out", str(tmp_path / "out")])
    md = (tmp_path / "out" / "cross_engine.md").read_text()
    assert "| DoublePendulumBalance-v0 | s | dip-hybrid | baseline | success yes → no" in md
    assert (tmp_path / "out" / "cross_engine.csv").read_text().count("\n") == 1 + len(res["rows"])
    # runs that cannot be compared are refused by name
    with pytest.raises(ce.CrossEngineError, match="expected only engine 'mujoco'"):
        ce.compare(pb, pb)
    with pytest.raises(SystemExit, match="results.json: not found"):
        ce.main([str(tmp_path), str(tmp_path / "mj"), "--out", str(tmp_path / "o2")])


def _rec_pe(task, ctrl, kind, engine, per_episode, members, seeds, scenario="s"):
    """A record as eval.stats.records writes it: per_episode matrices (members × eval_seeds) and their intervals."""
    from eval.stats.metrics import BOOT, metric_interval
    rec = _rec(task, ctrl, kind, engine, {}, scenario)
    rec.update(members=list(members), eval_seeds=list(seeds), episodes=len(members) * len(seeds),
               per_episode={k: np.asarray(v).tolist() for k, v in per_episode.items()})
    rec["metrics"] = {("success_rate" if k == "success" else k): metric_interval(k, np.asarray(v), **BOOT)
                      for k, v in per_episode.items()}
    return rec


def test_cross_engine_pairs_per_episode_values(tmp_path):
    from eval.tools import cross_engine as ce
    A, P = "TwoLinkArmTracking-v0", "DoublePendulumBalance-v0"
    rng = np.random.default_rng(3)
    members, seeds = ["s0", "s1", "s2"], list(range(100, 130))
    base = rng.uniform(0.01, 0.05, size=(3, 30))            # wide spread between episodes and training runs
    noise = rng.normal(0.0, 1e-4, size=(3, 30))
    c = 0.0025
    succ_pb = (rng.uniform(size=(1, 30)) < 0.8).astype(float)
    succ_mj = succ_pb.copy()
    succ_mj[0, :6] = 1.0 - succ_mj[0, :6]                  # 6 of 30 outcomes differ
    pb = {"suite": "paper", "records": [
        _rec_pe(A, "sac", "agent", "pybullet", {"rms_error_deg": base}, members, seeds),
        _rec_pe(A, "ppo", "agent", "pybullet", {"rms_error_deg": base}, members, seeds),
        _rec_pe(P, "dip-hybrid", "baseline", "pybullet", {"success": succ_pb}, ["-"], seeds),
        # an old record (no per_episode): the fallback
        _rec(A, "arm-ecc", "baseline", "pybullet", {"rms_error_deg": (0.020, 0.019, 0.021)})]}
    # MuJoCo: a constant shift c for sac (its eval seeds stored in another order), shift + small noise for ppo
    order = rng.permutation(30)
    mj = {"suite": "paper", "records": [
        _rec_pe(A, "sac", "agent", "mujoco", {"rms_error_deg": (base + c)[:, order]}, members,
                [seeds[i] for i in order]),
        _rec_pe(A, "ppo", "agent", "mujoco", {"rms_error_deg": base + c + noise}, members, seeds),
        _rec_pe(P, "dip-hybrid", "baseline", "mujoco", {"success": succ_mj}, ["-"], seeds),
        _rec(A, "arm-ecc", "baseline", "mujoco", {"rms_error_deg": (0.030, 0.029, 0.031)})]}
    res = ce.compare(pb, mj)
    row = {r["controller"]: r for r in res["rows"]}
    # a constant per-episode shift c: the paired interval is [c, c] (the fallback's would be wide)
    sac = row["sac"]
    assert sac["diff_method"] == "paired" and sac["pairs"] == 90
    assert (sac["diff"], sac["diff_ci_low"], sac["diff_ci_high"]) == pytest.approx((c, c, c), abs=1e-12)
    assert sac["interval_excludes_zero"] is True
    _, flo, fhi = ce.diff_interval(pb["records"][0]["metrics"]["rms_error_deg"],
                                   mj["records"][0]["metrics"]["rms_error_deg"])
    assert fhi - flo > 0.005                               # the conservative interval hides the shift
    # shift + noise: the paired interval is the bootstrap of the differences, narrow, around c
    ppo = row["ppo"]
    d = noise + c
    assert ppo["diff"] == pytest.approx(d.mean(), abs=1e-12)
    assert ppo["diff_ci_low"] < c < ppo["diff_ci_high"]
    assert ppo["diff_ci_high"] - ppo["diff_ci_low"] < 2e-4
    # success: 6 disagreements of 30, paired differences in {-1, 0, 1}
    dh = row["dip-hybrid"]
    assert dh["diff_method"] == "paired"
    assert dh["diff"] == pytest.approx(float((succ_mj - succ_pb).mean()))
    assert dh["diff_ci_low"] < dh["diff"] < dh["diff_ci_high"]
    # the old record still gets the fallback, and the table says which method each row used
    ecc = row["arm-ecc"]
    assert ecc["diff_method"] == "intervals" and ecc["pairs"] is None
    assert (ecc["diff_ci_low"], ecc["diff_ci_high"]) == pytest.approx((0.01 - math.hypot(0.001, 0.001),
                                                                       0.01 + math.hypot(0.001, 0.001)))
    assert any("no per_episode values" in n for n in res["notes"])
    md = ce.markdown(res, tmp_path / "pb", tmp_path / "mj")
    assert "| sac | agent |" in md and "| paired |" in md and "| intervals |" in md
    # seeded: the same inputs give the same numbers
    assert ce.compare(pb, mj)["rows"] == res["rows"]
    # different eval seeds: not paired, the fallback, with a note
    mj["records"][1]["eval_seeds"] = [s + 1000 for s in seeds]
    res2 = ce.compare(pb, mj)
    assert next(r for r in res2["rows"] if r["controller"] == "ppo")["diff_method"] == "intervals"
    assert any("different training seeds or eval seeds" in n for n in res2["notes"])
    # a malformed matrix is refused by name
    mj["records"][0]["per_episode"]["rms_error_deg"] = [[0.0]]
    with pytest.raises(ce.CrossEngineError, match=r"sac: per_episode\['rms_error_deg'\] has shape \(1, 1\)"):
        ce.compare(pb, mj)


@pytest.mark.parametrize("env_id", envs.ENV_IDS)
def test_diverging_episode_is_flagged_and_writes_no_log_file(env_id, tmp_path, monkeypatch, caplog):
    """A 1e12 N·m push makes MuJoCo warn of a huge QACC.  Its auto-reset would put the model back at
    its reference pose and let the episode run on (the arm's did, unflagged, before the MJCF
    disabled it); the episode must end flagged ``diverged``, and MuJoCo's warning go to the
    ``envs.engines.mujoco`` logger, not to stdout or a MUJOCO_LOG.TXT in the working directory."""
    import mujoco
    monkeypatch.chdir(tmp_path)
    env = gym.make(env_id, engine="mujoco",
                   torque_pulse={"time_s": 0.1, "duration_s": 0.05, "torque": 1e12}).unwrapped
    env.reset(seed=0)
    with caplog.at_level("INFO", logger="envs.engines.mujoco"):
        for _ in range(100):
            *_, terminated, truncated, info = env.step(np.zeros(env.action_space.shape, np.float32))
            if terminated or truncated:
                break
    assert env.world.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number >= 1  # MuJoCo did warn
    assert info["diverged"] and terminated and abs(info["time"] - 0.105) < 1e-9  # the step of the push
    assert any("simulation is unstable" in r.getMessage() for r in caplog.records)
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    env.close()
