"""Per-episode randomization of the plant, the disturbance and the actuator, as data.

An env takes ``randomize=`` (None by default: nothing is drawn and every number is
what it was without it): a dict of ranges.  At every ``reset`` the env draws one
value per range from its own seeded generator (``self.np_random``), in the fixed
order of :func:`draw`, turns the draws into the episode's env kwargs
(:func:`episode_kwargs`) and applies them; a run with the same seed is
bit-reproducible.  The draws are in the reset info and every step's info under
``info["randomization"]`` (a flat dict of floats, :func:`draw`'s keys).  The
nominal model the controllers read (``env.unwrapped.nominal_params``) never
changes; only the simulated plant does.

Schema (every range is ``[low, high]`` with low <= high, drawn uniformly; any key may be
left out, and a quantity left out keeps the env kwarg's value)
==========================  ==========================================================
``plant``                   {scale: [lo, hi]} factors of the plant only, on top of the
                            env's ``plant_error``.  Scales, one per link i (1-based):
                            ``mass<i>`` a uniformly heavier link (its mass and its
                            inertia about the joint × f, CoM unchanged);
                            ``length<i>`` a uniformly longer link (l, lc × f, the
                            inertia about the CoM × f², mass unchanged);
                            ``inertia<i>`` (pendulum) the inertia about the CoM × f.
                            These are the robustness suite's plant conditions
                            (:mod:`eval.run.suites`).  The arm's links are rods (eq. 40):
                            their inertias follow mass and length, no ``inertia<i>``.
``plant_friction``          [lo, hi] N·m·s/rad viscous friction of the plant, each
                            actuated-chain joint drawn on its own
``disturbance``             {``amplitude``: [lo, hi] (deg, or N·m in torque mode),
                            ``frequency_hz``: [lo, hi] Hz, ``phase``: "random"
                            (uniform in [0, 2π))}; the env's disturbance must be on
``obs_noise``               {``angle``: [lo, hi] rad, ``rate``: [lo, hi] rad/s} std
``action_delay_s``          [lo, hi] s (the env rounds to whole control steps)
``torque_lag_s``            [lo, hi] s, first-order actuator lag
``torque_pulse``            {``probability``: p in [0, 1], ``time_s``: [lo, hi] onset,
                            ``duration_s``: [lo, hi] (lo > 0), ``torque``: one [lo, hi]
                            N·m per robot joint}: with probability p an episode gets a
                            push (torques drawn per joint, signed ranges allowed)
``one_factor``              true / false (default false): one factor at a time (below)
``one_factor_weights``      {criterion: weight >= 0} (with ``one_factor``; default every
                            criterion 1): how often each criterion is picked (below)
==========================  ==========================================================

Draws (:func:`draw`), in this order: the plant scales in the order of
:func:`plant_scales` (links 1, 2, 3; mass, length, inertia), ``plant_friction<j>``
per joint, ``disturbance.amplitude``, ``disturbance.frequency_hz``,
``disturbance.phase``, ``obs_noise.angle``, ``obs_noise.rate``,
``action_delay_s``, ``torque_lag_s``, then ``torque_pulse.on`` (1.0 or 0.0),
``torque_pulse.time_s``, ``torque_pulse.duration_s``, ``torque_pulse.torque<j>``
(drawn even when the pulse is off, so the stream does not depend on p).  Only
the keys the spec names are drawn.

One factor at a time (``one_factor: true``).  By default an episode applies every draw at once.  With
``one_factor`` it applies one: after the draws above (the same number, in the same order), two more uniforms
pick one of the robustness criteria the spec randomizes (:data:`CRITERIA`, the names of the robustness
suite's criteria, each equally likely unless ``one_factor_weights`` says otherwise) and, within it, one unit (a plant criterion: one link's scale; the
others: the whole group, e.g. both joints' friction, both noise levels, the push with its probability; either
disturbance criterion draws the amplitude and the frequency together, as the suite's grid varies them).
Every other draw is replaced by the env's own value (``neutral``: the plant scale 1.0, the env kwargs'
friction, disturbance, noise, delay, lag and push), so the draws in the info are the values the episode runs
with; the disturbance's random phase is drawn in every episode (a nuisance, not a criterion).  The choice is
in the info too: ``one_factor.criterion`` (the index in :data:`CRITERIA`) and ``one_factor.unit``.
``one_factor_weights`` (e.g. ``{lengths: 4, masses: 2}``) makes a criterion picked in proportion to its weight
(a criterion it does not name weighs 1; a weight of 0 never picks it).  It changes only which criterion the
same uniform picks, not the number or order of the draws, and not the ranges: the inside / held-out split
(:func:`covers`) does not read it.  This is
the distribution of the robustness suite's conditions, which perturb one quantity each; :func:`covers`
reads it so (a condition is inside when one unit's range covers it and everything else is the training
value).

The same two functions serve the vector envs (:mod:`envs.vector`): env i of a batch draws
``draw(rng_i, spec)`` at each of its resets (autoresets included) from its own generator, in the
same order as the single env, and runs its episode with ``episode_kwargs(spec, draws, ...)``; its
draws are in ``info["randomization"]`` as a dict of arrays (one entry per key, with Gymnasium's
``_key`` masks), so row i equals the single env's dict.

A curriculum (:func:`narrow`): the ranges are a protocol and do not change, but a training run
may draw from narrower ranges early on.  ``narrow(spec, fraction, env_id)`` shrinks every range
towards the env's nominal value by ``fraction`` (1: the spec itself; 0: the nominal values);
``env.unwrapped.set_randomize_fraction(f)`` (single and vector env) makes later resets draw from
it, and :class:`agents.wrappers.RandomizationCurriculum` ramps ``f`` up during training.  The
number and order of draws do not depend on ``fraction``, so the generator's stream does not either.

The generalization protocol (docs/statistics.md, "Generalization: inside and
held-out conditions"): :func:`covers` says whether a condition's env kwargs lie
inside the ranges a recipe trains on.

World rebuilds: a changed plant rebuilds the engine's world at reset (``World.rebuild``: PyBullet
loads the new chain into the same physics client, about 7.5 ms an episode on this machine against
19 ms for a new client; MuJoCo compiles a new model).  An episode of training costs 0.5-10 s, so
worlds are not cached; a plant equal to the previous episode's is not rebuilt.
"""
from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

