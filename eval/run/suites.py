"""Evaluation suites as data: scenarios (env id + base kwargs) × conditions × seeded episodes.

A suite is a dict ``{"name", "description", "scenarios": [...], ...}``; a
scenario is ``{"name", "env_id", "base": env kwargs, "episodes": n,
"showcase": condition name, "conditions": [...]}``; a condition is
``{"name", "kwargs", "criteria": [...], "grid": [(amplitude_scale, frequency_hz), ...]}``.
The env kwargs of an episode are, merged in this order (dicts such as
``disturbance`` or ``plant_error`` merged key by key, see :func:`merge_kwargs`):
the agent's interface kwargs (e.g. ``control_hz``; none for a baseline), the
scenario's ``base``, the condition's ``kwargs``.

Suites
------
``smoke``
    Seconds, for the tests: one short arm episode (2 s, cosine reference,
    disturbance on) and the pendulum's recovery scenario (paper start, 20 s,
    disturbance on), one episode each.
``paper``
    The papers' scenarios: the arm on both references (cosine, trapezoid) from
    the paper's start θ = (0, 0) at rest (``start_noise_deg = 0``), the
    pendulum's recovery from the paper start (θ1 = 100°, θ2 = −25°), both
    deterministic (one episode; an agent group's interval is then over its
    training seeds), and the pendulum from seeded random starts
    (:data:`PAPER_EPISODES` = 30 per condition), each with the disturbance off
    and at its default.
``paper-quick``
    The quick profile of ``paper`` that ``make demo`` runs: the same scenarios
    with :data:`QUICK_EPISODES` = 10 random starts per condition (its report's
    description says so).
``robustness``
    Sweeps, in the spirit of the double-pendulum robustness benchmark
    (Wiebe et al. 2023, RealAIGym): one criterion per perturbed quantity, each
    a 1-D sweep through the nominal point; per criterion the success fraction
    over its conditions and episodes, overall the mean over criteria.  Base:
    random starts on the pendulum, the cosine reference on the arm, the
    disturbance on with a random (seeded) phase per episode.

    ===========================  =================================================
    disturbance amplitude        0, 0.5, 1, 1.5, 2 × default (pendulum 24°, arm 45°)
    disturbance frequency        0.1, 0.25, 0.5, 1, 2, 4 Hz (at the default amplitude)
    pendulum: amplitude × freq.  the full grid (heat map; amplitude 0 is one condition)
    masses                       each link's mass × 0.75 and × 1.25 (plant only)
    lengths                      each link's length × 0.75 and × 1.25 (plant only)
    inertias (pendulum)          each link's inertia about its CoM × 0.75, × 1.25
    friction                     viscous, pendulum 0, 0.01, 0.02; arm 2, 10, 20 N·m·s/rad
    measurement noise            (angle, rate) std (0.001, 0.01), (0.003, 0.03), (0.01, 0.1)
    action delay                 10, 20, 40 ms
    torque-response lag          first-order, 10, 20, 40 ms
    torque pulse                 0.1 s push: pendulum 0.05, 0.1, 0.2 N·m on the ankle
                                 at t = 12 s; arm (25, 12), (50, 25), (100, 50) N·m at t = 3 s
    ===========================  =================================================

    "Plant only": ``plant_error`` changes the simulated robot while every
    controller keeps its nominal model.  Pendulum masses scale each link's mass
    and its inertia about the joint together (a uniformly heavier link);
    lengths scale l_i, lc_i and the joint inertia by f² (a uniformly longer
    link); inertias scale the inertia about the centre of mass (Table 1's
    joint inertias read as SPEC section 2 does: I_com = I − m·lc²; scaling the
    joint inertia itself by 0.75 would make I_com negative).  The arm's
    inertias are m·l²/3 of its rods (eq. 40), so they follow its masses and
    lengths and have no criterion of their own.  Friction and ``obs_noise``
    etc. are env kwargs; the friction sweep uses ``plant_friction`` (the plant's friction only: controllers
    keep their nominal model's).

``robustness-fresh``
    A second held-out set (docs/statistics.md, "A second held-out set"): on the robustness suite's base, the
    nominal condition and one condition per criterion (:data:`FRESH_ARM`, :data:`FRESH_PENDULUM`), each
    beyond every shipped training range and between or past the robustness suite's levels: action delay and
    torque lag 30 ms, the disturbance at 3 Hz and at 1.75 × its amplitude, link-1 length × 1.2, link-2 mass
    × 1.2, friction (arm 15 N·m·s/rad, pendulum 0.015), noise (0.006, 0.06), a push (arm (75, 37) N·m,
    pendulum 0.15 N·m).  The nominal condition sets the arm's success threshold and counts for no criterion,
    so the overall score is the mean over the nine held-out criteria.

Episode counts (docs/statistics.md gives the reasons and the interval widths they buy)
    ``paper``: 30 seeded episodes per stochastic condition, 1 per deterministic one;
    ``paper-quick``: 10; ``robustness``: :data:`ROBUST_EPISODES` = 10 per condition.
    ``--episodes N`` overrides the counts (up to the 100 committed seeds of eval/seeds.json).
    A scenario's ``stochastic`` flag says whether its episodes differ (random start or phase).

Success per episode: the pendulum's is *balanced* (SPEC section 2, see
:mod:`envs.scoring`: off the ankle stop and |θv| < 45° over the last 10 s).  The arm's (:data:`ARM_SUCCESS`): RMS joint error at most
T_c = min(max(2·R_c, 1°), 5°), with R_c the same controller's mean RMS error
in the robustness suite's nominal condition -- "no worse than twice its own
nominal error", with a floor of 1° (so a near-perfect tracker is not failed for
a fraction of a degree) and a cap of 5° (a controller that does not track
nominally does not become "robust").
"""
from __future__ import annotations

