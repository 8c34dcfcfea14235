"""What both environments share: options, the control/physics step, robustness knobs.

An env subclass supplies its parameters, URDF, observation and reward; this class
validates keyword arguments (unknown keys raise a TypeError that lists the valid
ones; a wrong type is a TypeError, a wrong value a ValueError, each naming the kwarg
and its form), maps actions in [−1, 1] to torques (action 0 is zero torque), runs
the physics sub-steps with the disturbance servo evaluated at every sub-step, and
applies the robustness conditions the evaluation suites sweep.  The common keyword
arguments (:data:`COMMON_DEFAULTS`) are listed in :data:`COMMON_ARGUMENTS_DOC`, which
each env's docstring ends with.

Engine: ``engine="pybullet"`` (default), ``"mujoco"`` (with ``integrator=``
"RK4" (default), "Euler" or "implicitfast") or ``"analytic"`` (the compiled chain
model, :mod:`envs.engines.analytic`), behind :mod:`envs.engines`: the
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
    "engine": "pybullet",      # "pybullet" | "mujoco" | "analytic"
    "integrator": None,        # MuJoCo only: "RK4" (None: the default) | "Euler" | "implicitfast"
}

COMMON_ARGUMENTS_DOC = """
Common arguments
----------------
Of both envs (:mod:`envs.base`); n is the env's number of robot joints or actuated
joints as given.  ``None`` keeps the default named.

======================  ==========================================================
``disturbance``         None (the top link held at 0), ``"default"``, or a dict of
                        the env's disturbance fields (see the env's arguments above)
