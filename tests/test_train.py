"""The training pipeline through its real command: train, interrupt, resume, reload.

Each algorithm trains for a few hundred steps (a few seconds) in a temp folder;
speed belongs to benchmarks, so nothing here is timed.

A periodic evaluation is one whole task episode (1,000 steps on the pendulum, 800 on the arm), more than the
few hundred training steps of a run here and most of a short run's cost.  So a run evaluates (``--eval-freq
200``) where a test reads the evaluation or covers its path: the first sessions of the PPO and TD3 runs (their
``evaluations.npz``) and the batched run's resumed session (the one evaluation after a resume).  The other
sessions, the Ctrl-C'd SAC process, the same-seed runs and the TQC and CrossQ runs are given :data:`NO_EVAL`:
nothing they assert reads an evaluation, and its code (TaskEval over the model's ``predict``) is the one the
evaluating runs go through.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

import agents
from tests.cli import train_here
from train import config as cfgmod

ROOT = Path(__file__).resolve().parent.parent
PEN, ARM = "DoublePendulumBalance-v0", "TwoLinkArmTracking-v0"
FAST = ["--eval-freq", "200", "--save-freq", "200", "--eval-episodes", "1", "--no-progress-bar",
        "--env-kwargs", "episode_s:2.0"]
#: given after FAST: no periodic evaluation in the session (its first is due past the session's end)
NO_EVAL = ["--eval-freq", "1000000"]
# the off-policy runs take minibatches of 64 (the ymls: 256), the same updates on smaller matrices
SMALL = {"ppo": ["n_envs:2", "n_steps:64", "batch_size:64", "n_epochs:2"],
         "sac": ["learning_starts:100", "buffer_size:5000", "gradient_steps:2", "batch_size:64"],
         "td3": ["learning_starts:100", "buffer_size:5000", "gradient_steps:2", "batch_size:64"],
         # TQC's quantile critics as its yml (2 critics of 25 quantiles) on the narrow networks
         "tqc": ["learning_starts:100", "buffer_size:5000", "gradient_steps:2", "batch_size:64",
                 "policy_kwargs:dict(net_arch=[64, 64], n_critics=2, n_quantiles=25)"],
         # CrossQ's yml critics ([512, 512], batch 256) cost 26 CPU s for 300 steps; the test checks the run's
         # plumbing (class, step count, load, predict shapes), which narrow networks go through the same way;
         # one gradient step per env step, as its yml (2 cost 2 CPU s more, cProfile), from step 200: 100
         # updates, 33 of them the actor's (policy_delay 3)
         "crossq": ["learning_starts:200", "buffer_size:5000", "batch_size:64",
                    "policy_kwargs:dict(net_arch=dict(pi=[64, 64], qf=[64, 64]))"]}


def run_train(*args, check=True):
    """``python -m train ARGS`` in this process (:func:`tests.cli.train_here`); a failed run raises with its
    output unless ``check`` is false."""
    p = train_here(*args)
    if check and p.returncode != 0:
        raise AssertionError(f"python -m train {' '.join(args)} failed ({p.returncode}):\n{p.stdout[-2000:]}\n"
                             f"{p.stderr[-4000:]}")
    return p


def base_args(algo, env_id, out, timesteps):
    return ["--algo", algo, "--env", env_id, "--seed", "3", "--timesteps", str(timesteps), "--out", str(out),
            *FAST, "--hyperparams", *SMALL[algo]]


def interrupt_train(*args):
    """Start a long run, send SIGINT (Ctrl-C) once its first checkpoint exists; return its stdout."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    out = Path(args[args.index("--out") + 1])
    proc = subprocess.Popen([sys.executable, "-m", "train", *args], cwd=ROOT, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 240
    while not list((out / "checkpoints").glob("rl_model_*_steps.zip")) and time.time() < deadline:
        if proc.poll() is not None:
            break
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=240)
    assert proc.returncode == 130, stderr[-3000:]
    assert "interrupted: checkpoint saved" in stdout
    return stdout


