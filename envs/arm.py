"""``TwoLinkArmTracking-v0``: Han & Hong's two-link manipulator tracking a joint reference.

Description
-----------
A two-link arm in the vertical plane (Han & Hong 1998, section IV; uniform rods,
m1 = 15.91 kg, m2 = 11.36 kg, l1 = l2 = 0.432 m), both joints torque-actuated,
simulated in PyBullet (or MuJoCo: ``engine="mujoco"``) at ``physics_hz`` (1 kHz).  At the tip sits the periodic
top disturbance: a 2.0 kg, 0.2 m payload rod on its own servo following
θp(t) = 45°·sin(πt + φ) (SPEC section 3), so its reaction forces act on the arm.
The task is to track the paper's reference from θ = (0, 0) to (57.5°, 35°) and
back: a cosine (eq. 45, 0.25 Hz) or a trapezoidal-velocity profile (2 s a move).

Angles as in the paper: θ1 from the horizontal, θ2 relative to link 1, θp of the
payload relative to link 2; counter-clockwise positive, gravity −z.

Action space
------------
``Box(-1, 1, (2,), float32)``: torque = action × ``torque_limit`` (shape (2,):
τ1, τ2 limits, default (250, 120) N·m; one number sets both).  Action 0 is zero
torque (no hidden gravity feed-forward).  An action outside [−1, 1] is clipped
(``info["action_clipped"]``); NaN/inf or a size other than 2 is a ValueError.

Observation space
-----------------
``Box(-bound, bound, (12,), float32)`` (angles ±100 rad, rates ±200 rad/s,
accelerations ±1000 rad/s²):

===  =========================================  ======
idx  observation                                unit
===  =========================================  ======
0-1  θ1, θ2 (joint angles)                      rad
2-3  θ̇1, θ̇2                                     rad/s
4-5  θd1, θd2 (reference)                       rad
6-7  θ̇d1, θ̇d2                                   rad/s
8-9  θ̈d1, θ̈d2                                   rad/s²
10   θp, payload angle relative to link 2       rad (0 when the disturbance is off)
11   θ̇p                                          rad/s
===  =========================================  ======

Measurement noise (``obs_noise``) is added to 0-3 and 10-11.

Reward
------
``r = exp(−(‖θd − θ‖ / σ)²) − c_τ ‖a‖²`` with σ = ``reward_sigma_deg`` (2°) and
c_τ = ``torque_cost`` (0.001): at most 1 per step, dense and bounded.

Starting state
--------------
θ uniform in ±``start_noise_deg`` (1°) about (0, 0), at rest; payload at its
servo target.  ``reset(options={"qpos": [θ1, θ2], "qvel": [θ̇1, θ̇2]})`` sets it.

Episode end
-----------
Truncated after ``episode_s`` (8 s: two full reference cycles); terminated only
if the simulation diverges (``info["diverged"]``).

Arguments
---------
Of this env (``ARM_DEFAULTS``), then the common ones listed at the end:

======================  ==========================================================
``reference``           ``"cosine"`` (default, eq. 45) or ``"trapezoid"``
``reference_kwargs``    None or a dict of the reference's fields (:mod:`envs.references`):
                        cosine ``amplitude_deg`` ((2,) deg), ``frequency_hz`` (Hz > 0);
                        trapezoid ``amplitude_deg``, ``move_s`` (s > 0),
                        ``accel_fraction``, ``decel_fraction``
``start_noise_deg``     float >= 0, deg: half-range of the random start about (0, 0) (1)
``reward_sigma_deg``    float > 0, deg: the reward's σ (2)
``torque_cost``         float >= 0: the reward's c_τ (0.001)
======================  ==========================================================

``disturbance`` as a dict: ``mode`` ("position" | "torque"), ``amplitude`` (deg in
position mode, 45; N·m in torque mode, 1.0), ``frequency_hz`` (Hz >= 0, 0.5),
``phase`` (rad, or "random"), ``servo_omega`` (rad/s > 0, 80), ``mass`` (kg > 0,
2.0), ``length`` (m > 0, 0.2).  Joints here: ``friction``, ``plant_friction``,
``torque_limit`` and a ``torque_pulse`` torque are (joint 1, joint 2).  Unknown
keys raise a TypeError listing the valid ones.

Info
----
``qpos``, ``qvel`` (true θ, θ̇), ``reference`` (θd, θ̇d, θ̈d as a (3, 2) array),
``error`` (θd − θ, rad), ``torque`` (mean applied torque over the step, N·m),
``disturbance_qpos``, ``disturbance_qvel``, ``time`` (s, steps × dt), ``diverged``,
``action_clipped``; with ``randomize``, ``randomization`` (the episode's draws).

Version history
---------------
* v0: first release.
"""
from __future__ import annotations

import math
from typing import Mapping

import numpy as np
from gymnasium import spaces

