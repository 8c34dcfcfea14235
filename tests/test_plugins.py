"""Bring your own controller or agent: plug-in specs, run folders and the Controller Protocol.

Through the real command (``python -m eval``'s own entry, in this process: :func:`tests.cli.eval_here`): a
plug-in file outside the packages, run in two worker processes, must give the numbers of the same controller
run in this process; the committed example (examples/pd_controller.py) must track within a band explained
below; a training run folder must score exactly as the committed agent whose files it holds.
"""
import json
import shutil
import textwrap

import numpy as np
import pytest
import yaml

from envs.controller import Controller
from eval.stats.metrics import episode_metrics
from eval.run.rollout import ARM_ID, PENDULUM_ID, ZeroController, make_env, rollout
from tests.cli import eval_here


def test_every_controller_implements_the_protocol():
    import agents
    import baselines
    for env_id in (ARM_ID, PENDULUM_ID):
        env = make_env(env_id)
        for name in baselines.names(env_id):
            c = baselines.make(name, env)
            assert isinstance(c, Controller) and c.batched is True, name   # batch form (tests/test_baselines_batched.py)
        z = ZeroController(env)
        assert isinstance(z, Controller) and z.name == "zero" and z.batched is True
        env.close()
    pol = agents.load("ppo-arm-s0")
    assert isinstance(pol, Controller) and pol.batched is True and pol.name == "ppo-arm-s0"


def test_example_pd_controller_via_the_cli(tmp_path):
    p = eval_here("--suite", "smoke", "--out", tmp_path, "--controllers", "examples/pd_controller.py:make_controller",
                  "--episodes", "1", "--workers", "1", "--no-plots", "--quiet")
    assert p.returncode == 0, p.stderr[-3000:]
    recs = json.loads((tmp_path / "results.json").read_text())["records"]
    assert [(r["task"], r["controller"], r["kind"]) for r in recs] == [(ARM_ID, "arm-pd", "plugin")]
    rms = recs[0]["metrics"]["rms_error_deg"]["mean"]
    # Measured 2.47° (smoke: 2 s of the cosine reference, disturbance on, one seed; deterministic).
    # A PD without gravity compensation sags by about G/Kp: link 1's static gravity torque at
    # θ = 0 is (m1·lc1 + m2·l1)·g = (15.91·0.216 + 11.36·0.432)·9.81 = 82 N·m, over Kp = 2000 N·m/rad
    # that is 2.3°.  So the band [1.5°, 3.5°] holds for this PD and fails for the wrong controller
    # (arm-mvc, which compensates gravity: 0.31°; zero torque: 94°) or for gains not applied.
    assert 1.5 < rms < 3.5, rms


PLUGIN = '''
import numpy as np

class ArmPI:
    """PD plus an integral term (stateful: reset at episode_start)."""
    batched = False

    def __init__(self, limit):
        self.name, self.per_nm, self.i = "my-pi", 1.0 / np.asarray(limit), np.zeros(2)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        if episode_start is not None and np.any(episode_start):
            self.i = np.zeros(2)
        e, de = obs[4:6] - obs[0:2], obs[6:8] - obs[2:4]
        self.i = self.i + e * 0.005
        tau = 1500.0 * e + 100.0 * de + 4000.0 * self.i
        return np.clip(tau * self.per_nm, -1, 1).astype(np.float32), state

def make(env):
    if env.unwrapped.env_id != "TwoLinkArmTracking-v0":
        raise ValueError("an arm controller")
    return ArmPI(env.unwrapped.torque_limit)
'''


def test_plugin_file_in_two_workers_matches_in_process(tmp_path):
    f = tmp_path / "plug" / "my_ctrl.py"
    f.parent.mkdir()
    f.write_text(PLUGIN)
    out = tmp_path / "out"
    # the paper suite's arm: 4 conditions = 4 jobs over 2 worker processes; its pendulum
    # scenarios are dropped (the factory raises there, and declares no env_ids)
    p = eval_here("--suite", "paper", "--out", out, "--controllers", f"{f}:make", "--episodes", "1",
                  "--workers", "2", "--no-plots", "--quiet")
    assert p.returncode == 0, p.stderr[-3000:]
    doc = json.loads((out / "results.json").read_text())
    assert any("plug-in not run on DoublePendulumBalance-v0" in n for n in doc["notes"])
    recs = doc["records"]
    assert len(recs) == 4 and {r["task"] for r in recs} == {ARM_ID}
    ns = {}
    exec(compile(PLUGIN, str(f), "exec"), ns)
    for r in recs:
        env = make_env(ARM_ID, r["condition"]["kwargs"])
        trace, _ = rollout(env, ns["make"](env), r["eval_seeds"][0])
        env.close()
        mine = episode_metrics(ARM_ID, trace)
        assert r["metrics"]["rms_error_deg"]["mean"] == pytest.approx(mine["rms_error_deg"], rel=1e-12), \
            r["condition"]["name"]
        assert r["metrics"]["torque_rms"]["mean"] == pytest.approx(mine["torque_rms"], rel=1e-12)
    # the integral term makes it track better than the plain PD's gravity sag (about 2.3°)
    assert all(r["metrics"]["rms_error_deg"]["mean"] < 2.0 for r in recs)