import ast
import copy
import json
import math
from pathlib import Path
from typing import Any, Mapping

from envs.episode import ARM_ID, PENDULUM_ID
from envs.params import PendulumParams

__all__ = ["SEEDS_FILE", "DICT_KEYS", "ARM_SUCCESS", "PEND_AMP", "ARM_AMP", "AMP_SCALES", "FREQS", "DEFAULT_FREQ",
           "PLANT_FACTORS", "PENDULUM_PLANT_ERRORS", "pendulum_plant_error", "NOISE", "DELAYS", "LAGS", "eval_seeds",
           "merge_kwargs", "parse_value",
           "parse_conditions", "condition_name", "condition", "NOMINAL_CRITERIA", "OFF_DEFAULT", "PAPER_EPISODES",
           "ROBUST_EPISODES", "QUICK_EPISODES", "FRESH_ARM", "FRESH_PENDULUM", "SUITE_NAMES", "robustness_suites", "get_suite", "scenario_criteria",
           "scenario_conditions", "arm_threshold"]

SEEDS_FILE = Path(__file__).resolve().parent.parent / "seeds.json"   # eval/seeds.json: results.json names it

#: keys of env kwargs whose dict values are merged key by key
DICT_KEYS = ("disturbance", "plant_error", "params", "reference_kwargs")

ARM_SUCCESS = {"factor": 2.0, "floor_deg": 1.0, "cap_deg": 5.0, "nominal": "nominal"}

PEND_AMP, ARM_AMP = 24.0, 45.0  # default disturbance amplitudes, deg (envs.pendulum / envs.arm)
AMP_SCALES = (0.0, 0.5, 1.0, 1.5, 2.0)
FREQS = (0.1, 0.25, 0.5, 1.0, 2.0, 4.0)
DEFAULT_FREQ = 0.5
PLANT_FACTORS = (0.75, 1.25)
NOISE = ((0.001, 0.01), (0.003, 0.03), (0.01, 0.1))
DELAYS = (0.01, 0.02, 0.04)
LAGS = (0.01, 0.02, 0.04)


