"""Outputs a person reads: the animations, the plots, the summary table, and `make setup`'s import path."""
import hashlib
import math
import os
import subprocess
import sys
import sysconfig
from pathlib import Path

import matplotlib
import numpy as np
import pytest
from PIL import Image

matplotlib.use("Agg")

from eval.report import animate as A  # noqa: E402
from eval.report import plots as P  # noqa: E402
from eval.report import report_md as R  # noqa: E402
from eval.run.rollout import ARM_ID, PENDULUM_ID, ZeroController, _make_controller, make_env, rollout  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


# ------------------------------------------------------------------ animations
@pytest.fixture(scope="module")
def arm_episode():
    """A 1 s arm episode under zero torque: the arm falls away from its reference (robot ≠ ghost)."""
    kw = {"reference": "cosine", "episode_s": 1.0}
    env = make_env(ARM_ID, kw)
    trace, _ = rollout(env, ZeroController(env), seed=3)
    env.close()
    return kw, trace


@pytest.fixture(scope="module")
def pendulum_episode():
    kw = {"start": "paper", "episode_s": 1.0}
    env = make_env(PENDULUM_ID, kw)
    trace, _ = rollout(env, _make_controller("dip-sfc", env), seed=0)
    env.close()
    return kw, trace


def _pybullet_points(env_id, kwargs, qpos):
    """Joint and tip positions (x, z) of the simulated robot at ``qpos``, read from PyBullet."""
    env = make_env(env_id, kwargs)
    try:
        env.reset(seed=0, options={"qpos": list(qpos)})
        u = env.unwrapped
        c, body = u.world.client, u.world.body
        frames = [np.array(c.getLinkState(body, j, computeForwardKinematics=1)[4])[[0, 2]] for j in range(u.world.n)]
        last = u.plant_chain.links[-1]
        com = u.world.com(u.world.n - 1)
        tip = frames[-1] + (com - frames[-1]) * (last.length / last.com)
        return np.array(frames + [tip])
    finally:
        env.close()


def test_ghost_and_robot_poses_match_pybullet(arm_episode, pendulum_episode):
    """The drawn points are PyBullet's link positions: the ghost at the reference, the robot at its state.

    To 1 µm: PyBullet reports link positions in single precision (errors of 1.5e-8 m seen at 0.4 m).
    """
    kw, tr = arm_episode
    scene = A.scene_for(ARM_ID, kw)
    k = 150                                             # t = 0.75 s: the arm has fallen, the reference risen
    pose = A.poses(scene, tr, k)
    ref = np.asarray(tr["reference"][k])
    np.testing.assert_allclose(ref, tr["qpos"][k] + tr["error"][k], atol=1e-12)   # θd = θ + e
    assert np.linalg.norm(pose["ghost"][-1] - pose["robot"][-1]) > 0.3           # a visible difference (m)
    pb_ref = _pybullet_points(ARM_ID, {"disturbance": None}, ref)                   # the arm alone at θd
    np.testing.assert_allclose(pose["ghost"], pb_ref, atol=1e-6)
    pb_state = _pybullet_points(ARM_ID, kw, tr["qpos"][k])                         # the arm + payload at θ
    np.testing.assert_allclose(pose["robot"], pb_state[:3], atol=1e-6)
    # the payload on its servo target at t_k (reset puts it there): its drawn link ends where PyBullet's does
    np.testing.assert_allclose(pose["disturbance"][0], pb_state[2], atol=1e-6)
    kw, tr = pendulum_episode
    scene = A.scene_for(PENDULUM_ID, kw)
    k = len(tr["time"]) - 1
    pose = A.poses(scene, tr, k)
    pb = _pybullet_points(PENDULUM_ID, kw, tr["qpos"][k][:2])
    np.testing.assert_allclose(pose["robot"], pb[:3], atol=1e-6)
    assert math.isclose(math.degrees(scene.ankle_limit), 10.0)


def _frame_rgb(path, k):
    im = Image.open(path)
    im.seek(k)
    return np.asarray(im.convert("RGB"))