from .base import COMMON_ARGUMENTS_DOC, COMMON_DEFAULTS, OBS_LIMITS, PlanarRobotEnv, check_kwargs, square
from .disturbance import parse_disturbance
from .models import arm_chain, arm_payload_chain
from .params import ArmParams, PayloadParams
from .engines import arm_spec, fov_distance
from .references import REFERENCES, make_reference

ARM_DEFAULTS = dict(COMMON_DEFAULTS, **{
    "reference": "cosine",
    "reference_kwargs": None,
    "start_noise_deg": 1.0,
    "reward_sigma_deg": 2.0,
    "torque_cost": 0.001,
})
ARM_DISTURBANCE_DEFAULTS = {"mode": "position", "amplitude": 45.0, "frequency_hz": 0.5, "phase": 0.0,
                            "servo_omega": 80.0, "mass": 2.0, "length": 0.2, "torque_amplitude": 1.0}
# observation bounds: angles ±100 rad, rates ±200 rad/s (the divergence limit), accelerations ±1e3 rad/s²
OBS_BOUND = np.array([OBS_LIMITS["angle"]] * 2 + [OBS_LIMITS["rate"]] * 2 + [OBS_LIMITS["angle"]] * 2
                     + [OBS_LIMITS["rate"]] * 2 + [OBS_LIMITS["accel"]] * 2 + [OBS_LIMITS["angle"], OBS_LIMITS["rate"]],
                     dtype=np.float32)
_ANGLE_BOUND = float(OBS_LIMITS["angle"])  # rad, as a Python float (cheaper than a numpy scalar)
PAYLOAD_SERVO_LIMIT = 50.0  # N·m, the payload servo's torque limit
ARM_DISTURBANCE_KEYS = ("mode", "amplitude", "frequency_hz", "phase", "servo_omega", "mass", "length")


def step_terms(q0, q1, r0, r1, a0, a1, sigma, torque_cost):
    """The tracking error θd − θ (rad) and the reward of one step: the one definition (the single env
    calls it, :mod:`envs.vector` compiles it).  θ, θd in rad, the action in [−1, 1], σ in rad."""
    e0, e1 = r0 - q0, r1 - q1
    reward = math.exp(-(e0 * e0 + e1 * e1) / square(sigma)) - torque_cost * (a0 * a0 + a1 * a1)
    return e0, e1, reward


