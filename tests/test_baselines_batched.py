"""Every baseline's batch form (``predict`` on an (n, obs_dim) batch) equals its scalar form.

For each controller of ``baselines.names()`` (and option variants that take other code paths: anti-windup,
the printed gains, the weighted defuzzification, the joint switch angle, the other entry rules), B = 8
different episodes (seeds, random and paper starts, disturbance phases, plant errors, measurement noise) are
run twice on single ``gym.make`` envs of the analytic engine (``engine="analytic"``: the subject is the
controller, which reads only the observation, not the physics; on PyBullet, ``gym.make``'s default, the same
events happened at about the same steps, switches and model changes, and cost more CPU, below):

* the scalar form, one episode at a time, on one controller object (reset by ``episode_start``);
* one controller object on all 8 rows in lockstep, ``episode_start`` true for row i on its first step
  and again mid-way, where row i's env is reset to a second episode (rows restart at different steps).

The same run on a batch of one row (row 2 alone, its restart included) is asserted equal too: the episode
loop gives a baseline its rows unpadded (``rows_independent``), so its numbers must not depend on the
batch size.

Asserted: the float64 torque of every step (``last_torque`` / ``last_tau``) to 1e-9 relative (the
contract) and, measured, bit for bit; the float32 actions identical; the switching controllers' per-step
mode sequence (and dip-hybrid-adaptive's chosen model) identical, with both modes, a switch and a switch
in a second episode present (and a change of model).  Bit-identity is what the batch code is built for
(elementwise numpy ops in the scalar code's order, ``math.atan2`` per entry, stacked matmul whose per-row
products equal numpy's one-vector ``@``), and what the chaotic pendulum needs: one ulp of torque changes a
paper-start recovery verdict.

Runs of 200 control steps (1 s; they were 300 on PyBullet): every kind of event the 300 had is inside
them, and asserted. Measured (switches, not counting restarts): dip-hybrid switches both ways in rows 0, 4
and 7 (row 4 again after its restart at step 80, at 109 and 118), dip-hybrid-predicted and -adaptive
capture in rows 0, 2 (after its restart at 19, at 90), 6 and 7, dip-hybrid-adaptive's model moves in rows
3, 5 and 7; the weighted variant with the box+predicted entry stays in the fuzzy mode, as it did in 300
PyBullet steps.  The 13 cases' CPU in one process, twice each: 41.8 and 39.5 s on PyBullet at 300 steps,
35.7 and 30.7 on the analytic engine at 300, 24.6 and 22.2 at 200.
"""
from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import baselines
import envs  # noqa: F401  (registers the env ids)
from baselines.base import OneEnv
from envs.episode import ARM_ID, PENDULUM_ID

B = 8
STEPS = 200                                       # control steps per row (1 s at 5 ms)
RESTART = (None, None, 19, 47, 80, 113, 148, 181)   # the step at which row i starts its second episode

#: per row: env kwargs (the rows differ in start, disturbance phase, plant error, noise)
ARM_ROWS = [{}, {"obs_noise": (1e-3, 1e-2)}, {"plant_error": {"m1": 1.2, "l1": 1.05}},
            {"disturbance": {"phase": "random"}}, {"plant_error": {"m2": 0.8}, "obs_noise": (5e-4, 5e-3)},
            {"disturbance": None}, {"start_noise_deg": 3.0}, {"disturbance": {"phase": "random"},
                                                              "plant_error": {"l2": 1.1}}]
PEN_ROWS = [{"start": "paper"}, {"start": "random"}, {"start": "random", "disturbance": {"phase": "random"}},
            {"start": "random", "obs_noise": (2e-4, 2e-3)}, {"start": "paper", "disturbance": {"phase": "random"}},
            {"start": "random", "plant_error": {"m1": 1.1}}, {"start": "random", "disturbance": None},
            {"start": "paper", "plant_error": {"m2": 0.9}, "obs_noise": (1e-4, 1e-3)}]

CASES = [(n, {}) for n in baselines.names()] + [
    ("arm-mvc", {"anti_windup": "freeze", "reading": "printed"}),
    ("arm-mvc-scheduled", {"anti_windup": "freeze", "reading": "printed"}),
    ("arm-ecc", {"anti_windup": "freeze", "reading": "printed", "inner_pd": True}),
    ("dip-sfc", {"gain_mode": "fixed"}),
    ("dip-hybrid", {"defuzz": "weighted", "fuzzy_input": "theta_v", "switch_angles": "joint",
                    "entry": "box+predicted"}),
    ("dip-hybrid", {"coriolis_form": "printed", "dbar_form": "printed", "gain_mode": "fixed"}),
]