def eval_seeds() -> list[int]:
    """The committed evaluation seeds (eval/seeds.json), in order."""
    with open(SEEDS_FILE) as f:
        seeds = json.load(f)["seeds"]
    if len(set(seeds)) != len(seeds) or any(int(s) < 100 for s in seeds):
        raise ValueError(f"{SEEDS_FILE}: seeds must be distinct and >= 100 (0-99 are training seeds)")
    return [int(s) for s in seeds]


# ------------------------------------------------------------------ kwargs
def merge_kwargs(*layers: Mapping[str, Any] | None) -> dict[str, Any]:
    """Merge env kwargs left to right; dict values of :data:`DICT_KEYS` merge key by key.

    A later ``None`` (e.g. ``disturbance=None``) replaces an earlier dict; a
    later dict on top of ``"default"`` or ``None`` starts from the defaults.
    """
    out: dict[str, Any] = {}
    for layer in layers:
        for k, v in dict(layer or {}).items():
            if k in DICT_KEYS and isinstance(v, Mapping) and isinstance(out.get(k), Mapping):
                merged = dict(out[k])
                merged.update(v)
                out[k] = merged
            else:
                out[k] = copy.deepcopy(v)
    return out


def parse_value(text: str) -> Any:
    """A ``--condition`` value: JSON, else a Python literal, else the string itself."""
    try:
        return json.loads(text)
    except ValueError:
        pass
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text


def parse_conditions(items: list[str]) -> dict[str, Any]:
    """``["disturbance.frequency_hz=1.5", "obs_noise=[0.01, 0.1]"]`` -> env kwargs.

    A dotted key sets one entry of a dict-valued kwarg.  Raises ValueError on a
    malformed item.
    """
    out: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ValueError(f"--condition expects KEY=VALUE, got {item!r}")
        value = parse_value(text.strip())
        if "." in key:
            head, _, sub = key.partition(".")
            if not head or not sub or "." in sub:
                raise ValueError(f"--condition key {key!r}: use KEY or KEY.SUBKEY")
            cur = out.get(head)
            if cur is None or not isinstance(cur, dict):
                cur = {}
            cur[sub] = value
            out[head] = cur
        else:
            if isinstance(out.get(key), dict) and isinstance(value, dict):
                out[key].update(value)
            else:
                out[key] = value
    return out


def condition_name(kwargs: Mapping[str, Any]) -> str:
    """A compact, stable name for a user condition."""
    parts = []
    for k in sorted(kwargs):
        v = kwargs[k]
        if isinstance(v, Mapping):
            parts.append(",".join(f"{k}.{s}={_short(v[s])}" for s in sorted(v)))
        else:
            parts.append(f"{k}={_short(v)}")
    return "custom:" + ",".join(parts)


def _short(v):
    if isinstance(v, float):
        return f"{v:g}"
    if isinstance(v, (list, tuple)):
        return "(" + ",".join(str(_short(x)) for x in v) + ")"
    return str(v)


# ------------------------------------------------------------------ helpers
def condition(name: str, kwargs: Mapping[str, Any] | None = None, criteria=(), grid=()) -> dict:
    """A suite condition: its name, env kwargs, the robustness criteria it counts for, its (amplitude, frequency)
    grid cells."""
    return {"name": name, "kwargs": dict(kwargs or {}), "criteria": list(criteria), "grid": [list(g) for g in grid]}


#: the pendulum's plant-error criteria and the quantity each scales
PENDULUM_PLANT_ERRORS = {"masses": "mass", "lengths": "length", "inertias": "inertia"}


