"""``DoublePendulumBalance-v0``: Nam & Yi's double inverted pendulum with a disturbance link.

Description
-----------
Three links in the vertical plane (Nam & Yi, Table 1).  Joint 1 (the ankle, on
the base plate) is **passive** with a hard stop at ±10° about the vertical;
joint 2 (motor M1) is torque-actuated; joint 3 (motor M2) drives link 3, the
periodic top disturbance: by default link 3 follows θ3(t) = 24°·sin(πt + φ)
through a stiff servo, which swings the virtual link's centre of mass by ±3.5°
(the paper's stated disturbance, SPEC section 2).  The task: bring the
pendulum upright and hold it there, *off the ankle stop*.

Angles as in the paper: θ1 from the horizontal (upright = 90°), θ2 of link 2
relative to link 1, θ3 of link 3 relative to link 2.  The virtual link angle
θv = θ2 + θ2n(θ3) (eq. 4) is the direction of the combined CoM of links 2 and 3
relative to link 1.

Action space
------------
``Box(-1, 1, (1,), float32)``: τ2 = action × ``torque_limit`` (shape (1,),
default (2.0,) N·m; a number is accepted).  A scalar action is accepted as the
one joint's; outside [−1, 1] it is clipped (``info["action_clipped"]``); NaN/inf
or a size other than 1 is a ValueError.

Observation space
-----------------
``Box(-bound, bound, (6,), float32)``: θ1, θ2, θ3 (rad, ±100), θ̇1, θ̇2, θ̇3
(rad/s, ±200).
θ3, θ̇3 are the disturbance link's, assumed known as in the paper.

Reward
------
``r = exp(−(Δθ1/σ1)² − (θv/σv)²) − p·[on stop] − c_τ a²`` with Δθ1 = θ1 − 90°,
σ1 = 3°, σv = 10°, stop penalty p = ``stop_penalty`` (1.0) whenever link 1 is
within 0.5° of the stop (|Δθ1| ≥ 9.5°), c_τ = ``torque_cost`` (0.01).  Leaning
on the stop with link 2 upright therefore scores about −1 a step, balancing off
it about +1 (SPEC section 5: a reward for an upright top link alone is won by
leaning on the stop).

Success ("balanced", SPEC section 2) is judged on the trace, not the reward,
by :func:`envs.scoring.balanced`: over the last 10 s of a 20 s episode
|Δθ1| < 9.5° (never within 0.5° of the stop) and the upper body not fallen
(|θv| < 45°, or ``terminate_fall_deg`` when set).  The paper's 12° region is a
separate metric.  Each step's info says ``on_stop``, ``upright`` (both angles
inside 12°) and ``balanced_now`` (upright and off the stop).

Starting state
--------------
``start="random"`` (default): Δθ1 uniform in ±10° (the stop included), θ2
uniform in ±30°, at rest.  ``start="paper"``: θ1 = 100° (on the stop),
θ2 = −25°, at rest (section 3).  Link 3 starts on its servo target.
``reset(options={"qpos": [θ1, θ2(, θ3)], "qvel": [...]})`` sets it.

Episode end
-----------
Truncated after ``episode_s`` (20 s); terminated if the simulation diverges, or,
when ``terminate_fall_deg`` is set, once |θv| exceeds it (off by default).

Arguments
---------
Of this env (``PENDULUM_DEFAULTS``), then the common ones listed at the end:

======================  ==========================================================
``start``               ``"random"`` (default) or ``"paper"``: see Starting state
``start_range_deg``     (Δθ1 half-range deg, θ2 half-range deg), floats >= 0
                        ((10, 30)): the random start's ranges
``stop_penalty``        float >= 0: the reward's stop penalty p (1.0)
``torque_cost``         float >= 0: the reward's c_τ (0.01)
``terminate_fall_deg``  None (default: never) or float > 0, deg: terminate once
                        |θv| exceeds it
======================  ==========================================================

``disturbance`` as a dict: ``mode`` ("position" | "torque"), ``amplitude`` (deg in
position mode, 24; N·m in torque mode, 0.02), ``frequency_hz`` (Hz >= 0, 0.5),
``phase`` (rad, or "random": drawn per episode), ``servo_omega`` (rad/s > 0, 80).
Joints here: ``friction`` and ``plant_friction`` are (f1, f2) at joints 1 and 2;
``torque_limit`` is (1,) (motor M1); a ``torque_pulse`` torque is (τ1, τ2).
Unknown keys raise a TypeError listing the valid ones.

Info
----
``qpos``, ``qvel`` (θ1, θ2, θ3 and rates, true), ``theta_v``, ``theta_v_dot``,
``on_stop``, ``upright``, ``balanced_now``, ``torque`` (N·m, mean over the step),
``disturbance_qpos``, ``disturbance_qvel``, ``time`` (s, steps × dt), ``diverged``,
``action_clipped``; with ``randomize``, ``randomization`` (the episode's draws).

Version history
---------------
* v0: first release.
"""
from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces

from .base import (COMMON_ARGUMENTS_DOC, COMMON_DEFAULTS, OBS_LIMITS, PlanarRobotEnv, check_kwargs, check_number,
                   check_numbers, square)
from .disturbance import parse_disturbance
from .models import pendulum_chain, virtual_angle, virtual_link_constants
from .params import PendulumParams
from .engines import fov_distance, pendulum_spec
# the scoring constants live in envs.scoring (the one place of the judged window and of "balanced")
from .scoring import REGION_DEG as UPRIGHT_DEG  # the paper's hand-back threshold, 12°
from .scoring import STOP_DEV_DEG, WINDOW_S as BALANCE_WINDOW_S  # noqa: F401  (±10° stop − 0.5°; 10 s)
from .scoring import STOP_MARGIN_DEG as OFF_STOP_MARGIN_DEG  # "on the stop" = within 0.5° of the limit

PAPER_START_DEG = (100.0, -25.0)
_ANGLE_BOUND = float(OBS_LIMITS["angle"])  # rad, as a Python float (cheaper than a numpy scalar)
_HALF_PI = math.pi / 2
_INV_SIGMA1, _INV_SIGMAV = 1 / math.radians(3.0), 1 / math.radians(10.0)  # reward widths σ1 = 3°, σv = 10°

PENDULUM_DEFAULTS = dict(COMMON_DEFAULTS, **{
    "start": "random",
    "start_range_deg": (10.0, 30.0),
    "stop_penalty": 1.0,
    "torque_cost": 0.01,
    "terminate_fall_deg": None,
})
PENDULUM_DISTURBANCE_DEFAULTS = {"mode": "position", "amplitude": 24.0, "frequency_hz": 0.5, "phase": 0.0,
                                 "servo_omega": 80.0, "torque_amplitude": 0.02}
OBS_BOUND = np.array([OBS_LIMITS["angle"]] * 3 + [OBS_LIMITS["rate"]] * 3, dtype=np.float32)
PENDULUM_DISTURBANCE_KEYS = ("mode", "amplitude", "frequency_hz", "phase", "servo_omega")


def step_terms(q0, q1, q2, qd1, qd2, a0, C1, C2, C3, stop_dev, upright_dev, stop_penalty, torque_cost):
    """One step's flags and reward from the true state: the one definition (the single env calls it,
    :mod:`envs.vector` compiles it).

    Parameters: θ1, θ2, θ3 (rad), θ̇2, θ̇3 (rad/s), the action a0 in [−1, 1], the virtual-link
    constants C1..C3 (:func:`envs.models.virtual_link_constants`), the "on the stop" and "upright"
    deviations (rad), the stop penalty and the torque cost.

    Returns (Δθ1 rad, θv rad, θ̇v rad/s, on_stop, upright, reward) -- the reward of the module docstring.
    """
    dev1 = q0 - _HALF_PI
    th2n, th2n_dot = virtual_angle(C1, C2, C3, q2, qd2)
    tv, tvd = q1 + th2n, qd1 + th2n_dot
    on_stop = abs(dev1) >= stop_dev
    upright = abs(dev1) < upright_dev and abs(tv) < upright_dev
    reward = (math.exp(-square(dev1 * _INV_SIGMA1) - square(tv * _INV_SIGMAV))
              - stop_penalty * (1.0 if on_stop else 0.0) - torque_cost * a0 * a0)
    return dev1, tv, tvd, on_stop, upright, reward


