"""``python -m eval.tools.identified_inputs``: what an agent with :class:`agents.wrappers.IdentifiedPlant` is fed.

An IdentifiedPlant agent (the pure recipe ``agents/hyperparams/randomized/sac-hist-1f-id.yml``) appends the plant
scales its baseline's online identification has chosen, minus 1, to every observation; its network sees them after
the frozen observation normalization of training (VecNormalize: (x − mean) / std, clipped at ± clip).  The tool
prints, per agent:

* the normalization's std of each appended value (times the wrapper's ``encoding_std``, if it has one), and how many
  stds a scale 0.1 off nominal (one step of the candidates' grid) enters the network as: the inputs' scale the
  network learned on;
* per condition (the nominal task and the measurement noise 0.001 rad, 0.01 rad/s, the robustness suite's smallest;
  ``--noise`` sets it), over ``--episodes`` episodes from the tuning seeds 3000, 3001, ... (never the evaluation
  seeds of ``eval/seeds.json``): the fraction of steps on which the identification is off the nominal candidate, and
  how many episodes are balanced (the suites' success over the env's 20 s episode, :mod:`envs.scoring`).

``--criteria masses lengths`` (any of the robustness suite's pendulum criteria) adds a table over those conditions
(the suite's env kwargs): the fraction of steps on the nominal candidate and on the candidate nearest the simulated
plant (:func:`eval.tools.adaptive_fit.true_candidates`), and the episodes balanced.

It answers why such an agent can lose conditions whose plant is nominal: when noise moves the identification off
the nominal candidate, the network gets inputs many training stds away from what it mostly saw.
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

__all__ = ["IdentifiedInputsError", "feature_scales", "condition_stats", "episode_stats", "main"]

TUNING_SEED = 3000


class IdentifiedInputsError(ValueError):
    """A bad argument (names it)."""


def _observer(policy):
    if getattr(policy, "observer", None) is None:
        raise IdentifiedInputsError(f"{policy.name} has no agents.wrappers.IdentifiedPlant in its env_wrapper spec")
    return policy.observer


def feature_scales(policy) -> np.ndarray:
    """How much one unit of each appended scale − 1 is divided by before the network sees it, ``(k,)``: the
    normalization's std of the entry of the agent's current observation, times the wrapper's ``encoding_std`` when
    it has one (its entries are then pinned at variance 1, :mod:`agents.normalization`); ones without either."""
    from agents.wrappers import IdentifiedPlant
    kw = _observer(policy)
    k = IdentifiedPlant.n_features(kw)
    d = policy.obs_dim
    enc = 1.0 if kw.get("encoding_std") is None else float(kw["encoding_std"])
    if policy._mean is None:
        return np.full(k, enc)
    return np.asarray(policy._std[d:d + k], dtype=np.float64) * enc


class _Counting:
    """The agent with the candidate its identification has chosen after each step recorded (its episodes' first
    row; the episode loop's padding rows copy it)."""

    def __init__(self, policy):
        self.policy, self.models, self.start_model, self.candidates = policy, [], None, None

    def __getattr__(self, name):
        return getattr(self.policy, name)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        action, state = self.policy.predict(obs, state, episode_start, deterministic)
        ctrl = state.controller
        self.models.append(int(np.asarray(ctrl.model).ravel()[0]))
        self.start_model, self.candidates = ctrl.start_model, ctrl.candidates
        return action, state


def condition_stats(policy, env_kwargs: dict, episodes: int) -> dict:
    """How the agent's identification and the agent do on ``env_kwargs`` (its own control rate, the env's episode
    length), ``episodes`` episodes from the tuning seeds, each run by the one episode loop
    (:func:`envs.episode.rollout`): ``on_nominal`` and ``on_truth``, the mean over the episodes of the fraction of
    steps on the nominal candidate and on a candidate nearest the simulated plant
    (:func:`eval.tools.adaptive_fit.true_candidates`: the nominal one where the plant error is off the candidates'
    scales), and ``balanced``, the episodes the suites count a success (:func:`envs.scoring.pendulum_metrics`, SPEC
    section 2)."""
    from envs.episode import PENDULUM_ID, make_env, rollout
    from envs.scoring import pendulum_metrics
    from .adaptive_fit import true_candidates
    _observer(policy)
    kw = {"engine": "analytic", **policy.env_kwargs, **env_kwargs}
    nominal, truth, balanced = [], [], 0
    for i in range(episodes):
        counting = _Counting(policy)
        trace, _ = rollout(make_env(PENDULUM_ID, kw), counting, TUNING_SEED + i)
        models = np.asarray(counting.models, dtype=np.int64)
        true = true_candidates(counting.candidates, kw)
        nominal.append(float(np.mean(models == counting.start_model)) if models.size else 1.0)
        truth.append(float(np.mean(np.isin(models, true))) if models.size else 0.0)
        balanced += int(pendulum_metrics(trace)["success"] > 0)
    return {"on_nominal": float(np.mean(nominal)), "on_truth": float(np.mean(truth)), "balanced": balanced}


def episode_stats(policy, env_kwargs: dict, episodes: int) -> tuple[float, int]:
    """(mean fraction of steps off the nominal candidate, episodes balanced): :func:`condition_stats`."""
    st = condition_stats(policy, env_kwargs, episodes)
    return 1.0 - st["on_nominal"], st["balanced"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m eval.tools.identified_inputs", description=__doc__.split("\n\n")[0])
    ap.add_argument("agents", nargs="+", help="agent names (agents/trained/manifest.json) or a group")
    ap.add_argument("--episodes", type=int, default=5, help="episodes per condition (tuning seeds 3000, ...)")
    ap.add_argument("--noise", type=float, nargs=2, default=(0.001, 0.01), metavar=("ANGLE", "RATE"),
                    help="the noisy condition's std, rad and rad/s")
    ap.add_argument("--criteria", nargs="+", default=None,
                    help="also a table over the robustness suite's pendulum conditions of these criteria (e.g. "
                         "masses lengths): steps on the nominal and on the true candidate, episodes balanced")
    args = ap.parse_args(argv)
    import agents
    t0 = time.process_time()
    try:
        if args.episodes < 1:
            raise IdentifiedInputsError(f"--episodes must be >= 1, got {args.episodes}")
        if min(args.noise) < 0:
            raise IdentifiedInputsError(f"--noise must be >= 0, got {args.noise}")
        try:
            names = agents.expand(args.agents)
        except ValueError as exc:
            raise IdentifiedInputsError(str(exc)) from None
        conds = []
        if args.criteria is not None:
            from .adaptive_fit import AdaptiveFitError, conditions
            try:
                conds = [c for c in conditions(args.criteria) if c["name"] != "nominal"]
            except AdaptiveFitError as e:
                raise IdentifiedInputsError(str(e)) from None
        print("| agent | std of the appended values | a 0.1 step in stds | nominal: off-nominal, balanced | "
              f"noise {args.noise[0]:g} rad, {args.noise[1]:g} rad/s: off-nominal, balanced |")
        print("|---|---|---|---|---|")
        for name in names:
            pol = agents.load(name)
            std = feature_scales(pol)
            cells = []
            for kw in ({}, {"obs_noise": tuple(args.noise)}):
                off, up = episode_stats(pol, kw, args.episodes)
                cells.append(f"{off:.2f}, {up}/{args.episodes}")
            print(f"| {name} | {' '.join(f'{s:.3f}' for s in std)} | {' '.join(f'{0.1 / s:.0f}' for s in std)} | "
                  f"{cells[0]} | {cells[1]} |")
        if conds:
            print("\nPer condition (the suite's env kwargs; tuning seeds): steps on the nominal candidate / on the "
                  "true one (nearest the simulated plant), episodes balanced\n")
            print("| agent | " + " | ".join(c["name"] for c in conds) + " |")
            print("|---|" + "---|" * len(conds))
            for name in names:
                pol = agents.load(name)
                row = []
                for c in conds:
                    st = condition_stats(pol, c["kwargs"], args.episodes)
                    row.append(f"{st['on_nominal']:.2f} / {st['on_truth']:.2f}, {st['balanced']}/{args.episodes}")
                print(f"| {name} | " + " | ".join(row) + " |")
    except IdentifiedInputsError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"\n{len(names)} agent(s), {time.process_time() - t0:.1f} CPU s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