__all__ = ["RandomizationError", "SPEC_KEYS", "ONE_FACTOR_KEYS", "CENTRE_KEYS", "CRITERIA", "check_spec", "plant_scales", "draw",
           "episode_kwargs", "plant_factors", "covers", "narrow", "check_fraction", "max_delay_s", "units",
           "restrict"]

SPEC_KEYS = ("plant", "plant_friction", "disturbance", "obs_noise", "action_delay_s", "torque_lag_s",
             "torque_pulse", "one_factor", "one_factor_weights")
#: the keys that say how the draws are applied (one factor at a time), not ranges
ONE_FACTOR_KEYS = ("one_factor", "one_factor_weights")
#: the robustness criteria a ``one_factor`` episode picks from, in this order (the robustness suite's names)
CRITERIA = ("disturbance amplitude", "disturbance frequency", "masses", "lengths", "inertias", "friction",
            "measurement noise", "action delay", "torque lag", "torque pulse")
DISTURBANCE_KEYS = ("amplitude", "frequency_hz", "phase")
NOISE_KEYS = ("angle", "rate")
PULSE_KEYS = ("probability", "time_s", "duration_s", "torque")
TOL = 1e-9  # relative tolerance of covers() (the suite rounds its inertia factors to 12 decimals)

_ROBOTS = {  # env id -> (links, scale kinds, robot joints)
    "DoublePendulumBalance-v0": (3, ("mass", "length", "inertia"), 2),
    "TwoLinkArmTracking-v0": (2, ("mass", "length"), 2),
}


class RandomizationError(ValueError):
    """A ``randomize`` spec that cannot be used; the message names the bad key and value."""


# ----------------------------------------------------------------------------------------------- the spec
def plant_scales(env_id: str) -> tuple[str, ...]:
    """The plant scales of a robot, in draw order: ``("mass1", "length1", "inertia1", "mass2", ...)``."""
    if env_id not in _ROBOTS:
        raise RandomizationError(f"no randomization for env {env_id!r}; valid: {sorted(_ROBOTS)}")
    n, kinds, _ = _ROBOTS[env_id]
    return tuple(f"{k}{i}" for i in range(1, n + 1) for k in kinds)


