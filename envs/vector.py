"""Both tasks as Gymnasium vector envs on the analytic engine: N episodes stepped as arrays.

``gym.make_vec("DoublePendulumBalance-v0", num_envs=N, vectorization_mode="vector_entry_point",
**kwargs)`` (and ``"TwoLinkArmTracking-v0"``) builds :class:`DoublePendulumBalanceVectorEnv`
(:class:`TwoLinkArmTrackingVectorEnv`): observations ``(N, obs_dim)`` float32, actions
``(N, act_dim)``, rewards, ``terminated``, ``truncated`` arrays and the single env's ``info``
keys as arrays ``(N, ...)`` with Gymnasium's ``_key`` masks.

Heterogeneous batches: ``per_env_kwargs=[{...}, ...]`` (one dict per env) are merged onto the
common kwargs (a key of env i's dict replaces the common one), so one batch can span a suite's
conditions.  Only the keys of :data:`PER_ENV_KEYS` (the plant errors, the disturbance, noise,
delay, lag, pulses, starts) may differ within a batch; any other key is refused by name (the
rates, the episode length, the engine, and every key that changes the controllers' nominal
model or the reward must be the batch's own).  Each env's kwargs are validated by the single
env's own code (an env of them is made, shared by the envs of equal kwargs).  On the arm, the
disturbance on or off changes the chain (the payload link), so it must be the same for every env
of a batch too.  :func:`batch_key` is what a batch must share (the evaluation groups its
episodes by it).

Every keyword argument of ``gym.make`` for the task is taken and validated by the single
env's own code (a template env is built from them); ``engine`` must be ``"analytic"`` (the
default here), and ``render_mode`` None: anything else is an error naming it, raised when the
vector env is made.  ``autoreset_mode`` is ``"next_step"`` (Gymnasium's default: an env that
ended is reset by the next ``step``, which returns its first observation with reward 0) or
``"same_step"`` (it is reset in the step that ends it; that step's observation and info are in
``info["final_obs"]``, ``info["final_info"]``, masked by ``info["_final_obs"]``) or ``"disabled"`` (no
env is reset by ``step``: the caller resets the envs it wants ended with ``reset(options={"reset_mask":
mask})``, Gymnasium's partial reset, which every autoreset mode takes; an env that ended is not stepped
again until it is reset: its observation and state stay, its reward is 0 and its flags false -- the
evaluation runs its batches so, one episode per env).  A partial reset returns every env's observation (the others' unchanged, no new
draws for them) and the reset envs' info (``_key`` masks = ``reset_mask``).

Determinism: env i behaves bit for bit as ``gym.make(id, engine="analytic", **kwargs)``
reset with env i's seed and stepped with env i's actions -- its own generator
(``gymnasium.utils.seeding.np_random``), drawing the randomized values, the start, the
disturbance phase and the observation noise in the same order, and the same compiled kernel (scalar code per env), so
whatever N and however episodes are split into batches.  ``reset(seed=s)`` seeds env i with
``s + i`` (Gymnasium's convention); ``reset(seed=[s0, s1, ...])`` each with its own;
``reset(options={"qpos": ..., "qvel": ...})`` takes one env's values (for every env) or one row
per env.  Autoresets draw random starts (no options), as Gymnasium's own vector envs do.

The compiled loops are built once per machine, not per process: numba's on-disk cache (``__pycache__``
beside this file, or ``NUMBA_CACHE_DIR``: :func:`envs.engines.jit.cached_njit`), its index keyed also by
the files of the step terms compiled into them; a process that finds no writable cache directory compiles
them, as without a cache.  The C library's ``pow`` that the rewards' ``square`` calls is
reached by a symbol of its own, which keeps LLVM from folding ``pow(x, 2.0)`` into ``x * x`` (:func:`_square`).

A diverging episode (a non-finite state or a rate beyond ``envs.base.DIVERGED_RATE``) ends
that env alone: terminated, ``info["diverged"]`` True.

Per-episode randomization (``randomize=``, :mod:`envs.randomization`; a common kwarg, the same spec
for every env): at each of env i's resets (autoresets included) env i draws its episode's values
from its own generator, in the single env's order and by its code (``PlanarRobotEnv._episode_draws``:
the plant scales and friction, the disturbance's amplitude, frequency and phase, the observation
noise, the action delay, the torque lag and the push), before its start; row i then runs with them
(its own noise, delay -- the buffer sized from the spec's longest delay --, lag and pulse), so env i
is bit for bit the single env made with ``randomize`` and seeded alike.  Its draws are in every
step's and reset's ``info["randomization"]``: a dict of arrays (N,) keyed as the single env's flat
dict, with Gymnasium's ``_key`` masks inside and ``info["_randomization"]`` beside it (Gymnasium's
form of a dict-valued info).  :meth:`PlanarRobotVectorEnv.set_randomize_fraction` narrows the ranges
for the next resets of every env or of the envs of a row mask (a curriculum, :func:`envs.randomization.narrow`;
each env keeps its own fraction and narrowed spec, ``randomize_fractions``).

Every physical parameter lives per env in a :class:`envs.engines.analytic.ChainBatch` and
the task's per-env arrays, filled at each env's reset from the plant and disturbance that
:meth:`PlanarRobotVectorEnv._episode_params` returns for it (env i's kwargs', or its draws):
the one place where per-episode parameters plug in.
"""
from __future__ import annotations

import json
import math
import types
from typing import Any, Mapping

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .arm import TwoLinkArmTrackingEnv
from .arm import step_terms as arm_step_terms
from . import randomization as _rand
from .base import DIVERGED_RATE, noisy
from .engines import EngineError
from .engines.jit import cached_njit
from .models import virtual_angle
from .params import PayloadParams
from .pendulum import DoublePendulumBalanceEnv
from .pendulum import step_terms as pendulum_step_terms