def pendulum_plant_error(criterion: str, link: int, factor: float) -> dict:
    """The ``plant_error`` of the pendulum's link ``link`` (1-3) scaled by ``factor`` for ``criterion`` (a key of
    :data:`PENDULUM_PLANT_ERRORS`), as the robustness suite's conditions scale it (the module docstring):
    masses m_i and the joint inertia by f; lengths l_i, lc_i by f and the joint inertia by f²; inertias the
    inertia about the CoM by f (the joint inertia's factor (m·lc² + f·I_com) / I)."""
    if criterion not in PENDULUM_PLANT_ERRORS:
        raise ValueError(f"criterion {criterion!r}: one of {list(PENDULUM_PLANT_ERRORS)}")
    if link not in (1, 2, 3):
        raise ValueError(f"link {link!r}: 1, 2 or 3")
    f = float(factor)
    if not (math.isfinite(f) and f > 0):
        raise ValueError(f"factor {factor!r}: a finite number > 0")
    if criterion == "masses":
        return {f"m{link}": f, f"I{link}": f}
    if criterion == "lengths":
        return {f"l{link}": f, f"lc{link}": f, f"I{link}": f * f}
    p = PendulumParams()
    m, lc, I = getattr(p, f"m{link}"), getattr(p, f"lc{link}"), getattr(p, f"I{link}")
    return {f"I{link}": round((m * lc**2 + f * (I - m * lc**2)) / I, 12)}


def _pendulum_plant_errors():
    """Pendulum plant-error conditions: masses, lengths, inertias (see the module docstring)."""
    out = []
    for i in (1, 2, 3):
        for f in PLANT_FACTORS:
            for crit, what in PENDULUM_PLANT_ERRORS.items():
                out.append(condition(f"{what}{i}-x{f:g}", {"plant_error": pendulum_plant_error(crit, i, f)}, [crit]))
    return out


def _arm_plant_errors():
    out = []
    for i in (1, 2):
        for f in PLANT_FACTORS:
            tag = f"x{f:g}"
            out.append(condition(f"mass{i}-{tag}", {"plant_error": {f"m{i}": f}}, ["masses"]))
            out.append(condition(f"length{i}-{tag}", {"plant_error": {f"l{i}": f}}, ["lengths"]))
    return out


def _common_sweeps(friction, pulses):
    out = []
    for fr in friction:
        out.append(condition(f"friction-{fr[0]:g}", {"plant_friction": list(fr)}, ["friction"]))
    for sa, sr in NOISE:
        out.append(condition(f"noise-{sa:g}-{sr:g}", {"obs_noise": [sa, sr]}, ["measurement noise"]))
    for d in DELAYS:
        out.append(condition(f"delay-{1000 * d:g}ms", {"action_delay_s": d}, ["action delay"]))
    for lag in LAGS:
        out.append(condition(f"lag-{1000 * lag:g}ms", {"torque_lag_s": lag}, ["torque lag"]))
    for name, pulse in pulses:
        out.append(condition(name, {"torque_pulse": pulse}, ["torque pulse"]))
    return out


NOMINAL_CRITERIA = ["disturbance amplitude", "disturbance frequency", "masses", "lengths", "friction",
                    "measurement noise", "action delay", "torque lag", "torque pulse"]


def _robust_pendulum():
    conds = [condition("nominal", {}, NOMINAL_CRITERIA + ["inertias"], [(1.0, DEFAULT_FREQ)])]
    conds.append(condition("amp-0", {"disturbance": {"amplitude": 0.0}}, ["disturbance amplitude"],
                       [(0.0, f) for f in FREQS]))
    for a in AMP_SCALES[1:]:
        for f in FREQS:
            if a == 1.0 and f == DEFAULT_FREQ:
                continue
            crit = (["disturbance amplitude"] if f == DEFAULT_FREQ else []) + \
                   (["disturbance frequency"] if a == 1.0 else [])
            conds.append(condition(f"amp-{a:g}x-freq-{f:g}Hz",
                               {"disturbance": {"amplitude": a * PEND_AMP, "frequency_hz": f}}, crit, [(a, f)]))
    conds += _pendulum_plant_errors()
    conds += _common_sweeps([(0.0, 0.0), (0.01, 0.01), (0.02, 0.02)],
                            [(f"pulse-{t:g}Nm", {"time_s": 12.0, "duration_s": 0.1, "torque": [t, 0.0]})
                             for t in (0.05, 0.1, 0.2)])
    return conds