class DoublePendulumBalanceEnv(PlanarRobotEnv):
    __doc__ = __doc__ + COMMON_ARGUMENTS_DOC
    env_id = "DoublePendulumBalance-v0"
    default_episode_s = 20.0
    n_robot_joints = 2

    def __init__(self, **kwargs):
        opts = check_kwargs(kwargs, PENDULUM_DEFAULTS, self.env_id)
        self.plant_params, self.nominal_params = self._apply_params(PendulumParams(), opts)
        self.disturbance = parse_disturbance(opts["disturbance"], PENDULUM_DISTURBANCE_DEFAULTS,
                                             PENDULUM_DISTURBANCE_KEYS)
        self._setup_common(opts)
        if opts["start"] not in ("random", "paper"):
            raise ValueError(f"start must be 'random' or 'paper', got {opts['start']!r}")
        self.start = opts["start"]
        sr = check_numbers(opts["start_range_deg"], "start_range_deg", 2,
                           "(Δθ1 half-range deg, θ2 half-range deg)")
        self.start_range = np.radians(sr)
        self.stop_penalty, self.torque_cost = self._floats(opts, ("stop_penalty", "torque_cost"))
        tf = opts["terminate_fall_deg"]
        self.terminate_fall = (None if tf is None else
                               math.radians(check_number(tf, "terminate_fall_deg", positive=True, unit="deg, or None")))

        p = self.plant_params
        self.actuated = [1]
        self.disturbance_joint = 2
        terms = self.plant_terms(p)
        self.torque_limit = np.array(p.torque_limit)
        self.torque_limit_list = list(terms["torque_limit"])
        self.world = self._make_world(self._build_plant(p))
        self.camera_target = (0.0, 0.0, 0.22)
        self.camera_distance = fov_distance(0.85)
        self.metadata = dict(self.metadata, render_fps=int(round(1 / self.dt)))
        self.action_space = spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        self._action_shape = self.action_space.shape
        self._noise_free = self.obs_noise == (0.0, 0.0)
        self.observation_space = spaces.Box(-OBS_BOUND, OBS_BOUND, dtype=np.float32)
        self.stop_dev = terms["stop_dev"]
        self.upright_dev = math.radians(UPRIGHT_DEG)

    @staticmethod
    def plant_terms(p: PendulumParams) -> dict:
        """What the physics and the step terms read from the plant's parameters: the chain ``spec``,
        ``servo_inertia`` (link 3 about its joint, kg·m²), ``servo_limit`` (N·m), ``torque_limit``
        (N·m per actuated joint), ``vl_constants`` (C1..C3 of eq. 4) and ``stop_dev`` (rad: "on the
        stop" beyond it).  :mod:`envs.vector` fills each env's arrays from it."""
        return {"spec": pendulum_spec(p), "servo_inertia": p.links()[2].inertia_joint,
                "servo_limit": p.servo_torque_limit, "torque_limit": tuple(float(x) for x in p.torque_limit),
                "vl_constants": virtual_link_constants(p),
                "stop_dev": p.ankle_limit - math.radians(OFF_STOP_MARGIN_DEG)}

    def _build_plant(self, p: PendulumParams):
        """Make ``p`` the simulated plant (its chain, servo inertia and limit, virtual link constants);
        return its ChainSpec (:meth:`plant_terms`: the terms :mod:`envs.vector` reads too)."""
        self.plant_params = p
        self.plant_chain = pendulum_chain(p)
        terms = self.plant_terms(p)
        self.servo_inertia, self.servo_limit = terms["servo_inertia"], terms["servo_limit"]
        self._vl_constants = terms["vl_constants"]
        return terms["spec"]

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        options = self._check_reset_options(options)
        self._randomize_episode()           # draws first (envs.randomization), then the start
        q, qd, phase = self._draw_start(options)
        self._reset_common(q, qd, phase)
        return self._obs(), self._info()

    def _draw_start(self, options):
        """The episode's start (q, q̇ of all three joints) and disturbance phase, drawn from ``np_random``
        in this order: θ1, θ2 (``start="random"``), the phase (``phase="random"``)."""
        lim = self.plant_params.ankle_limit
        if "qpos" in options:
            q = np.asarray(options["qpos"], float).reshape(-1)
        elif self.start == "paper":
            q = np.radians(PAPER_START_DEG)
        else:
            d1, d2 = self.start_range
            q = np.array([math.pi / 2 + self.np_random.uniform(-min(d1, lim), min(d1, lim)),
                          self.np_random.uniform(-d2, d2)])
        qd = np.asarray(options.get("qvel", np.zeros(len(q))), float).reshape(-1)
        if q.shape not in ((2,), (3,)) or qd.shape != q.shape or not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
            raise ValueError(f"{self.env_id}: qpos and qvel must be 2 or 3 finite values each, of equal length")
        if abs(q[0] - math.pi / 2) > lim + 1e-9:
            raise ValueError(f"{self.env_id}: θ1 = {math.degrees(q[0]):.2f}° is outside the ankle stop "
                             f"(90 ± {self.plant_params.ankle_limit_deg}°)")
        phase = self._draw_phase()
        if q.shape == (2,):
            q3, qd3, _ = self.servo.target(0.0, phase)  # link 3 starts on its servo target
            q, qd = np.append(q, q3), np.append(qd, qd3)
        return q, qd, phase

    def theta_v(self, q, qd):
        """The plant's true virtual-link angle and rate (eqs. 4, 9), rad and rad/s."""
        th2n, th2n_dot = virtual_angle(*self._vl_constants, q[2], qd[2])
        return q[1] + th2n, qd[1] + th2n_dot

    def _obs(self):
        if self._noise_free:
            ang, rate = self.q_list, self.qd_list
        else:
            ang, rate = self._noisy(self.q_list, self.qd_list)
        obs = np.array([ang[0], ang[1], ang[2], rate[0], rate[1], rate[2]], dtype=np.float32)
        if self.diverged or abs(ang[1]) > _ANGLE_BOUND or abs(ang[2]) > _ANGLE_BOUND:
            obs = np.clip(obs, -OBS_BOUND, OBS_BOUND)
        return obs

    def _flags(self, a0=0.0):
        """(Δθ1, θv, θ̇v, on_stop, upright, reward) of the current state under the action ``a0``."""
        q, qd = self.q_list, self.qd_list
        C1, C2, C3 = self._vl_constants
        return step_terms(q[0], q[1], q[2], qd[1], qd[2], a0, C1, C2, C3, self.stop_dev, self.upright_dev,
                          self.stop_penalty, self.torque_cost)

    def _info(self, flags=None):
        dev1, tv, tvd, on_stop, upright, _ = self._flags() if flags is None else flags
        q, qd = self.q_list, self.qd_list
        buf = np.array(q + qd + self._applied)  # one array per step, the entries views of it
        info = {
            "qpos": buf[0:3], "qvel": buf[3:6], "theta_v": tv, "theta_v_dot": tvd,
            "on_stop": on_stop, "upright": upright, "balanced_now": upright and not on_stop,
            "torque": buf[6:7], "disturbance_qpos": q[2], "disturbance_qvel": qd[2],
            "time": self.steps * self.dt, "diverged": self.diverged, "action_clipped": self.action_clipped,
        }
        if self.randomization is not None:
            info["randomization"] = dict(self.randomization)
        return info

    def step(self, action):
        a = self._check_action(action)
        self._physics([a[0] * self.torque_limit_list[0]])
        flags = self._flags(a[0])
        tv, reward = flags[1], flags[5]
        fell = self.terminate_fall is not None and abs(tv) > self.terminate_fall
        terminated = self.diverged or fell
        truncated = (not terminated) and self.steps >= self.max_steps
        return self._obs(), float(reward), terminated, truncated, self._info(flags)
