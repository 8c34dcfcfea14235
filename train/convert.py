"""SBX's SAC and TQC (JAX) as stable-baselines3 SAC / sb3-contrib TQC zips: the networks an agent trained with
``--algo sbx-sac`` or ``--algo sbx-tqc`` acts with, loadable wherever the testbed runs, without JAX.

SBX is an optional install (``make setup-sbx``); an agent that only SBX could load would make every default suite
depend on it.  :func:`sbx_sac_to_sb3` and :func:`sbx_tqc_to_sb3` copy the trained networks into the same networks
of SB3's SAC and of sb3-contrib's TQC, layer by layer, and check the two models on probe inputs before anything is
written; :mod:`train.export` calls them (through :func:`sbx_to_sb3`) for ``sbx-sac`` and ``sbx-tqc`` runs, so the
committed agent is an SB3 ``sac`` or an sb3-contrib ``tqc`` model (:data:`CONVERTED`) with a ``converted_from``
record (the SBX zip's sha256 and the largest differences measured).  The same agent then gives the same numbers on
every machine, with or without SBX: it is always the converted model that acts.

The networks match one to one (``sbx.common.policies`` and ``sbx.tqc.policies``, sbx-rl 0.28, against
``stable_baselines3.sac.policies`` and ``sb3_contrib.tqc.policies``, sb3-contrib 2.9):

* actor (the same squashed Gaussian actor in all four): ``Dense_0 … Dense_{k-1}`` (the hidden layers, ReLU),
  ``Dense_k`` the mean, ``Dense_{k+1}`` the log std (clipped to [-20, 2] in both) -> ``actor.latent_pi.{0,2,…}``,
  ``actor.mu``, ``actor.log_std``; the deterministic action is ``tanh(mean)`` in both, rescaled to the action
  space;
* SAC's critics: ``VmapContinuousCritic_0`` holds the ``n_critics`` critics stacked on a leading axis, each an MLP
  on ``concat(obs, action)`` with one output -> ``critic.qf{i}.{0,2,…}``;
* TQC's critics: SBX trains exactly two quantile critics, ``qf1_state`` and ``qf2_state``, each its own tree of
  ``Dense_0 … Dense_k`` on ``concat(obs, action)`` with ``n_quantiles`` outputs -> sb3-contrib's
  ``critic.qf0`` and ``critic.qf1`` (``n_critics=2``; SBX's ``n_critics`` only enters its count of target
  quantiles, so a model saying another number is refused); ``n_quantiles`` and ``top_quantiles_to_drop_per_net``
  are carried into the sb3-contrib model;
* the target critics the same into ``critic_target``; a flax kernel ``(in, out)`` is a torch weight ``(out, in)``
  transposed; the entropy coefficient's log is copied (a constant coefficient, SBX's ``ent_coef=<float>``, stays
  that constant).

The check compares the deterministic actions on probe observations (:data:`ACTION_TOL`) and the critics' and
target critics' outputs (SAC's Q values, TQC's quantiles) on probe (observation, action) pairs
(:data:`CRITIC_TOL`), 512 of each.  Measured (sbx-rl 0.28, jax 0.10 and torch 2.13 on CPU; float32 matmuls in XLA
and in torch differ in their last bits, not more): on TQCs untrained, trained 200 steps on Pendulum-v1, and 300 and
3,000 steps of sac-tuned-dip's recipe on the pendulum, the actions differ by 2.4-4.8e-7 and the quantiles by 0 to
3.6e-7 (at most 1e-7 of their scale, 3.7-94; the trained ones came out bit-equal); on SACs trained 300 and 3,000
steps the actions by 2.4-3.6e-7 and the Q values by 0.7-7.6e-6 (1.1-1.3e-7 of their scale, 6.7-57); on the shipped
SBX SAC agents the actions differed by 0.7-1.1e-6.

Only the plain networks convert (:class:`ConvertError` names what is not: gSDE, layer norm, dropout, another
activation than ReLU, Simba or other actor / critic types, a non-Box observation space).  What is not carried: the
optimizers' states and the replay buffer (an exported agent acts; to train on, continue the SBX run itself).
SBX's CrossQ (batch normalization, no target critics) is not converted.
"""
from __future__ import annotations