def _torque(ctrl):
    return ctrl.last_torque if hasattr(ctrl, "last_torque") else ctrl.last_tau


def _envs(env_id):
    rows = ARM_ROWS if env_id == ARM_ID else PEN_ROWS
    return [gym.make(env_id, disable_env_checker=True, engine="analytic", **kw) for kw in rows]


def _seeds(i):
    return 100 + i, 200 + i     # the row's first and second episode


def _scalar_run(name, kw, env_id):
    """Each row's two episodes with one scalar controller, one at a time: actions, torques, modes and models
    (dip-hybrid-adaptive's candidate; None for the others) per step."""
    envs_ = _envs(env_id)
    ctrl = baselines.make(name, envs_[0], **kw)
    out = []
    for i, env in enumerate(envs_):
        obs, _ = env.reset(seed=_seeds(i)[0])
        acts, taus, modes, models = [], [], [], []
        for k in range(STEPS):
            start = k == 0 or k == RESTART[i]
            if k == RESTART[i]:
                obs, _ = env.reset(seed=_seeds(i)[1])
            a, _ = ctrl.predict(obs, episode_start=np.array([start]))
            acts.append(a)
            taus.append(np.array(_torque(ctrl), dtype=np.float64).reshape(-1))
            modes.append(getattr(ctrl, "mode", None))
            models.append(getattr(ctrl, "model", None))
            obs, *_ = env.step(a)
        out.append((np.array(acts), np.array(taus), modes, models))
        env.close()
    return out


def _batch_run(name, kw, env_id, rows=tuple(range(B))):
    """The rows ``rows`` in lockstep on one controller; row i restarts (episode_start) at step RESTART[i]."""
    every = _envs(env_id)
    envs_ = [every[i] for i in rows]
    for i, e in enumerate(every):
        if i not in rows:
            e.close()
    ctrl = baselines.make(name, envs_[0], **kw)
    obs = np.stack([env.reset(seed=_seeds(i)[0])[0] for i, env in zip(rows, envs_)])
    n = len(rows)
    acts, taus, modes, models = [], [], [], []
    for k in range(STEPS):
        start = np.array([k == 0 or k == RESTART[i] for i in rows])
        for j in np.flatnonzero(start & (k > 0)):
            obs[j] = envs_[j].reset(seed=_seeds(rows[j])[1])[0]
        a, _ = ctrl.predict(obs, episode_start=start)
        assert a.shape == (n, envs_[0].action_space.shape[0]) and a.dtype == np.float32
        acts.append(a)
        taus.append(np.array(_torque(ctrl), dtype=np.float64).reshape(n, -1))
        modes.append(None if getattr(ctrl, "mode", None) is None else list(ctrl.mode))
        models.append(None if getattr(ctrl, "model", None) is None else [int(m) for m in ctrl.model])
        obs = np.stack([env.step(a[i])[0] for i, env in enumerate(envs_)])
    for env in envs_:
        env.close()
    return np.array(acts), np.array(taus), modes, models