def _check_rounding_note_and_eval_command(p, out, env_id, asked, run_as):
    """PPO with n_steps 64 × n_envs 2 collects 128 steps a rollout: ``asked`` steps run as ``run_as``, said at
    the start and in config.yml; the printed eval command resolves (with eval's own parser and resolver) to
    the run and the task's baselines."""
    import shlex
    import baselines
    from eval.__main__ import build_parser
    from eval.run.controllers import resolve_controllers
    note = [l for l in p.stdout.splitlines() if l.startswith("note:")]
    assert note == [note[0]] and f"--timesteps {asked} is run as {run_as} env steps" in note[0]
    assert "64 × 2 = 128" in note[0] and p.stdout.index("note:") < p.stdout.index("finished:")
    cfg = yaml.safe_load((out / "config.yml").read_text())
    assert cfg["n_timesteps"] == asked and cfg["n_timesteps_run"] == run_as and str(run_as) in cfg["n_timesteps_note"]
    assert json.loads((out / "run.json").read_text())["num_timesteps"] == run_as   # the prediction held
    line = [l for l in p.stdout.splitlines() if "python -m eval" in l][0]
    argv = shlex.split(line[line.index("python -m eval"):])[3:]
    ns = build_parser().parse_args(argv)
    assert ns.suite == "paper" and ns.controllers[0] == str(out)
    units = resolve_controllers(ns.controllers, [PEN, ARM], ns.suite, None, [])
    other = ARM if env_id == PEN else PEN
    keys = [u["key"] for u in units[env_id]]
    assert units[other] == [] and sorted(keys[1:]) == sorted(baselines.names(env_id))
    assert len(keys) == 1 + len(baselines.names(env_id))
    assert units[env_id][0]["kind"] == "agent" and units[env_id][0]["run"]


@pytest.mark.slow
@pytest.mark.parametrize("algo,env_id,interrupt", [("ppo", ARM, False), ("td3", PEN, False), ("sac", PEN, True)])
def test_train_resume_reload(tmp_path, algo, env_id, interrupt):
    """Train through the CLI (its entry in this process; SAC: a process of its own, stopped by Ctrl-C), check
    the run folder, resume it, reload it.

    TD3 trains 300 steps (304: whole train_freq rounds) and PPO 200 (256: two whole rollouts), each with a
    checkpoint and an evaluation at 200; SAC is stopped once its checkpoint at 200 exists and checkpoints
    where it stopped (no evaluation: the interrupt, the files and the exit status are what is asserted).
    The resume goes on from the newest checkpoint (PPO and TD3: the one at 200, before the first session's
    end; SAC: the interrupted one), with the replay buffer for SAC and TD3, past learning_starts (100), to 64
    steps beyond the first session's end, without an evaluation (:data:`NO_EVAL`)."""
    out = tmp_path / "run"
    if interrupt:
        interrupt_train(*base_args(algo, env_id, out, 100000), *NO_EVAL)
        info = json.loads((out / "run.json").read_text())
        assert info["status"] == "interrupted"
        n = info["num_timesteps"]
        assert (out / "checkpoints" / f"rl_model_{n}_steps.zip").is_file()
        assert (out / "checkpoints" / f"rl_model_vecnormalize_{n}_steps.pkl").is_file()
        assert (out / "checkpoints" / f"rl_model_replay_buffer_{n}_steps.pkl").is_file()
        assert not (out / "model.zip").exists()
    else:
        asked = 200 if algo == "ppo" else 300
        p = run_train(*base_args(algo, env_id, out, asked))
        import baselines
        cmd = f"python -m eval --suite paper --controllers {out} {' '.join(baselines.names(env_id))} --out runs/eval-run"
        assert cmd in p.stdout, p.stdout
        if algo == "ppo":
            _check_rounding_note_and_eval_command(p, out, env_id, 200, 256)
        n = json.loads((out / "run.json").read_text())["num_timesteps"]
        for f in ("model.zip", "vecnormalize.pkl", "evaluations.npz"):
            assert (out / f).is_file(), f"run folder lacks {f}: {sorted(p.name for p in out.iterdir())}"
    for f in ("config.yml", "command.txt", "run.json", "progress.csv"):
        assert (out / f).is_file(), f"run folder lacks {f}: {sorted(p.name for p in out.iterdir())}"
    assert list(out.glob("events.out.tfevents.*")), "no TensorBoard log"
    assert list((out / "checkpoints").glob("rl_model_*_steps.zip"))
    assert list((out / "checkpoints").glob("rl_model_vecnormalize_*_steps.pkl"))
    if algo != "ppo":
        assert len(list((out / "checkpoints").glob("rl_model_replay_buffer_*_steps.pkl"))) == 1  # pruned to newest
    info = json.loads((out / "run.json").read_text())
    assert info["seed"] == 3 and info["num_timesteps"] >= min(n, 300)
    for pkg in ("torch", "stable-baselines3", "gymnasium", "pybullet"):
        assert info["versions"][pkg], pkg
    assert info["wall_time_s"] > 0 and info["env_steps_per_s"] > 0 and info["hardware"]["cores"] >= 1
    cfg = yaml.safe_load((out / "config.yml").read_text())
    assert cfg["policy_env_kwargs"] == {"control_hz": cfg["env_kwargs"]["control_hz"]}

    # resume to a larger total: continues from the newest checkpoint (with the replay buffer for SAC/TD3)
    p = train_here(*base_args(algo, env_id, out, n + 64), "--resume", *NO_EVAL)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    assert "resuming" in p.stdout, p.stdout
    if algo != "ppo":
        assert "with its replay buffer" in p.stdout
    info = json.loads((out / "run.json").read_text())
    assert len(info["sessions"]) == 2 and info["num_timesteps"] >= n + 64 and info["status"] == "finished"
    assert info["sessions"][1]["env_steps"] < n + 64  # continued, not restarted
    assert (out / "model.zip").is_file() and (out / "vecnormalize.pkl").is_file()

    pol = agents.load_run(out)
    assert (pol.kind, pol.algo, pol.seed, pol.env_id) == ("agent", algo, 3, env_id)
    import gymnasium as gym
    import envs  # noqa: F401
    env = gym.make(env_id, **pol.env_kwargs)
    obs, _ = env.reset(seed=0)
    pol.check_env(env)
    a1, state = pol.predict(obs)
    assert a1.shape == env.action_space.shape and state is None and np.all(np.abs(a1) <= 1)
    if env_id == PEN:  # the yml's ActionScale(0.5) is part of the agent: applied by the Policy too
        assert np.all(np.abs(a1) <= 0.5 + 1e-6)
    a2, _ = pol.predict(np.stack([obs, obs]))
    assert a2.shape == (2,) + env.action_space.shape
    np.testing.assert_allclose(a2[0], a1, atol=1e-6)
    with pytest.raises(ValueError, match="observation must have shape"):
        pol.predict(obs[:-1])


