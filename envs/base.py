"""What both environments share: options, the control/physics step, robustness knobs.

An env subclass supplies its parameters, URDF, observation and reward; this class
validates keyword arguments (unknown keys raise a TypeError that lists the valid
ones), maps actions in [−1, 1] to torques (action 0 is zero torque), runs the
physics sub-steps with the disturbance servo evaluated at every sub-step, and
applies the robustness conditions the evaluation suites sweep:

=================  ==========================================================
``obs_noise``      (angle std rad, rate std rad/s) Gaussian measurement noise
``action_delay_s`` s, transport delay of the torque command (whole control steps)
``torque_lag_s``   s, first-order lag of the actuator torque (per sub-step)
``torque_pulse``   {"time_s", "duration_s", "torque"}: an external torque pulse
                   (N·m per robot joint, passive joints included) -- a push
``plant_error``    {param: factor}: the simulated plant's parameters scaled while
                   the model that controllers read (``nominal_params``) is not
``plant_friction`` viscous friction (N·m·s/rad per joint) of the plant only
                   (``friction`` changes the plant and the nominal model alike)
``randomize``      None, or ranges drawn at every reset (plant, disturbance, noise,
                   delay, lag, pulse): :mod:`envs.randomization`; the episode's
                   draws in ``info["randomization"]``
=================  ==========================================================

Engine: ``engine="pybullet"`` (default) or ``"mujoco"`` (with ``integrator=``
"RK4" (default), "Euler" or "implicitfast"), behind :mod:`envs.engines`: the
same parameters, observation, action, reward, info, start states, servo and
knobs.  An unknown engine or integrator is a ValueError naming the valid ones;
MuJoCo not installed is an :class:`envs.engines.EngineError`.

Conventions of both envs: an action outside [−1, 1] is **clipped** (a NaN or
infinity is refused) and ``info["action_clipped"]`` says whether this step's
was; an action of the right size but another shape (a scalar for the one-joint
pendulum, a (2, 1) array for the arm) is accepted and flattened, any other size
refused.  ``friction``, ``plant_friction`` and ``torque_limit`` take one value per
joint (a tuple, shapes in the env docstrings) or one number for every joint.
``info["time"]`` is ``steps × dt`` (no accumulated rounding).  ``render()``
without ``render_mode="rgb_array"`` warns and returns None.
"""
from __future__ import annotations

import collections
import dataclasses
import math
from typing import Any, Mapping

import gymnasium as gym
import numpy as np

from .disturbance import Disturbance
from .engines import ChainSpec, World, check_engine, make_world
from . import randomization as _rand

COMMON_DEFAULTS: dict[str, Any] = {
    "disturbance": "default",
    "friction": None,          # None: the params' default
    "torque_limit": None,      # None: the params' default
    "control_hz": 200.0,
    "physics_hz": 1000.0,
    "episode_s": None,         # None: the env's default
    "params": None,            # overrides of the robot's parameters (plant and nominal model)
    "plant_error": None,       # {name: factor}: the plant only
    "plant_friction": None,    # viscous friction of the plant only (N·m·s/rad per joint)
    "obs_noise": (0.0, 0.0),
    "action_delay_s": 0.0,
    "torque_lag_s": 0.0,
    "torque_pulse": None,
    "randomize": None,         # None | ranges drawn per episode (envs.randomization)
    "render_mode": None,
    "render_size": (320, 240),
    "engine": "pybullet",      # "pybullet" | "mujoco"
    "integrator": None,        # MuJoCo only: "RK4" (None: the default) | "Euler" | "implicitfast"
}

DIVERGED_RATE = 200.0  # rad/s: a joint faster than this means the simulation blew up
OBS_LIMITS = {"angle": 100.0, "rate": DIVERGED_RATE, "accel": 1000.0}  # observation-space bounds


def check_kwargs(kwargs: Mapping[str, Any], defaults: Mapping[str, Any], env_id: str) -> dict[str, Any]:
    unknown = sorted(set(kwargs) - set(defaults))
    if unknown:
        raise TypeError(f"{env_id}: unknown keyword argument(s) {unknown}; valid: {sorted(defaults)}")
    out = dict(defaults)
    out.update(kwargs)
    return out