def _robust_arm():
    conds = [condition("nominal", {}, NOMINAL_CRITERIA)]
    for a in AMP_SCALES:
        if a != 1.0:
            conds.append(condition(f"amp-{a:g}x", {"disturbance": {"amplitude": a * ARM_AMP}}, ["disturbance amplitude"]))
    for f in FREQS:
        if f != DEFAULT_FREQ:
            conds.append(condition(f"freq-{f:g}Hz", {"disturbance": {"frequency_hz": f}}, ["disturbance frequency"]))
    conds += _arm_plant_errors()
    conds += _common_sweeps([(2.0, 2.0), (10.0, 10.0), (20.0, 20.0)],
                            [(f"pulse-{t[0]:g}-{t[1]:g}Nm", {"time_s": 3.0, "duration_s": 0.1, "torque": list(t)})
                             for t in ((25.0, 12.0), (50.0, 25.0), (100.0, 50.0))])
    return conds


#: the robustness-fresh suite's conditions, per task: (name, env kwargs, criterion); each beyond the shipped
#: training ranges (docs/statistics.md, "A second held-out set"), between or past the robustness suite's levels,
#: fixed before any controller ran them on the pendulum (the arm's were probed first with ``--condition``,
#: docs/pure-agents.md) and never used for tuning
FRESH_ARM = (
    ("delay-30ms", {"action_delay_s": 0.03}, "action delay"),
    ("lag-30ms", {"torque_lag_s": 0.03}, "torque lag"),
    ("freq-3Hz", {"disturbance": {"frequency_hz": 3.0}}, "disturbance frequency"),
    ("amp-1.75x", {"disturbance": {"amplitude": 1.75 * ARM_AMP}}, "disturbance amplitude"),
    ("length1-x1.2", {"plant_error": {"l1": 1.2}}, "lengths"),
    ("mass2-x1.2", {"plant_error": {"m2": 1.2}}, "masses"),
    ("friction-15", {"plant_friction": [15.0, 15.0]}, "friction"),
    ("noise-0.006-0.06", {"obs_noise": [0.006, 0.06]}, "measurement noise"),
    ("pulse-75-37Nm", {"torque_pulse": {"time_s": 3.0, "duration_s": 0.1, "torque": [75.0, 37.0]}}, "torque pulse"),
)
FRESH_PENDULUM = (
    ("delay-30ms", {"action_delay_s": 0.03}, "action delay"),
    ("lag-30ms", {"torque_lag_s": 0.03}, "torque lag"),
    ("freq-3Hz", {"disturbance": {"amplitude": PEND_AMP, "frequency_hz": 3.0}}, "disturbance frequency"),
    ("amp-1.75x", {"disturbance": {"amplitude": 1.75 * PEND_AMP, "frequency_hz": DEFAULT_FREQ}},
     "disturbance amplitude"),
    ("length1-x1.2", {"plant_error": pendulum_plant_error("lengths", 1, 1.2)}, "lengths"),
    ("mass2-x1.2", {"plant_error": pendulum_plant_error("masses", 2, 1.2)}, "masses"),
    ("friction-0.015", {"plant_friction": [0.015, 0.015]}, "friction"),
    ("noise-0.006-0.06", {"obs_noise": [0.006, 0.06]}, "measurement noise"),
    ("pulse-0.15Nm", {"torque_pulse": {"time_s": 12.0, "duration_s": 0.1, "torque": [0.15, 0.0]}}, "torque pulse"),
)


def _fresh(table) -> list[dict]:
    """The nominal condition (the arm's success threshold is relative to it; it counts for no criterion here)
    and one condition per criterion from ``table``."""
    return [condition("nominal", {}, [])] + [condition(n, kw, [c]) for n, kw, c in table]


OFF_DEFAULT = [condition("disturbance-off", {"disturbance": None}), condition("disturbance-default", {"disturbance": "default"})]


#: episodes per condition of each suite's scenarios (the counts and their reasons: docs/statistics.md)
PAPER_EPISODES = 30       # stochastic conditions of the paper suite (pendulum random starts)
ROBUST_EPISODES = 10      # every condition of the robustness suite
QUICK_EPISODES = 10       # the quick profile of the paper suite (make demo)


