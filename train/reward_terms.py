"""What each term of the pendulum's training reward pays, per controller, on a recipe's randomized episodes.

Usage::

    python -m train.reward_terms RECIPE.yml --controllers ppo-res-rand-dip-s1 sac-tuned-dip-s0 dip-sfc zero
        [--episodes 20] [--first-seed 700000] [--engine analytic] [--env-kwargs KEY:VALUE ...] [--json out.json]
        [--quiet]

The recipe's ``DoublePendulumBalance-v0`` section gives the training episodes: its ``env_kwargs`` (control rate,
episode length, ``terminate_fall_deg``, the ``randomize`` ranges, drawn per episode from the episode's seed) and
its :class:`agents.wrappers.PendulumAliveBonus` (its kwargs as trained, training-only rules on, the touch rule
from the first step: ``touch_from_step`` 0, its state at the end of training), whose reward is
split into its terms by :func:`agents.wrappers.rewards.pendulum_bonus_terms` -- the function the wrapper's own
``step`` calls, so the terms add up to the reward the training saw.  The recipe's other wrappers are not applied:
every controller acts on the env's own action (an agent's :class:`agents.policy.Policy` applies its own prior),
the starts are the env's random start (``start_range_deg``, the end state of :class:`PendulumStartCurriculum`)
and the ranges are the full ones (the end state of a :class:`RandomizationCurriculum`).  ``w_action`` therefore
charges the env's action, which is the network's own output only for a pure agent (the pendulum recipes have it
off).

Episode ``k`` of every controller is reset with seed ``first_seed + k``: the same draw, the same start for all
of them.  Per episode: every term summed over the episode, and discounted at the recipe's ``gamma``
(Σ γᵗ·term_t, what PPO's value estimates); the length (a fall ends it); the fraction of steps on the stop;
*balanced*: SPEC's rule (never on the stop, never fallen) over the episode's second half (SPEC judges the last
10 s of 20; a training episode is 10 s) and the episode run to its end.  Per draw: which controllers balanced it,
and, where one balanced and another leaned on the stop, the discounted return of the best of each and the terms
that make the difference; over pairs of episodes of one draw, whether the one with less time on the stop earns
more; and each term's mean per step on the stop and off it.  ``--env-kwargs`` puts env kwargs over the recipe's
(e.g. ``randomize:null`` for the nominal plant, ``"randomize:{plant: {...}}"`` for one part of the ranges,
``stop_penalty:3.0`` for a reward change).  Numbers only depend on the recipe, the overrides, the controllers,
the seeds and the engine.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import gymnasium as gym
import numpy as np

from envs.controller import ZeroController
from envs.episode import PENDULUM_ID, rollout
from envs.files import write_json_atomic
from envs.scoring import pendulum_metrics

__all__ = ["RewardAuditError", "BONUS", "STOP_LEAN_FRAC", "PAIR_MIN_STOP_DIFF", "Recipe", "TermLog",
           "load_recipe",
           "controller_names", "build_controller", "make_audit_env", "run_episode", "audit", "summarize",
           "compare_draws", "format_report", "main"]

#: the wrapper whose reward is split into terms
BONUS = "agents.wrappers.PendulumAliveBonus"
#: an episode that ran to its end unbalanced with at least this fraction of its steps on the stop leans on it
STOP_LEAN_FRAC = 0.5
#: two episodes of one draw are compared (less time on the stop: more return?) when their on-stop fractions differ
#: by at least this
PAIR_MIN_STOP_DIFF = 0.1


class RewardAuditError(ValueError):
    """A recipe, controller or argument the audit cannot use (the message names it)."""


@dataclass
class Recipe:
    """The parts of a recipe the audit uses.

    Attributes
    ----------
    path : str
        The recipe file.
    env_kwargs : dict
        Its ``env_kwargs`` for ``DoublePendulumBalance-v0`` (``randomize`` included).
    bonus_kwargs : dict
        Its :class:`PendulumAliveBonus` kwargs.
    gamma : float
        Its discount (0.99 when it names none: stable-baselines3's default).
    not_applied : list of str
        Its other wrappers (see the module docstring for why they are left out).
    env_overrides : dict
        The env kwargs given over the recipe's (already in ``env_kwargs``).
    """

    path: str
    env_kwargs: dict
    bonus_kwargs: dict
    gamma: float
    not_applied: list = field(default_factory=list)
    env_overrides: dict = field(default_factory=dict)


class TermLog(gym.Wrapper):
    """Keeps, for each step, the wrapped :class:`PendulumAliveBonus`'s terms (``last_terms``) and its reward.

    ``terms`` is a list of dicts (one per step since the last reset), ``rewards`` the rewards the wrapper
    returned.
    """

    def __init__(self, env: gym.Env):
        super().__init__(env)
        from agents.wrappers import PendulumAliveBonus
        if not isinstance(env, PendulumAliveBonus):
            raise RewardAuditError(f"TermLog wraps a PendulumAliveBonus, got {type(env).__name__}")
        self.terms: list[dict] = []
        self.rewards: list[float] = []

    def reset(self, **kwargs):
        self.terms, self.rewards = [], []
        return self.env.reset(**kwargs)

    def step(self, action):
        out = self.env.step(action)
        self.terms.append({k: float(v) for k, v in self.env.last_terms.items()})
        self.rewards.append(float(out[1]))
        return out


def load_recipe(path: str | Path, env_overrides: dict | None = None) -> Recipe:
    """Read a recipe's pendulum section (see :class:`Recipe`), ``env_overrides`` put over its ``env_kwargs``; a
    :class:`RewardAuditError` when it has none, its env kwargs do not make an env, or it has no
    :class:`PendulumAliveBonus`."""
    from agents.wrappers import normalize_spec
    from .config import load_hyperparams
    path = Path(path)
    try:
        hp, env_kwargs = load_hyperparams("ppo", PENDULUM_ID, path)   # "ppo": any algo; the path is given
    except (FileNotFoundError, ValueError) as e:
        raise RewardAuditError(f"recipe {path}: {e}") from e
    try:
        spec = normalize_spec(hp.get("env_wrapper"))
    except ValueError as e:
        raise RewardAuditError(f"recipe {path}: {e}") from e
    bonus = [kw for name, kw in spec if name == BONUS]
    if len(bonus) != 1:
        raise RewardAuditError(f"recipe {path}: its {PENDULUM_ID} env_wrapper has {len(bonus)} {BONUS} "
                               f"(the audit splits the reward of exactly one)")
    gamma = float(hp.get("gamma", 0.99))
    if not 0.0 < gamma <= 1.0:
        raise RewardAuditError(f"recipe {path}: gamma must be in (0, 1], got {gamma!r}")
    env_kwargs.update(env_overrides or {})
    # the touch rule as at the end of training: its per-env step gate (touch_from_step) long passed.  The audit's
    # one wrapper counts every controller's steps in turn, so a gate left at the recipe's value would switch the
    # rule on part-way through the controllers, and their numbers would depend on their order.
    kwargs = dict(bonus[0], **({"touch_from_step": 0} if "touch_from_step" in bonus[0] else {}))
    rec = Recipe(str(path), env_kwargs, kwargs, gamma, [n for n, _ in spec if n != BONUS],
                 dict(env_overrides or {}))
    try:
        make_audit_env(rec, "analytic").close()
    except (TypeError, ValueError) as e:
        raise RewardAuditError(f"recipe {path}: its env_kwargs or {BONUS} kwargs do not make an env: {e}") from e
    return rec


def controller_names() -> list[str]:
    """The names :func:`build_controller` knows: ``zero``, the pendulum's baselines and committed agents."""
    import agents
    import baselines
    return ["zero"] + baselines.names(PENDULUM_ID) + agents.names(PENDULUM_ID)


def build_controller(name: str, env: gym.Env, recipe: Recipe):
    """``zero``, a pendulum baseline (``baselines.make``) or a committed agent (``agents.load``) for ``env``.

    An agent trained at another control rate than the recipe's is refused (it would act at a rate it never saw).
    """
    import agents
    import baselines
    if name == "zero":
        return ZeroController(env)
    if name in baselines.names(PENDULUM_ID):
        return baselines.make(name, env)
    if name in agents.names():
        pol = agents.load(name)
        if pol.env_id != PENDULUM_ID:
            raise RewardAuditError(f"agent {name!r} runs on {pol.env_id}, not on {PENDULUM_ID}")
        hz, run_hz = pol.env_kwargs.get("control_hz"), 1.0 / float(env.unwrapped.dt)
        if hz is not None and not math.isclose(float(hz), run_hz):
            raise RewardAuditError(f"agent {name!r} was trained at {hz} Hz, the recipe runs at {run_hz:g} Hz")
        return pol
    raise RewardAuditError(f"unknown controller {name!r}; valid: {controller_names()}")


def make_audit_env(recipe: Recipe, engine: str = "analytic") -> TermLog:
    """The recipe's env (its env kwargs on ``engine``) under its :class:`PendulumAliveBonus`, in a :class:`TermLog`."""
    from agents.wrappers import PendulumAliveBonus
    kw = {**recipe.env_kwargs, "engine": engine}
    return TermLog(PendulumAliveBonus(gym.make(PENDULUM_ID, **kw), **recipe.bonus_kwargs))


def run_episode(env: TermLog, controller, seed: int, gamma: float) -> dict[str, Any]:
    """One training episode of ``controller`` on ``env`` (:func:`make_audit_env`), reset with ``seed``.

    Returns
    -------
    dict
        ``seed``; ``draw`` (the episode's randomization draws, plus ``delay_steps``: the delay in whole control
        steps); ``terms`` and ``discounted`` (:data:`PENDULUM_BONUS_TERMS` -> Σ term_t and Σ γᵗ·term_t);
        ``return`` and ``discounted_return`` (the same of the wrapper's rewards); ``sum_error`` (max over the
        steps of |Σ terms − reward|); ``steps``; ``fell`` (ended before its time); ``on_stop_frac`` (of the
        steps); ``on_stop_terms`` / ``off_stop_terms`` and ``on_stop_steps`` / ``off_stop_steps`` (each term
        summed over the steps that end with link 1 on / off the stop, and their counts); ``balanced``;
        ``stop_leaning`` (ran to its end, not balanced, on the stop at least
        :data:`STOP_LEAN_FRAC` of the steps).
    """
    from agents.wrappers.rewards import PENDULUM_BONUS_TERMS
    trace, _ = rollout(env, controller, int(seed))
    u = env.unwrapped
    draw = {k: float(v) for k, v in (u.randomization or {}).items()}
    draw["delay_steps"] = float(u.delay_steps)
    n = len(env.rewards)
    disc = gamma ** np.arange(n)
    terms = {k: np.array([t[k] for t in env.terms]) for k in PENDULUM_BONUS_TERMS}
    rewards = np.array(env.rewards)
    total = np.sum([terms[k] for k in PENDULUM_BONUS_TERMS], axis=0) if n else np.zeros(0)
    half = pendulum_metrics(trace, window_s=0.5 * float(trace["episode_s"]))
    on = np.asarray(trace["on_stop"][1:], bool)     # link 1 on the stop after each step
    on_stop = float(np.mean(on)) if n else 0.0
    fell = bool(trace["terminated"])
    balanced = bool(half["success"])
    return {"seed": int(seed), "draw": draw,
            "terms": {k: float(np.sum(v)) for k, v in terms.items()},
            "discounted": {k: float(disc @ v) for k, v in terms.items()},
            "return": float(np.sum(rewards)), "discounted_return": float(disc @ rewards),
            "on_stop_terms": {k: float(np.sum(v[on])) for k, v in terms.items()}, "on_stop_steps": int(on.sum()),
            "off_stop_terms": {k: float(np.sum(v[~on])) for k, v in terms.items()}, "off_stop_steps": int((~on).sum()),
            "sum_error": float(np.max(np.abs(total - rewards))) if n else 0.0,
            "steps": n, "fell": fell, "on_stop_frac": on_stop, "balanced": balanced,
            "stop_leaning": (not fell) and (not balanced) and on_stop >= STOP_LEAN_FRAC}


def audit(recipe: Recipe, controllers: Sequence[str], episodes: int, first_seed: int, engine: str = "analytic",
          quiet: bool = True) -> dict[str, Any]:
    """Episodes ``first_seed .. first_seed + episodes − 1`` of every controller on the recipe's training episodes.

    Returns
    -------
    dict
        ``recipe``, ``bonus_kwargs``, ``gamma``, ``engine``, ``seeds``, ``not_applied``, ``env_overrides``,
        ``controllers`` (names, in
        order), ``episodes`` (name -> list of :func:`run_episode` dicts), ``summary`` (:func:`summarize`) and
        ``draws`` (:func:`compare_draws`).
    """
    from envs.progress import progress_bar
    if int(episodes) < 1:
        raise RewardAuditError(f"episodes must be >= 1, got {episodes!r}")
    if not controllers:
        raise RewardAuditError("give at least one controller")
    if len(set(controllers)) != len(controllers):
        raise RewardAuditError(f"controllers named twice: {list(controllers)}")
    seeds = [int(first_seed) + k for k in range(int(episodes))]
    import torch
    torch.set_num_threads(1)   # the agents' forward passes: one thread (faster on a shared machine, fixed sums)
    env = make_audit_env(recipe, engine)
    built = {name: build_controller(name, env, recipe) for name in controllers}   # every name checked first
    bar = progress_bar(len(seeds) * len(controllers), "reward-terms", unit="episode", quiet=quiet)
    eps: dict[str, list] = {}
    try:
        for name in controllers:
            eps[name] = []
            for s in seeds:
                eps[name].append(run_episode(env, built[name], s, recipe.gamma))
                bar.update()
    finally:
        bar.close()
        env.close()
    out = {"recipe": recipe.path, "bonus_kwargs": recipe.bonus_kwargs, "gamma": recipe.gamma, "engine": engine,
           "seeds": seeds, "not_applied": recipe.not_applied, "env_overrides": recipe.env_overrides,
           "controllers": list(controllers), "episodes": eps}
    out["summary"] = summarize(out)
    out["draws"] = compare_draws(out)
    return out


def summarize(result: dict) -> dict[str, dict]:
    """Per controller: the mean over its episodes of every term (summed and discounted), of both returns, the
    steps and the on-stop fraction, and the counts of balanced, fallen and stop-leaning episodes."""
    from agents.wrappers.rewards import PENDULUM_BONUS_TERMS
    out = {}
    for name in result["controllers"]:
        eps = result["episodes"][name]
        out[name] = {
            "terms": {k: float(np.mean([e["terms"][k] for e in eps])) for k in PENDULUM_BONUS_TERMS},
            "discounted": {k: float(np.mean([e["discounted"][k] for e in eps])) for k in PENDULUM_BONUS_TERMS},
            "return": float(np.mean([e["return"] for e in eps])),
            "discounted_return": float(np.mean([e["discounted_return"] for e in eps])),
            "steps": float(np.mean([e["steps"] for e in eps])),
            "on_stop_frac": float(np.mean([e["on_stop_frac"] for e in eps])),
            "balanced": int(sum(e["balanced"] for e in eps)), "fell": int(sum(e["fell"] for e in eps)),
            "stop_leaning": int(sum(e["stop_leaning"] for e in eps)), "episodes": len(eps),
            "sum_error": float(max(e["sum_error"] for e in eps)),
            "per_step": _per_step(eps),
        }
    return out


def _per_step(eps: Sequence[dict]) -> dict[str, Any]:
    """Each term's mean per step on the stop and off it, pooled over ``eps`` (NaN where there is no such step)."""
    from agents.wrappers.rewards import PENDULUM_BONUS_TERMS
    out: dict[str, Any] = {}
    for side in ("on_stop", "off_stop"):
        n = sum(e[f"{side}_steps"] for e in eps)
        out[side] = {k: (sum(e[f"{side}_terms"][k] for e in eps) / n if n else math.nan) for k in PENDULUM_BONUS_TERMS}
        out[side]["total"] = sum(out[side][k] for k in PENDULUM_BONUS_TERMS) if n else math.nan
        out[f"{side}_steps"] = n
    return out


def compare_draws(result: dict) -> dict[str, Any]:
    """Per draw (seed): who balanced it; the balanced and the stop-leaning episode of highest discounted return.

    Returns
    -------
    dict
        ``per_draw``: one dict per seed (``seed``, ``draw``, ``balanced_by``, ``stop_leaning_by``,
        ``best_balanced`` / ``best_stop`` (name and discounted return, or None), ``stop_minus_balanced`` (per term,
        the best stop-leaning episode's discounted term less the best balanced one's, where both exist));
        ``pairs`` (pairs of episodes of one draw, both run to their end, whose on-stop fractions differ by at least
        :data:`PAIR_MIN_STOP_DIFF`), ``less_stop_wins`` / ``less_stop_wins_discounted`` (those where the episode
        with less time on the stop has the higher return / discounted return); ``per_step`` (every controller's
        episodes pooled: each term's mean per step on the stop and off it);
        ``balanced_frac`` (draws balanced by at least one controller); ``best_controller`` (the one balancing most
        draws) and its fraction; ``both``, ``stop_wins`` (draws with both kinds, and those where the stop-leaning
        episode's discounted return is ≥ the balanced one's); ``mean_stop_minus_balanced`` (per term, over
        ``both``); ``draw_means`` (per draw parameter, its mean over the draws balanced by some controller and over
        the others).
    """
    from agents.wrappers.rewards import PENDULUM_BONUS_TERMS
    names, seeds = result["controllers"], result["seeds"]
    per = []
    for k, s in enumerate(seeds):
        row = {n: result["episodes"][n][k] for n in names}
        bal = [n for n in names if row[n]["balanced"]]
        lean = [n for n in names if row[n]["stop_leaning"]]
        best_b = max(bal, key=lambda n: row[n]["discounted_return"]) if bal else None
        best_s = max(lean, key=lambda n: row[n]["discounted_return"]) if lean else None
        d = {"seed": s, "draw": row[names[0]]["draw"], "balanced_by": bal, "stop_leaning_by": lean,
             "best_balanced": None if best_b is None else [best_b, row[best_b]["discounted_return"]],
             "best_stop": None if best_s is None else [best_s, row[best_s]["discounted_return"]],
             "stop_minus_balanced": None}
        if best_b and best_s:
            d["stop_minus_balanced"] = {t: row[best_s]["discounted"][t] - row[best_b]["discounted"][t]
                                        for t in PENDULUM_BONUS_TERMS}
        per.append(d)
    pairs = wins = wins_disc = 0
    for k in range(len(seeds)):   # completed episodes of one draw: does less time on the stop earn more?
        done = [result["episodes"][n][k] for n in names if not result["episodes"][n][k]["fell"]]
        for i, a in enumerate(done):
            for b in done[i + 1:]:
                if abs(a["on_stop_frac"] - b["on_stop_frac"]) >= PAIR_MIN_STOP_DIFF:
                    lo, hi = (a, b) if a["on_stop_frac"] < b["on_stop_frac"] else (b, a)
                    pairs += 1
                    wins += lo["return"] > hi["return"]
                    wins_disc += lo["discounted_return"] > hi["discounted_return"]
    counts = {n: sum(n in d["balanced_by"] for d in per) for n in names}
    best = max(names, key=lambda n: counts[n])
    both = [d for d in per if d["stop_minus_balanced"] is not None]
    keys = sorted(per[0]["draw"]) if per else []
    ok = [d for d in per if d["balanced_by"]]
    bad = [d for d in per if not d["balanced_by"]]
    return {"per_draw": per, "pairs": pairs, "less_stop_wins": wins, "less_stop_wins_discounted": wins_disc,
            "per_step": _per_step([e for n in names for e in result["episodes"][n]]),
            "balanced_frac": len(ok) / len(per), "best_controller": best,
            "best_controller_frac": counts[best] / len(per), "balanced_counts": counts, "both": len(both),
            "stop_wins": sum(d["best_stop"][1] >= d["best_balanced"][1] for d in both),
            "mean_stop_minus_balanced": ({t: float(np.mean([d["stop_minus_balanced"][t] for d in both]))
                                          for t in PENDULUM_BONUS_TERMS} if both else None),
            "draw_means": {k: [float(np.mean([d["draw"][k] for d in ok])) if ok else math.nan,
                               float(np.mean([d["draw"][k] for d in bad])) if bad else math.nan] for k in keys}}


def _f(x: float) -> str:
    return f"{x:,.1f}" if abs(x) >= 10 else f"{x:.3f}"


def format_report(result: dict) -> str:
    """The tables of :func:`audit`'s result as markdown: one per controller (each term summed and discounted,
    means over the episodes), the controllers side by side, the draws, and balanced against stop-leaning."""
    from agents.wrappers.rewards import PENDULUM_BONUS_TERMS
    S, D = result["summary"], result["draws"]
    s0, n = result["seeds"][0], len(result["seeds"])
    over = result.get("env_overrides") or {}
    lines = [f"{result['recipe']}{' with ' + json.dumps(over) if over else ''}: {BONUS} "
             f"{json.dumps(result['bonus_kwargs'])}, gamma {result['gamma']}, "
             f"engine {result['engine']}, seeds {s0}-{s0 + n - 1} ({n} episodes a controller; not applied: "
             f"{', '.join(result['not_applied']) or 'none'})", ""]
    for name in result["controllers"]:
        m = S[name]
        lines += [f"### {name}: balanced {m['balanced']}/{m['episodes']}, fell {m['fell']}, stop-leaning "
                  f"{m['stop_leaning']}, mean length {m['steps']:.1f} steps, on the stop {m['on_stop_frac']:.3f} "
                  f"of the steps", "", "| term | Σ over the episode | Σ γᵗ (discounted) |", "|---|---|---|"]
        lines += [f"| {t} | {_f(m['terms'][t])} | {_f(m['discounted'][t])} |" for t in PENDULUM_BONUS_TERMS]
        lines += [f"| **return** | **{_f(m['return'])}** | **{_f(m['discounted_return'])}** |", ""]
    D_ps = D["per_step"]
    lines += [f"### Per step on the stop ({D_ps['on_stop_steps']} steps) and off it ({D_ps['off_stop_steps']}), every "
              "controller's episodes pooled", "", "| term | on the stop | off the stop |", "|---|---|---|"]
    lines += [f"| {t} | {D_ps['on_stop'][t]:.3f} | {D_ps['off_stop'][t]:.3f} |"
              for t in PENDULUM_BONUS_TERMS + ("total",)]
    lines.append("")
    lines += ["### Side by side (means over the episodes; per step: the reward's mean over the steps on / off the "
              "stop)", "",
              "| controller | balanced | fell | stop-leaning | steps | on stop | return | discounted | per step on "
              "| per step off |", "|---|---|---|---|---|---|---|---|---|---|"]
    for name in result["controllers"]:
        m = S[name]
        lines.append(f"| {name} | {m['balanced']}/{m['episodes']} | {m['fell']} | {m['stop_leaning']} | "
                     f"{m['steps']:.1f} | {m['on_stop_frac']:.3f} | {_f(m['return'])} | "
                     f"{_f(m['discounted_return'])} | {m['per_step']['on_stop']['total']:.3f} | "
                     f"{m['per_step']['off_stop']['total']:.3f} |")
    lines += ["", f"Episodes of one draw run to their end, on-stop fractions ≥ {PAIR_MIN_STOP_DIFF} apart: "
                  f"{D['pairs']} pairs; the one with less time on the stop has the higher return in {D['less_stop_wins']}, the "
                  f"higher discounted return in {D['less_stop_wins_discounted']}"]
    lines += ["", f"### Draws: balanced by at least one controller {D['balanced_frac']:.2f} of {n}; best "
                  f"{D['best_controller']} {D['best_controller_frac']:.2f}", "",
              "| draw parameter | mean over draws balanced by some controller | over the others |", "|---|---|---|"]
    lines += [f"| {k} | {v[0]:.4g} | {v[1]:.4g} |" for k, v in D["draw_means"].items()]
    lines += ["", f"### Same draw, balanced against stop-leaning: {D['both']} draws with both, the stop-leaning "
                  f"episode's discounted return ≥ the balanced one's on {D['stop_wins']}", ""]
    if D["mean_stop_minus_balanced"]:
        lines += ["| term | stop-leaning − balanced (discounted, mean over those draws) |", "|---|---|"]
        lines += [f"| {t} | {_f(v)} |" for t, v in D["mean_stop_minus_balanced"].items()]
        lines.append("")
    lines += ["| seed | balanced by | stop-leaning | best balanced (disc.) | best stop-leaning (disc.) |",
              "|---|---|---|---|---|"]
    for d in D["per_draw"]:
        b = "–" if d["best_balanced"] is None else f"{d['best_balanced'][0]} {_f(d['best_balanced'][1])}"
        st = "–" if d["best_stop"] is None else f"{d['best_stop'][0]} {_f(d['best_stop'][1])}"
        lines.append(f"| {d['seed']} | {', '.join(d['balanced_by']) or '–'} | "
                     f"{', '.join(d['stop_leaning_by']) or '–'}"
                     f" | {b} | {st} |")
    return "\n".join(lines) + "\n"


def _no_nan(x):
    """``x`` with every NaN float as None (strict JSON)."""
    if isinstance(x, dict):
        return {k: _no_nan(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_no_nan(v) for v in x]
    return None if isinstance(x, float) and math.isnan(x) else x


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m train.reward_terms``: the CLI of :func:`audit` (see the module docstring)."""
    p = argparse.ArgumentParser(prog="python -m train.reward_terms", description=__doc__.split("\n\n")[0])
    p.add_argument("recipe", help="a recipe yml with a DoublePendulumBalance-v0 section")
    p.add_argument("--controllers", nargs="+", required=True,
                   help="agent names, pendulum baselines, zero")
    p.add_argument("--episodes", type=int, default=20, help="episodes a controller (default 20)")
    p.add_argument("--first-seed", type=int, default=700000, help="seed of the first episode (default 700000)")
    p.add_argument("--engine", default="analytic", help="physics engine (default analytic)")
    p.add_argument("--env-kwargs", nargs="*", metavar="KEY:VALUE",
                   help="env kwargs over the recipe's (python -m train's syntax), e.g. start_range_deg:[2,5]")
    p.add_argument("--json", help="also write the result here (every episode's numbers)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    a = p.parse_args(argv)
    from .config import parse_key_values
    try:
        try:
            over = parse_key_values(a.env_kwargs, "--env-kwargs")
        except ValueError as e:
            raise RewardAuditError(str(e)) from e
        rec = load_recipe(a.recipe, over)
        result = audit(rec, a.controllers, a.episodes, a.first_seed, a.engine, quiet=a.quiet)
    except RewardAuditError as e:
        print(f"python -m train.reward_terms: {e}", file=sys.stderr)
        return 2
    print(format_report(result), end="")
    if a.json:
        write_json_atomic(Path(a.json), _no_nan(result), indent=1, allow_nan=False)
    return 0


if __name__ == "__main__":
    sys.exit(main())