def test_episode_gif_size_frames_and_ghost_pixels(tmp_path, arm_episode):
    kw, tr = arm_episode
    scene = A.scene_for(ARM_ID, kw)
    p = A.episode_gif(tmp_path / "arm.gif", scene, tr, "zero", "disturbance-default", note="seed 3")
    im = Image.open(p)
    n = len(tr["time"])                       # 201 samples at 5 ms; one frame per 50 ms and the last
    assert n == 201 and im.n_frames == len(A.frame_indices(tr["time"], 0.05)) == 21
    assert im.size == (A.PANEL_W, A.PANEL_H + 22) and im.size[0] >= 480
    assert im.info["duration"] == 50          # real time: 50 ms a frame for 0.05 s of simulation
    # frame 15 is sample 150: the ghost's first link is drawn in the ghost colour at its midpoint
    panel = A._Panel(scene, tr, "zero", "x")
    pose = A.poses(scene, tr, 150)
    (x, y), = panel.px((pose["ghost"][0] + pose["ghost"][1]) / 2)
    rgb = _frame_rgb(p, 15)[int(round(y)), int(round(x))]
    assert np.abs(rgb.astype(int) - np.array(A.GHOST)).max() <= 25, rgb
    (x, y), = panel.px((pose["robot"][0] + pose["robot"][1]) / 2)
    rgb = _frame_rgb(p, 15)[int(round(y)), int(round(x))]
    assert np.abs(rgb.astype(int) - np.array(A.ROBOT)).max() <= 25, rgb


def test_side_by_side_shares_the_time_axis(tmp_path, pendulum_episode):
    kw, tr = pendulum_episode
    short = {k: (v[:51] if isinstance(v, np.ndarray) and len(v) == len(tr["time"]) else v) for k, v in tr.items()}
    scene = A.scene_for(PENDULUM_ID, kw)
    p = A.side_by_side_gif(tmp_path / "sbs.gif", scene,
                           [{"trace": tr, "controller": "dip-sfc"}, {"trace": short, "controller": "short"}],
                           "disturbance-default", title="t")
    im = Image.open(p)
    # 1 s at 0.1 s a frame: 11 frames, set by the longer episode; the shorter holds its last frame
    assert im.n_frames == 11 and im.size == (2 * A.PANEL_W, A.PANEL_H + 26 + 22)
    with pytest.raises(A.AnimationError, match="lacks"):
        A.episode_gif(tmp_path / "x.gif", scene, {"time": tr["time"], "qpos": tr["qpos"]}, "c", "x")


def _frames_whole(panels, idx_per_panel, title):
    """eval.report.animate's frames as drawn before it worked on the changed rows only: each frame's geometry
    drawn on a new white supersampled image, the whole image reduced, the whole layer pasted."""
    from PIL import ImageDraw
    pal = A._palette_image()
    n = max(len(ix) for ix in idx_per_panel)
    head = panels[0].y0
    W, H = A.PANEL_W * len(panels), A.PANEL_H + head + 22
    layer = Image.new("RGBA", (W, H), A.WHITE + (0,))
    dl = ImageDraw.Draw(layer)
    if title:
        dl.text((W / 2, 5), title, fill=A.BLACK, font=A._font(15), anchor="ma")
    for k, p in enumerate(panels):
        p.static_text(dl)
        if k:
            dl.line([(p.x0, head), (p.x0, head + A.PANEL_H)], fill=A.LIGHT, width=2)
    A._legend(dl, panels[0].s.env_id, head + A.PANEL_H)
    out = []
    for f in range(n):
        big = Image.new("RGB", (W * A.SS, H * A.SS), A.WHITE)
        dg = ImageDraw.Draw(big)
        rows = [int(ix[min(f, len(ix) - 1)]) for ix in idx_per_panel]
        for p, i in zip(panels, rows):
            p.geometry(dg, i)
        im = big.reduce(A.SS)
        im.paste(layer, (0, 0), layer)
        d = ImageDraw.Draw(im)
        for p, i in zip(panels, rows):
            p.text(d, i)
        out.append(im.quantize(palette=pal, dither=Image.Dither.NONE))
    return out


def test_frames_are_the_whole_frames_drawn(pendulum_episode, arm_episode):
    """The frames drawn on the geometry's rows and the layer's visible rows only (eval.report.animate._frames)
    are, byte for byte, the frames drawn, reduced and pasted whole: an arm that falls away from its reference
    (the zero torque), the pendulum, and two pendulum panels side by side under a title, one shorter."""
    (pkw, ptr), (akw, atr) = pendulum_episode, arm_episode
    pen, arm = A.scene_for(PENDULUM_ID, pkw), A.scene_for(ARM_ID, akw)
    short = {k: (v[:51] if isinstance(v, np.ndarray) and len(v) == len(ptr["time"]) else v) for k, v in ptr.items()}
    cases = []
    for scene, tr in ((arm, atr), (pen, ptr)):
        p = A._Panel(scene, tr, "zero", "disturbance-default", "seed 3\nline two")
        cases.append(([p], [A.frame_indices(p.t, A.FRAME_S[scene.env_id])[::2]], None))
    panels = [A._Panel(pen, t, c, "c", x0=k * A.PANEL_W, y0=26) for k, (t, c) in enumerate(((ptr, "a"), (short, "b")))]
    idx0 = A.frame_indices(ptr["time"], A.FRAME_S[PENDULUM_ID])
    cases.append((panels, [idx0, np.minimum(idx0, len(short["time"]) - 1)], "title"))
    for panels, idx, title in cases:
        got, want = A._frames(panels, idx, title), _frames_whole(panels, idx, title)
        assert len(got) == len(want) > 5
        assert all(g.tobytes() == w.tobytes() and g.getpalette() == w.getpalette() for g, w in zip(got, want))