__all__ = ["PlanarRobotVectorEnv", "DoublePendulumBalanceVectorEnv", "TwoLinkArmTrackingVectorEnv",
           "AUTORESET_MODES", "PER_ENV_KEYS", "VectorKwargsError", "batch_key"]

AUTORESET_MODES = (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP, AutoresetMode.DISABLED)

#: env kwargs that may differ between the envs of one batch (``per_env_kwargs``): what the plant, the
#: disturbance, the sensors, the actuators and the start of an episode are; none of them changes the
#: controllers' nominal model (``params``, ``friction``, ``torque_limit``), the rates or the reward
PER_ENV_KEYS = ("plant_error", "plant_friction", "disturbance", "obs_noise", "action_delay_s", "torque_lag_s",
                "torque_pulse", "start", "start_range_deg", "start_noise_deg", "reference", "reference_kwargs")


class VectorKwargsError(TypeError):
    """A ``per_env_kwargs`` entry the vector env cannot honour (a key that must be the batch's own)."""


def batch_key(env_id: str, kwargs: dict) -> str:
    """What the episodes of one vector-env batch must share, as a string (equal strings: one batch can
    hold both): ``kwargs`` without :data:`PER_ENV_KEYS`, and on the arm whether the disturbance is on."""
    shared = {k: v for k, v in kwargs.items() if k not in PER_ENV_KEYS}
    if env_id == TwoLinkArmTrackingEnv.env_id:
        shared["_payload"] = kwargs.get("disturbance", "default") is not None
    return json.dumps(shared, sort_keys=True, default=repr)


#: the symbol under which the compiled kernels call the C library's ``pow`` (:func:`_square`): a name LLVM does
#: not know as a library function, so that it cannot rewrite ``pow(x, 2.0)`` as ``x * x`` as it does ``pow``'s;
#: bound in every process to the address of libm's ``pow`` (the function Python's float ``**`` calls)
_POW_SYMBOL = "envs_vector_libm_pow"

_LOOPS: dict[str, Any] = {}


def _jit_scalar(fn, cache: bool = False, **deps):
    """``fn`` compiled by numba with its global helpers ``deps`` replaced by compiled ones (one source);
    ``cache``: kept on disk between processes (:func:`envs.engines.jit.cached_njit`, its index keyed by the
    files of ``fn`` and of every function compiled into it)."""
    from numba import njit
    g = dict(fn.__globals__)
    g.update(deps)
    clone = types.FunctionType(fn.__code__, g, fn.__name__, fn.__defaults__, fn.__closure__)
    clone.__qualname__ = fn.__qualname__
    return cached_njit(clone) if cache else njit(clone)


def _square():
    """:func:`envs.base.square` compiled: the C library's ``pow(x, 2.0)``, the very function Python's
    ``x ** 2`` calls (numba would turn ``x ** 2`` into ``x * x``, and LLVM ``pow(x, 2.0)`` too), called
    by the symbol :data:`_POW_SYMBOL`, which this binds to libm's ``pow``.  A numba intrinsic: the kernels
    that call it hold no address, so numba can cache them; a kernel loaded from the cache finds the symbol
    bound here (the loops call this before they are built)."""
    if "square" not in _LOOPS:
        import ctypes
        import ctypes.util
        import llvmlite.binding as llvm
        from llvmlite import ir
        from numba import types as nbt
        from numba.core import cgutils
        from numba.extending import intrinsic
        libm = ctypes.CDLL(ctypes.util.find_library("m"))
        llvm.add_symbol(_POW_SYMBOL, ctypes.cast(libm.pow, ctypes.c_void_p).value)

        @intrinsic
        def square(typingctx, x):
            if not isinstance(x, (nbt.Float, nbt.Integer)):
                return None

            def codegen(context, builder, signature, args):
                d = ir.DoubleType()
                c_pow = cgutils.get_or_insert_function(builder.module, ir.FunctionType(d, [d, d]), _POW_SYMBOL)
                return builder.call(c_pow, [args[0], ir.Constant(d, 2.0)])
            return nbt.float64(nbt.float64), codegen
        _LOOPS["square"] = square
    return _LOOPS["square"]


def _pendulum_rows(q, qd, a, C, stop_dev, upright_dev, stop_penalty, torque_cost, out_f, out_b):
    """The per-env loop over :func:`envs.pendulum.step_terms` (compiled by :func:`_pendulum_loop`)."""
    for e in range(q.shape[0]):
        d1, tv, tvd, on, up, r = pendulum_step_terms(q[e, 0], q[e, 1], q[e, 2], qd[e, 1], qd[e, 2], a[e],
                                                     C[e, 0], C[e, 1], C[e, 2], stop_dev[e], upright_dev,
                                                     stop_penalty, torque_cost)
        out_f[e, 0] = d1
        out_f[e, 1] = tv
        out_f[e, 2] = tvd
        out_f[e, 3] = r
        out_b[e, 0] = on
        out_b[e, 1] = up


def _arm_rows(q, ref, a, sigma, torque_cost, out):
    """The per-env loop over :func:`envs.arm.step_terms` (compiled by :func:`_arm_loop`)."""
    for e in range(q.shape[0]):
        e0, e1, r = arm_step_terms(q[e, 0], q[e, 1], ref[e, 0], ref[e, 1], a[e, 0], a[e, 1], sigma, torque_cost)
        out[e, 0] = e0
        out[e, 1] = e1
        out[e, 2] = r