def _range(value, where: str, low: float | None = None, positive: bool = False) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in value)
    except (TypeError, ValueError):
        raise RandomizationError(f"randomize {where}: expected a range [low, high], got {value!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
        raise RandomizationError(f"randomize {where}: need finite low <= high, got {value!r}")
    if low is not None and lo < low:
        raise RandomizationError(f"randomize {where}: low must be >= {low:g}, got {value!r}")
    if positive and lo <= 0:
        raise RandomizationError(f"randomize {where}: low must be > 0, got {value!r}")
    return lo, hi


def _mapping(value, where: str, valid: tuple[str, ...]) -> Mapping:
    if not isinstance(value, Mapping):
        raise RandomizationError(f"randomize {where}: expected a dict with keys from {list(valid)}, got {value!r}")
    unknown = sorted(set(value) - set(valid))
    if unknown:
        raise RandomizationError(f"randomize {where}: unknown key(s) {unknown}; valid: {list(valid)}")
    return value


def check_spec(spec: Mapping[str, Any] | None, env_id: str) -> dict | None:
    """Validate a ``randomize`` spec for one env; return it normalised (ranges as float tuples) or None.

    Raises
    ------
    RandomizationError
        An unknown key, a malformed range, a value out of its domain -- naming the key and the value.
    """
    if spec is None:
        return None
    scales = plant_scales(env_id)
    n_joints = _ROBOTS[env_id][2]
    spec = _mapping(spec, "", SPEC_KEYS)
    out: dict[str, Any] = {}
    if "plant" in spec:
        plant = _mapping(spec["plant"], "plant", scales)
        out["plant"] = {k: _range(plant[k], f"plant.{k}", positive=True) for k in scales if k in plant}
    if "plant_friction" in spec:
        out["plant_friction"] = _range(spec["plant_friction"], "plant_friction", low=0.0)
    if "disturbance" in spec:
        d = _mapping(spec["disturbance"], "disturbance", DISTURBANCE_KEYS)
        dd: dict[str, Any] = {}
        if "amplitude" in d:
            dd["amplitude"] = _range(d["amplitude"], "disturbance.amplitude", low=0.0)
        if "frequency_hz" in d:
            dd["frequency_hz"] = _range(d["frequency_hz"], "disturbance.frequency_hz", low=0.0)
        if "phase" in d:
            if d["phase"] != "random":
                raise RandomizationError(f"randomize disturbance.phase: only 'random' (uniform in [0, 2π)), "
                                         f"got {d['phase']!r}")
            dd["phase"] = "random"
        out["disturbance"] = dd
    if "obs_noise" in spec:
        n = _mapping(spec["obs_noise"], "obs_noise", NOISE_KEYS)
        out["obs_noise"] = {k: _range(n[k], f"obs_noise.{k}", low=0.0) for k in NOISE_KEYS if k in n}
    for key in ("action_delay_s", "torque_lag_s"):
        if key in spec:
            out[key] = _range(spec[key], key, low=0.0)
    if "torque_pulse" in spec:
        p = _mapping(spec["torque_pulse"], "torque_pulse", PULSE_KEYS)
        missing = [k for k in PULSE_KEYS if k not in p]
        if missing:
            raise RandomizationError(f"randomize torque_pulse: missing key(s) {missing}; it needs {list(PULSE_KEYS)}")
        try:
            prob = float(p["probability"])
        except (TypeError, ValueError):
            prob = math.nan
        if not 0.0 <= prob <= 1.0:
            raise RandomizationError(f"randomize torque_pulse.probability: need 0 <= p <= 1, got {p['probability']!r}")
        torque = p["torque"]
        if not isinstance(torque, (list, tuple)) or len(torque) != n_joints:
            raise RandomizationError(f"randomize torque_pulse.torque: need {n_joints} ranges [low, high] N·m "
                                     f"(one per robot joint), got {torque!r}")
        out["torque_pulse"] = {
            "probability": prob, "time_s": _range(p["time_s"], "torque_pulse.time_s", low=0.0),
            "duration_s": _range(p["duration_s"], "torque_pulse.duration_s", positive=True),
            "torque": tuple(_range(t, f"torque_pulse.torque[{j}]") for j, t in enumerate(torque))}
    if "one_factor" in spec:
        if not isinstance(spec["one_factor"], bool):
            raise RandomizationError(f"randomize one_factor: expected true or false, got {spec['one_factor']!r}")
        if spec["one_factor"]:
            if not units(out):
                raise RandomizationError("randomize one_factor: the spec randomizes no criterion to pick from "
                                         "(a random disturbance phase alone is not one)")
            out["one_factor"] = True
    if "one_factor_weights" in spec:
        out["one_factor_weights"] = _weights(spec["one_factor_weights"], out)
    return out


def _weights(value, out: Mapping[str, Any]) -> dict[str, float]:
    """``one_factor_weights`` checked against a checked spec ``out``: {criterion: weight} over every criterion
    the spec randomizes, in :data:`CRITERIA` order (1.0 where ``value`` names none)."""
    if not out.get("one_factor"):
        raise RandomizationError("randomize one_factor_weights: only with one_factor: true (all at once, every "
                                 "criterion moves in every episode)")
    crits = list(units(out))
    if not isinstance(value, Mapping) or not value:
        raise RandomizationError(f"randomize one_factor_weights: expected a dict {{criterion: weight}} with "
                                 f"criteria from {crits}, got {value!r}")
    unknown = [k for k in value if k not in crits]
    if unknown:
        raise RandomizationError(f"randomize one_factor_weights: {unknown} not criteria this spec randomizes; "
                                 f"valid: {crits}")
    w = {}
    for c in crits:
        x = value.get(c, 1.0)
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) or x < 0:
            raise RandomizationError(f"randomize one_factor_weights[{c!r}]: expected a finite number >= 0, "
                                     f"got {x!r}")
        w[c] = float(x)
    if not sum(w.values()) > 0:
        raise RandomizationError(f"randomize one_factor_weights: every weight is 0, so no criterion can be "
                                 f"picked: {dict(value)!r}")
    return w