def test_existing_run_is_not_overwritten(tmp_path):
    from train.__main__ import main
    out = tmp_path / "run"
    out.mkdir()
    (out / "config.yml").write_text("algo: sac\n")
    with pytest.raises(SystemExit, match="already holds a run"):
        main(["--algo", "sac", "--env", PEN, "--out", str(out)])
    with pytest.raises(SystemExit, match="holds no run"):
        main(["--algo", "sac", "--env", PEN, "--out", str(tmp_path / "none"), "--resume"])


def test_same_seed_same_run(tmp_path):
    """Two runs with one seed give identical networks (in-process, through the CLI's main): 256 steps, 156 of
    them past learning_starts, with a checkpoint at 200; no periodic evaluation (deterministic actions on its
    own seeded env: no input to the training)."""
    from train.__main__ import main
    import torch
    for name in ("a", "b"):
        args = ["--algo", "td3", "--env", PEN, "--seed", "5", "--timesteps", "250", "--out", str(tmp_path / name),
                *FAST, *NO_EVAL, "--hyperparams", *SMALL["td3"]]
        assert main(args) == 0
    pa, pb = agents.load_run(tmp_path / "a"), agents.load_run(tmp_path / "b")
    for (ka, va), (kb, vb) in zip(pa.model.policy.state_dict().items(), pb.model.policy.state_dict().items()):
        assert ka == kb and torch.equal(va, vb), ka
    obs = np.linspace(-1, 1, 6).astype(np.float32)
    assert np.array_equal(pa.predict(obs)[0], pb.predict(obs)[0])