BAD = {
    "wrong_shape": ("class C:\n    name = 'c'\n    def predict(self, obs, state=None, episode_start=None, "
                    "deterministic=True):\n        return [0.0], state\ndef make(env):\n    return C()\n"
                    "make.env_ids = ['TwoLinkArmTracking-v0']\n", "returned an action of shape (1,)"),
    "raises": ("def make(env):\n    raise RuntimeError('no gains for this robot')\n"
               "make.env_ids = ['TwoLinkArmTracking-v0']\n", "make(env) raised RuntimeError: no gains"),
    "name_not_str": ("class C:\n    name = 3\n    def predict(self, obs, state=None, episode_start=None, "
                     "deterministic=True):\n        return obs[:2], state\ndef make(env):\n    return C()\n",
                     "has no str attribute 'name'"),
    # a new user's first try: the committed zip as is (trained at 50 Hz behind VecNormalize)
    "bare_sb3_model": ("from stable_baselines3 import PPO\nimport agents\ndef make(env):\n"
                       "    return PPO.load(str(agents.TRAINED_DIR / 'ppo-dip-s0.zip'), device='cpu')\n"
                       "make.env_ids = ['DoublePendulumBalance-v0']\n",
                       "returned a bare stable-baselines3 PPO model"),
    "bad_import": ("import no_such_module_abc\n", "importing"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_plugin_fails_before_running(tmp_path, case):
    src, message = BAD[case]
    f = tmp_path / f"{case}.py"
    f.write_text(src)
    p = eval_here("--suite", "smoke", "--out", tmp_path / "out", "--controllers", f"{f}:make", "--quiet")
    assert p.returncode == 2 and message in p.stderr, p.stderr[-2000:]
    assert not (tmp_path / "out").exists()


def test_bare_model_refusal_names_the_ways_to_wrap_it(tmp_path):
    """The refusal says what to do instead: agents.Policy, the run folder, the export."""
    from eval.run.controllers import EvalError, build_plugin
    f = tmp_path / "bare.py"
    f.write_text(BAD["bare_sb3_model"][0])
    env = make_env(PENDULUM_ID)
    with pytest.raises(EvalError) as e:
        build_plugin(f"{f}:make", env)
    env.close()
    for hint in ("agents.Policy", "load_run", "agents.load", "--controllers", "python -m train.export", "VecNormalize"):
        assert hint in str(e.value), hint


def test_controller_without_a_name_is_named_after_its_spec(tmp_path):
    from eval.run.controllers import build_plugin, spec_name
    f = tmp_path / "mine.py"
    f.write_text("class C:\n    def predict(self, obs, state=None, episode_start=None, deterministic=True):\n"
                 "        return obs[:2] * 0.0, state\ndef make(env):\n    return C()\n")
    env = make_env(ARM_ID)
    c = build_plugin(f"{f}:make", env)
    env.close()
    assert c.name == "mine.make" == spec_name(f"{f}:make")
    assert spec_name("my_pkg.sub.ctrl:make") == "ctrl.make"


def test_two_plugin_files_of_one_name_are_two_modules(tmp_path):
    """ctrl.py in two folders: each spec builds its own file's controller (in one process, as in one run)."""
    from eval.run.controllers import build_plugin
    env = make_env(ARM_ID)
    names = []
    for sub in ("first", "second"):
        f = tmp_path / sub / "ctrl.py"
        f.parent.mkdir()
        f.write_text(f"class C:\n    name = {sub!r}\n    def predict(self, obs, state=None, episode_start=None, "
                     "deterministic=True):\n        return obs[:2] * 0.0, state\ndef make(env):\n    return C()\n")
        names.append(build_plugin(f"{f}:make", env).name)
    env.close()
    assert names == ["first", "second"]


def test_run_folder_scores_as_the_committed_agent(tmp_path):
    """A run folder holding ppo-arm-s0's files gives ppo-arm-s0's numbers, next to it in the report."""
    import agents
    e = agents.entry("ppo-arm-s0")
    run = tmp_path / "runs" / "my-arm-run"
    run.mkdir(parents=True)
    shutil.copy(agents.TRAINED_DIR / e["files"]["model"]["path"], run / "model.zip")
    shutil.copy(agents.TRAINED_DIR / e["files"]["vecnormalize"]["path"], run / "vecnormalize.pkl")
    (run / "config.yml").write_text(yaml.safe_dump({
        "name": "my-arm-run", "algo": "ppo", "seed": 7, "env_id": ARM_ID, "env_kwargs": e["train_env_kwargs"],
        "normalize": e["normalize"], "env_wrapper": e["env_wrapper"]}))
    (run / "run.json").write_text(json.dumps({"seed": 7, "status": "finished"}))
    out = tmp_path / "out"
    p = eval_here("--suite", "smoke", "--out", out, "--controllers", run, "ppo-arm-s0", "--episodes", "1",
                  "--workers", "1", "--no-plots", "--quiet")
    assert p.returncode == 0, p.stderr[-3000:]
    assert "WITHOUT a sha256 check" in p.stderr
    doc = json.loads((out / "results.json").read_text())
    recs = {r["controller"]: r for r in doc["records"]}
    assert set(recs) == {"my-arm-run", "ppo-arm-s0"}
    assert recs["my-arm-run"]["kind"] == "agent" and recs["my-arm-run"]["train_seeds"] == [7]
    assert recs["my-arm-run"]["metrics"] == recs["ppo-arm-s0"]["metrics"]
    assert np.isfinite(recs["my-arm-run"]["metrics"]["rms_error_deg"]["mean"])
    report = (out / "report.md").read_text()
    assert "my-arm-run" in report and "ppo-arm-s0" in report