def test_frame_indices():
    t = np.arange(0, 1.0001, 0.005)
    idx = A.frame_indices(t, 0.05)
    assert idx[0] == 0 and idx[-1] == 200 and np.all(np.diff(idx) == 10)
    idx = A.frame_indices(t[:196], 0.05)              # not a whole number of frames: the last sample is kept
    assert list(idx[-2:]) == [190, 195]
    with pytest.raises(A.AnimationError, match="frame_s"):
        A.frame_indices(t, 0.0)


# ------------------------------------------------------------------ plots
def test_log_scale_rule():
    assert P.use_log_scale([0.02, 0.5, 80.0])          # 3.6 decades
    assert not P.use_log_scale([2.0, 10.0, 50.0])      # 1.4 decades
    assert not P.use_log_scale([0.0, 0.0, 5.0])        # zeros do not count: one positive value


def test_bars_zero_and_missing_are_distinct(tmp_path):
    v = lambda m: {"mean": m, "ci_low": m * 0.9, "ci_high": m * 1.1}  # noqa: E731
    vals = {("c1", "a"): v(0.02), ("c1", "b"): v(40.0), ("c1", "z"): v(0.0),
            ("c2", "a"): v(0.03), ("c2", "z"): v(0.0)}                       # ("c2", "b") missing
    seen = {}

    def grab(fig, path):
        seen["axes"] = fig.axes
        return Path(path)
    orig = P._save
    P._save = grab
    try:
        P.bars(tmp_path / "b.png", "t", ["c1", "c2"], ["a", "b", "z"], [("rms (deg)", vals)])
    finally:
        P._save = orig
    ax = seen["axes"][0]
    texts = [t.get_text() for t in ax.texts]
    assert ax.get_yscale() == "log"
    assert texts.count("0") == 2 and texts.count("n/a") == 1
    out = P.bars(tmp_path / "b.png", "t", ["c1", "c2"], ["a", "b", "z"], [("rms (deg)", vals)])
    assert out.stat().st_size > 5_000


def test_trajectory_panels_one_per_controller(tmp_path, pendulum_episode):
    _, tr = pendulum_episode
    sizes = {}
    for n in (2, 5):
        p = P.trajectories(tmp_path / f"t{n}.png", PENDULUM_ID, "title", {f"c{i}": tr for i in range(n)},
                           outcomes={"c0": "success_rate 1.00"})
        sizes[n] = Image.open(p).size
    # 2 columns: 1 row for 2 controllers, 3 rows for 5
    assert sizes[2][0] == pytest.approx(sizes[5][0], rel=0.05)
    assert 2.0 < sizes[5][1] / sizes[2][1] < 3.2


# ------------------------------------------------------------------ summary table
def _rec(scen, ctrl, kind, mean, lo=None, hi=None, metric="rms_error_deg", task=ARM_ID, cond="nominal"):
    lo = mean if lo is None else lo
    hi = mean if hi is None else hi
    return {"task": task, "scenario": scen, "controller": ctrl, "kind": kind, "members": [ctrl], "episodes": 3,
            "condition": {"name": cond, "kwargs": {}, "criteria": [], "grid": []},
            "metrics": {metric: {"mean": mean, "ci_low": lo, "ci_high": hi}}}