import gymnasium as gym
import numpy as np

__all__ = ["ACTION_TOL", "CONVERTED", "CRITIC_TOL", "ConvertError", "probe_actions", "probe_observations",
           "sac_state_dict", "sb3_sac_from_state", "sb3_tqc_from_state", "sbx_sac_to_sb3", "sbx_to_sb3",
           "sbx_tqc_to_sb3", "tqc_state_dict"]

#: The largest |action difference| a conversion may show on its probe observations, in the policy's squashed
#: units ([-1, 1], before rescaling to the action space): float32 matmuls in XLA and in torch differ in their last
#: bits (measured 0.7-1.1e-6 on the shipped SAC agents), not more.
ACTION_TOL = 1e-5
#: The largest |critic output difference| (a Q value, a quantile) a conversion may show on its probe
#: (observation, action) pairs, relative to the outputs' scale ``max(1, max |output|)``: a trained critic's values
#: reach the return's scale (hundreds on the pendulum), and float32 rounding grows with it (measured at most
#: 1.3e-7 of it, module docstring).
CRITIC_TOL = 1e-5
#: SBX algorithm -> the algorithm (:data:`agents.algos.ALGOS`) of the model its conversion writes
CONVERTED = {"sbx-sac": "sac", "sbx-tqc": "tqc"}


class ConvertError(ValueError):
    """A model that cannot be converted (an unsupported architecture, or outputs that do not match)."""


def _inner(tree: dict) -> dict:
    return tree["params"] if "params" in tree else tree


def _dense_layers(tree: dict, what: str) -> list[dict]:
    names = sorted((k for k in tree if k.startswith("Dense_")), key=lambda k: int(k.split("_")[1]))
    if [int(k.split("_")[1]) for k in names] != list(range(len(names))) or len(names) != len(tree):
        raise ConvertError(f"{what}: expected only Dense_0 … Dense_n layers, got {sorted(tree)}")
    return [tree[k] for k in names]


def _linear(layer: dict, index=None) -> tuple[np.ndarray, np.ndarray]:
    k, b = np.asarray(layer["kernel"], dtype=np.float32), np.asarray(layer["bias"], dtype=np.float32)
    if index is not None:
        k, b = k[index], b[index]
    return np.ascontiguousarray(k.T), b.copy()


def _actor_entries(actor_params: dict) -> dict[str, np.ndarray]:
    actor = _dense_layers(_inner(actor_params), "actor")
    if len(actor) < 3:
        raise ConvertError(f"actor: {len(actor)} Dense layers; SAC's has its hidden layers, a mean and a log std")
    out: dict[str, np.ndarray] = {}
    for i, layer in enumerate(actor[:-2]):
        out[f"actor.latent_pi.{2 * i}.weight"], out[f"actor.latent_pi.{2 * i}.bias"] = _linear(layer)
    out["actor.mu.weight"], out["actor.mu.bias"] = _linear(actor[-2])
    out["actor.log_std.weight"], out["actor.log_std.bias"] = _linear(actor[-1])
    return out


def _critic_entries(prefix: str, critics: list[tuple[list[dict], int | None]]) -> dict[str, np.ndarray]:
    """``{prefix}.qf{q}.{0,2,…}`` from each critic's Dense layers (and its index on a stacked leading axis)."""
    out: dict[str, np.ndarray] = {}
    for q, (layers, index) in enumerate(critics):
        for i, layer in enumerate(layers):
            out[f"{prefix}.qf{q}.{2 * i}.weight"], out[f"{prefix}.qf{q}.{2 * i}.bias"] = _linear(layer, index)
    return out