def _unit_of(key: str) -> tuple[str, str] | None:
    """(criterion, unit) of a flat draw key; None for the disturbance phase (drawn in every episode)."""
    if key == "disturbance.phase":
        return None
    for kind, crit in (("mass", "masses"), ("length", "lengths"), ("inertia", "inertias")):
        if key.startswith(kind) and key[len(kind):].isdigit():
            return crit, key
    if key.startswith("plant_friction"):
        return "friction", "plant_friction"
    head = key.split(".")[0]
    return {"disturbance.amplitude": ("disturbance amplitude", "disturbance"),
            "disturbance.frequency_hz": ("disturbance frequency", "disturbance"),
            "obs_noise": ("measurement noise", "obs_noise"), "action_delay_s": ("action delay", key),
            "torque_lag_s": ("torque lag", key), "torque_pulse": ("torque pulse", "torque_pulse")}.get(
        key if key.startswith("disturbance.") else head)


def units(spec: Mapping[str, Any] | None) -> dict[str, list[str]]:
    """{criterion: [unit, ...]} that a checked spec randomizes, criteria in :data:`CRITERIA` order, units in
    draw order (a plant criterion: one unit per link's scale, ``"mass1"``; the others one unit each)."""
    return _groups(_draw_keys(spec)) if spec else {}


def _groups(keys) -> dict[str, list[str]]:
    """{criterion: [unit, ...]} of flat draw keys (:func:`units`)."""
    found: dict[str, list[str]] = {}
    for key in keys:
        cu = _unit_of(key)
        if cu is not None and cu[1] not in found.setdefault(cu[0], []):
            found[cu[0]].append(cu[1])
    return {c: found[c] for c in CRITERIA if found.get(c)}


def restrict(spec: Mapping[str, Any], unit: str) -> dict:
    """The checked spec with one unit's ranges only (and a random phase, drawn in every episode): the
    all-at-once spec whose draws are what a ``one_factor`` episode of that unit can run with."""
    out: dict[str, Any] = {}
    if spec.get("disturbance", {}).get("phase") == "random":
        out["disturbance"] = {"phase": "random"}
    if unit in spec.get("plant", {}):
        out["plant"] = {unit: spec["plant"][unit]}
    elif unit in spec:
        out[unit] = spec[unit]
    else:
        raise RandomizationError(f"restrict: {unit!r} is not a unit of this spec; valid: "
                                 f"{[u for us in units(spec).values() for u in us]}")
    return out


def _draw_keys(spec: Mapping[str, Any]) -> list[str]:
    """The flat keys :func:`draw` returns for a checked spec, in order (without the one-factor choice)."""
    return list(draw(np.random.default_rng(0), {k: v for k, v in spec.items() if k not in ONE_FACTOR_KEYS}))


def max_delay_s(spec: Mapping[str, Any] | None) -> float:
    """The longest action delay a checked spec can draw, s (0 when it does not randomize the delay): what a
    vector env sizes its delay buffer from."""
    return float(spec["action_delay_s"][1]) if spec and "action_delay_s" in spec else 0.0


# ------------------------------------------------------------------------------------------ the curriculum
#: the ranges :func:`narrow` shrinks, by flat name (a plant scale's name, or these), and where they shrink to
#: by default: plant scales to 1.0 (the nominal plant), every other range to its low end (no friction,
#: noise, delay, lag; the smallest amplitude; the lowest frequency)
CENTRE_KEYS = ("plant_friction", "disturbance.amplitude", "disturbance.frequency_hz", "obs_noise.angle",
               "obs_noise.rate", "action_delay_s", "torque_lag_s")