def _pendulum_loop():
    """:func:`_pendulum_rows` compiled (cached on disk)."""
    if "pendulum" not in _LOOPS:
        terms = _jit_scalar(pendulum_step_terms, virtual_angle=_jit_scalar(virtual_angle), square=_square())
        _LOOPS["pendulum"] = _jit_scalar(_pendulum_rows, cache=True, pendulum_step_terms=terms)
    return _LOOPS["pendulum"]


def _arm_loop():
    """:func:`_arm_rows` compiled (cached on disk)."""
    if "arm" not in _LOOPS:
        terms = _jit_scalar(arm_step_terms, square=_square())
        _LOOPS["arm"] = _jit_scalar(_arm_rows, cache=True, arm_step_terms=terms)
    return _LOOPS["arm"]


def _masked(d: dict, n: int) -> dict:
    """A dict of arrays (n,) with Gymnasium's ``_key`` masks, every env's."""
    d.update(zip(["_" + k for k in d], np.ones((len(d), n), bool)))
    return d


def _set_masks(info: dict, mask: np.ndarray) -> None:
    """Every ``_key`` mask of ``info`` (those of its dict values too) set to ``mask``."""
    for k, v in info.items():
        if k.startswith("_"):
            info[k] = mask.copy()
        elif isinstance(v, dict):
            _set_masks(v, mask)


def _copy(v):
    """An info value copied (its arrays, a dict's arrays) so that later writes into the step's info leave it."""
    if isinstance(v, dict):
        return {k: _copy(x) for k, x in v.items()}
    return v.copy() if isinstance(v, np.ndarray) else v


