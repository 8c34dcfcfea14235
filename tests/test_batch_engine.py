"""The analytic engine (envs/engines/analytic.py) against the analytic model, MuJoCo RK4 and PyBullet.

Every bound is measured by the test next to it (figures in the comments; docs/engines.md).
"""
import math

import gymnasium as gym
import numpy as np
import pytest

import envs
from envs.engines import EngineError, arm_spec, make_world, pendulum_spec
from envs.engines.analytic import ChainBatch
from envs.models import arm_chain, pendulum_chain
from envs.params import ArmParams, PendulumParams
from tests.test_mujoco import _overshoot_deg

AN = {"engine": "analytic"}


def _chain_case(robot):
    if robot == "arm":
        p = ArmParams()
        return arm_chain(p), arm_spec(p, None), np.array([0.5, -0.3]), np.array([60.0, 30.0])
    p = PendulumParams()
    # the stop dropped: the analytic model has none; start leaning, the three links free
    spec = pendulum_spec(p)
    spec = type(spec)(spec.name, spec.links, spec.joint_names, (None, None, None), spec.friction, spec.g,
                      spec.radius, spec.base_size)
    return pendulum_chain(p), spec, np.array([1.2, 0.4, -0.3]), np.array([0.5, 0.5, 0.02])


# Measured, max |q − q_model| after 1 s at 1 kHz (RK4 against PlanarChain.rk4 at the same step):
# arm free 2.3e-15 / random torques 4.3e-15, pendulum (3 links, no stop) 8.9e-15 / 1.7e-13 rad
# (round-off of two codings of the same equations); 1e-9 asserted.
@pytest.mark.parametrize("robot", ["arm", "pendulum"])
@pytest.mark.parametrize("kind", ["free", "random-torque"])
def test_analytic_engine_equals_the_models_rk4(robot, kind):
    chain, spec, q0, tau_scale = _chain_case(robot)
    world = make_world("analytic", spec, 1e-3)
    world.load()
    world.reset_state(q0, np.zeros(chain.n))
    q, qd = q0.copy(), np.zeros(chain.n)
    rng = np.random.default_rng(4)
    for _ in range(1000):
        tau = np.zeros(chain.n) if kind == "free" else rng.uniform(-1, 1, chain.n) * tau_scale
        world.set_torques(tau)
        world.step()
        q, qd = chain.rk4(q, qd, tau, dt=1e-3)
    wq, wqd = world.state()
    assert np.max(np.abs(wq - q)) < 1e-9 and np.max(np.abs(wqd - qd)) < 1e-7, (wq - q, wqd - qd)
    assert np.max(np.abs(wq - q0)) > 0.5  # it moved


# Measured, max |q_analytic − q_MuJoCo| over 1 s (200 control steps), free / random torques with lag
# and pulse: arm (payload servo) 2.1e-15 / 1.4e-14, pendulum (servo; on the stop 91 / 71 of the 200
# steps) 2.4e-14 / 1.3e-13 rad; 1e-9 asserted.
@pytest.mark.parametrize("env_id", envs.ENV_IDS)
@pytest.mark.parametrize("kind", ["free", "random-torque"])
def test_analytic_engine_equals_mujoco_rk4(env_id, kind):
    kw = {} if kind == "free" else {"torque_lag_s": 0.01,
                                    "torque_pulse": {"time_s": 0.3, "duration_s": 0.05, "torque": 0.4}}
    a = gym.make(env_id, **AN, **kw).unwrapped
    b = gym.make(env_id, engine="mujoco", **kw).unwrapped
    a.reset(seed=1)
    b.reset(seed=1)
    rng = np.random.default_rng(1)
    worst, on_stop = 0.0, 0
    for _ in range(200):
        act = (np.zeros(a.action_space.shape) if kind == "free"
               else rng.uniform(-1, 1, a.action_space.shape)).astype(np.float32)
        ia, ib = a.step(act)[4], b.step(act)[4]
        worst = max(worst, float(np.max(np.abs(a.q - b.q))))
        on_stop += bool(ia.get("on_stop", False))
    assert worst < 1e-9, worst
    if env_id.startswith("Double"):
        assert on_stop > 0  # the stop was exercised
    a.close()
    b.close()


def test_ankle_stop_overshoot_matches_pybullet_and_mujoco():
    """Measured: analytic 0.447° (MuJoCo RK4's soft limit, the same numbers), PyBullet 0.383°."""
    an, pb = _overshoot_deg(**AN), _overshoot_deg()
    print(f"\nankle-stop overshoot on a full-torque impact: analytic {an:.3f}°, PyBullet {pb:.3f}°")
    assert 0.2 < an < 0.6 and abs(an - pb) < 0.1


def test_kernel_results_do_not_depend_on_the_batch():
    """Seven pendulums with different parameters and torques stepped together equal each stepped alone, bit for bit."""
    spec = pendulum_spec(PendulumParams())
    rng = np.random.default_rng(9)
    N, n_sub = 7, 5

    def batch(k):
        b = ChainBatch(k, 3, 1e-3, True, 2, [1])
        return b

    big = batch(N)
    rows = []
    for i in range(N):
        big.set_spec(i, spec)
        big.links[i] *= rng.uniform(0.8, 1.2, (3, 4))
        big.g[i] *= rng.uniform(0.9, 1.1)
        row = (0, math.radians(rng.uniform(10, 30)), rng.uniform(1, 4), rng.uniform(0, 6), 2.0, 0.1, 0.5)
        lag = [0.0, 0.01][i % 2]
        pulse = (0.05, 0.1, np.array([0.1, -0.2])) if i % 3 == 0 else None
        big.set_episode(i, row, lag, pulse)
        q0 = [math.pi / 2 + rng.uniform(-0.15, 0.15), rng.uniform(-0.5, 0.5), 0.0]
        big.reset_state(i, q0, [0.0, 0.0, 0.0])
        rows.append((big.links[i].copy(), big.g[i], row, lag, pulse, q0))
    alone = []
    for links, g, row, lag, pulse, q0 in rows:
        b = batch(1)
        b.set_spec(0, spec)
        b.links[0], b.g[0] = links, g
        b.set_episode(0, row, lag, pulse)
        b.reset_state(0, q0, [0.0, 0.0, 0.0])
        alone.append(b)
    mask = np.ones(N, bool)
    for k in range(60):
        cmd = np.zeros((N, 3))
        cmd[:, 1] = rng.uniform(-2, 2, N)
        big.t[:] = k * 5e-3
        big.step(cmd, mask, n_sub)
        for i, b in enumerate(alone):
            b.t[0] = k * 5e-3
            b.step(cmd[i:i + 1], mask[:1], n_sub)
    for i, b in enumerate(alone):
        assert np.array_equal(big.q[i], b.q[0]) and np.array_equal(big.qd[i], b.qd[0])
        assert np.array_equal(big.applied[i], b.applied[0])
    assert len({tuple(big.q[i]) for i in range(N)}) == N  # the envs differ


def test_engine_errors():
    with pytest.raises(ValueError, match="integrator"):
        gym.make("TwoLinkArmTracking-v0", engine="analytic", integrator="RK4")
    with pytest.raises(ValueError, match="unknown engine"):
        gym.make("TwoLinkArmTracking-v0", engine="jax")
    env = gym.make("DoublePendulumBalance-v0", engine="analytic", render_mode="rgb_array")
    env.reset(seed=0)
    with pytest.raises(EngineError, match="does not render"):
        env.render()
    env.close()