def check_fraction(fraction, where: str = "fraction") -> float:
    """A curriculum fraction as a float in [0, 1], or a :class:`RandomizationError` naming ``where``."""
    if isinstance(fraction, bool) or not isinstance(fraction, (int, float, np.integer, np.floating)):
        raise RandomizationError(f"{where} must be a number in [0, 1], got {fraction!r} ({type(fraction).__name__})")
    f = float(fraction)
    if not 0.0 <= f <= 1.0:  # NaN fails too
        raise RandomizationError(f"{where} must be in [0, 1], got {fraction!r}")
    return f


def _shrink(r: tuple[float, float], c: float, f: float) -> tuple[float, float]:
    """[lo, hi] shrunk by f towards c (clipped into [lo, hi]): [c + f·(lo − c), c + f·(hi − c)]."""
    lo, hi = r
    c = min(max(float(c), lo), hi)
    return max(lo, c + f * (lo - c)), min(hi, c + f * (hi - c))


def narrow(spec: Mapping[str, Any] | None, fraction: float, env_id: str,
           centre: Mapping[str, float] | None = None) -> dict | None:
    """The spec with every range shrunk towards the env's nominal value by ``fraction`` (a curriculum).

    Each range [lo, hi] becomes [c + f·(lo − c), c + f·(hi − c)], c its centre clipped into [lo, hi]:
    the plant scales' 1.0 (the nominal plant), and the low end of every other range (friction, noise,
    delay, lag, disturbance amplitude and frequency: :data:`CENTRE_KEYS`), unless ``centre`` names
    another value.  The pulse probability is scaled by f (its onset, duration and torques keep their
    ranges: f scales how often a push comes); a random phase stays random.  ``fraction`` 1 returns the
    checked spec itself (the same draws, bit for bit); 0 draws the centres (every range [c, c]).  The
    ranges never grow: the result lies inside ``spec``.

    Parameters
    ----------
    spec : a ``randomize`` spec (checked here; None gives None).
    fraction : float in [0, 1].
    env_id : the task (its plant scales).
    centre : optional {flat name: value}, a plant scale's name or one of :data:`CENTRE_KEYS`.

    Raises
    ------
    RandomizationError
        A bad spec, a fraction outside [0, 1], an unknown centre key -- named.
    """
    f = check_fraction(fraction)
    spec = check_spec(spec, env_id)
    centre = dict(centre or {})
    valid = plant_scales(env_id) + CENTRE_KEYS
    unknown = sorted(set(centre) - set(valid))
    if unknown:
        raise RandomizationError(f"narrow centre: unknown key(s) {unknown}; valid: {list(valid)}")
    for k, v in centre.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise RandomizationError(f"narrow centre[{k!r}]: expected a finite number, got {v!r}")
    if spec is None or f == 1.0:
        return spec
    out: dict[str, Any] = {}
    for key, value in spec.items():
        if key == "plant":
            out[key] = {k: _shrink(r, centre.get(k, 1.0), f) for k, r in value.items()}
        elif key in ("disturbance", "obs_noise"):
            out[key] = {k: (r if r == "random" else _shrink(r, centre.get(f"{key}.{k}", r[0]), f))
                        for k, r in value.items()}
        elif key == "torque_pulse":
            out[key] = dict(value, probability=value["probability"] * f)
        elif key in ONE_FACTOR_KEYS:
            out[key] = value
        else:
            out[key] = _shrink(value, centre.get(key, value[0]), f)
    return out