def _paper_scenarios(random_episodes: int) -> list[dict]:
    # the arm's paper scenarios start where the paper does, θ = (0, 0) at rest (start_noise_deg = 0) with the
    # disturbance's fixed phase: deterministic, one episode (the arm's random starts and phases are swept in
    # `robustness`); the pendulum's paper start likewise; its random starts are the stochastic condition
    arm0 = {"start_noise_deg": 0.0}
    return [
        {"name": "arm-cosine", "env_id": ARM_ID, "base": dict(arm0, reference="cosine"), "episodes": 1,
         "stochastic": False, "showcase": "disturbance-default", "conditions": copy.deepcopy(OFF_DEFAULT)},
        {"name": "arm-trapezoid", "env_id": ARM_ID, "base": dict(arm0, reference="trapezoid"), "episodes": 1,
         "stochastic": False, "showcase": "disturbance-default", "conditions": copy.deepcopy(OFF_DEFAULT)},
        {"name": "pendulum-paper-start", "env_id": PENDULUM_ID, "base": {"start": "paper"}, "episodes": 1,
         "stochastic": False, "showcase": "disturbance-default", "conditions": copy.deepcopy(OFF_DEFAULT)},
        {"name": "pendulum-random-start", "env_id": PENDULUM_ID, "base": {"start": "random"},
         "episodes": random_episodes, "stochastic": True, "showcase": "disturbance-default",
         "conditions": copy.deepcopy(OFF_DEFAULT)},
    ]


def _suites() -> dict[str, dict]:
    return {
        "smoke": {
            "name": "smoke",
            "description": "a few short episodes, for the tests",
            "scenarios": [
                {"name": "arm-cosine", "env_id": ARM_ID, "base": {"reference": "cosine", "episode_s": 2.0},
                 "episodes": 1, "stochastic": True, "showcase": "disturbance-default",
                 "conditions": [condition("disturbance-default", {"disturbance": "default"})]},
                {"name": "pendulum-paper-start", "env_id": PENDULUM_ID, "base": {"start": "paper"},
                 "episodes": 1, "stochastic": False, "showcase": "disturbance-default",
                 "conditions": [condition("disturbance-default", {"disturbance": "default"})]},
            ],
        },
        "paper": {
            "name": "paper",
            "description": "the papers' scenarios: both arm references and the pendulum's recovery from the paper "
                           "start (deterministic: one episode each) and from random starts "
                           f"({PAPER_EPISODES} seeded episodes per condition); disturbance off and at default",
            "scenarios": _paper_scenarios(PAPER_EPISODES),
        },
        "paper-quick": {
            "name": "paper-quick",
            "description": "QUICK PROFILE of the paper suite (make demo): the same scenarios with "
                           f"{QUICK_EPISODES} instead of {PAPER_EPISODES} random starts per condition, so its "
                           "intervals are wider; `python -m eval --suite paper` is the full suite",
            "scenarios": _paper_scenarios(QUICK_EPISODES),
        },
        "robustness": {
            "name": "robustness",
            "description": "sweeps of the disturbance (amplitude, frequency), plant parameters, friction, "
                           f"measurement noise, action delay, torque lag and torque pulses; {ROBUST_EPISODES} "
                           "seeded episodes per condition",
            "arm_success": dict(ARM_SUCCESS),
            "scenarios": [
                {"name": "arm-robustness", "env_id": ARM_ID,
                 "base": {"reference": "cosine", "disturbance": {"phase": "random"}}, "episodes": ROBUST_EPISODES,
                 "stochastic": True, "showcase": "nominal", "conditions": _robust_arm()},
                {"name": "pendulum-robustness", "env_id": PENDULUM_ID,
                 "base": {"start": "random", "disturbance": {"phase": "random"}}, "episodes": ROBUST_EPISODES,
                 "stochastic": True, "showcase": "nominal", "conditions": _robust_pendulum()},
            ],
        },
        "robustness-fresh": {
            "name": "robustness-fresh",
            "description": "a second held-out set: one condition per robustness criterion, each beyond every "
                           "shipped training range and between or past the robustness suite's own levels "
                           "(30 ms delay and lag, 3 Hz, 1.75 x amplitude, link-1 length and link-2 mass x 1.2, "
                           "friction, noise, a push), and the nominal condition; the robustness suite's base, "
                           f"{ROBUST_EPISODES} seeded episodes per condition",
            "arm_success": dict(ARM_SUCCESS),
            "scenarios": [
                {"name": "arm-robustness-fresh", "env_id": ARM_ID,
                 "base": {"reference": "cosine", "disturbance": {"phase": "random"}}, "episodes": ROBUST_EPISODES,
                 "stochastic": True, "showcase": "nominal", "conditions": _fresh(FRESH_ARM)},
                {"name": "pendulum-robustness-fresh", "env_id": PENDULUM_ID,
                 "base": {"start": "random", "disturbance": {"phase": "random"}}, "episodes": ROBUST_EPISODES,
                 "stochastic": True, "showcase": "nominal", "conditions": _fresh(FRESH_PENDULUM)},
            ],
        },
    }