@pytest.mark.parametrize("name,kw", CASES, ids=[f"{n}{'-' + '-'.join(kw) if kw else ''}" for n, kw in CASES])
def test_batch_equals_scalar(name, kw):
    env_id = baselines.env_id_of(name)
    scalar = _scalar_run(name, kw, env_id)
    acts, taus, modes, models = _batch_run(name, kw, env_id)
    worst = 0.0
    for i, (a_s, t_s, m_s, c_s) in enumerate(scalar):
        t_b = taus[:, i]
        worst = max(worst, float(np.max(np.abs(t_b - t_s) / np.maximum(np.abs(t_s), 1e-6))))
        assert np.array_equal(t_b, t_s), (name, i, np.max(np.abs(t_b - t_s)))   # measured: bit-identical
        assert np.array_equal(acts[:, i], a_s), (name, i)
        if env_id == PENDULUM_ID and name != "dip-sfc":
            assert [m[i] for m in modes] == m_s, (name, i)
        if name == "dip-hybrid-adaptive":
            assert [c[i] for c in models] == c_s, (name, i)
    assert worst <= 1e-9, worst
    # a batch of one row (the episode loop's single episode: baselines are rows_independent, not padded)
    # is the same too, so row i's action does not depend on the batch size
    a1, t1, _, _ = _batch_run(name, kw, env_id, rows=(2,))
    assert np.array_equal(t1[:, 0], scalar[2][1]) and np.array_equal(a1[:, 0], scalar[2][0]), name
    # the episodes are not trivial: the torques vary, and the switching controller switches (within an
    # episode, not at a restart; and again in a second episode: the per-row restart of the switch's state)
    assert np.std(taus) > 1e-3

    def changes(seq, i, after=0):
        return [k for k in range(max(1, after + 1), STEPS) if k != RESTART[i] and seq[k] != seq[k - 1]]

    if env_id == PENDULUM_ID and name != "dip-sfc" and not kw:    # (a variant may stay in one mode for 2 s)
        flat = [m for ms in modes for m in ms]
        assert set(flat) == {"sfc", "fuzzy"}, set(flat)
        assert any(changes(m_s, i) for i, (_, _, m_s, _) in enumerate(scalar))
        assert any(changes(m_s, i, RESTART[i]) for i, (_, _, m_s, _) in enumerate(scalar) if RESTART[i])
    if name == "dip-hybrid-adaptive":                  # the identification moves off the nominal model
        assert any(changes(c_s, i) for i, (_, _, _, c_s) in enumerate(scalar))


def test_per_row_state_and_attributes():
    """Per-row state: a row's reset leaves the other rows alone; the attributes are (n,) arrays in batch
    form and scalar values in scalar form; a batch of another size must start every row."""
    env = gym.make(PENDULUM_ID, disable_env_checker=True, start="random")
    ctrl = baselines.make("dip-hybrid", env)
    obs = np.stack([env.reset(seed=s)[0] for s in range(4)])
    ctrl.predict(obs, episode_start=np.ones(4, bool))
    assert ctrl.mode.shape == ctrl.theta2d.shape == ctrl.last_tau.shape == ctrl.switches.shape == (4,)
    assert set(ctrl.mode) <= {"sfc", "fuzzy"} and ctrl.rows == 4
    with pytest.raises(ValueError, match="must start every row"):
        ctrl.predict(obs[:3], episode_start=np.array([True, False, True]))
    with pytest.raises(ValueError, match="one bool or one per row"):
        ctrl.predict(obs, episode_start=np.ones(3, bool))
    with pytest.raises(ValueError, match="shape"):
        ctrl.predict(obs[:, :5])
    bad = obs.copy()
    bad[2, 0] = math.nan
    with pytest.raises(ValueError, match=r"NaN or infinity \(rows \[2\]\)"):
        ctrl.predict(bad)
    # the scalar form after a batch starts afresh and gives scalar attributes
    a, _ = ctrl.predict(obs[0])
    assert a.shape == (1,) and ctrl.mode in ("sfc", "fuzzy") and isinstance(ctrl.last_tau, float)
    # OneEnv: the scalar form behind batched = False, attributes forwarded
    one = OneEnv(ctrl)
    assert one.batched is False and one.name == "dip-hybrid" and ctrl.batched is True
    with pytest.raises(ValueError, match="one observation"):
        one.predict(obs)
    env.close()


def test_arm_ecc_row_reset_restarts_only_that_rows_model():
    """arm-ecc's parallel model restarts from the measured state on a starting row only."""
    env = gym.make(ARM_ID, disable_env_checker=True)
    ctrl = baselines.make("arm-ecc", env)
    obs = np.stack([env.reset(seed=s)[0] for s in range(3)])
    for k in range(5):
        ctrl.predict(obs + 0.01 * k, episode_start=np.full(3, k == 0))
    x_m = ctrl.x_m.copy()
    ctrl.predict(obs, episode_start=np.array([False, True, False]))
    q = obs[1, 0:2]            # θ − q_p with q_p = 0
    # row 1's model was set from its observation (then advanced one step); rows 0, 2 continued
    assert not np.allclose(ctrl.x_m[1], x_m[1]) and np.allclose(ctrl.x_m[1, :2], q, atol=1e-3)
    assert np.array_equal(ctrl.acc_er[1], np.zeros(2)) and not np.array_equal(ctrl.acc_er[0], np.zeros(2))
    env.close()