# --------------------------------------------------------------------------------------------- the draws
def draw(rng: np.random.Generator, spec: Mapping[str, Any] | None, n_friction: int = 2,
         neutral: Mapping[str, float] | None = None) -> dict[str, float]:
    """One episode's draws from a checked spec (:func:`check_spec`), in the fixed order of the module docstring.

    Parameters
    ----------
    rng : the env's generator (``env.np_random``); one ``uniform`` call per drawn value.
    spec : a spec returned by :func:`check_spec` (or None: no draws, {}).
    n_friction : joints with plant friction (pendulum 2: f1, f2; arm 2).
    neutral : with ``one_factor``, the env's own value of every flat key (what the draws of the units not
        picked are replaced by; a plant scale's is 1.0).  Required then.

    Returns
    -------
    dict : flat, ``{"mass1": 1.07, "disturbance.amplitude": 21.3, ..., "torque_pulse.torque0": -0.04}``.
    """
    out: dict[str, float] = {}
    if not spec:
        return out

    def u(lo_hi):
        return float(rng.uniform(lo_hi[0], lo_hi[1]))

    for k, r in spec.get("plant", {}).items():  # check_spec keeps plant_scales' order
        out[k] = u(r)
    if "plant_friction" in spec:
        for j in range(n_friction):
            out[f"plant_friction{j}"] = u(spec["plant_friction"])
    d = spec.get("disturbance", {})
    for k in ("amplitude", "frequency_hz"):
        if k in d:
            out[f"disturbance.{k}"] = u(d[k])
    if d.get("phase") == "random":
        out["disturbance.phase"] = u((0.0, 2 * math.pi))
    for k, r in spec.get("obs_noise", {}).items():
        out[f"obs_noise.{k}"] = u(r)
    for k in ("action_delay_s", "torque_lag_s"):
        if k in spec:
            out[k] = u(spec[k])
    if "torque_pulse" in spec:
        p = spec["torque_pulse"]
        out["torque_pulse.on"] = 1.0 if float(rng.uniform()) < p["probability"] else 0.0
        out["torque_pulse.time_s"] = u(p["time_s"])
        out["torque_pulse.duration_s"] = u(p["duration_s"])
        for j, r in enumerate(p["torque"]):
            out[f"torque_pulse.torque{j}"] = u(r)
    if spec.get("one_factor"):
        groups = _groups(out)  # the keys just drawn: no second draw to find them
        crits = list(groups)
        # one uniform read against the cumulative weights (a zero-weight criterion has no width); with every weight 1
        # (the default) that is int(u · n), the pick of the specs written before the weights, bit for bit
        weights = spec.get("one_factor_weights") or dict.fromkeys(crits, 1.0)
        cum = np.cumsum([weights[k] for k in crits])
        c = crits[min(int(np.searchsorted(cum, float(rng.uniform()) * cum[-1], side="right")), len(crits) - 1)]
        us = groups[c]
        unit = us[min(int(rng.uniform() * len(us)), len(us) - 1)]
        neutral = dict(neutral or {})
        for key in out:
            cu = _unit_of(key)
            if cu is None or cu[1] == unit:
                continue
            if key in neutral:
                out[key] = float(neutral[key])
            else:
                raise RandomizationError(f"one_factor draw: no neutral value for {key!r} (the env's own value)")
        out["one_factor.criterion"] = float(CRITERIA.index(c))
        out["one_factor.unit"] = float(us.index(unit))
    return out


def plant_factors(params, draws: Mapping[str, float], env_id: str) -> dict[str, float]:
    """The ``plant_error``-style factors {parameter: factor} on ``params`` that the drawn plant scales make.

    Pendulum link i with mass m, CoM distance lc, joint inertia I and inertia about the CoM
    I_c (Table 1 read about the joint: I = m·lc² + I_c): mass a, length b, inertia c give
    m' = a·m, l' = b·l, lc' = b·lc, I_c' = a·b²·c·I_c, so I' = a·b²·(m·lc² + c·I_c)
    (read about the CoM: I' = a·b²·c·I).  Arm link i: m' = a·m, l' = b·l (rods, eq. 40).
    """
    n, kinds, _ = _ROBOTS[env_id]
    out: dict[str, float] = {}
    links = params.links() if "inertia" in kinds else None
    for i in range(1, n + 1):
        a, b = draws.get(f"mass{i}", 1.0), draws.get(f"length{i}", 1.0)
        c = draws.get(f"inertia{i}", 1.0)
        if (a, b, c) == (1.0, 1.0, 1.0):
            continue
        if a != 1.0:
            out[f"m{i}"] = a
        if b != 1.0:
            out[f"l{i}"] = b
        if links is not None:
            if b != 1.0:
                out[f"lc{i}"] = b
            m, lc, I, Ic = (getattr(params, f"m{i}"), getattr(params, f"lc{i}"), getattr(params, f"I{i}"),
                            links[i - 1].inertia_com)
            fi = a * b * b * ((m * lc * lc + c * Ic) / I if params.inertia_reading == "joint" else c)
            if fi != 1.0:
                out[f"I{i}"] = fi
    return out