def test_hyperparams_follow_zoo_conventions():
    from agents.algos import algo_class
    defaults = sorted(p.stem for p in (ROOT / "agents" / "hyperparams").glob("*.yml"))
    assert defaults == ["ppo", "sac", "td3"]
    pure = sorted((ROOT / "agents" / "hyperparams" / "pure").glob("*.yml"))
    assert {p.stem for p in pure} >= {"ppo", "sac", "td3", "tqc", "crossq"}
    for algo, path in [(a, None) for a in defaults] + [(p.stem, str(p)) for p in pure]:
        for env_id in (PEN, ARM):
            hp, env_kwargs = cfgmod.load_hyperparams(algo, env_id, path)
            res = cfgmod.resolve(algo, hp, 2)
            assert res["n_timesteps"] > 0 and res["n_envs"] >= 1 and res["normalize"] is not None
            assert isinstance(res["algo_kwargs"]["policy_kwargs"], dict)
            assert "control_hz" in env_kwargs
            # every key is a constructor argument of the algorithm (nothing silently dropped)
            import inspect
            params = set(inspect.signature(algo_class(algo).__init__).parameters)
            assert set(res["algo_kwargs"]) <= params, (algo, path, set(res["algo_kwargs"]) - params)
    for path in sorted((ROOT / "agents" / "hyperparams" / "residual").glob("*.yml")):
        with open(path) as f:
            ids = [k for k in yaml.safe_load(f) if k != "env_kwargs"]
        assert ids, path
        for env_id in ids:
            algo = path.stem.split("-")[0]  # ppo.yml, ppo-mix.yml (a variant of the same algo)
            hp, env_kwargs = cfgmod.load_hyperparams(algo, env_id, str(path))
            res = cfgmod.resolve(algo, hp, 2)
            assert res["n_timesteps"] > 0 and "control_hz" in env_kwargs
            assert "ArmComputedTorque" in str(hp["env_wrapper"]) or "PendulumStateFeedback" in str(hp["env_wrapper"])
    with pytest.raises(ValueError, match="no hyperparameters"):
        cfgmod.load_hyperparams("ppo", "CartPole-v1")
    with pytest.raises(ValueError, match="only dict"):
        cfgmod.resolve("ppo", {"n_timesteps": 10, "policy_kwargs": "dict(x=__import__('os'))"}, 1)
    with pytest.raises(ValueError, match="off-policy"):
        cfgmod.resolve("ppo", {"n_timesteps": 10, "buffer_size": 10}, 1)
    assert cfgmod.parse_key_values(["control_hz:50", "disturbance:{phase: random}"], "x") == {
        "control_hz": 50, "disturbance": {"phase": "random"}}
    with pytest.raises(ValueError, match="key:value"):
        cfgmod.parse_key_values(["control_hz=50"], "--env-kwargs")


def test_wrappers_match_between_training_env_and_policy():
    """The observation/action transforms a Policy applies equal what the training wrappers did."""
    import gymnasium as gym
    import envs  # noqa: F401
    from agents.wrappers import ActionScale, ArmTrackingError, action_transforms, apply_wrappers, obs_transforms
    spec = ["agents.wrappers.ArmTrackingError", {"agents.wrappers.ArmTrackingReward": {"sigma_fine_deg": 0.5}}]
    env = apply_wrappers(gym.make(ARM), spec)
    obs, _ = env.reset(seed=0)
    raw = env.unwrapped._obs()
    (tf,) = obs_transforms(spec)
    np.testing.assert_array_equal(tf(raw), obs)
    np.testing.assert_allclose(obs[12:14], raw[4:6] - raw[0:2], atol=1e-7)
    assert action_transforms(spec) == []
    (ta,) = action_transforms([{"agents.wrappers.ActionScale": {"scale": 0.25}}])
    np.testing.assert_allclose(ta(np.array([1.0, -2.0]), None), [0.25, -0.25])
    with pytest.raises(ValueError, match="scale"):
        ActionScale(gym.make(PEN), scale=2.0)
    with pytest.raises(ValueError, match="12-dim"):
        ArmTrackingError(gym.make(PEN))
    with pytest.raises(ValueError, match="unknown env_wrapper"):
        apply_wrappers(gym.make(PEN), "agents.wrappers.Nope")