def sac_state_dict(actor_params: dict, qf_params: dict, qf_target_params: dict) -> dict[str, np.ndarray]:
    """SB3 SAC policy state-dict entries from SBX SAC parameter trees.

    Parameters
    ----------
    actor_params, qf_params, qf_target_params : dict
        ``policy.actor_state.params``, ``policy.qf_state.params`` and ``policy.qf_state.target_params`` of an SBX
        SAC (``{"params": …}`` or their inside).

    Returns
    -------
    dict of str to numpy.ndarray
        ``actor.*``, ``critic.qf{i}.*`` and ``critic_target.qf{i}.*`` entries, torch's layouts, float32.

    Raises
    ------
    ConvertError
        A tree that is not SBX's plain SAC actor / vector critic (layer norm, dropout and Simba networks have
        other layers).
    """
    out = _actor_entries(actor_params)
    for prefix, tree in (("critic", qf_params), ("critic_target", qf_target_params)):
        t = _inner(tree)
        if set(t) != {"VmapContinuousCritic_0"}:
            raise ConvertError(f"{prefix}: expected SBX's VectorCritic (VmapContinuousCritic_0), got {sorted(t)}")
        layers = _dense_layers(t["VmapContinuousCritic_0"], prefix)
        n_critics = np.asarray(layers[0]["kernel"]).shape[0]
        out.update(_critic_entries(prefix, [(layers, q) for q in range(n_critics)]))
    return out


def tqc_state_dict(actor_params: dict, qf_params: list[dict], qf_target_params: list[dict]) -> dict[str, np.ndarray]:
    """sb3-contrib TQC policy state-dict entries from SBX TQC parameter trees.

    Parameters
    ----------
    actor_params : dict
        ``policy.actor_state.params`` of an SBX TQC (``{"params": …}`` or its inside).
    qf_params, qf_target_params : list of dict
        One tree per critic: ``[policy.qf1_state.params, policy.qf2_state.params]`` and the same
        ``target_params``.

    Returns
    -------
    dict of str to numpy.ndarray
        ``actor.*``, ``critic.qf{i}.*`` and ``critic_target.qf{i}.*`` entries, torch's layouts, float32.

    Raises
    ------
    ConvertError
        A tree that is not SBX's plain actor / ContinuousCritic (layer norm, dropout and Simba networks have other
        layers), or not as many target critics as critics.
    """
    if len(qf_params) != len(qf_target_params):
        raise ConvertError(f"{len(qf_params)} critics but {len(qf_target_params)} target critics")
    out = _actor_entries(actor_params)
    for prefix, trees in (("critic", qf_params), ("critic_target", qf_target_params)):
        out.update(_critic_entries(prefix, [(_dense_layers(_inner(t), f"{prefix} {q}"), None)
                                            for q, t in enumerate(trees)]))
    return out


class _SpacesOnly(gym.Env):
    """A gymnasium env with the model's spaces and nothing else: what SB3 needs to build a model."""

    def __init__(self, observation_space, action_space):
        self.observation_space, self.action_space = observation_space, action_space

    def reset(self, *, seed=None, options=None):  # pragma: no cover - never stepped
        super().reset(seed=seed)
        return self.observation_space.sample(), {}

    def step(self, action):  # pragma: no cover - never stepped
        raise RuntimeError("a conversion's placeholder env is not stepped")