def episode_kwargs(spec: Mapping[str, Any] | None, draws: Mapping[str, float], n_friction: int = 2) -> dict:
    """The env kwargs an episode runs with (besides the plant: :func:`plant_factors`), from its draws.

    Returns only the quantities the spec randomizes: ``plant_friction`` (tuple), ``disturbance``
    (a dict of the drawn fields), ``obs_noise`` (angle, rate), ``action_delay_s``, ``torque_lag_s``,
    ``torque_pulse`` (a dict, or None for an episode without a push); ``disturbance`` and
    ``obs_noise`` hold the drawn entries only (a dict: the env keeps its own value of the others).
    """
    out: dict[str, Any] = {}
    if not spec:
        return out
    if "plant_friction" in spec:
        out["plant_friction"] = tuple(draws[f"plant_friction{j}"] for j in range(n_friction))
    d = {k: draws[f"disturbance.{k}"] for k in DISTURBANCE_KEYS if f"disturbance.{k}" in draws}
    if d:
        out["disturbance"] = d
    if "obs_noise" in spec:
        out["obs_noise"] = {k: draws[f"obs_noise.{k}"] for k in NOISE_KEYS if f"obs_noise.{k}" in draws}
    for k in ("action_delay_s", "torque_lag_s"):
        if k in spec:
            out[k] = draws[k]
    if "torque_pulse" in spec:
        if draws["torque_pulse.on"]:
            nj = len(spec["torque_pulse"]["torque"])
            out["torque_pulse"] = {"time_s": draws["torque_pulse.time_s"],
                                   "duration_s": draws["torque_pulse.duration_s"],
                                   "torque": [draws[f"torque_pulse.torque{j}"] for j in range(nj)]}
        else:
            out["torque_pulse"] = None
    return out


# --------------------------------------------------------------------------- the generalization protocol
def _within(x: float, r) -> bool:
    lo, hi = r
    eps = TOL * max(1.0, abs(lo), abs(hi))
    return lo - eps <= x <= hi + eps


def _same(x: float, y: float) -> bool:
    return abs(x - y) <= TOL * max(1.0, abs(x), abs(y))


def _plant_scales_of(env_id: str, nominal, factors: Mapping[str, float]) -> dict[str, float] | None:
    """Invert :func:`plant_factors`: the plant scales that give ``factors`` (None if none do)."""
    n, kinds, _ = _ROBOTS[env_id]
    known = {f"{p}{i}" for i in range(1, n + 1) for p in (("m", "l", "lc", "I") if "inertia" in kinds else ("m", "l"))}
    for k, f in factors.items():
        if k not in known and not _same(float(f), 1.0):
            return None  # a parameter no scale reaches (g, ankle limit, ...)
    out = {}
    links = nominal.links() if "inertia" in kinds else None
    for i in range(1, n + 1):
        a, b = float(factors.get(f"m{i}", 1.0)), float(factors.get(f"l{i}", 1.0))
        out[f"mass{i}"], out[f"length{i}"] = a, b
        if links is not None:
            if not _same(float(factors.get(f"lc{i}", 1.0)), b):
                return None  # lc scaled apart from l: not a uniformly longer link
            m, lc, I, Ic = (getattr(nominal, f"m{i}"), getattr(nominal, f"lc{i}"), getattr(nominal, f"I{i}"),
                            links[i - 1].inertia_com)
            fi = float(factors.get(f"I{i}", 1.0))
            if nominal.inertia_reading == "joint":
                out[f"inertia{i}"] = (fi * I / (a * b * b) - m * lc * lc) / Ic
            else:
                out[f"inertia{i}"] = fi / (a * b * b)
    return out