class PlanarRobotVectorEnv(VectorEnv):
    """N episodes of one task on the analytic engine (see the module docstring).  Not registered itself."""

    env_class: type = None  # the single env whose kwargs, validation, starts and terms are shared
    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, autoreset_mode=AutoresetMode.NEXT_STEP, per_env_kwargs=None,
                 **kwargs):
        name = self.env_class.env_id
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"{name}: num_envs must be an int >= 1, got {num_envs!r}")
        try:
            autoreset_mode = (AutoresetMode[autoreset_mode.upper()] if isinstance(autoreset_mode, str)
                              and autoreset_mode.upper() in AutoresetMode.__members__
                              else AutoresetMode(autoreset_mode))
        except ValueError:
            raise ValueError(f"{name}: autoreset_mode must be one of {[m.value for m in AUTORESET_MODES]} "
                             f"(or 'next_step', 'same_step', 'disabled'), got {autoreset_mode!r}") from None
        if autoreset_mode not in AUTORESET_MODES:
            raise ValueError(f"{name}: autoreset_mode {autoreset_mode.value!r} is not supported; "
                             f"valid: {[m.value for m in AUTORESET_MODES]}")
        engine = kwargs.pop("engine", "analytic")
        if engine != "analytic":
            raise EngineError(f"{name} vector env: engine={engine!r} is not supported; the vector envs run on "
                              f"engine='analytic' (use gym.make_vec(..., vectorization_mode='sync') for "
                              f"another engine)")
        if kwargs.get("render_mode") is not None:
            raise ValueError(f"{name} vector env: render_mode={kwargs['render_mode']!r} is not supported "
                             f"(the analytic engine does not render)")
        self.num_envs = int(num_envs)
        self.autoreset_mode = autoreset_mode
        self.metadata = dict(self.metadata, autoreset_mode=autoreset_mode)
        self.render_mode = None
        self.kwargs = dict(kwargs)
        self.protos = self._make_protos(per_env_kwargs)   # env i's single env (validates its kwargs)
        self.proto = proto = self.protos[0]               # the template: rates, spaces, layout, reward
        self.single_observation_space = proto.observation_space
        self.single_action_space = proto.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.dt, self.n_sub, self.max_steps = proto.dt, proto.n_sub, proto.max_steps
        N, spec = self.num_envs, proto.world.spec
        self.n = spec.n
        self.actuated = list(proto.actuated)
        self.act_dim = len(self.actuated)
        from .engines.analytic import ChainBatch
        self.batch = ChainBatch(N, spec.n, proto.physics_dt, spec.limits[0] is not None,
                                proto.disturbance_joint, self.actuated)
        # the clock after k steps, kept as the single env keeps it (the running sum t + dt)
        times = [0.0]
        for _ in range(self.max_steps + 1):
            times.append(times[-1] + self.dt)
        self._times = np.array(times)
        self.torque_limit = np.tile(np.asarray(proto.torque_limit_list, float), (N, 1))  # N·m, per env
        self._gens: list = [None] * N
        self._seeds: list = [None] * N
        self.steps = np.zeros(N, np.int64)
        self.diverged = np.zeros(N, bool)
        self.clipped = np.zeros(N, bool)
        self.phase = np.zeros(N)
        self._done = np.zeros(N, bool)
        # randomize (envs.randomization): the checked spec, shared by every env (a common kwarg); each
        # env's episode values below are its kwargs' until a reset draws them
        spec = self._randomize_full = proto._randomize_full
        self._delay_steps = np.array([pi.delay_steps for pi in self.protos], np.int64)   # control steps, per env
        self._obs_noise = [pi.obs_noise for pi in self.protos]                            # (rad, rad/s), per env
        self._lag = [pi.torque_lag_s for pi in self.protos]                               # s, per env
        self._pulse = [pi.pulse for pi in self.protos]                                    # parsed, per env
        # the curriculum's fraction of each env and the spec its next resets draw from (narrow(spec, f), one
        # object per distinct fraction in use: the protos may be one object shared by several envs)
        self._row_specs = [spec] * N
        self._row_keys = [(1.0, None)] * N         # (fraction, centre items) of each env's narrowed spec
        self._narrowed = {(1.0, None): spec}
        # the delay buffer holds the longest delay a draw can give (the spec's upper bound)
        d_max = int(round(_rand.max_delay_s(spec) / self.dt))
        self._delay = np.zeros((N, max(int(self._delay_steps.max()), d_max), self.act_dim))
        self._uniform_delay = (bool((self._delay_steps == self._delay.shape[1]).all())
                               and not (spec and "action_delay_s" in spec))
        self._cmd = np.zeros((N, self.n))
        self._noise_free = (all(pi.obs_noise == (0.0, 0.0) for pi in self.protos)
                            and not (spec and "obs_noise" in spec))
        # the draws of each env's episode, (N, K) in draw order (K = 0 without randomize)
        self._draw_keys = list(_rand.draw(np.random.default_rng(0), spec,
                                          n_friction=len(proto.plant_params.friction),
                                          neutral=proto._neutral if spec else None))
        self._draws = np.zeros((N, len(self._draw_keys)))
        self._ones = np.ones(N, bool)
        self._started = False
        self._last_obs = None  # the observation last returned (a partial reset keeps the other envs' rows)

    # -- per-env kwargs --------------------------------------------------------------
    def _make_protos(self, per_env_kwargs) -> list:
        """One single analytic env per env (one object per distinct kwargs), from the common kwargs and
        ``per_env_kwargs``; a key outside :data:`PER_ENV_KEYS` or a layout that differs is refused by name."""
        name, N = self.env_class.env_id, self.num_envs
        if per_env_kwargs is None:
            return [self.env_class(engine="analytic", **self.kwargs)] * N   # validates every kwarg
        if isinstance(per_env_kwargs, (str, bytes, dict)) or not hasattr(per_env_kwargs, "__len__") \
                or len(per_env_kwargs) != N or not all(isinstance(d, dict) for d in per_env_kwargs):
            raise VectorKwargsError(f"{name} vector env: per_env_kwargs must be a list of {N} dicts (one per env), "
                                    f"got {per_env_kwargs!r}"[:400])
        protos, made = [], {}
        for i, extra in enumerate(per_env_kwargs):
            fixed = sorted(set(extra) - set(PER_ENV_KEYS))
            if fixed:
                raise VectorKwargsError(f"{name} vector env: per_env_kwargs[{i}] sets {fixed}, which cannot differ "
                                        f"within a batch (pass them with the common kwargs); keys that can: "
                                        f"{list(PER_ENV_KEYS)}")
            merged = dict(self.kwargs, **extra)
            key = json.dumps(merged, sort_keys=True, default=repr)
            if key not in made:
                try:
                    made[key] = self.env_class(engine="analytic", **merged)
                except (TypeError, ValueError) as e:
                    raise type(e)(f"{name} vector env: per_env_kwargs[{i}]: {e}") from None
            protos.append(made[key])
        p0 = protos[0]
        for i, pi in enumerate(protos):
            if pi.world.spec.n != p0.world.spec.n or pi.disturbance_joint != p0.disturbance_joint:
                raise VectorKwargsError(f"{name} vector env: per_env_kwargs[{i}]: disturbance "
                                        f"{per_env_kwargs[i].get('disturbance', self.kwargs.get('disturbance'))!r} "
                                        f"changes the chain (the payload link) of env 0's; the disturbance must be "
                                        f"on for every env of a batch or off for every env")
        return protos

    # -- per-env episodes ------------------------------------------------------------
    def _episode_params(self, i: int) -> tuple:
        """(plant, disturbance) of env ``i``'s new episode: an ``envs.params`` object and a
        :class:`envs.disturbance.Disturbance`, None for env i's own kwargs'.  With ``randomize``, env i's
        draws from its own generator ``self._gens[i]`` (the single env's rule and order,
        ``PlanarRobotEnv._episode_draws``), which also set its noise, delay, lag and pulse for the
        episode; the start is then drawn for them and every per-env array set from them
        (:meth:`_episode_setup`)."""
        p, spec = self.protos[i], self._row_specs[i]
        if spec is None:
            return None, None
        ep = p._episode_draws(self._gens[i], spec)
        self._obs_noise[i] = ep.get("obs_noise", p.obs_noise)
        self._delay_steps[i] = ep.get("delay_steps", p.delay_steps)
        self._lag[i] = ep.get("torque_lag_s", p.torque_lag_s)
        self._pulse[i] = ep.get("pulse", p.pulse)
        draws = ep["draws"]
        self._draws[i] = [draws[k] for k in self._draw_keys]
        plant = ep["plant"]
        return (None if plant is p.plant_params else plant), ep.get("disturbance")

    def set_randomize_fraction(self, fraction: float, rows=None, centre=None) -> None:
        """The next resets of every env (``rows`` None) or of the envs of ``rows`` (a numpy bool mask of shape
        (N,)) draw from ``randomize`` narrowed by ``fraction`` in [0, 1] (:func:`envs.randomization.narrow`,
        as the single env's ``set_randomize_fraction``, ``centre`` too: None, a mapping, or ``"task"``, each
        env's own values, its single env's ``task_centre``); the other envs keep their fraction, the episodes
        under way go on as drawn.  The narrowed spec is computed once per distinct (fraction, centre) in use.

        Raises
        ------
        envs.randomization.RandomizationError
            No ``randomize`` spec, ``fraction`` not a number in [0, 1], ``rows`` not a bool mask of shape (N,),
            or ``centre`` not None, ``"task"`` or a mapping.
        """
        name = self.env_class.env_id
        if self._randomize_full is None:
            raise _rand.RandomizationError(f"{name} vector env: set_randomize_fraction needs an env made with "
                                           f"randomize= (this one has randomize=None)")
        f = _rand.check_fraction(fraction, "set_randomize_fraction: fraction")
        if rows is None:
            mask = self._ones
        elif (isinstance(rows, np.ndarray) and rows.dtype == np.bool_ and rows.shape == (self.num_envs,)) or (
                isinstance(rows, (list, tuple)) and len(rows) == self.num_envs
                and all(isinstance(r, (bool, np.bool_)) for r in rows)):
            mask = np.asarray(rows, bool)
        else:
            raise _rand.RandomizationError(f"{name} vector env: set_randomize_fraction rows must be None (every "
                                           f"env) or a bool mask of length {self.num_envs}, got {rows!r}"[:300])
        if not (centre is None or centre == "task" or isinstance(centre, Mapping)):
            raise _rand.RandomizationError(f"{name} vector env: set_randomize_fraction centre must be None, "
                                           f"'task' or a mapping, got {centre!r}"[:300])
        if not mask.any():
            return
        for i in np.flatnonzero(mask):
            c = self.protos[i]._task_centre if centre == "task" else centre
            key = (f, None if c is None or f == 1.0 else tuple(sorted(c.items())))
            if key not in self._narrowed:
                self._narrowed[key] = _rand.narrow(self._randomize_full, f, name, centre=c)
            self._row_specs[i], self._row_keys[i] = self._narrowed[key], key
        if len(self._narrowed) > self.num_envs + 1:   # keep only the specs in use (a ramp sets many)
            live = set(self._row_keys)
            self._narrowed = {k: v for k, v in self._narrowed.items() if k in live}

    @property
    def randomize_spec(self) -> dict | None:
        """The batch's ``randomize`` spec as checked (None without one), the full ranges."""
        return self._randomize_full

    @property
    def randomize_fractions(self) -> np.ndarray:
        """Each env's curriculum fraction, (N,) (a copy): what its next reset draws with (1.0: the spec itself)."""
        return np.array([k[0] for k in self._row_keys])

    @property
    def randomize_fraction(self) -> float:
        """The curriculum's fraction the next resets draw with (1.0: the spec itself) when every env has the
        same one; when the envs' fractions differ (a per-row ``set_randomize_fraction``), the largest of them
        (``randomize_fractions`` has each env's)."""
        return float(max(k[0] for k in self._row_keys))

    def _episode_setup(self, i: int, phase: float, plant=None, disturbance=None) -> None:
        """Env ``i``'s physical parameters for its new episode, from ``plant`` and ``disturbance``
        (see :meth:`_episode_params`)."""
        p = self.protos[i]
        terms = self._plant_terms(i, plant, disturbance)
        self.batch.set_spec(i, terms["spec"])
        dj = p.disturbance_joint
        servo = p.servo if disturbance is None else disturbance
        row = (0.0,) * 7 if dj is None else servo.servo_row(phase, terms["servo_inertia"], terms["servo_limit"])
        self.batch.set_episode(i, row, self._lag[i], self._pulse[i])
        self.torque_limit[i] = terms["torque_limit"]
        self._set_terms(i, terms)

    def _set_terms(self, i: int, terms: dict) -> None:
        """The task's per-env constants from :meth:`plant_terms` (none in the base class)."""

    def _plant_terms(self, i: int, plant, disturbance) -> dict:
        """The task's ``plant_terms`` of env ``i`` for this plant and disturbance (None, None: env i's
        kwargs')."""
        raise NotImplementedError

    def _proto_terms(self, i: int) -> dict:
        """``plant_terms`` of env ``i``'s own kwargs (computed once per distinct kwargs)."""
        p = self.protos[i]
        cache = self.__dict__.setdefault("_terms_cache", {})
        if id(p) not in cache:
            cache[id(p)] = self._own_terms(p)
        return cache[id(p)]

    def _reset_env(self, i: int, seed, options=None) -> None:
        if seed is not None:
            self._gens[i], self._seeds[i] = seeding.np_random(int(seed))
        elif self._gens[i] is None:
            self._gens[i], self._seeds[i] = seeding.np_random()
        p = self.protos[i]
        p._np_random = self._gens[i]
        plant, disturbance = self._episode_params(i)
        saved = p.plant_params, p.disturbance
        p.plant_params = saved[0] if plant is None else plant  # the start may depend on both (the stop,
        p.disturbance = saved[1] if disturbance is None else disturbance  # the servo's target)
        try:
            q, qd, phase = p._draw_start(options or {})
        finally:
            p.plant_params, p.disturbance = saved
        self._episode_setup(i, phase, plant, disturbance)
        self.batch.reset_state(i, q, qd)
        self.phase[i] = phase
        self.steps[i] = 0
        self.diverged[i] = False
        self.clipped[i] = False
        self.batch.applied[i] = 0.0
        self._delay[i] = 0.0

    def _seed_list(self, seed):
        N = self.num_envs
        if seed is None:
            return [None] * N
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            return [int(seed) + i for i in range(N)]
        seeds = list(seed)
        if len(seeds) != N or not all(s is None or (isinstance(s, (int, np.integer)) and not isinstance(s, bool))
                                      for s in seeds):
            raise ValueError(f"{self.env_class.env_id}: seed must be None, an int or {N} ints (or None), "
                             f"got {seed!r}")
        return seeds

    def _options_list(self, options) -> list:
        """Per-env reset options from ``{"qpos": ..., "qvel": ...}``: one env's values (for every env)
        or one row per env, shape (N, k)."""
        N, name = self.num_envs, self.env_class.env_id
        options = dict(options or {})
        options.pop("reset_mask", None)
        unknown = sorted(set(options) - {"qpos", "qvel"})
        if unknown:
            raise TypeError(f"{name} vector env: unknown reset option(s) {unknown}; valid: ['qpos', 'qvel', "
                            f"'reset_mask']")
        out = [{} for _ in range(N)]
        for key, value in options.items():
            a = np.asarray(value, float)
            if a.ndim == 2 and a.shape[0] == N:
                rows = list(a)
            elif a.ndim == 1:
                rows = [a] * N
            else:
                raise ValueError(f"{name} vector env: reset option {key!r} must be one env's values or "
                                 f"{N} rows of them, got shape {a.shape}")
            for i in range(N):
                out[i][key] = rows[i]
        return out

    def _reset_mask(self, options) -> np.ndarray | None:
        """``options["reset_mask"]`` checked (Gymnasium's form: a bool array of shape (N,), some True), or None."""
        if not options or "reset_mask" not in options:
            return None
        m, name = options["reset_mask"], self.env_class.env_id
        if not isinstance(m, np.ndarray) or m.dtype != np.bool_ or m.shape != (self.num_envs,):
            raise ValueError(f"{name} vector env: reset option 'reset_mask' must be a numpy bool array of shape "
                             f"({self.num_envs},), got {m!r}")
        if not m.any():
            raise ValueError(f"{name} vector env: reset option 'reset_mask' has no True entry")
        if not self._started and not m.all():
            raise RuntimeError(f"{name} vector env: the first reset() must reset every env (no reset_mask)")
        return m

    def reset(self, *, seed=None, options=None):
        """Reset every env, or those of ``options["reset_mask"]``; ``seed``: None, an int (env i gets seed + i)
        or one per env (only the reset envs' are used); ``options``: ``qpos``/``qvel`` as the single env
        takes them, for every env or one row per env, and ``reset_mask``."""
        mask = self._reset_mask(options)
        rows = self._ones if mask is None else mask
        opts = self._options_list(options)
        for i, s in enumerate(self._seed_list(seed)):
            if rows[i]:
                self._reset_env(i, s, opts[i])
        self._done[rows] = False
        self._started = True
        q, qd = self._clean_state(rows)
        terms = self._terms(q, qd, np.zeros((self.num_envs, self.act_dim)))
        obs = self._obs(q, qd, rows)
        info = self._info(q, qd, terms)
        if mask is not None:
            obs_all = self._last_obs.copy()
            obs_all[mask] = obs[mask]
            obs = obs_all
            _set_masks(info, mask)
        self._last_obs = obs.copy()  # a caller may write into the returned array
        return obs, info

    # -- the step ---------------------------------------------------------------------
    def _check_actions(self, actions) -> np.ndarray:
        name = self.env_class.env_id
        try:
            a = np.asarray(actions, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"{name} vector env: actions must be numeric, got {actions!r}") from None
        if a.size != self.num_envs * self.act_dim:
            raise ValueError(f"{name} vector env: actions must have shape {(self.num_envs, self.act_dim)}, "
                             f"got {np.shape(actions)}")
        a = a.reshape(self.num_envs, self.act_dim)
        if not math.isfinite(a.sum()):
            bad = ~np.isfinite(a).all(axis=1)
            raise ValueError(f"{name} vector env: actions of env(s) {np.flatnonzero(bad).tolist()} contain "
                             f"NaN or infinity")
        c = np.minimum(np.maximum(a, -1.0), 1.0)  # np.clip's values, without its Python overhead
        self._clip_now = (c != a).any(axis=1)
        return c

    def _clean_state(self, mask):
        """(q, q̇) of every env, with a diverged env's replaced as the single env replaces them."""
        q, qd = self.batch.q, self.batch.qd
        # a NaN or infinity anywhere makes the sum non-finite (the common case: one test for the batch)
        if not (math.isfinite(q.sum() + qd.sum()) and np.abs(qd).max() <= DIVERGED_RATE):
            bad = ~(np.isfinite(q).all(axis=1) & np.isfinite(qd).all(axis=1)) | (np.abs(qd) > DIVERGED_RATE).any(axis=1)
            self.diverged |= bad & mask
        if self.diverged.any():
            q, qd = q.copy(), qd.copy()
            d = self.diverged
            q[d] = np.nan_to_num(q[d], nan=0.0, posinf=0.0, neginf=0.0)
            qd[d] = np.clip(np.nan_to_num(qd[d], nan=0.0), -DIVERGED_RATE, DIVERGED_RATE)
        return q, qd

    def step(self, actions):
        if not self._started:
            raise RuntimeError(f"{self.env_class.env_id} vector env: call reset() before step()")
        a = self._check_actions(actions)
        N = self.num_envs
        next_step = self.autoreset_mode == AutoresetMode.NEXT_STEP
        disabled = self.autoreset_mode == AutoresetMode.DISABLED
        resetting = self._done.copy() if next_step else np.zeros(N, bool)
        run = ~(self._done if disabled else resetting)
        self.clipped = self._clip_now & run
        tau = a * self.torque_limit
        D = self._delay.shape[1]
        if D:
            # env i's command of delay_steps[i] steps ago (the newest command is the buffer's last row)
            out = (self._delay[:, 0].copy() if self._uniform_delay else
                   np.where(self._delay_steps[:, None] > 0,
                            self._delay[np.arange(N), np.minimum(D - self._delay_steps, D - 1)], tau))
            self._delay[run, :-1] = self._delay[run, 1:]
            self._delay[run, -1] = tau[run]
            tau = out
        self._cmd[:, self.actuated] = tau
        self.batch.t[:] = self._times[self.steps]
        self.batch.step(self._cmd, run, self.n_sub)
        self.steps += run
        q, qd = self._clean_state(run)
        terms = self._terms(q, qd, a)
        reward, terminated = terms["reward"].copy(), self.diverged | terms["fell"]
        terminated &= run
        truncated = run & ~terminated & (self.steps >= self.max_steps)
        obs = self._obs(q, qd, run)
        info = self._info(q, qd, terms)
        done = terminated | truncated
        if disabled:
            reward[~run] = 0.0
            self._done = self._done | done
        elif next_step:
            if resetting.any():
                for i in np.flatnonzero(resetting):
                    self._reset_env(i, None)
                self._fill_reset_rows(resetting, obs, info)
                reward[resetting] = 0.0
            self._done = done
        elif done.any():
            info["final_obs"] = np.full(N, None, dtype=object)
            for i in np.flatnonzero(done):
                info["final_obs"][i] = obs[i].copy()
            info["_final_obs"] = done.copy()
            final = {k: _copy(v) for k, v in info.items() if not k.startswith("_") and k != "final_obs"}
            for k in list(final):
                final["_" + k] = done.copy()
            _set_masks(final, done)
            info["final_info"] = final
            info["_final_info"] = done.copy()
            for i in np.flatnonzero(done):
                self._reset_env(i, None)
            self._fill_reset_rows(done, obs, info)
        self._last_obs = obs.copy()  # a caller may write into the returned array
        return obs, reward, terminated, truncated, info

    def _fill_reset_rows(self, rows, obs, info) -> None:
        """Overwrite the rows of the envs just reset with their first observation and info."""
        q, qd = self._clean_state(rows)
        zeros = np.zeros((self.num_envs, self.act_dim))
        terms = self._terms(q, qd, zeros)
        obs_r = self._obs(q, qd, rows)
        info_r = self._info(q, qd, terms)
        obs[rows] = obs_r[rows]
        for k, v in info_r.items():
            if isinstance(v, dict):
                for kk, vv in v.items():
                    if not kk.startswith("_"):
                        info[k][kk][rows] = vv[rows]
            elif not k.startswith("_"):
                info[k][rows] = v[rows]

    def _noisy(self, ang, rate, mask):
        """Angles and rates with the observation noise of the masked envs, each from its own generator."""
        if self._noise_free:
            return ang, rate
        ang, rate = ang.copy(), rate.copy()
        n, both = ang.shape[1], []
        z = self.__dict__.get("_z")
        if z is None or z.shape != (self.num_envs, 2 * n):
            z = self._z = np.empty((self.num_envs, 2 * n))
        for i in np.flatnonzero(mask):
            sn = self._obs_noise[i]
            if sn[0] > 0 and sn[1] > 0:
                # envs.base.noisy's draws in one call: its normal(0, s, n) is 0 + s·z of the same standard
                # normals (numpy's definition), the angles' n then the rates' n, each drawn alone (no cache)
                self._gens[i].standard_normal(out=z[i])
                both.append(i)
            elif sn != (0.0, 0.0):
                ang[i], rate[i] = noisy(self._gens[i], sn, ang[i], rate[i])
        if both:
            b = np.array(both)
            sd = np.array([self._obs_noise[i] for i in both])
            ang[b] += 0.0 + sd[:, :1] * z[b, :n]
            rate[b] += 0.0 + sd[:, 1:] * z[b, n:]
        return ang, rate

    def _masks(self, info) -> dict:
        """Gymnasium's ``_key`` masks: every key is every env's (rows of one fresh array); with ``randomize``,
        ``info["randomization"]``: each env's draws as a dict of arrays (N,), with its own ``_key`` masks,
        as Gymnasium's vector envs batch a dict-valued info."""
        masks = np.ones((len(info) + bool(self._draw_keys), self.num_envs), bool)
        if self._draw_keys:
            keys = self._draw_keys
            info["randomization"] = _masked(dict(zip(keys, self._draws.T.copy())), self.num_envs)
        info.update(zip(["_" + k for k in info], masks))
        return info

    def render(self):
        raise EngineError(f"{self.env_class.env_id} vector env: the analytic engine does not render; use "
                          f"gym.make(id, engine='pybullet' or 'mujoco', render_mode='rgb_array') for images")

    def close_extras(self, **kwargs):
        if self.proto is not None:
            for p in {id(p): p for p in self.protos}.values():
                p.close()
            self.proto, self.protos = None, []