def test_computed_torque_prior_matches_policy_and_tracks():
    """ArmComputedTorque: the env action the training wrapper sends equals the Policy's transform of the
    same network action and observation; with a zero residual it is the computed-torque PD on the nominal
    model, which tracks with the payload on to 0.03 / 0.17 deg RMS (measured, seed 1000, 100 Hz)."""
    import gymnasium as gym
    import envs  # noqa: F401
    from agents.wrappers import ArmComputedTorque, action_transforms, apply_wrappers
    spec = ["agents.wrappers.ArmTrackingError", {"agents.wrappers.ArmComputedTorque": {"omega": 80.0, "scale": 0.1}}]
    env = apply_wrappers(gym.make(ARM, control_hz=100.0), spec)
    (ta,) = action_transforms(spec)
    obs, _ = env.reset(seed=1000)
    sent = []
    inner_step = env.env.step
    env.env.step = lambda a: (sent.append(np.array(a)), inner_step(a))[1]
    rng, errs, done = np.random.default_rng(0), [], False
    while not done:
        a = rng.uniform(-1, 1, 2).astype(np.float32) if len(errs) < 5 else np.zeros(2, np.float32)
        expect = ta(a[None], obs[None])[0]
        obs, _, term, trunc, info = env.step(a)
        np.testing.assert_array_equal(sent[-1], expect)
        errs.append(info["error"])
        done = term or trunc
    rms = np.degrees(np.sqrt(np.mean(np.square(errs[100:]), axis=0)))
    assert rms[0] < 0.06 and 0.08 < rms[1] < 0.3, rms  # j2 carries the payload the nominal model lacks
    with pytest.raises(ValueError, match="scale"):
        ArmComputedTorque(gym.make(ARM), scale=0.0)
    with pytest.raises(ValueError, match="TwoLinkArmTracking"):
        ArmComputedTorque(gym.make(PEN))
    with pytest.raises(ValueError, match="torque limits"):
        ArmComputedTorque(gym.make(ARM, torque_limit=(100.0, 50.0)))


def test_state_feedback_prior_is_dip_sfc():
    """PendulumStateFeedback with a zero residual sends exactly dip-sfc's action; a residual adds scale·a."""
    import gymnasium as gym
    import baselines
    import envs  # noqa: F401
    from agents.wrappers import PendulumStateFeedback, action_transforms
    spec = [{"agents.wrappers.PendulumStateFeedback": {"scale": 0.25}}]
    (ta,) = action_transforms(spec)
    env = gym.make(PEN, control_hz=50.0)
    sfc = baselines.make("dip-sfc", env)
    obs, _ = env.reset(seed=3)
    batch = []
    for _ in range(50):
        a_raw = sfc.torque(obs) / sfc.torque_limit  # dip-sfc's action before its clip
        a_sfc = np.clip(sfc.predict(obs)[0], -1, 1)
        np.testing.assert_allclose(ta(np.zeros((1, 1), np.float32), obs[None])[0], a_sfc, atol=1e-6)
        np.testing.assert_allclose(ta(np.full((1, 1), 0.4, np.float32), obs[None])[0],
                                   np.clip(np.clip(a_raw, -1, 1) + 0.1, -1, 1), atol=1e-6)
        batch.append(obs)
        obs, *_ = env.step(a_sfc.astype(np.float32))
    batch = np.array(batch)
    assert ta(np.zeros((50, 1)), batch).shape == (50, 1)
    # the hand-over blend: dip-sfc alone at the upright rest state, the network alone far from it
    (tb,) = action_transforms([{"agents.wrappers.PendulumStateFeedback": {"scale": 1.0, "gate": 3.0, "blend": True}}])
    up = np.array([[np.pi / 2 + np.radians(0.2), 0.0, 0.0, 0.0, 0.0, 0.0]], np.float32)
    far = np.array([[np.pi / 2 + np.radians(8.0), np.radians(25.0), 0.0, 0.0, 0.0, 0.0]], np.float32)
    np.testing.assert_allclose(tb(np.full((1, 1), 0.7), up), np.clip(sfc.torque(up[0]) / 2.0, -1, 1)[None, None],
                               atol=1e-3)
    np.testing.assert_allclose(tb(np.full((1, 1), 0.7), far), [[0.7]], atol=1e-6)
    with pytest.raises(ValueError, match="blend"):
        PendulumStateFeedback(gym.make(PEN), blend=True)
    with pytest.raises(ValueError, match="scale"):
        PendulumStateFeedback(gym.make(PEN), scale=2.5)
    with pytest.raises(ValueError, match="DoublePendulumBalance"):
        PendulumStateFeedback(gym.make(ARM))