def _sb3_from_state(cls, state: dict[str, np.ndarray], observation_space, action_space, policy_kwargs: dict,
                    log_ent_coef: float | None, ent_coef: float, seed: int, **algo_kwargs):
    import torch as th
    from stable_baselines3.common.vec_env import DummyVecEnv

    env = DummyVecEnv([lambda: _SpacesOnly(observation_space, action_space)])
    model = cls("MlpPolicy", env, policy_kwargs=policy_kwargs, buffer_size=1, learning_starts=0,
                ent_coef="auto" if log_ent_coef is not None else float(ent_coef), device="cpu", seed=seed,
                **algo_kwargs)
    own = model.policy.state_dict()
    if set(own) != set(state):
        raise ConvertError(f"layers do not match {cls.__module__.split('.')[0]}'s {cls.__name__}: missing "
                           f"{sorted(set(own) - set(state))}, extra {sorted(set(state) - set(own))}")
    for k, v in state.items():
        if tuple(own[k].shape) != v.shape:
            raise ConvertError(f"{k}: shape {v.shape} against {cls.__name__}'s {tuple(own[k].shape)}")
    model.policy.load_state_dict({k: th.tensor(v) for k, v in state.items()}, strict=True)
    if log_ent_coef is not None:
        with th.no_grad():
            model.log_ent_coef.fill_(float(log_ent_coef))
    model.replay_buffer = None
    return model


def sb3_sac_from_state(state: dict[str, np.ndarray], observation_space, action_space, net_arch_pi: list[int],
                       net_arch_qf: list[int], log_ent_coef: float | None, seed: int = 0, *, ent_coef: float = 0.0,
                       n_critics: int = 2):
    """An SB3 SAC model with these networks, loaded strictly.

    Parameters
    ----------
    state : dict of str to numpy.ndarray
        :func:`sac_state_dict`'s entries.
    observation_space, action_space : gymnasium.spaces.Box
        The trained model's spaces.
    net_arch_pi, net_arch_qf : list of int
        The actor's and the critics' hidden layers.
    log_ent_coef : float or None
        The learned entropy coefficient's log (``ent_coef="auto"``); None: the constant ``ent_coef``.
    seed : int
        The SB3 model's seed (its initial weights are all overwritten).
    ent_coef : float
        The constant entropy coefficient where ``log_ent_coef`` is None.
    n_critics : int
        The number of critics.

    Raises
    ------
    ConvertError
        ``state`` has other layers or shapes than this SAC's.
    """
    from stable_baselines3 import SAC
    return _sb3_from_state(SAC, state, observation_space, action_space,
                           {"net_arch": {"pi": list(net_arch_pi), "qf": list(net_arch_qf)},
                            "n_critics": int(n_critics)}, log_ent_coef, ent_coef, seed)


def sb3_tqc_from_state(state: dict[str, np.ndarray], observation_space, action_space, net_arch_pi: list[int],
                       net_arch_qf: list[int], log_ent_coef: float | None, *, n_quantiles: int, n_critics: int = 2,
                       top_quantiles_to_drop_per_net: int, seed: int = 0, ent_coef: float = 0.0):
    """An sb3-contrib TQC model with these networks, loaded strictly.

    Parameters
    ----------
    state : dict of str to numpy.ndarray
        :func:`tqc_state_dict`'s entries.
    observation_space, action_space, net_arch_pi, net_arch_qf, log_ent_coef, seed, ent_coef
        As :func:`sb3_sac_from_state`'s.
    n_quantiles, n_critics : int
        Each critic's number of quantiles and the number of critics.
    top_quantiles_to_drop_per_net : int
        The quantiles per critic the target drops (TQC's truncation).

    Raises
    ------
    ConvertError
        ``state`` has other layers or shapes than this TQC's.
    """
    from sb3_contrib import TQC
    return _sb3_from_state(TQC, state, observation_space, action_space,
                           {"net_arch": {"pi": list(net_arch_pi), "qf": list(net_arch_qf)},
                            "n_quantiles": int(n_quantiles), "n_critics": int(n_critics)}, log_ent_coef, ent_coef,
                           seed, top_quantiles_to_drop_per_net=int(top_quantiles_to_drop_per_net))


def probe_observations(observation_space, n: int = 512, seed: int = 0) -> np.ndarray:
    """Observations to compare actions on: standard-normal draws (the agents see VecNormalize'd observations)
    scaled by 2 and clipped to a bounded space's box."""
    rng = np.random.default_rng(seed)
    x = rng.standard_normal((n, *observation_space.shape)).astype(np.float32) * 2.0
    return np.clip(x, observation_space.low, observation_space.high)