class DoublePendulumBalanceVectorEnv(PlanarRobotVectorEnv):
    """``DoublePendulumBalance-v0`` as a vector env (:mod:`envs.vector`; the task: :mod:`envs.pendulum`)."""

    env_class = DoublePendulumBalanceEnv

    def __init__(self, num_envs: int = 1, autoreset_mode=AutoresetMode.NEXT_STEP, per_env_kwargs=None,
                 **kwargs):
        super().__init__(num_envs, autoreset_mode, per_env_kwargs, **kwargs)
        p, N = self.proto, self.num_envs
        self._loop = _pendulum_loop()
        self.vl_constants = np.tile(np.asarray(p._vl_constants, float), (N, 1))   # C1..C3 per env
        self.stop_dev = np.full(N, p.stop_dev)                                      # rad, per env
        from .pendulum import OBS_BOUND, _ANGLE_BOUND
        self._bound, self._angle_bound = OBS_BOUND, _ANGLE_BOUND
        self._tf = p.terminate_fall

    @staticmethod
    def _own_terms(p) -> dict:
        return p.plant_terms(p.plant_params)

    def _plant_terms(self, i: int, plant, disturbance) -> dict:
        return self._proto_terms(i) if plant is None else self.protos[i].plant_terms(plant)

    def _set_terms(self, i: int, terms: dict) -> None:
        self.vl_constants[i] = terms["vl_constants"]
        self.stop_dev[i] = terms["stop_dev"]

    def _terms(self, q, qd, a):
        N, p = self.num_envs, self.proto
        f, b = np.empty((N, 4)), np.empty((N, 2), bool)
        self._loop(q, qd, np.ascontiguousarray(a[:, 0]), self.vl_constants, self.stop_dev, p.upright_dev,
                   p.stop_penalty, p.torque_cost, f, b)
        fell = np.zeros(N, bool) if self._tf is None else np.abs(f[:, 1]) > self._tf
        return {"dev1": f[:, 0], "theta_v": f[:, 1], "theta_v_dot": f[:, 2], "reward": f[:, 3],
                "on_stop": b[:, 0], "upright": b[:, 1], "fell": fell}

    def _obs(self, q, qd, mask):
        ang, rate = self._noisy(q, qd, mask)
        obs = np.concatenate([ang, rate], axis=1).astype(np.float32)
        if self.diverged.any() or np.abs(ang[:, 1:3]).max() > self._angle_bound:
            clip = self.diverged | (np.abs(ang[:, 1]) > self._angle_bound) | (np.abs(ang[:, 2]) > self._angle_bound)
            obs[clip] = np.clip(obs[clip], -self._bound, self._bound)
        return obs

    def _info(self, q, qd, terms):
        on, up = terms["on_stop"], terms["upright"]
        info = {
            "qpos": q.copy(), "qvel": qd.copy(), "theta_v": terms["theta_v"], "theta_v_dot": terms["theta_v_dot"],
            "on_stop": on, "upright": up, "balanced_now": up & ~on,
            "torque": self.batch.applied[:, self.actuated], "disturbance_qpos": q[:, 2].copy(),
            "disturbance_qvel": qd[:, 2].copy(), "time": self.steps * self.dt, "diverged": self.diverged.copy(),
            "action_clipped": self.clipped.copy(),
        }
        return self._masks(info)