SUITE_NAMES = ("smoke", "paper", "paper-quick", "robustness", "robustness-fresh")


def robustness_suites() -> tuple[str, ...]:
    """The suites whose conditions count for robustness criteria (``robustness``, ``robustness-fresh``): scored per
    criterion, split inside / held out, run without ``zero`` by default."""
    return tuple(n for n, s in _suites().items()
                 if any(c["criteria"] for sc in s["scenarios"] for c in sc["conditions"]))


def get_suite(name: str) -> dict:
    """A fresh copy of suite ``name``; ValueError naming the valid suites otherwise."""
    suites = _suites()
    if name not in suites:
        raise ValueError(f"unknown suite {name!r}; valid suites: {sorted(suites)}")
    return suites[name]


def scenario_criteria(suite: str, env_id: str) -> list[str]:
    """The criteria of ``suite``'s scenario for ``env_id``, in the order its conditions name them."""
    return list(dict.fromkeys(k for c in _scenario(suite, env_id)["conditions"] for k in c["criteria"]))


def scenario_conditions(suite: str, env_id: str, criteria) -> list[dict]:
    """The conditions of ``suite``'s scenario for ``env_id`` that belong to one of ``criteria``, and the
    nominal one, in the suite's order: each ``{"name", "criterion"}`` (the first of ``criteria`` it belongs
    to; None for the nominal one) and ``"kwargs"``, the scenario's base merged in.  ValueError naming the
    valid criteria for one the scenario does not have."""
    sc = _scenario(suite, env_id)
    valid = scenario_criteria(suite, env_id)
    bad = [c for c in criteria if c not in valid]
    if bad:
        raise ValueError(f"criteria {bad}: not criteria of the {suite} suite's {env_id} scenario; valid: {valid}")
    out = []
    for c in sc["conditions"]:
        crit = [k for k in c["criteria"] if k in criteria]
        if c["name"] == "nominal" or crit:
            out.append({"name": c["name"], "criterion": None if c["name"] == "nominal" else crit[0],
                        "kwargs": merge_kwargs(sc["base"], c["kwargs"])})
    return out


def _scenario(suite: str, env_id: str) -> dict:
    found = [s for s in get_suite(suite)["scenarios"] if s["env_id"] == env_id]
    if not found:
        raise ValueError(f"the {suite} suite has no {env_id} scenario")
    return found[0]


def arm_threshold(nominal_rms_deg: float, spec: Mapping = ARM_SUCCESS) -> float:
    """The arm's success threshold T_c (deg) from the controller's nominal RMS error."""
    if not math.isfinite(nominal_rms_deg):
        return float(spec["floor_deg"])
    return float(min(max(spec["factor"] * nominal_rms_deg, spec["floor_deg"]), spec["cap_deg"]))