def probe_actions(action_space, n: int = 512, seed: int = 1) -> np.ndarray:
    """Actions to compare critics on: uniform in the policy's squashed units [-1, 1] (what the critics see)."""
    return np.random.default_rng(seed).uniform(-1.0, 1.0, (n, *action_space.shape)).astype(np.float32)


def _refuse_unplain(src_zip: str, src, what: str, critic_class: str) -> None:
    """:class:`ConvertError` naming every part of ``src``'s policy that is not SBX's plain ``what``."""
    pol = src.policy
    activation = getattr(pol.activation_fn, "__name__", repr(pol.activation_fn))  # a loaded model's is a copy
    problems = [p for bad, p in (
        (bool(pol.use_sde), "gSDE (use_sde=True)"),
        (bool(pol.layer_norm), "layer norm (layer_norm=True)"),
        ((pol.dropout_rate or 0.0) > 0, f"dropout (dropout_rate={pol.dropout_rate})"),
        (activation != "relu", f"activation_fn {activation} (not relu)"),
        (type(pol.actor).__name__ != "SquashedGaussianActor", f"actor {type(pol.actor).__name__}"),
        (type(pol.qf).__name__ != critic_class, f"critic {type(pol.qf).__name__}"),
        (not isinstance(src.observation_space, gym.spaces.Box),
         f"observation space {type(src.observation_space).__name__}"),
    ) if bad]
    if problems:
        raise ConvertError(f"{src_zip}: only SBX's plain {what} converts (SquashedGaussianActor, {critic_class}, ReLU, "
                           f"no gSDE, layer norm or dropout); this one has {', '.join(problems)}")


def _entropy(src) -> tuple[float | None, float]:
    """(the learned entropy coefficient's log or None, the constant coefficient where it is not learned)."""
    params = getattr(getattr(src, "ent_coef_state", None), "params", None) or {}
    if "log_ent_coef" in params:
        return float(np.asarray(params["log_ent_coef"])), 0.0
    if "dummy_param" in params:  # SBX's ConstantEntropyCoef keeps the constant there
        return None, float(np.asarray(params["dummy_param"]))
    return None, 0.0


def _check_and_write(src_zip: str, dst_zip: str, src, dst, sbx_critics, n_probe: int) -> dict:
    """Compare ``src`` and ``dst`` on probe inputs, write ``dst`` atomically; the check's record.

    ``sbx_critics(obs, act)`` gives SBX's (critics, target critics) outputs, each ``(n, n_critics, n_out)``."""
    import torch as th

    from envs.files import atomic_path
    obs = probe_observations(src.observation_space, n_probe)
    a_src, a_dst = (dst.policy.scale_action(np.asarray(m.predict(obs, deterministic=True)[0], dtype=np.float64))
                    for m in (src, dst))  # both back in [-1, 1]: the tolerance does not depend on the torque range
    action_diff = float(np.max(np.abs(a_src - a_dst)))
    act = probe_actions(src.action_space, n_probe)
    with th.no_grad():
        o, a = th.as_tensor(obs), th.as_tensor(act)
        mine = [np.asarray(th.stack(tuple(q), dim=1) if isinstance(q, tuple) else q, dtype=np.float64)
                for q in (dst.critic(o, a), dst.critic_target(o, a))]  # SAC: a tuple of (n, 1); TQC: (n, c, q)
    theirs = [np.asarray(q, dtype=np.float64) for q in sbx_critics(obs, act)]
    if [t.shape for t in theirs] != [m.shape for m in mine]:
        raise ConvertError(f"{src_zip}: the critics' outputs have shapes {[t.shape for t in theirs]} in SBX, "
                           f"{[m.shape for m in mine]} converted; nothing written")
    critic_diff = max(float(np.max(np.abs(t - m))) for t, m in zip(theirs, mine))
    critic_scale = max(1.0, *(float(np.max(np.abs(t))) for t in theirs))
    if not action_diff <= ACTION_TOL:
        raise ConvertError(f"{src_zip}: the converted model's actions differ by up to {action_diff:.3g} "
                           f"(tolerance {ACTION_TOL:g}) on {n_probe} probe observations; nothing written")
    if not critic_diff <= CRITIC_TOL * critic_scale:
        raise ConvertError(f"{src_zip}: the converted model's critics differ by up to {critic_diff:.3g} (tolerance "
                           f"{CRITIC_TOL:g} x their scale {critic_scale:.3g}) on {n_probe} probe (observation, action) "
                           f"pairs; nothing written")
    if not str(dst_zip).endswith(".zip"):
        raise ConvertError(f"{dst_zip}: the converted model's file must end in .zip (SB3 adds it otherwise)")
    with atomic_path(dst_zip) as tmp:  # a temporary name ending in .zip: SB3 writes it as named
        dst.save(str(tmp))
    return {"probe_observations": n_probe, "max_abs_action_diff": action_diff, "action_tolerance": ACTION_TOL,
            "max_abs_critic_diff": critic_diff, "critic_scale": critic_scale, "critic_tolerance": CRITIC_TOL}