def test_summary_ties_and_zero_reference():
    recs = [
        # arm: 0.0261 and 0.0264 both print 0.026 -> a tie; zero is lower still but never best
        _rec("arm", "ecc", "baseline", 0.0261, 0.012, 0.049), _rec("arm", "sched", "baseline", 0.0264, 0.013, 0.05),
        _rec("arm", "ppo", "agent", 0.046, 0.043, 0.049), _rec("arm", "sac", "agent", 50.0, 40.0, 60.0),
        _rec("arm", "zero", "baseline", 0.001),
        # pendulum: nobody succeeds in one condition; zero "ties" at 0 in the other
        *[_rec("dip", c, k, m, metric="success_rate", task=PENDULUM_ID, cond=cond)
          for cond, vals in (("hard", (0.0, 0.0, 0.0)), ("easy", (1.0, 0.67, 0.0)))
          for (c, k), m in zip((("sfc", "baseline"), ("res", "agent"), ("zero", "baseline")), vals)],
    ]
    best, near = R.winners({r["controller"]: r["metrics"]["rms_error_deg"] for r in recs if r["scenario"] == "arm"},
                           "rms_error_deg")
    assert best == ["ecc", "sched"] and near == ["ppo"]            # ppo's [0.043, 0.049] overlaps ecc's
    lines = "\n".join(R._summary(recs, ["arm", "dip"]))
    arm_row = next(line for line in lines.splitlines() if line.startswith("| arm |"))
    assert "**0.026 [0.012, 0.049]**" in arm_row and "**0.026 [0.013, 0.050]**" in arm_row
    assert "ecc = sched (tie)" in arm_row and "**0.001**" not in arm_row
    hard = next(line for line in lines.splitlines() if "| hard |" in line)
    assert "**" not in hard and hard.split("|")[-3].strip() == "none"
    easy = next(line for line in lines.splitlines() if "| easy |" in line)
    assert easy.count("**") == 2 and "| sfc |" in easy
    assert R.best_of(recs, "baseline", "nominal", ARM_ID) == "ecc"          # not zero's 0.001
    assert R.best_of(recs, "agent", "easy", PENDULUM_ID) == "res"


# ------------------------------------------------------------------ make setup
def test_make_setup_makes_the_project_importable_anywhere(tmp_path):
    """`make setup` on a venv whose requirements are installed: a script in another folder imports envs.

    The venv is a fresh one (no pip) whose site-packages also sees this test's
    interpreter's packages, standing in for `pip install -r requirements.txt`;
    its install stamp is set, so `make setup` runs only the import-path step.
    """
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=60)
    py = venv / "bin" / "python"
    site = Path(subprocess.run([py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               check=True, capture_output=True, text=True).stdout.strip())
    (site / "installed_requirements.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    sha = hashlib.sha1((ROOT / "requirements.txt").read_bytes()).hexdigest()[:12]
    (venv / f".installed-{sha}").touch()
    script = tmp_path / "elsewhere" / "user_script.py"
    script.parent.mkdir()
    script.write_text("import gymnasium as gym\nimport envs\n"
                      "env = gym.make('DoublePendulumBalance-v0')\nobs, _ = env.reset(seed=0)\n"
                      "print(envs.__file__, obs.shape)\n")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    before = subprocess.run([py, script.name], cwd=script.parent, capture_output=True, text=True, env=env,
                            timeout=60)
    assert before.returncode != 0 and "No module named 'envs'" in before.stderr   # the control
    made = subprocess.run(["make", "-C", str(ROOT), "setup", f"VENV={venv}"], capture_output=True, text=True,
                          env=env, timeout=60)
    assert made.returncode == 0, made.stdout + made.stderr
    assert "pip install" not in made.stdout                                        # the stamp held
    after = subprocess.run([py, script.name], cwd=script.parent, capture_output=True, text=True, env=env,
                           timeout=60)
    assert after.returncode == 0, after.stderr[-2000:]
    path, shape = after.stdout.strip().splitlines()[-1].rsplit(" ", 1)[0], after.stdout.strip().split()[-1]
    assert Path(path).resolve() == ROOT / "envs" / "__init__.py" and shape == "(6,)"


def test_render_gifs_writes_the_same_files_whatever_the_workers(tmp_path, pendulum_episode, arm_episode):
    def short(tr, n):
        return {k: (v[:n] if isinstance(v, np.ndarray) and len(v) == len(tr["time"]) else v) for k, v in tr.items()}
    (pkw, ptr), (akw, atr) = pendulum_episode, arm_episode
    pen, arm = A.scene_for(PENDULUM_ID, pkw), A.scene_for(ARM_ID, akw)

    def tasks(d):
        return [("episode", (d / "p.gif", pen, short(ptr, 101), "dip-sfc", "c"), {"note": "seed 1"}),
                ("episode", (d / "a.gif", arm, short(atr, 101), "zero", "c"), {}),
                ("side_by_side", (d / "s.gif", pen, [{"trace": short(ptr, 101), "controller": "x"},
                                                     {"trace": short(ptr, 41), "controller": "y"}], "c"),
                 {"title": "t"})]
    one, two = tmp_path / "one", tmp_path / "two"
    paths1, paths2 = A.render_gifs(tasks(one), workers=1), A.render_gifs(tasks(two), workers=2)
    assert [p.name for p in paths1] == [p.name for p in paths2] == ["p.gif", "a.gif", "s.gif"]
    for a, b in zip(paths1, paths2):
        assert a.read_bytes() == b.read_bytes() and Image.open(a).n_frames > 3, a.name
    with pytest.raises(A.AnimationError, match="unknown GIF kind"):
        A.render_gifs([("movie", (), {})])