def test_start_curriculum_widens_and_repeats():
    import gymnasium as gym
    import envs  # noqa: F401
    from agents.wrappers import PendulumStartCurriculum

    def starts(n_resets):
        env = PendulumStartCurriculum(gym.make(PEN, control_hz=50.0), start_deg=(1.0, 2.0), full_deg=(10.0, 30.0),
                                      ramp_steps=20)
        out = [env.reset(seed=5)[1]["qpos"][:2]]
        for _ in range(n_resets):
            for _ in range(5):
                env.step(np.zeros(1, np.float32))
            out.append(env.reset()[1]["qpos"][:2])
        return np.degrees(np.array(out)) - [90.0, 0.0], env

    a, env = starts(6)
    b, _ = starts(6)
    np.testing.assert_array_equal(a, b)                      # seeded: the same starts
    assert np.all(np.abs(a[0]) <= [1.0, 2.0])                 # first reset: the narrow range
    np.testing.assert_allclose(env.current_range_deg(), [10.0, 30.0])  # after 30 steps > ramp: full range
    assert np.all(np.abs(a) <= [10.0 + 1e-9, 30.0])
    with pytest.raises(ValueError, match="start_deg"):
        PendulumStartCurriculum(gym.make(PEN), start_deg=(20.0, 5.0), full_deg=(10.0, 30.0))


def test_default_eval_schedule_scales_with_the_run():
    """Short runs: the periodic evaluation's env steps stay within 15 % of the run's; long runs keep
    the old schedule (5 episodes every T/20 steps)."""
    from train.run import default_eval_schedule
    for total in (3_000, 20_000, 60_000, 120_000, 300_000, 1_500_000):
        for episode_steps in (500, 800, 1000, 4000):
            freq, eps = default_eval_schedule(total, episode_steps)
            n_evals = total // freq
            assert 1 <= eps <= 5 and 1 <= n_evals <= 20
            if n_evals > 1 or eps > 1:  # one single-episode evaluation is the floor
                assert n_evals * eps * episode_steps <= 0.15 * total + 1e-9, (total, episode_steps, freq, eps)
    assert default_eval_schedule(1_500_000, 800) == (75_000, 5)   # the committed PPO arm agents' schedule
    assert default_eval_schedule(20_000, 1000) == (6_666, 1)      # was 20 evaluations of 5 episodes


def test_train_refuses_seeds_that_touch_evaluation_seeds(tmp_path):
    from train.run import TrainArgs, TrainError, train
    with pytest.raises(TrainError, match="overlap eval/seeds.json"):
        train(TrainArgs(algo="ppo", env=PEN, seed=63, out=str(tmp_path / "r")))
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize("algo", ["tqc", "crossq"])
def test_sb3_contrib_algos_train_and_load(tmp_path, algo):
    """TQC and CrossQ (sb3-contrib) go through the same run, export-free load and predict as sb3's: 300 steps
    with a checkpoint at 200 and updates past learning_starts, no periodic evaluation (TaskEval calls the
    model's predict, which every collection step past learning_starts calls too, and the Policy's below)."""
    from train.__main__ import main
    from agents.algos import AlgoError, algo_class
    out = tmp_path / algo
    conf = ROOT / "agents" / "hyperparams" / "pure" / f"{algo}.yml"
    assert main(["--algo", algo, "--env", ARM, "--seed", "4", "--timesteps", "300", "--out", str(out),
                 "--conf-file", str(conf), *FAST, *NO_EVAL, "--hyperparams", *SMALL[algo]]) == 0
    pol = agents.load_run(out)
    assert pol.algo == algo and type(pol.model) is algo_class(algo)
    assert 300 <= pol.model.num_timesteps < 300 + 8  # whole train_freq rounds (tqc: 8)
    act = pol.predict(np.zeros((3, 12), dtype=np.float32))[0]
    assert act.shape == (3, 2) and np.all(np.isfinite(act)) and np.all(np.abs(act) <= 1.0)
    with pytest.raises(AlgoError, match="unknown algo 'dqn'"):
        algo_class("dqn")


def test_progress_bar_only_on_a_terminal(monkeypatch):
    """No bar when stdout or stderr is not a terminal (pytest captures both); one when both are."""
    import io
    from train.callbacks import on_terminal
    assert not on_terminal()

    class Tty(io.StringIO):
        def isatty(self):
            return True
    monkeypatch.setattr(sys, "stdout", Tty())
    monkeypatch.setattr(sys, "stderr", Tty())
    assert on_terminal()
    monkeypatch.setattr(sys, "stdout", io.StringIO())
    assert not on_terminal()