def _record(algo: str, check: dict, log_ent: float | None, ent_coef: float) -> dict:
    rec = {"algo": algo, **check, "log_ent_coef": log_ent}
    if log_ent is None:
        rec["ent_coef"] = ent_coef
    return rec


def sbx_sac_to_sb3(src_zip: str, dst_zip: str, *, n_probe: int = 512) -> dict:
    """Convert SBX SAC ``src_zip`` into the SB3 SAC zip ``dst_zip``.

    The two models' deterministic actions are compared on ``n_probe`` observations (:func:`probe_observations`)
    and their critics and target critics on ``n_probe`` (observation, action) pairs before ``dst_zip`` is
    written.  Needs sbx-rl (``make setup-sbx``).

    Parameters
    ----------
    src_zip : str
        An SBX SAC model (``--algo sbx-sac``).
    dst_zip : str
        The SB3 SAC zip to write (ending in ``.zip``); written atomically, and only if the check passes.
    n_probe : int
        Probe observations (and probe pairs).

    Returns
    -------
    dict
        The check's record: ``algo`` (``sbx-sac``), ``probe_observations``, ``max_abs_action_diff``,
        ``action_tolerance``, ``max_abs_critic_diff``, ``critic_scale``, ``critic_tolerance``, ``log_ent_coef``
        (and ``ent_coef`` where it is a constant).

    Raises
    ------
    ConvertError
        Not a plain SBX SAC, or differences above :data:`ACTION_TOL` / :data:`CRITIC_TOL` (nothing written).
    agents.algos.MissingPackageError
        sbx-rl is not installed.
    """
    from agents.algos import algo_class

    src = algo_class("sbx-sac").load(str(src_zip), device="cpu")
    _refuse_unplain(src_zip, src, "SAC", "VectorCritic")
    pol = src.policy
    state = sac_state_dict(pol.actor_state.params, pol.qf_state.params, pol.qf_state.target_params)
    log_ent, ent_coef = _entropy(src)
    dst = sb3_sac_from_state(state, src.observation_space, src.action_space, pol.net_arch_pi, pol.net_arch_qf,
                             log_ent, ent_coef=ent_coef, n_critics=pol.n_critics)

    def critics(obs, act):  # VectorCritic: (n_critics, n, 1)
        return [np.moveaxis(np.asarray(pol.qf.apply(p, obs, act)), 0, 1)
                for p in (pol.qf_state.params, pol.qf_state.target_params)]
    return _record("sbx-sac", _check_and_write(src_zip, dst_zip, src, dst, critics, n_probe), log_ent, ent_coef)