class TwoLinkArmTrackingEnv(PlanarRobotEnv):
    __doc__ = __doc__ + COMMON_ARGUMENTS_DOC
    env_id = "TwoLinkArmTracking-v0"
    default_episode_s = 8.0
    n_robot_joints = 2

    def __init__(self, **kwargs):
        opts = check_kwargs(kwargs, ARM_DEFAULTS, self.env_id)
        self.plant_params, self.nominal_params = self._apply_params(ArmParams(), opts)
        self.disturbance = parse_disturbance(opts["disturbance"], ARM_DISTURBANCE_DEFAULTS, ARM_DISTURBANCE_KEYS)
        self.reference = self._parse_reference(opts["reference"], opts["reference_kwargs"])
        self._setup_common(opts)
        noise, sigma, self.torque_cost = self._floats(opts, ("start_noise_deg", "reward_sigma_deg", "torque_cost"),
                                                      positive=("reward_sigma_deg",))
        self.start_noise, self.sigma = math.radians(noise), math.radians(sigma)

        p = self.plant_params
        self.payload = (None if self.disturbance is None else
                        PayloadParams(mass=self.disturbance.mass, length=self.disturbance.length))
        self.actuated = [0, 1]
        self.disturbance_joint = None if self.payload is None else 2
        terms = self.plant_terms(p, self.payload)
        if self.payload is not None:
            self.servo_inertia, self.servo_limit = terms["servo_inertia"], terms["servo_limit"]
        self.torque_limit = np.array(p.torque_limit)
        self.torque_limit_list = list(terms["torque_limit"])
        self.world = self._make_world(self._build_plant(p))
        self.camera_target = (0.35, 0.0, 0.1)
        self.camera_distance = fov_distance(2.4)
        self.metadata = dict(self.metadata, render_fps=int(round(1 / self.dt)))
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self._action_shape = self.action_space.shape
        self._noise_free = self.obs_noise == (0.0, 0.0)
        self.observation_space = spaces.Box(-OBS_BOUND, OBS_BOUND, dtype=np.float32)

    @staticmethod
    def _parse_reference(kind, kwargs):
        """The reference from the ``reference`` and ``reference_kwargs`` kwargs, or an error naming them."""
        if not isinstance(kind, str) or kind not in REFERENCES:
            err = TypeError if not isinstance(kind, str) else ValueError
            raise err(f"reference must be one of {sorted(REFERENCES)}, got {kind!r} ({type(kind).__name__})")
        if kwargs is not None and not isinstance(kwargs, Mapping):
            raise TypeError(f"reference_kwargs must be None or a dict of the {kind} reference's fields "
                            f"(see envs.references), got {kwargs!r} ({type(kwargs).__name__})")
        try:
            return make_reference(kind, **dict(kwargs or {}))
        except (TypeError, ValueError) as exc:
            raise type(exc)(f"reference_kwargs: {exc}") from None

    @staticmethod
    def plant_terms(p: ArmParams, payload: PayloadParams | None) -> dict:
        """What the physics reads from the plant's parameters: the chain ``spec``, ``servo_inertia``
        (the payload about its joint, kg·m²; None without payload), ``servo_limit`` (N·m) and
        ``torque_limit`` (N·m per joint).  :mod:`envs.vector` fills each env's arrays from it."""
        return {"spec": arm_spec(p, payload),
                "servo_inertia": None if payload is None else payload.link().inertia_joint,
                "servo_limit": PAYLOAD_SERVO_LIMIT, "torque_limit": tuple(float(x) for x in p.torque_limit)}

    def _build_plant(self, p: ArmParams):
        """Make ``p`` the simulated plant (its chain, with the payload; the servo's inertia and limit);
        return its ChainSpec (:meth:`plant_terms`: the terms :mod:`envs.vector` reads too)."""
        self.plant_params = p
        self.plant_chain = arm_chain(p) if self.payload is None else arm_payload_chain(p, self.payload)
        terms = self.plant_terms(p, self.payload)
        if self.payload is not None:
            self.servo_inertia, self.servo_limit = terms["servo_inertia"], terms["servo_limit"]
        return terms["spec"]

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        options = self._check_reset_options(options)
        self._randomize_episode()           # draws first (envs.randomization), then the start
        q, qd, phase = self._draw_start(options)
        self._reset_common(q, qd, phase)
        self._update_ref()
        return self._obs(), self._info(*self._error())

    def _draw_start(self, options):
        """The episode's start (q, q̇, the payload's included) and disturbance phase, drawn from
        ``np_random`` in this order: θ1, θ2, the phase (``phase="random"``)."""
        if "qpos" in options:
            q = np.asarray(options["qpos"], float).reshape(-1)[:2]
        else:
            q = self.np_random.uniform(-self.start_noise, self.start_noise, size=2)
        qd = np.asarray(options.get("qvel", np.zeros(2)), float).reshape(-1)[:2]
        if q.shape != (2,) or qd.shape != (2,) or not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
            raise ValueError(f"{self.env_id}: qpos and qvel must be 2 finite values each")
        phase = self._draw_phase()
        if self.disturbance is not None:  # the payload starts on its servo target
            pt, pdt, _ = self.disturbance.target(0.0, phase)
            q, qd = np.append(q, pt), np.append(qd, pdt)
        return q, qd, phase

    def _update_ref(self):
        self._ref_t = self.reference(self.t)  # ((θd1, θd2), (θ̇d1, θ̇d2), (θ̈d1, θ̈d2)) at the current time

    def _obs(self):
        if self._noise_free:
            ang, rate = self.q_list, self.qd_list
        else:
            ang, rate = self._noisy(self.q_list, self.qd_list)
        (r0, r1), (v0, v1), (a0, a1) = self._ref_t
        pq, pqd = (ang[2], rate[2]) if self.payload is not None else (0.0, 0.0)
        obs = np.array([ang[0], ang[1], rate[0], rate[1], r0, r1, v0, v1, a0, a1, pq, pqd], dtype=np.float32)
        if self.diverged or abs(ang[0]) > _ANGLE_BOUND or abs(ang[1]) > _ANGLE_BOUND:
            obs = np.clip(obs, -OBS_BOUND, OBS_BOUND)
        return obs

    def _info(self, e0, e1):
        q, qd, T = self.q_list, self.qd_list, self._applied
        (r0, r1), (v0, v1), (c0, c1) = self._ref_t
        # one array per step, the entries views of it (fewer allocations on the hot path)
        buf = np.array([q[0], q[1], qd[0], qd[1], r0, r1, v0, v1, c0, c1, e0, e1, T[0], T[1]])
        pay = self.payload is not None
        info = {
            "qpos": buf[0:2], "qvel": buf[2:4], "reference": buf[4:10].reshape(3, 2), "error": buf[10:12],
            "torque": buf[12:14],
            "disturbance_qpos": q[2] if pay else 0.0, "disturbance_qvel": qd[2] if pay else 0.0,
            "time": self.steps * self.dt, "diverged": self.diverged, "action_clipped": self.action_clipped,
        }
        if self.randomization is not None:
            info["randomization"] = dict(self.randomization)
        return info

    def _error(self):
        (r0, r1), _, _ = self._ref_t
        return r0 - self.q_list[0], r1 - self.q_list[1]

    def step(self, action):
        a = self._check_action(action)
        lim = self.torque_limit_list
        self._physics([a[0] * lim[0], a[1] * lim[1]])
        self._ref_t = self.reference(self.t)
        q = self.q_list
        (r0, r1), _, _ = self._ref_t
        e0, e1, reward = step_terms(q[0], q[1], r0, r1, a[0], a[1], self.sigma, self.torque_cost)
        terminated = self.diverged
        truncated = (not terminated) and self.steps >= self.max_steps
        return self._obs(), float(reward), terminated, truncated, self._info(e0, e1)
