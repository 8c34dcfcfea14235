"""``python -m eval.tools.memory_use``: how much an agent with a long memory reads it.

An agent trained with :class:`agents.wrappers.ObsActionHistory`'s long memory (``long_steps`` L, ``long_stride``
s; e.g. ``agents/hyperparams/randomized/sac-hist-1f-long-300k.yml``, ten observations every fifth step) sees,
beside its dense history, observations up to L·s control steps back.  The tool runs the agent through the one
episode loop (:func:`envs.episode.rollout`) and, at every step but an episode's first, also asks it for the action
it would send with its long memory withheld: every long entry replaced by the oldest dense one, ``o_{t-k}``
(``o_{t-1}`` when k = 0), as every held entry is ``o_0`` at an episode's first step.  The withheld action is only
asked, never sent, so each episode is the agent's own.  Per condition (the robustness suite's env kwargs, the
nominal one first; ``--criteria`` picks them), over ``--episodes`` episodes from the tuning seeds 3000, 3001, …
(never the evaluation seeds of ``eval/seeds.json``), it prints:

* the mean absolute action ``|a|`` the agent sends (after its action wrappers), over steps and action entries;
* the mean absolute change ``|Δa|`` of that action when the memory is withheld, and their ratio ``|Δa| / |a|``;
* the episodes' outcome by the suites' rule: pendulum episodes balanced (:func:`envs.scoring.pendulum_metrics`,
  SPEC section 2), arm episodes' mean RMS error (:func:`envs.scoring.arm_metrics`).

A ``|Δa|`` near 0 says the policy ignores its memory; one of the order of ``|a|`` says it leans on it.  The
withheld input is one the policy met only at its episodes' starts, so ``|Δa|`` measures reliance, not what the
policy would do without a memory it was never trained without.  ``--json PATH`` also writes the table
(atomically).
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

__all__ = ["MemoryUseError", "withheld", "condition_use", "main"]

TUNING_SEED = 3000


class MemoryUseError(ValueError):
    """A bad argument (names it)."""


def _layout(policy):
    layout = getattr(policy, "history_layout", None)
    if layout is None or layout.long_steps == 0:
        raise MemoryUseError(f"{policy.name} has no long memory (an ObsActionHistory with long_steps > 0 in its "
                             f"env_wrapper spec)")
    return layout


def withheld(state, layout):
    """The history state ``(obs_prev, act_prev)`` with the long memory withheld: every held observation past the
    k dense ones replaced by the oldest dense one, ``o_{t-k}``, or by the newest held one, ``o_{t-1}``, when k = 0.
    At an episode's first step every held entry is ``o_0``, so the policy has met such a state there."""
    obs_prev, act_prev = state
    out = np.array(obs_prev, dtype=np.float32, copy=True)
    k = max(layout.obs_steps, 1)
    out[:, k:] = out[:, k - 1:k]
    return out, act_prev


class _Probe:
    """The agent, with the change of its action when its long memory is withheld recorded at each step (one
    episode at a time: :func:`envs.episode.rollout`)."""

    def __init__(self, policy, layout):
        self.policy, self.layout, self.delta, self.size = policy, layout, [], []

    def __getattr__(self, name):
        return getattr(self.policy, name)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        action, new_state = self.policy.predict(obs, state, episode_start, deterministic)
        if state is not None and not np.all(episode_start):
            alt, _ = self.policy.predict(obs, withheld(state, self.layout), episode_start, deterministic)
            a = np.asarray(action, np.float64)
            self.delta.append(np.abs(np.asarray(alt, np.float64) - a).ravel())
            self.size.append(np.abs(a).ravel())
        return action, new_state


def condition_use(policy, env_kwargs: dict, episodes: int) -> dict:
    """``{"action", "delta", "ratio", "outcome"}`` of ``policy`` on ``env_kwargs`` (its own env kwargs over them,
    the analytic engine unless they name one), ``episodes`` episodes from the tuning seeds: the mean ``|a|``, the
    mean ``|Δa|`` with the long memory withheld, their ratio, and the pendulum's episodes balanced or the arm's
    mean RMS error (deg)."""
    from envs.episode import PENDULUM_ID, make_env, rollout
    from envs.scoring import arm_metrics, pendulum_metrics
    layout = _layout(policy)
    kw = {"engine": "analytic", **env_kwargs, **policy.env_kwargs}
    deltas, sizes, outcome = [], [], []
    for i in range(episodes):
        probe = _Probe(policy, layout)
        trace, _ = rollout(make_env(policy.env_id, kw), probe, TUNING_SEED + i)
        deltas += probe.delta
        sizes += probe.size
        if policy.env_id == PENDULUM_ID:
            outcome.append(float(pendulum_metrics(trace)["success"] > 0))
        else:
            outcome.append(float(arm_metrics(trace)["rms_error_deg"]))
    d = float(np.mean(np.concatenate(deltas))) if deltas else 0.0
    a = float(np.mean(np.concatenate(sizes))) if sizes else 0.0
    out = float(np.sum(outcome)) if policy.env_id == PENDULUM_ID else float(np.mean(outcome))
    return {"action": a, "delta": d, "ratio": d / a if a > 0 else float("inf"), "outcome": out}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m eval.tools.memory_use", description=__doc__.split("\n\n")[0])
    ap.add_argument("agents", nargs="+", help="agent names (agents/trained/manifest.json) or a group")
    ap.add_argument("--episodes", type=int, default=3, help="episodes per condition (tuning seeds 3000, ...)")
    ap.add_argument("--criteria", nargs="+", default=["disturbance frequency", "lengths"],
                    help="the robustness suite's criteria whose conditions are run (the nominal one first)")
    ap.add_argument("--json", default=None, help="also write the table here")
    args = ap.parse_args(argv)
    import agents
    from envs.files import write_json_atomic
    from ..run.suites import scenario_conditions
    t0, c0 = time.time(), time.process_time()
    table = {}
    try:
        if args.episodes < 1:
            raise MemoryUseError(f"--episodes must be >= 1, got {args.episodes}")
        try:
            names = agents.expand(args.agents)
        except ValueError as exc:
            raise MemoryUseError(str(exc)) from None
        for name in names:
            pol = agents.load(name)
            layout = _layout(pol)
            try:
                conds = scenario_conditions("robustness", pol.env_id, list(args.criteria))
            except ValueError as exc:
                raise MemoryUseError(f"--criteria: {exc}") from None
            unit = "balanced" if pol.env_id.startswith("Double") else "mean RMS error, deg"
            print(f"\n{name}: long memory {layout.long_steps} observations every {layout.long_stride} steps "
                  f"(dense {layout.obs_steps}); {args.episodes} episodes a condition, tuning seeds\n\n"
                  f"| condition | mean abs. action | its mean abs. change, memory withheld | ratio | {unit} |\n"
                  "|---|---|---|---|---|")
            table[name] = {}
            for c in conds:
                r = condition_use(pol, c["kwargs"], args.episodes)
                table[name][c["name"]] = r
                res = f"{int(r['outcome'])}/{args.episodes}" if unit == "balanced" else f"{r['outcome']:.3f}"
                print(f"| {c['name']} | {r['action']:.3f} | {r['delta']:.3f} | {r['ratio']:.2f} | {res} |",
                      flush=True)
    except MemoryUseError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"\n{len(table)} agent(s), {time.time() - t0:.0f} s wall, {time.process_time() - c0:.0f} CPU s")
    if args.json:
        write_json_atomic(args.json, {"args": vars(args), "table": table})
    return 0


if __name__ == "__main__":
    sys.exit(main())