def sbx_tqc_to_sb3(src_zip: str, dst_zip: str, *, n_probe: int = 512) -> dict:
    """Convert SBX TQC ``src_zip`` into the sb3-contrib TQC zip ``dst_zip``.

    The actor, both quantile critics, their targets, the entropy coefficient, ``n_quantiles`` and
    ``top_quantiles_to_drop_per_net`` are carried; the two models' deterministic actions are compared on
    ``n_probe`` observations and every critic's and target critic's quantiles on ``n_probe`` (observation,
    action) pairs before ``dst_zip`` is written.  Needs sbx-rl (``make setup-sbx``).

    Parameters
    ----------
    src_zip : str
        An SBX TQC model (``--algo sbx-tqc``).
    dst_zip : str
        The sb3-contrib TQC zip to write (ending in ``.zip``); written atomically, and only if the check passes.
    n_probe : int
        Probe observations (and probe pairs).

    Returns
    -------
    dict
        The check's record, as :func:`sbx_sac_to_sb3`'s with ``algo`` ``sbx-tqc`` (``max_abs_critic_diff`` over
        the quantiles).

    Raises
    ------
    ConvertError
        Not a plain SBX TQC (or ``n_critics`` other than the two critics SBX trains), or differences above
        :data:`ACTION_TOL` / :data:`CRITIC_TOL` (nothing written).
    agents.algos.MissingPackageError
        sbx-rl is not installed.
    """
    from agents.algos import algo_class

    src = algo_class("sbx-tqc").load(str(src_zip), device="cpu")
    _refuse_unplain(src_zip, src, "TQC", "ContinuousCritic")
    pol = src.policy
    qfs = (pol.qf1_state, pol.qf2_state)  # SBX's TQC: two critics, whatever n_critics says
    if pol.n_critics != len(qfs):
        raise ConvertError(f"{src_zip}: n_critics={pol.n_critics}, but SBX's TQC trains {len(qfs)} critics (its "
                           f"n_critics only changes the number of target quantiles); only n_critics={len(qfs)} "
                           f"converts")
    state = tqc_state_dict(pol.actor_state.params, [s.params for s in qfs], [s.target_params for s in qfs])
    log_ent, ent_coef = _entropy(src)
    dst = sb3_tqc_from_state(state, src.observation_space, src.action_space, pol.net_arch_pi, pol.net_arch_qf,
                             log_ent, n_quantiles=pol.n_quantiles, n_critics=len(qfs),
                             top_quantiles_to_drop_per_net=pol.top_quantiles_to_drop_per_net, ent_coef=ent_coef)

    def critics(obs, act):  # each ContinuousCritic: (n, n_quantiles)
        return [np.stack([np.asarray(pol.qf.apply(getattr(s, which), obs, act)) for s in qfs], axis=1)
                for which in ("params", "target_params")]
    return _record("sbx-tqc", _check_and_write(src_zip, dst_zip, src, dst, critics, n_probe), log_ent, ent_coef)


def sbx_to_sb3(algo: str, src_zip: str, dst_zip: str, *, n_probe: int = 512) -> dict:
    """Convert an SBX model of algorithm ``algo`` (a key of :data:`CONVERTED`) into its SB3 / sb3-contrib zip.

    Parameters
    ----------
    algo : str
        ``sbx-sac`` (-> :func:`sbx_sac_to_sb3`) or ``sbx-tqc`` (-> :func:`sbx_tqc_to_sb3`).
    src_zip, dst_zip, n_probe
        As theirs.

    Returns
    -------
    dict
        The conversion's record.

    Raises
    ------
    ConvertError
        ``algo`` has no conversion, or the conversion's own errors.
    """
    converters = {"sbx-sac": sbx_sac_to_sb3, "sbx-tqc": sbx_tqc_to_sb3}  # looked up per call
    if algo not in converters:
        raise ConvertError(f"no conversion for algo {algo!r}; converted: {sorted(converters)}")
    return converters[algo](src_zip, dst_zip, n_probe=n_probe)
