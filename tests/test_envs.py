"""Both environments: API checkers, determinism, physics behaviour, bad input."""
import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import envs
from envs import urdf

IDS = envs.ENV_IDS
VARIANTS = [(i, {}) for i in IDS] + [(i, {"disturbance": None}) for i in IDS]


@pytest.mark.parametrize("env_id,kw", VARIANTS)
def test_gymnasium_and_sb3_checkers_pass(env_id, kw):
    env = gym.make(env_id, **kw)
    gym_check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(env.unwrapped, warn=True)
    env.close()


def _rollout(env_id, seed, n=120, **kw):
    env = gym.make(env_id, **kw)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = [obs]
    for _ in range(n):
        obs, r, term, trunc, info = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
        out.append(np.r_[obs, r, info["qpos"]])
    env.close()
    return np.concatenate(out)


@pytest.mark.parametrize("env_id", IDS)
def test_same_seed_bit_identical_different_seed_differs(env_id):
    kw = {"disturbance": {"phase": "random"}}
    a, b = _rollout(env_id, 7, **kw), _rollout(env_id, 7, **kw)
    assert np.array_equal(a, b)
    c = _rollout(env_id, 8, **kw)
    assert not np.array_equal(a, c)
    # a reset in the middle of an episode gives the same episode as a fresh env
    env = gym.make(env_id, **kw)
    env.reset(seed=3)
    for _ in range(50):
        env.step(env.action_space.sample())
    obs1, _ = env.reset(seed=7)
    fresh = gym.make(env_id, **kw)
    obs2, _ = fresh.reset(seed=7)
    assert np.array_equal(obs1, obs2)
    for _ in range(30):
        a1 = env.step(np.full(env.action_space.shape, 0.3, np.float32))[0]
        a2 = fresh.step(np.full(env.action_space.shape, 0.3, np.float32))[0]
        assert np.array_equal(a1, a2)


@pytest.mark.parametrize("env_id", IDS)
def test_bad_input_raises_clear_errors(env_id):
    env = gym.make(env_id).unwrapped
    env.reset(seed=0)
    shape = env.action_space.shape
    with pytest.raises(ValueError, match="NaN"):
        env.step(np.full(shape, np.nan, np.float32))
    with pytest.raises(ValueError, match="infinity"):
        env.step(np.full(shape, np.inf, np.float32))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(shape[0] + 2, np.float32))
    with pytest.raises(TypeError, match=r"unknown keyword argument\(s\) \['contrl_hz'\]; valid: .*control_hz"):
        gym.make(env_id, contrl_hz=100)
    with pytest.raises(ValueError, match="m1 must be a finite number > 0"):
        gym.make(env_id, params={"m1": -1.0})
    with pytest.raises(TypeError, match="unknown .*parameter"):
        gym.make(env_id, params={"mass1": 1.0})
    with pytest.raises(ValueError, match="whole multiple"):
        gym.make(env_id, control_hz=300.0)
    with pytest.raises(TypeError, match="unknown disturbance key"):
        gym.make(env_id, disturbance={"amplitde": 3})
    with pytest.raises(ValueError, match="disturbance mode"):
        gym.make(env_id, disturbance={"mode": "chaos"})
    with pytest.raises(TypeError, match="unknown plant_error"):
        gym.make(env_id, plant_error={"mass": 1.1})
    with pytest.raises(ValueError, match="plant_error"):
        gym.make(env_id, plant_error={"m1": -2})
    with pytest.raises(TypeError, match="reset option"):
        env.reset(options={"qpoz": [0, 0]})
    env.close()