@pytest.mark.slow
def test_batched_run_records_its_vec_env_and_resumes(tmp_path):
    """python -m train --vec batched (a whole number of rollouts: no rounding note): config.yml says batched on the analytic engine (the periodic evaluation on
    the same physics), the run resumes on it (from the checkpoint at 200 past 384: two rollouts; the first
    session does not evaluate, the resumed one does: the one evaluation after a resume here), and a resume
    that asks for other envs is refused."""
    out = tmp_path / "run"
    args = base_args("ppo", ARM, out, 256)
    p = run_train(*args, "--vec", "batched", *NO_EVAL)
    assert p.returncode == 0 and "finished:" in p.stdout     # the default engine (RUN_ENGINE) is already analytic
    cfg = yaml.safe_load((out / "config.yml").read_text())
    # 256 steps are two whole PPO rollouts (64 × 2): no rounding note
    assert "note:" not in p.stdout and cfg["n_timesteps_note"] is None
    assert (cfg["vec_env"], cfg["engine"], cfg["env_kwargs"]["engine"]) == ("batched", "analytic", "analytic")
    assert cfg["eval_env_kwargs"]["engine"] == "analytic" and "engine" not in cfg["policy_env_kwargs"]
    n = json.loads((out / "run.json").read_text())["num_timesteps"]
    p = train_here(*base_args("ppo", ARM, out, n + 128), "--resume")
    info = json.loads((out / "run.json").read_text())
    assert p.returncode == 0 and "resuming" in p.stdout
    assert info["num_timesteps"] >= n + 128 and len(info["sessions"]) == 2
    assert info["sessions"][1]["eval_time_s"] > 0     # the resumed session evaluated
    p = train_here(*base_args("ppo", ARM, out, n + 512), "--resume", "--vec", "single")
    assert p.returncode == 1 and "trained with --vec batched, not single" in p.stderr, p.stderr[-2000:]


def test_engine_is_recorded_and_checked(tmp_path):
    """--engine goes into the run's env kwargs (config.yml), the in-training evaluation's too; the default is
    envs.engines.RUN_ENGINE; an engine given twice and differently is refused by name."""
    from envs.engines import RUN_ENGINE
    from train.run import TrainArgs, TrainError, make_config, run_engine
    cfg, _ = make_config(TrainArgs(algo="ppo", env="TwoLinkArmTracking-v0", out=str(tmp_path / "a")))
    assert cfg["env_kwargs"]["engine"] == RUN_ENGINE == cfg["eval_env_kwargs"]["engine"]
    assert "engine" not in cfg["policy_env_kwargs"]
    cfg, _ = make_config(TrainArgs(algo="ppo", env="TwoLinkArmTracking-v0", engine="pybullet",
                                   out=str(tmp_path / "b")))
    assert cfg["env_kwargs"]["engine"] == "pybullet" == cfg["eval_env_kwargs"]["engine"]
    with pytest.raises(TrainError, match="--engine mujoco and the env kwargs' engine 'pybullet' disagree"):
        run_engine("mujoco", "pybullet")
    with pytest.raises(TrainError, match="valid engines"):
        run_engine("bullet", None)


def test_versions_record_the_optional_algorithms_packages_where_installed(monkeypatch):
    """An SBX or sb3-contrib agent's record names the JAX / contrib versions it trained on; absent ones are left out."""
    import importlib.metadata as md

    from train.run import OPTIONAL_PACKAGES, versions

    def fake(pkg):
        if pkg in ("jax", "flax"):
            raise md.PackageNotFoundError(pkg)
        return f"v-{pkg}"

    monkeypatch.setattr(md, "version", fake)
    got = versions()
    assert got["sbx-rl"] == "v-sbx-rl" and got["jaxlib"] == "v-jaxlib" and got["sb3-contrib"] == "v-sb3-contrib"
    assert "jax" not in got and "flax" not in got
    assert got["stable-baselines3"] == "v-stable-baselines3"         # the required packages as before
    assert set(OPTIONAL_PACKAGES) - {"jax", "flax"} <= set(got)