def covers(ranges: Mapping[str, Any] | None, env_kwargs: Mapping[str, Any], env_id: str,
           train_kwargs: Mapping[str, Any] | None = None) -> bool:
    """Whether an episode with ``env_kwargs`` lies inside the training distribution of ``ranges``.

    Every perturbed quantity of the condition -- plant scales (from its ``plant_error``), plant
    friction, disturbance amplitude, frequency and phase, measurement noise, action delay, torque
    lag, torque pulse -- must be inside its range, or, where ``ranges`` does not randomize it,
    equal to the training value (``train_kwargs``, else the env's default).  Quantities the
    condition leaves out are at the env's defaults.  A torque pulse is judged by its torques and
    duration (its onset time is where in the episode it lands, not its size).  A condition that
    changes the nominal model too (``params``, ``friction``, ``torque_limit``) is never inside
    unless the training kwargs change it alike.  Other kwargs (start, reference, episode length)
    are the scenario's and are not compared.

    Parameters
    ----------
    ranges : a ``randomize`` spec (None: nothing randomized).
    env_kwargs : the condition's env kwargs, merged over the scenario's base (eval.run.suites.merge_kwargs).
    env_id : the task.
    train_kwargs : the recipe's other env kwargs (its fixed perturbations; ``randomize`` ignored).
    """
    from .arm import ARM_DISTURBANCE_DEFAULTS
    from .params import ArmParams, PendulumParams
    from .pendulum import PENDULUM_DISTURBANCE_DEFAULTS
    spec = check_spec(ranges, env_id) or {}
    if spec.get("one_factor"):  # one unit at a time: inside one unit's ranges, everything else the training value
        return any(covers(restrict(spec, u), env_kwargs, env_id, train_kwargs)
                   for us in units(spec).values() for u in us)
    train = {k: v for k, v in dict(train_kwargs or {}).items() if k != "randomize"}
    cond = dict(env_kwargs)
    for key in ("params", "friction", "torque_limit"):
        if cond.get(key) != train.get(key):
            return False
    pend = env_id == "DoublePendulumBalance-v0"
    nominal = (PendulumParams() if pend else ArmParams())
    if cond.get("params"):
        nominal = nominal.replace(**cond["params"])
    # plant: the condition's scales against the ranges (or the training plant_error's scales)
    scales = _plant_scales_of(env_id, nominal, dict(cond.get("plant_error") or {}))
    train_scales = _plant_scales_of(env_id, nominal, dict(train.get("plant_error") or {}))
    if scales is None or train_scales is None:
        return False
    for k, v in scales.items():
        r = spec.get("plant", {}).get(k)
        if not (_within(v, r) if r is not None else _same(v, train_scales[k])):
            return False
    # plant friction, per joint
    fr0 = nominal.friction

    def friction(kw):
        f = kw.get("plant_friction")
        if f is None:
            return tuple(float(x) for x in fr0)
        return (float(f),) * len(fr0) if isinstance(f, (int, float)) else tuple(float(x) for x in f)
    for x, y in zip(friction(cond), friction(train)):
        if not (_within(x, spec["plant_friction"]) if "plant_friction" in spec else _same(x, y)):
            return False
    # disturbance: amplitude, frequency, phase (None holds the link: amplitude 0)
    defaults = PENDULUM_DISTURBANCE_DEFAULTS if pend else ARM_DISTURBANCE_DEFAULTS

    def disturbance(kw):
        d = kw.get("disturbance", "default")
        if d is None:
            return {"mode": "position", "amplitude": 0.0, "frequency_hz": 0.0, "phase": 0.0}, True
        out = {k: v for k, v in defaults.items() if k != "torque_amplitude"}
        out.update({} if d == "default" else dict(d))
        return out, False
    dc, off_c = disturbance(cond)
    dt_, off_t = disturbance(train)
    sd = spec.get("disturbance", {})
    if not (off_c or off_t) and (dc["mode"] != dt_["mode"] or any(
            not _same(float(dc[k]), float(dt_[k])) for k in ("servo_omega", "mass", "length") if k in dc)):
        return False  # another servo or payload (mass, length) is another task, not a drawn perturbation
    for k in ("amplitude", "frequency_hz"):
        if off_c and k == "frequency_hz":
            continue  # a held link has no frequency
        x = float(dc[k])
        if not (_within(x, sd[k]) if k in sd else (not off_t and _same(x, float(dt_[k])))):
            return False
    if not off_c and not off_t and sd.get("phase") != "random":
        pc, pt = dc.get("phase", 0.0), dt_.get("phase", 0.0)
        if pc != pt and not (pc != "random" and pt != "random" and _same(float(pc), float(pt))):
            return False
    # measurement noise (angle, rate)
    nc = tuple(float(x) for x in cond.get("obs_noise", (0.0, 0.0)))
    nt = tuple(float(x) for x in train.get("obs_noise", (0.0, 0.0)))
    sn = spec.get("obs_noise", {})
    for k, x, y in zip(NOISE_KEYS, nc, nt):
        if not (_within(x, sn[k]) if k in sn else _same(x, y)):
            return False
    # delay and lag
    for k in ("action_delay_s", "torque_lag_s"):
        x, y = float(cond.get(k, 0.0)), float(train.get(k, 0.0))
        if not (_within(x, spec[k]) if k in spec else _same(x, y)):
            return False
    # torque pulse: its torques and duration
    pc, pt = cond.get("torque_pulse"), train.get("torque_pulse")
    sp = spec.get("torque_pulse")
    if pc is None:
        return pt is None and (sp is None or sp["probability"] < 1.0)
    if sp is not None:
        if sp["probability"] <= 0.0 or not _within(float(pc["duration_s"]), sp["duration_s"]):
            return False
        tq = list(np.atleast_1d(np.asarray(pc["torque"], float)))
        tq = tq * len(sp["torque"]) if len(tq) == 1 else tq
        return len(tq) == len(sp["torque"]) and all(_within(t, r) for t, r in zip(tq, sp["torque"]))
    return pt is not None and dict(pt) == dict(pc)