``friction``            float or (2,) floats >= 0, N·m·s/rad: viscous friction per
                        joint of the plant *and* the nominal model (None: the params')
``torque_limit``        float or (n actuated,) floats > 0, N·m: action ±1 maps to ±limit
``control_hz``          float > 0, Hz: control rate (200); ``step()`` is 1/control_hz s
``physics_hz``          float > 0, Hz: physics rate (1000), a whole multiple of control_hz
``episode_s``           float > 0, s: episode length (None: the env's default)
``params``              dict {parameter: value} of the robot's parameter dataclass
                        (:mod:`envs.params`): plant and nominal model alike
``plant_error``         dict {parameter: factor > 0}: the plant's numeric parameters
                        scaled while ``nominal_params`` (what controllers read) is not,
                        e.g. ``{"m2": 1.2}``
``plant_friction``      float or (2,) floats >= 0, N·m·s/rad: viscous friction of the
                        plant only
``obs_noise``           (angle std rad, rate std rad/s), floats >= 0: Gaussian
                        measurement noise from the env's seeded generator ((0, 0))
``action_delay_s``      float >= 0, s: transport delay of the torque command, rounded
                        to whole control steps (0)
``torque_lag_s``        float >= 0, s: time constant of a first-order actuator lag,
                        applied per physics sub-step (0)
``torque_pulse``        None or dict {"time_s": s >= 0, "duration_s": s > 0,
                        "torque": N·m, one number or one per robot joint (passive
                        joints included)}: an external torque pulse -- a push
``randomize``           None or a dict of ranges drawn at every reset (``plant``,
                        ``plant_friction``, ``disturbance``, ``obs_noise``,
                        ``action_delay_s``, ``torque_lag_s``, ``torque_pulse``; and
                        ``one_factor: true`` to move one of them an episode, with
                        ``one_factor_weights`` saying how often each is picked):
                        :mod:`envs.randomization`; the draws in ``info["randomization"]``;
                        ``env.unwrapped.set_randomize_fraction(f)`` narrows them (a curriculum)
``render_mode``         None or ``"rgb_array"``
``render_size``         (width px, height px), whole numbers >= 16 ((320, 240))
``engine``              ``"pybullet"`` (default), ``"mujoco"`` or ``"analytic"``
``integrator``          MuJoCo only: None (``"RK4"``), ``"RK4"``, ``"Euler"`` or
                        ``"implicitfast"``
======================  ==========================================================
"""

__all__ = ["COMMON_ARGUMENTS_DOC", "COMMON_DEFAULTS", "DIVERGED_RATE", "OBS_LIMITS", "PlanarRobotEnv", "noisy",
           "check_kwargs", "check_number", "check_numbers"]

DIVERGED_RATE = 200.0  # rad/s: a joint faster than this means the simulation blew up
OBS_LIMITS = {"angle": 100.0, "rate": DIVERGED_RATE, "accel": 1000.0}  # observation-space bounds


def square(x: float) -> float:
    """``x ** 2`` as Python computes it: C ``pow(x, 2.0)``, which is not always ``x * x`` (1 ulp off in
    about 1 case in 1,400, measured).  The rewards are written with it so that the compiled copy of
    them in :mod:`envs.vector` calls the same ``pow`` and gives the same numbers."""
    return x ** 2


def check_kwargs(kwargs: Mapping[str, Any], defaults: Mapping[str, Any], env_id: str) -> dict[str, Any]:
    unknown = sorted(set(kwargs) - set(defaults))
    if unknown:
        raise TypeError(f"{env_id}: unknown keyword argument(s) {unknown}; valid: {sorted(defaults)}")
    out = dict(defaults)
    out.update(kwargs)
    return out


def _is_number(value) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))


def check_number(value, name: str, *, positive: bool = False, unit: str = "") -> float:
    """``value`` as a finite float >= 0 (> 0 when ``positive``); a wrong type is a TypeError.

    The messages name the kwarg and give its form, e.g. "torque_lag_s must be a finite
    number >= 0 (s), got 'x' (str)".
    """
    form = f"a finite number {'> 0' if positive else '>= 0'}" + (f" ({unit})" if unit else "")
    if not _is_number(value):
        raise TypeError(f"{name} must be {form}, got {value!r} ({type(value).__name__})")
    v = float(value)
    if not math.isfinite(v) or v < 0 or (positive and v == 0):
        raise ValueError(f"{name} must be {form}, got {value!r}")
    return v


def check_numbers(value, name: str, n: int, form: str, *, positive: bool = False) -> tuple[float, ...]:
    """``value`` as ``n`` finite floats >= 0 (> 0 when ``positive``) from a sequence.

    ``form`` is the kwarg's shape in words, e.g. "(angle std rad, rate std rad/s)"; a scalar,
    a string or a mapping is a TypeError, a wrong length or range a ValueError.
    """
    if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, "__len__") \
            or not all(_is_number(x) for x in value):
        raise TypeError(f"{name} must be {form}, got {value!r} ({type(value).__name__})")
    v = tuple(float(x) for x in value)
    if len(v) != n or any(not math.isfinite(x) or x < 0 or (positive and x == 0) for x in v):
        raise ValueError(f"{name} must be {form}: {n} finite numbers {'> 0' if positive else '>= 0'}, "
                         f"got {value!r}")
    return v


def noisy(rng: np.random.Generator, obs_noise: tuple[float, float], angles, rates):
    """Angles (rad) and rates (rad/s) as measured: plus Gaussian noise of std ``obs_noise`` = (angle, rate)
    drawn from ``rng`` (the angles' first, then the rates'; none for a zero std).  The single env's and
    the vector env's rows' one rule."""
    sa, sr = obs_noise
    if sa == 0 and sr == 0:
        return angles, rates
    angles, rates = np.asarray(angles), np.asarray(rates)
    if sa > 0:
        angles = angles + rng.normal(0.0, sa, size=angles.shape)
    if sr > 0:
        rates = rates + rng.normal(0.0, sr, size=rates.shape)
    return angles, rates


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
        for key in ("engine", "integrator"):
            if opts[key] is not None and not isinstance(opts[key], str):
                raise TypeError(f"{key} must be a string (see the envs.base docstring), got {opts[key]!r} "
                                f"({type(opts[key]).__name__})")
        self.engine = opts["engine"]
        self._engine_opts = check_engine(opts["engine"], opts["integrator"])
        if opts["render_mode"] is not None and not isinstance(opts["render_mode"], str):
            raise TypeError(f"render_mode must be None or 'rgb_array', got {opts['render_mode']!r} "
                            f"({type(opts['render_mode']).__name__})")
        if opts["render_mode"] not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {opts['render_mode']!r}")
        self.render_mode = opts["render_mode"]
        control_hz = check_number(opts["control_hz"], "control_hz", positive=True, unit="Hz")
        physics_hz = check_number(opts["physics_hz"], "physics_hz", positive=True, unit="Hz")
        n_sub = physics_hz / control_hz
        if abs(n_sub - round(n_sub)) > 1e-9 or round(n_sub) < 1:
            raise ValueError(f"physics_hz ({physics_hz}) must be a whole multiple of control_hz ({control_hz})")
        self.n_sub = int(round(n_sub))
        self.physics_dt = 1.0 / physics_hz
        self.dt = self.n_sub * self.physics_dt           # control period, s
        episode_s = (self.default_episode_s if opts["episode_s"] is None
                     else check_number(opts["episode_s"], "episode_s", positive=True, unit="s"))
        self.episode_s = episode_s
        self.max_steps = int(round(episode_s / self.dt))
        self.obs_noise = check_numbers(opts["obs_noise"], "obs_noise", 2, "(angle std rad, rate std rad/s)")
        for key in ("action_delay_s", "torque_lag_s"):
            check_number(opts[key], key, unit="s")
        self.delay_steps = int(round(float(opts["action_delay_s"]) / self.dt))
        self.torque_lag_s = float(opts["torque_lag_s"])
        self.pulse = self._parse_pulse(opts["torque_pulse"])
        self._setup_randomize(opts)
        rs = check_numbers(opts["render_size"], "render_size", 2, "(width px, height px), whole numbers >= 16")
        if min(rs) < 16 or any(x != int(x) for x in rs):
            raise ValueError(f"render_size must be (width px, height px), whole numbers >= 16, "
                             f"got {opts['render_size']!r}")
        self.render_size = tuple(int(x) for x in rs)

    @staticmethod
    def _floats(opts, keys, positive=()) -> list[float]:
        """opts[key] as finite floats >= 0 (> 0 for the keys in ``positive``), or a ValueError."""
        return [check_number(opts[key], key, positive=key in positive) for key in keys]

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
    def _per_joint(value, n: int, name: str, unit: str, positive: bool = False) -> tuple:
        """A per-joint tuple from a sequence, or one number broadcast to every joint."""
        form = f"a number or {n} numbers (one per joint, {unit}) {'> 0' if positive else '>= 0'}"
        if _is_number(value):
            return (check_number(value, name, positive=positive, unit=unit),) * n
        return check_numbers(value, name, n, form, positive=positive)

    def _apply_params(self, base, opts):
        """(plant, nominal) parameters from the defaults, ``params``, friction/torque_limit, ``plant_error``."""
        fields = [f.name for f in dataclasses.fields(base)]
        if opts["params"] is not None and not isinstance(opts["params"], Mapping):
            raise TypeError(f"params must be a dict {{parameter: value}}, got {opts['params']!r} "
                            f"({type(opts['params']).__name__}); valid parameters: {fields}")
        overrides = dict(opts["params"] or {})
        if opts["friction"] is not None:
            overrides["friction"] = self._per_joint(opts["friction"], len(base.friction), "friction",
                                                    "N·m·s/rad")
        if opts["torque_limit"] is not None:
            overrides["torque_limit"] = self._per_joint(opts["torque_limit"], len(base.torque_limit),
                                                        "torque_limit", "N·m", positive=True)
        try:
            nominal = base.replace(**overrides)
        except (TypeError, ValueError) as exc:
            raise type(exc)(f"params: {exc}") from None
        valid = [f.name for f in dataclasses.fields(nominal)
                 if isinstance(getattr(nominal, f.name), (int, float)) and not isinstance(getattr(nominal, f.name), bool)]
        if opts["plant_error"] is not None and not isinstance(opts["plant_error"], Mapping):
            raise TypeError(f"plant_error must be a dict {{parameter: factor > 0}}, got {opts['plant_error']!r} "
                            f"({type(opts['plant_error']).__name__}); valid parameters: {valid}")
        err = dict(opts["plant_error"] or {})
        unknown = sorted(set(err) - set(valid))
        if unknown:
            raise TypeError(f"{self.env_id}: unknown plant_error parameter(s) {unknown}; valid: {valid}")
        for k, f in err.items():
            check_number(f, f"plant_error[{k!r}] (a factor)", positive=True)
        try:
            plant = nominal.replace(**{k: getattr(nominal, k) * f for k, f in err.items()})
        except (TypeError, ValueError) as exc:
            raise type(exc)(f"plant_error: {exc}") from None
        if opts["plant_friction"] is not None:
            plant = plant.replace(friction=self._per_joint(opts["plant_friction"], len(base.friction),
                                                           "plant_friction", "N·m·s/rad"))
        return plant, nominal

    def _parse_pulse(self, pulse):
        if pulse is None:
            return None
        if not isinstance(pulse, Mapping):
            raise TypeError(f"torque_pulse must be a dict {{'time_s': s, 'duration_s': s, 'torque': N·m}}, "
                            f"got {pulse!r} ({type(pulse).__name__})")
        keys = {"time_s", "duration_s", "torque"}
        unknown = sorted(set(pulse) - keys)
        if unknown or not keys <= set(pulse):
            raise TypeError(f"torque_pulse needs exactly the keys {sorted(keys)}, got {sorted(pulse)}")
        raw = pulse["torque"]
        n = self.n_robot_joints
        form = f"one number or {n} numbers (N·m, one per robot joint)"
        if isinstance(raw, (str, bytes, Mapping)) or not (_is_number(raw) or hasattr(raw, "__len__")) \
                or (not _is_number(raw) and not all(_is_number(x) for x in raw)):
            raise TypeError(f"torque_pulse['torque'] must be {form}, got {raw!r} ({type(raw).__name__})")
        torque = np.atleast_1d(np.asarray(raw, float))
        if torque.shape == (1,):
            torque = np.repeat(torque, n)
        if torque.shape != (n,) or not np.all(np.isfinite(torque)):
            raise ValueError(f"torque_pulse['torque'] must be {form}, finite, got {raw!r}")
        t0 = check_number(pulse["time_s"], "torque_pulse['time_s']", unit="s")
        dur = check_number(pulse["duration_s"], "torque_pulse['duration_s']", positive=True, unit="s")
        return t0, t0 + dur, torque

    # -- randomization (envs.randomization) ------------------------------------------
    def _setup_randomize(self, opts) -> None:
        """Check ``randomize`` and keep the fixed (kwarg) values the episode's draws replace."""
        self._randomize_full = self._randomize = _rand.check_spec(opts["randomize"], self.env_id)
        self.randomize_fraction = 1.0  # the curriculum's fraction (set_randomize_fraction)
        self.randomization = None  # the episode's draws (a flat dict), or None without ``randomize``
        if self._randomize is None:
            return
        if "disturbance" in self._randomize and self.disturbance is None:
            raise _rand.RandomizationError(f"{self.env_id}: randomize['disturbance'] needs the disturbance on "
                                           f"(the env has disturbance=None)")
        # what a draw is applied to (a delay, lag or pulse the spec randomizes is replaced outright)
        self._fixed = {"plant": self.plant_params, "disturbance": self.disturbance, "obs_noise": self.obs_noise}
        # the task's own values as a centre of envs.randomization.narrow (task_centre)
        c = {"obs_noise.angle": self.obs_noise[0], "obs_noise.rate": self.obs_noise[1],
             "action_delay_s": float(opts["action_delay_s"]), "torque_lag_s": self.torque_lag_s}
        if self.disturbance is not None:
            c.update({"disturbance.amplitude": self.disturbance.amplitude,
                      "disturbance.frequency_hz": self.disturbance.frequency_hz})
        fr = tuple(self.plant_params.friction)
        if len(set(fr)) == 1:   # one friction for every joint: a centre of the one plant_friction range
            c["plant_friction"] = float(fr[0])
        self._task_centre = {k: float(v) for k, v in c.items()}
        # the env's own value of every flat draw key: what a one-factor episode runs with where it draws nothing
        nu = dict.fromkeys(_rand.plant_scales(self.env_id), 1.0)
        nu.update({f"plant_friction{j}": float(x) for j, x in enumerate(fr)})
        nu.update({k: v for k, v in self._task_centre.items() if k != "plant_friction"})
        pulse = self.pulse
        nu["torque_pulse.on"] = 0.0 if pulse is None else 1.0
        t0, t1, tq = (0.0, 0.0, np.zeros(self.n_robot_joints)) if pulse is None else pulse
        nu.update({"torque_pulse.time_s": float(t0), "torque_pulse.duration_s": float(t1 - t0),
                   **{f"torque_pulse.torque{j}": float(x) for j, x in enumerate(tq)}})
        self._neutral = nu

    @property
    def randomize_spec(self) -> dict | None:
        """The env's ``randomize`` spec as checked (:func:`envs.randomization.check_spec`; None without one),
        the full ranges whatever the curriculum's fraction."""
        return self._randomize_full

    @property
    def task_centre(self) -> dict | None:
        """The task's own values (the env's kwargs: its disturbance's amplitude and frequency, noise, delay,
        lag, and the plant friction when every joint has the same) as a ``centre`` of
        :func:`envs.randomization.narrow`: ``set_randomize_fraction(0.0, centre="task")`` draws the
        episode the env runs without ``randomize`` (each value clipped into its range; a random phase
        stays random).  None without ``randomize``."""
        return None if self._randomize_full is None else dict(self._task_centre)

    def set_randomize_fraction(self, fraction: float, centre: Mapping[str, float] | str | None = None) -> None:
        """Draw the next resets' values from ``randomize`` narrowed by ``fraction`` in [0, 1]
        (:func:`envs.randomization.narrow`: 1 the spec itself, 0 the centres: the plant scales' 1.0 and
        the other ranges' low ends unless ``centre`` names another value; ``centre="task"``:
        :attr:`task_centre`, the env's own values); the env is not rebuilt, the current episode goes on
        as drawn.

        Raises
        ------
        envs.randomization.RandomizationError
            The env has no ``randomize`` spec, or ``fraction`` is not a number in [0, 1].
        """
        if self._randomize_full is None:
            raise _rand.RandomizationError(f"{self.env_id}: set_randomize_fraction needs an env made with "
                                           f"randomize= (this one has randomize=None)")
        f = _rand.check_fraction(fraction, "set_randomize_fraction: fraction")
        if isinstance(centre, str):
            if centre != "task":
                raise _rand.RandomizationError(f"{self.env_id}: set_randomize_fraction centre must be None, "
                                               f"'task' or a mapping, got {centre!r}")
            centre = self._task_centre
        self._randomize = _rand.narrow(self._randomize_full, f, self.env_id, centre=centre)
        self.randomize_fraction = f

    def _episode_draws(self, rng: np.random.Generator, spec) -> dict:
        """One episode's draws from ``rng`` and the values they make, from the fixed (kwarg) ones:
        ``draws`` (the flat dict), ``plant`` (the plant's parameters), and those the spec randomizes
        of ``disturbance``, ``obs_noise``, ``delay_steps``, ``torque_lag_s``, ``pulse`` (parsed).
        The one rule, for the single env (:meth:`_randomize_episode`) and the vector env's rows."""
        fixed = self._fixed
        n_fr = len(fixed["plant"].friction)
        draws = _rand.draw(rng, spec, n_friction=n_fr, neutral=self._neutral)
        kw = _rand.episode_kwargs(spec, draws, n_friction=n_fr)
        plant = fixed["plant"]
        factors = _rand.plant_factors(plant, draws, self.env_id)
        if factors:
            plant = plant.replace(**{k: getattr(plant, k) * f for k, f in factors.items()})
        if "plant_friction" in kw:
            plant = plant.replace(friction=kw["plant_friction"])
        out = {"draws": draws, "plant": plant}
        if "disturbance" in kw:
            out["disturbance"] = dataclasses.replace(fixed["disturbance"], **kw["disturbance"])
        if "obs_noise" in kw:
            sa, sr = fixed["obs_noise"]
            out["obs_noise"] = (kw["obs_noise"].get("angle", sa), kw["obs_noise"].get("rate", sr))
        if "action_delay_s" in kw:
            out["delay_steps"] = int(round(kw["action_delay_s"] / self.dt))
        if "torque_lag_s" in kw:
            out["torque_lag_s"] = kw["torque_lag_s"]
        if "torque_pulse" in kw:
            out["pulse"] = self._parse_pulse(kw["torque_pulse"])
        return out

    def _randomize_episode(self) -> None:
        """Draw this episode's values (``self.np_random``) and apply them; called first in ``reset``."""
        if self._randomize is None:
            return
        ep = self._episode_draws(self.np_random, self._randomize)
        plant = ep["plant"]
        if plant != self.plant_params:
            chain = self._build_plant(plant)
            if not self.world.rebuild(chain):
                self.world.close()
                self.world = self._make_world(chain)
        if "disturbance" in ep:
            self.disturbance = ep["disturbance"]
        if "obs_noise" in ep:
            self.obs_noise = ep["obs_noise"]
            self._noise_free = self.obs_noise == (0.0, 0.0)
        if "delay_steps" in ep:
            self.delay_steps = ep["delay_steps"]
        if "torque_lag_s" in ep:
            self.torque_lag_s = ep["torque_lag_s"]
        if "pulse" in ep:
            self.pulse = ep["pulse"]
        self.randomization = ep["draws"]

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
        # an engine that runs whole control steps itself (servo, lag and pulse included: the analytic one)
        self._world_steps = getattr(self.world, "control_steps", False)
        if self._world_steps:
            dj = self.disturbance_joint
            row = None if dj is None else self.servo.servo_row(phase, self.servo_inertia, self.servo_limit)
            self.world.configure(self.actuated, dj, row if row is not None else (0.0,) * 7,
                                 self.torque_lag_s, self.pulse, self.n_sub)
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
        if self._world_steps:
            self._applied = world.control_step(tau_cmd, t0)
        elif self._fast and self._pad is not None:  # the common case: constant torque over the period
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
        return noisy(self.np_random, self.obs_noise, angles, rates)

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