class TwoLinkArmTrackingVectorEnv(PlanarRobotVectorEnv):
    """``TwoLinkArmTracking-v0`` as a vector env (:mod:`envs.vector`; the task: :mod:`envs.arm`)."""

    env_class = TwoLinkArmTrackingEnv

    def __init__(self, num_envs: int = 1, autoreset_mode=AutoresetMode.NEXT_STEP, per_env_kwargs=None,
                 **kwargs):
        super().__init__(num_envs, autoreset_mode, per_env_kwargs, **kwargs)
        p = self.proto
        self._loop = _arm_loop()
        # env i's reference at every step's clock, as its single env evaluates it: (steps + 1, N, 6)
        tables = {}
        for pi in self.protos:
            if id(pi) not in tables:
                tables[id(pi)] = np.array([[x for pair in pi.reference(t) for x in pair] for t in self._times])
        self._ref_table = np.stack([tables[id(pi)] for pi in self.protos], axis=1)
        self._rows = np.arange(self.num_envs)
        from .arm import OBS_BOUND, _ANGLE_BOUND
        self._bound, self._angle_bound = OBS_BOUND, _ANGLE_BOUND
        self._payload = p.payload is not None

    @staticmethod
    def _own_terms(p) -> dict:
        return p.plant_terms(p.plant_params, p.payload)

    def _plant_terms(self, i: int, plant, disturbance) -> dict:
        if plant is None and disturbance is None:
            return self._proto_terms(i)
        p = self.protos[i]
        payload = p.payload
        if disturbance is not None and payload is not None:  # the payload link is the disturbance's
            payload = PayloadParams(mass=disturbance.mass, length=disturbance.length)
        return p.plant_terms(p.plant_params if plant is None else plant, payload)

    def _terms(self, q, qd, a):
        out = np.empty((self.num_envs, 3))
        ref = self._ref_table[self.steps, self._rows]
        self._loop(q, ref, a, self.proto.sigma, self.proto.torque_cost, out)
        return {"error": out[:, 0:2], "reward": out[:, 2], "ref": ref, "fell": np.zeros(self.num_envs, bool)}

    def _obs(self, q, qd, mask):
        ang, rate = self._noisy(q, qd, mask)
        ref = self._ref_table[self.steps, self._rows]
        N = self.num_envs
        pay = (np.stack([ang[:, 2], rate[:, 2]], axis=1) if self._payload else np.zeros((N, 2)))
        obs = np.concatenate([ang[:, :2], rate[:, :2], ref, pay], axis=1).astype(np.float32)
        if self.diverged.any() or np.abs(ang[:, 0:2]).max() > self._angle_bound:
            clip = self.diverged | (np.abs(ang[:, 0]) > self._angle_bound) | (np.abs(ang[:, 1]) > self._angle_bound)
            obs[clip] = np.clip(obs[clip], -self._bound, self._bound)
        return obs

    def _info(self, q, qd, terms):
        N = self.num_envs
        info = {
            "qpos": q[:, :2].copy(), "qvel": qd[:, :2].copy(), "reference": terms["ref"].reshape(N, 3, 2),
            "error": terms["error"], "torque": self.batch.applied[:, self.actuated],
            "disturbance_qpos": q[:, 2].copy() if self._payload else np.zeros(N),
            "disturbance_qvel": qd[:, 2].copy() if self._payload else np.zeros(N),
            "time": self.steps * self.dt, "diverged": self.diverged.copy(), "action_clipped": self.clipped.copy(),
        }
        return self._masks(info)