def test_pendulum_ankle_is_a_hard_stop():
    env = gym.make("DoublePendulumBalance-v0", start="paper").unwrapped
    worst = 0.0
    rng = np.random.default_rng(0)
    for seed in range(3):
        env.reset(seed=seed)
        for i in range(800):  # 4 s of full-torque bang-bang, hitting both stops
            a = np.array([1.0 if (i // 60) % 2 == 0 else -1.0]) * (1 if seed != 2 else rng.uniform(-1, 1))
            _, r, _, _, info = env.step(a.astype(np.float32))
            worst = max(worst, abs(info["qpos"][0] - math.pi / 2))
    # a hard joint-limit constraint: measured penetration 0.2-0.3° past 10° on impact
    assert worst < math.radians(10.5), math.degrees(worst)
    assert worst > math.radians(9.5)  # the stop was actually reached
    env.close()


def test_pendulum_reward_and_flags_tell_leaning_from_balancing():
    env = gym.make("DoublePendulumBalance-v0", disturbance=None).unwrapped
    # leaning on the stop, links aligned: flagged on_stop, negative reward
    env.reset(seed=0, options={"qpos": [math.radians(100), math.radians(-10)], "qvel": [0, 0]})
    _, r, _, _, info = env.step(np.zeros(1, np.float32))
    assert info["on_stop"] and not info["balanced_now"] and r < -0.9
    # exactly upright at rest: balanced, reward near 1
    env.reset(seed=0, options={"qpos": [math.pi / 2, 0.0], "qvel": [0, 0]})
    _, r, _, _, info = env.step(np.zeros(1, np.float32))
    assert info["balanced_now"] and not info["on_stop"] and r > 0.95
    env.close()


def test_disturbance_link_follows_its_trajectory_at_every_substep():
    env = gym.make("DoublePendulumBalance-v0", disturbance="default").unwrapped
    env.reset(seed=0, options={"qpos": [math.pi / 2, 0.0], "qvel": [0.0, 0.0]})
    errs, th2n = [], []
    for _ in range(400):  # 2 s = one period
        _, _, _, _, info = env.step(np.zeros(1, np.float32))
        target = math.radians(24) * math.sin(math.pi * info["time"])
        errs.append(info["disturbance_qpos"] - target)
        th2n.append(info["theta_v"] - info["qpos"][1])
    # stiff servo (80 rad/s): measured tracking error ≤ 0.9° while the pendulum falls around it
    assert np.max(np.abs(errs)) < math.radians(1.5), math.degrees(np.max(np.abs(errs)))
    assert 3.2 < math.degrees(max(th2n)) < 3.7 and -3.7 < math.degrees(min(th2n)) < -3.2
    # torque mode (eq. 15 read literally, 0.02 N·m on the servo holding 0): the link barely moves
    # (measured 1.3°, mostly from the pendulum falling around it) -- nothing like the ±24° needed
    env = gym.make("DoublePendulumBalance-v0", disturbance={"mode": "torque"}).unwrapped
    env.reset(seed=0, options={"qpos": [math.pi / 2, 0.0], "qvel": [0.0, 0.0]})
    swing = max(abs(env.step(np.zeros(1, np.float32))[4]["disturbance_qpos"]) for _ in range(400))
    assert swing < math.radians(2.5), math.degrees(swing)
    env.close()


def test_random_phase_is_seeded_and_payload_reacts_on_the_arm():
    a = gym.make("TwoLinkArmTracking-v0", disturbance={"phase": "random"}).unwrapped
    p1 = [a.reset(seed=s)[0][10] for s in (1, 1, 2)]
    assert p1[0] == p1[1] != p1[2]
    # the payload's reaction moves the arm: same zero torque, different joint motion
    on = gym.make("TwoLinkArmTracking-v0", start_noise_deg=0.0).unwrapped
    off = gym.make("TwoLinkArmTracking-v0", start_noise_deg=0.0, disturbance=None).unwrapped
    on.reset(seed=0)
    off.reset(seed=0)
    for _ in range(20):
        qo = on.step(np.zeros(2, np.float32))[4]["qpos"]
        qf = off.step(np.zeros(2, np.float32))[4]["qpos"]
    assert np.max(np.abs(qo - qf)) > 1e-3


def test_robustness_knobs_act():
    env_id = "TwoLinkArmTracking-v0"
    # action delay: the commanded torque appears only after the delay (2 control steps)
    env = gym.make(env_id, disturbance=None, action_delay_s=0.010).unwrapped
    env.reset(seed=0)
    torques = [env.step(np.ones(2, np.float32))[4]["torque"][0] for _ in range(4)]
    assert torques[0] == torques[1] == 0.0 and torques[2] == torques[3] == env.torque_limit[0]
    # torque lag: first-order response (τ_lag = 20 ms): after one 5 ms step, 1 − e^{-t/τ} averaged
    env = gym.make(env_id, disturbance=None, torque_lag_s=0.02).unwrapped
    env.reset(seed=0)
    t0 = env.step(np.ones(2, np.float32))[4]["torque"][0] / env.torque_limit[0]
    assert 0.05 < t0 < 0.2
    # plant error changes the plant, not the nominal model
    env = gym.make(env_id, plant_error={"m2": 1.25}).unwrapped
    assert env.plant_params.m2 == pytest.approx(1.25 * env.nominal_params.m2)
    env = gym.make(env_id, plant_friction=(3.0, 1.0)).unwrapped
    assert env.plant_params.friction == (3.0, 1.0) and env.nominal_params.friction == (0.0, 0.0)
    with pytest.raises(ValueError, match="friction"):
        gym.make(env_id, plant_friction=(-1.0, 0.0))
    # measurement noise: the observation differs from the true state
    env = gym.make(env_id, obs_noise=(0.01, 0.1)).unwrapped
    obs, info = env.reset(seed=0)
    assert 0 < np.max(np.abs(obs[:2] - env.q[:2])) < 0.05
    # a torque pulse on the pendulum's passive ankle pushes it
    kw = dict(disturbance=None)
    push = gym.make("DoublePendulumBalance-v0", torque_pulse={"time_s": 0.0, "duration_s": 0.05, "torque": [0.5, 0.0]}, **kw).unwrapped
    calm = gym.make("DoublePendulumBalance-v0", **kw).unwrapped
    for e in (push, calm):
        e.reset(seed=0, options={"qpos": [math.pi / 2, 0.0], "qvel": [0, 0]})
    dq = [e.step(np.zeros(1, np.float32))[4]["qvel"][0] for e in (push, calm)]
    assert dq[0] > 0.05 and abs(dq[1]) < 1e-6


def test_diverging_simulation_is_flagged():
    env = gym.make("TwoLinkArmTracking-v0", disturbance=None, torque_limit=(1e5, 1e5))
    env.reset(seed=0)
    for i in range(200):
        _, _, term, trunc, info = env.step(np.ones(2, np.float32))
        if term:
            break
    assert term and info["diverged"] and not trunc


@pytest.mark.parametrize("env_id", IDS)
def test_rgb_array_render_headless(env_id):
    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    img = env.render()
    assert img.shape == (240, 320, 3) and img.dtype == np.uint8
    assert img.std() > 5  # not a blank frame: the robot is drawn
    env.close()


def test_episode_length_and_truncation():
    env = gym.make("TwoLinkArmTracking-v0", episode_s=0.5, control_hz=100.0)
    env.reset(seed=0)
    n = 0
    while True:
        n += 1
        _, _, term, trunc, _ = env.step(np.zeros(2, np.float32))
        if term or trunc:
            break
    assert n == 50 and trunc


def test_committed_urdf_files_are_what_the_generator_writes():
    for name, text in urdf.default_files().items():
        assert (urdf.ASSETS / name).read_text() == text, f"regenerate with python -m envs.urdf ({name})"


# ------------------------------------------------------------ small conventions (envs/base.py docstring)
@pytest.mark.parametrize("env_id", IDS)
def test_render_without_a_mode_warns_and_returns_none(env_id):
    env = gym.make(env_id).unwrapped
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_out_of_range_action_is_clipped_and_flagged(env_id):
    env = gym.make(env_id, disturbance=None).unwrapped
    n = env.action_space.shape[0]
    _, info = env.reset(seed=0)
    assert info["action_clipped"] is False
    info = env.step(np.full(n, 3.0, np.float32))[4]
    assert info["action_clipped"] is True
    np.testing.assert_array_equal(info["torque"], env.torque_limit)   # clipped to +1: the full limit
    info = env.step(np.full(n, -0.5, np.float32))[4]
    assert info["action_clipped"] is False
    np.testing.assert_array_equal(info["torque"], -0.5 * env.torque_limit)
    env.close()


def test_scalar_action_is_accepted_for_the_one_joint_pendulum_only():
    a, b = (gym.make("DoublePendulumBalance-v0").unwrapped for _ in range(2))
    a.reset(seed=0)
    b.reset(seed=0)
    assert np.array_equal(a.step(0.4)[0], b.step(np.array([0.4], np.float32))[0])
    arm = gym.make("TwoLinkArmTracking-v0").unwrapped
    arm.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(2,\)"):
        arm.step(0.4)


def test_per_joint_scalars_are_broadcast_or_refused_by_name():
    env = gym.make("DoublePendulumBalance-v0", friction=0.0, plant_friction=0.01).unwrapped
    assert env.nominal_params.friction == (0.0, 0.0) and env.plant_params.friction == (0.01, 0.01)
    env = gym.make("TwoLinkArmTracking-v0", friction=1.5, torque_limit=100).unwrapped
    assert env.plant_params.friction == (1.5, 1.5) and env.plant_params.torque_limit == (100.0, 100.0)
    with pytest.raises(TypeError, match="friction must be a number or 2 numbers"):
        gym.make("TwoLinkArmTracking-v0", friction="high")
    with pytest.raises(ValueError, match="friction must be a number or 2 numbers .*: 2 finite numbers >= 0"):
        gym.make("TwoLinkArmTracking-v0", friction=(1.0, 2.0, 3.0))


def test_info_time_is_steps_times_dt():
    env = gym.make("DoublePendulumBalance-v0", disturbance=None).unwrapped
    env.reset(seed=0)
    for n in range(1, 1001):
        t = env.step(np.zeros(1, np.float32))[4]["time"]
        assert t == n * env.dt
    assert t == 5.0        # a running sum of 0.005 s is 4.999999999999916 here
    env.close()


def test_making_an_env_prints_nothing(capfd):
    """PyBullet's C-level banners (argv[0]=, build time) are filtered at the fd level."""
    capfd.readouterr()
    for env_id in IDS:
        env = gym.make(env_id)
        env.reset(seed=0)
        env.step(env.action_space.sample())
        env.close()
    out, err = capfd.readouterr()
    assert out == "" and "argv[0]" not in err, (out, err)
    # real output still gets through the filter
    import os
    from envs.engines._quiet import quiet_fds
    with quiet_fds(("argv[0]=",)):
        os.write(1, b"argv[0]=\nreal error\n")
    out, _ = capfd.readouterr()
    assert out == "real error\n"