def _finite_pair(value, name):
    v = tuple(float(x) for x in value)
    if len(v) != 2 or any(not math.isfinite(x) or x < 0 for x in v):
        raise ValueError(f"{name} must be two finite numbers >= 0, got {value!r}")
    return v


class PlanarRobotEnv(gym.Env):
    """Base class: see the module docstring.  Not registered itself."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}
    env_id = "PlanarRobot"
    default_episode_s = 10.0

    # subclasses set: self.plant_params, self.nominal_params, self.world_urdf,
    # self.actuated (joint indices), self.disturbance_joint (or None),
    # self.n_robot_joints, self.torque_limit (np.array)
    def _setup_common(self, opts: dict[str, Any]) -> None:
        self.opts = opts
        self.engine = opts["engine"]
        self._engine_opts = check_engine(opts["engine"], opts["integrator"])
        if opts["render_mode"] not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {opts['render_mode']!r}")
        self.render_mode = opts["render_mode"]
        control_hz, physics_hz = float(opts["control_hz"]), float(opts["physics_hz"])
        if not (math.isfinite(control_hz) and control_hz > 0 and math.isfinite(physics_hz) and physics_hz > 0):
            raise ValueError(f"control_hz and physics_hz must be > 0, got {control_hz}, {physics_hz}")
        n_sub = physics_hz / control_hz
        if abs(n_sub - round(n_sub)) > 1e-9 or round(n_sub) < 1:
            raise ValueError(f"physics_hz ({physics_hz}) must be a whole multiple of control_hz ({control_hz})")
        self.n_sub = int(round(n_sub))
        self.physics_dt = 1.0 / physics_hz
        self.dt = self.n_sub * self.physics_dt           # control period, s
        episode_s = self.default_episode_s if opts["episode_s"] is None else float(opts["episode_s"])
        if not (math.isfinite(episode_s) and episode_s > 0):
            raise ValueError(f"episode_s must be > 0, got {episode_s}")
        self.episode_s = episode_s
        self.max_steps = int(round(episode_s / self.dt))
        self.obs_noise = _finite_pair(opts["obs_noise"], "obs_noise")
        for key in ("action_delay_s", "torque_lag_s"):
            v = float(opts[key])
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{key} must be a finite number >= 0, got {opts[key]!r}")
        self.delay_steps = int(round(float(opts["action_delay_s"]) / self.dt))
        self.torque_lag_s = float(opts["torque_lag_s"])
        self.pulse = self._parse_pulse(opts["torque_pulse"])
        self._setup_randomize(opts)
        rs = tuple(int(x) for x in opts["render_size"])
        if len(rs) != 2 or min(rs) < 16:
            raise ValueError(f"render_size must be (width, height) >= 16, got {opts['render_size']!r}")
        self.render_size = rs

    @staticmethod
    def _floats(opts, keys, positive=()) -> list[float]:
        """opts[key] as finite floats >= 0 (> 0 for the keys in ``positive``), or a ValueError."""
        out = []
        for key in keys:
            v = float(opts[key])
            if not math.isfinite(v) or v < 0 or (key in positive and v == 0):
                raise ValueError(f"{key} must be a finite number {'> 0' if key in positive else '>= 0'}, "
                                 f"got {opts[key]!r}")
            out.append(v)
        return out

    def _check_reset_options(self, options) -> dict:
        options = dict(options or {})
        unknown = sorted(set(options) - {"qpos", "qvel"})
        if unknown:
            raise TypeError(f"{self.env_id}: unknown reset option(s) {unknown}; valid: ['qpos', 'qvel']")
        return options

    def _make_world(self, spec: ChainSpec) -> World:
        """The engine's world for this robot (the only place an env meets the engine)."""
        return make_world(self.engine, spec, self.physics_dt, **self._engine_opts)

    @staticmethod
    def _per_joint(value, n: int, name: str) -> tuple:
        """A per-joint tuple from a sequence, or one number broadcast to every joint."""
        if isinstance(value, (int, float, np.number)) and not isinstance(value, bool):
            return (float(value),) * n
        try:
            return tuple(float(x) for x in value)
        except (TypeError, ValueError):
            raise ValueError(f"{name} must be a number or {n} numbers (one per joint), got {value!r}") from None

    def _apply_params(self, base, opts):
        """(plant, nominal) parameters from the defaults, ``params``, friction/torque_limit, ``plant_error``."""
        overrides = dict(opts["params"] or {})
        if opts["friction"] is not None:
            overrides["friction"] = self._per_joint(opts["friction"], len(base.friction), "friction")
        if opts["torque_limit"] is not None:
            overrides["torque_limit"] = self._per_joint(opts["torque_limit"], len(base.torque_limit), "torque_limit")
        nominal = base.replace(**overrides)
        err = dict(opts["plant_error"] or {})
        valid = [f.name for f in dataclasses.fields(nominal)
                 if isinstance(getattr(nominal, f.name), (int, float)) and not isinstance(getattr(nominal, f.name), bool)]
        unknown = sorted(set(err) - set(valid))
        if unknown:
            raise TypeError(f"{self.env_id}: unknown plant_error parameter(s) {unknown}; valid: {valid}")
        for k, f in err.items():
            if not (isinstance(f, (int, float)) and math.isfinite(f) and f > 0):
                raise ValueError(f"plant_error[{k!r}] must be a factor > 0, got {f!r}")
        plant = nominal.replace(**{k: getattr(nominal, k) * f for k, f in err.items()})
        if opts["plant_friction"] is not None:
            plant = plant.replace(friction=self._per_joint(opts["plant_friction"], len(base.friction),
                                                           "plant_friction"))
        return plant, nominal

    def _parse_pulse(self, pulse):
        if pulse is None:
            return None
        if not isinstance(pulse, Mapping):
            raise TypeError(f"torque_pulse must be a dict with time_s, duration_s, torque; got {pulse!r}")
        keys = {"time_s", "duration_s", "torque"}
        unknown = sorted(set(pulse) - keys)
        if unknown or not keys <= set(pulse):
            raise TypeError(f"torque_pulse needs exactly the keys {sorted(keys)}, got {sorted(pulse)}")
        torque = np.atleast_1d(np.asarray(pulse["torque"], float))
        if torque.shape == (1,):
            torque = np.repeat(torque, self.n_robot_joints)
        if torque.shape != (self.n_robot_joints,) or not np.all(np.isfinite(torque)):
            raise ValueError(f"torque_pulse torque must be {self.n_robot_joints} finite values (N·m), got {pulse['torque']!r}")
        t0, dur = float(pulse["time_s"]), float(pulse["duration_s"])
        if not (math.isfinite(t0) and t0 >= 0 and math.isfinite(dur) and dur > 0):
            raise ValueError(f"torque_pulse needs time_s >= 0 and duration_s > 0, got {t0}, {dur}")
        return t0, t0 + dur, torque

    # -- randomization (envs.randomization) ------------------------------------------
    def _setup_randomize(self, opts) -> None:
        """Check ``randomize`` and keep the fixed (kwarg) values the episode's draws replace."""
        self._randomize = _rand.check_spec(opts["randomize"], self.env_id)
        self.randomization = None  # the episode's draws (a flat dict), or None without ``randomize``
        if self._randomize is None:
            return
        if "disturbance" in self._randomize and self.disturbance is None:
            raise _rand.RandomizationError(f"{self.env_id}: randomize['disturbance'] needs the disturbance on "
                                           f"(the env has disturbance=None)")
        # what a draw is applied to (a delay, lag or pulse the spec randomizes is replaced outright)
        self._fixed = {"plant": self.plant_params, "disturbance": self.disturbance, "obs_noise": self.obs_noise}

    def _randomize_episode(self) -> None:
        """Draw this episode's values (``self.np_random``) and apply them; called first in ``reset``."""
        spec = self._randomize
        if spec is None:
            return
        fixed = self._fixed
        n_fr = len(fixed["plant"].friction)
        draws = _rand.draw(self.np_random, spec, n_friction=n_fr)
        kw = _rand.episode_kwargs(spec, draws, n_friction=n_fr)
        plant = fixed["plant"]
        factors = _rand.plant_factors(plant, draws, self.env_id)
        if factors:
            plant = plant.replace(**{k: getattr(plant, k) * f for k, f in factors.items()})
        if "plant_friction" in kw:
            plant = plant.replace(friction=kw["plant_friction"])
        if plant != self.plant_params:
            chain = self._build_plant(plant)
            if not self.world.rebuild(chain):
                self.world.close()
                self.world = self._make_world(chain)
        if "disturbance" in kw:
            self.disturbance = dataclasses.replace(fixed["disturbance"], **kw["disturbance"])
        if "obs_noise" in kw:
            sa, sr = fixed["obs_noise"]
            self.obs_noise = (kw["obs_noise"].get("angle", sa), kw["obs_noise"].get("rate", sr))
            self._noise_free = self.obs_noise == (0.0, 0.0)
        if "action_delay_s" in kw:
            self.delay_steps = int(round(kw["action_delay_s"] / self.dt))
        if "torque_lag_s" in kw:
            self.torque_lag_s = kw["torque_lag_s"]
        if "torque_pulse" in kw:
            self.pulse = self._parse_pulse(kw["torque_pulse"])
        self.randomization = draws

    # -- the loop -----------------------------------------------------------------
    def _draw_phase(self) -> float:
        """The disturbance phase for this episode (seeded when ``phase="random"``)."""
        d = self.disturbance
        if d is not None and d.phase == "random":
            return float(self.np_random.uniform(0.0, 2 * math.pi))
        return 0.0 if d is None else float(d.phase)

    def _reset_common(self, q0: np.ndarray, qd0: np.ndarray, phase: float) -> None:
        self.world.load()
        self.world.reset_state(q0, qd0)
        self.t = 0.0
        self.steps = 0
        self.action_clipped = False
        self.dist_phase = phase
        n = len(self.actuated)
        self._queue = collections.deque([[0.0] * n] * self.delay_steps)
        self._tau_act = [0.0] * n
        self._servo_fn = (None if self.disturbance_joint is None else
                          self.servo.servo_law(phase, self.servo_inertia, self.servo_limit))
        # torques of the common case are placed by list concatenation: (zeros before, zeros after)
        act = list(self.actuated)
        self._pad = (([0.0] * act[0], [0.0] * (self.world.n - act[-1] - 1))
                     if act == list(range(act[0], act[0] + n)) else None)
        self._fast = self.torque_lag_s <= 0 and self.pulse is None
        self.q_list, self.qd_list = self.world.state_lists()
        self._applied = [0.0] * n
        self.diverged = False

    @property
    def q(self) -> np.ndarray:
        """The plant's true joint angles now, rad (every joint, the disturbance link's included)."""
        return np.array(self.q_list)

    @property
    def qd(self) -> np.ndarray:
        """The plant's true joint rates now, rad/s."""
        return np.array(self.qd_list)

    def _check_action(self, action) -> list[float]:
        """Validate an action; return it clipped to [−1, 1] as a list of floats.

        Sets ``self.action_clipped`` (reported as ``info["action_clipped"]``).
        """
        if type(action) is np.ndarray and action.shape == self._action_shape:
            out = action.tolist()                 # the common case: no conversion, no reshape
        else:
            try:
                a = np.asarray(action, dtype=np.float64)
            except (TypeError, ValueError):
                raise ValueError(f"{self.env_id}: action must be numeric, got {action!r}") from None
            if a.size != self._action_shape[0]:
                raise ValueError(f"{self.env_id}: action must have shape {self._action_shape}, "
                                 f"got {np.shape(action)}")
            out = a.reshape(self._action_shape).tolist()
        if not math.isfinite(sum(out)):
            raise ValueError(f"{self.env_id}: action contains NaN or infinity: {action!r}")
        if max(out) > 1.0 or min(out) < -1.0:
            self.action_clipped = True
            return [-1.0 if x < -1.0 else (1.0 if x > 1.0 else x) for x in out]
        self.action_clipped = False
        return out

    def _physics(self, tau_cmd: list[float]) -> None:
        """Run one control period under the commanded torques (N·m, one per actuated joint).

        Leaves the new joint state in ``q_list``/``qd_list`` and the mean applied
        actuator torque over the period (N·m) in ``_applied``.  The disturbance
        servo, the torque lag and the pulse are evaluated at every physics sub-step;
        torques are re-sent before every engine step.
        """
        if self.delay_steps:
            self._queue.append(tau_cmd)
            tau_cmd = self._queue.popleft()
        world = self.world
        t0 = self.t
        if self._fast and self._pad is not None:  # the common case: constant torque over the period
            pre, post = self._pad
            world.run(pre + tau_cmd + post, self.n_sub, self._servo_fn, self.disturbance_joint, t0)
            self._applied = tau_cmd
        else:
            self._physics_general(tau_cmd, t0)
        # the clock that samples the servo target and the reference: kept as the running sum t0 + dt
        # (not steps * dt) so every PyBullet trace stays bit-identical to the committed results (the
        # paper-start recovery of dip-hybrid is chaotic: one ulp of servo time changes its verdict);
        # info["time"] reports steps * dt (see time_s)
        self.t = t0 + self.dt
        self.steps += 1
        q, qd = world.state_lists()
        # a NaN or infinity anywhere makes the sum non-finite
        if not math.isfinite(sum(q) + sum(qd)) or max(qd) > DIVERGED_RATE or min(qd) < -DIVERGED_RATE:
            self.diverged = True
            q = np.nan_to_num(np.array(q), nan=0.0, posinf=0.0, neginf=0.0).tolist()
            qd = np.clip(np.nan_to_num(np.array(qd), nan=0.0), -DIVERGED_RATE, DIVERGED_RATE).tolist()
        self.q_list, self.qd_list = q, qd

    def _physics_general(self, tau_cmd: list[float], t0: float) -> None:
        """Sub-step by sub-step: the torque lag, the pulse, any actuated-joint layout."""
        world, act, dt = self.world, self.actuated, self.physics_dt
        dj, servo_fn, pulse, lag = self.disturbance_joint, self._servo_fn, self.pulse, self.torque_lag_s
        tau = [0.0] * world.n
        if lag <= 0 and pulse is None:
            for i, j in enumerate(act):
                tau[j] = tau_cmd[i]
            world.run(tau, self.n_sub, servo_fn, dj, t0)
            self._applied = tau_cmd
            return
        alpha = 1.0 - math.exp(-dt / lag) if lag > 0 else 1.0
        acc = [0.0] * len(act)
        for k in range(self.n_sub):
            t = t0 + k * dt
            self._tau_act = [ta + alpha * (tc - ta) for ta, tc in zip(self._tau_act, tau_cmd)]
            for j in range(world.n):
                tau[j] = 0.0
            for i, j in enumerate(act):
                tau[j] = self._tau_act[i]
                acc[i] += self._tau_act[i]
            if pulse is not None and pulse[0] <= t < pulse[1]:
                for j in range(self.n_robot_joints):
                    tau[j] += float(pulse[2][j])
            if dj is not None:
                q3, qd3 = world.joint_state(dj)
                tau[dj] = servo_fn(t, q3, qd3)
            world.set_torques(tau)
            world.step()
        self._applied = (np.array(acc) / self.n_sub).tolist()

    def _noisy(self, angles, rates):
        """Angles and rates as measured: with ``obs_noise`` drawn from the env's generator."""
        sa, sr = self.obs_noise
        if sa == 0 and sr == 0:
            return angles, rates
        angles, rates = np.asarray(angles), np.asarray(rates)
        if sa > 0:
            angles = angles + self.np_random.normal(0.0, sa, size=angles.shape)
        if sr > 0:
            rates = rates + self.np_random.normal(0.0, sr, size=rates.shape)
        return angles, rates

    @property
    def servo(self) -> Disturbance:
        """The disturbance servo's drive (a zero-amplitude hold when the disturbance is off)."""
        return self.disturbance if self.disturbance is not None else self._hold

    _hold = Disturbance(mode="position", amplitude=0.0, frequency_hz=0.0)

    def render(self):
        if self.render_mode != "rgb_array":
            gym.logger.warn(f"{self.env_id}: render() called without render_mode='rgb_array' "
                            f"(got render_mode={self.render_mode!r}); returning None")
            return None
        w, h = self.render_size
        return self.world.render(w, h, self.camera_target, self.camera_distance)

    def close(self):
        if getattr(self, "world", None) is not None:
            self.world.close()
            self.world = None
