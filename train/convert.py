"""SBX's SAC (JAX) as a stable-baselines3 SAC zip: the networks an agent trained with ``--algo sbx-sac`` acts with,
loadable wherever the testbed runs, without JAX.

SBX is an optional install (``make setup-sbx``); an agent that only SBX could load would make every default suite
depend on it.  :func:`sbx_sac_to_sb3` copies the trained networks into the same networks of SB3's SAC, layer by
layer, and checks the two on probe observations before anything is written; :mod:`train.export` calls it for
``sbx-sac`` runs, so the committed agent is an SB3 ``sac`` model with a ``converted_from`` record (the SBX zip's
sha256 and the largest action difference measured).  The same agent then gives the same numbers on every machine,
with or without SBX: it is always the converted model that acts.

The networks match one to one (``sbx.common.policies``, sbx-rl 0.28, against ``stable_baselines3.sac.policies``):

* actor: ``Dense_0 … Dense_{k-1}`` (the hidden layers, ReLU), ``Dense_k`` the mean, ``Dense_{k+1}`` the log std
  (clipped to [-20, 2] in both) -> ``actor.latent_pi.{0,2,…}``, ``actor.mu``, ``actor.log_std``; the deterministic
  action is ``tanh(mean)`` in both, rescaled to the action space;
* critics: ``VmapContinuousCritic_0`` holds the ``n_critics`` critics stacked on a leading axis, each an MLP on
  ``concat(obs, action)`` -> ``critic.qf{i}.{0,2,…}``; the target critics the same into ``critic_target``;
* a flax kernel ``(in, out)`` is a torch weight ``(out, in)`` transposed; the entropy coefficient's log is copied.

What is not carried: the optimizers' states and the replay buffer (an exported agent acts; to train on, continue
the SBX run itself).  Other SBX algorithms (TQC, CrossQ: other critics, batch normalization) are not converted.
"""
from __future__ import annotations

import gymnasium as gym
import numpy as np

__all__ = ["ConvertError", "sac_state_dict", "sbx_sac_to_sb3"]

#: The largest |action difference| a conversion may show on its probe observations, in the policy's squashed
#: units ([-1, 1], before rescaling to the action space): float32 matmuls in XLA and in torch differ in their last
#: bits (measured 0.7-1.1e-6 on the shipped agents), not more.
ACTION_TOL = 1e-5


class ConvertError(ValueError):
    """A model that cannot be converted (an unsupported architecture, or actions that do not match)."""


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


def sac_state_dict(actor_params: dict, qf_params: dict, qf_target_params: dict) -> dict[str, np.ndarray]:
    """SB3 SAC policy state-dict entries (numpy) from SBX SAC parameter trees (``{"params": …}`` or their inside).

    Raises :class:`ConvertError` for a tree that is not SBX's plain SAC actor / vector critic (layer norm,
    dropout and Simba networks have other layers)."""
    def inner(t):
        return t["params"] if "params" in t else t
    actor = _dense_layers(inner(actor_params), "actor")
    if len(actor) < 3:
        raise ConvertError(f"actor: {len(actor)} Dense layers; SAC's has its hidden layers, a mean and a log std")
    out: dict[str, np.ndarray] = {}
    for i, layer in enumerate(actor[:-2]):
        out[f"actor.latent_pi.{2 * i}.weight"], out[f"actor.latent_pi.{2 * i}.bias"] = _linear(layer)
    out["actor.mu.weight"], out["actor.mu.bias"] = _linear(actor[-2])
    out["actor.log_std.weight"], out["actor.log_std.bias"] = _linear(actor[-1])
    for prefix, tree in (("critic", qf_params), ("critic_target", qf_target_params)):
        t = inner(tree)
        if set(t) != {"VmapContinuousCritic_0"}:
            raise ConvertError(f"{prefix}: expected SBX's VectorCritic (VmapContinuousCritic_0), got {sorted(t)}")
        layers = _dense_layers(t["VmapContinuousCritic_0"], prefix)
        n_critics = np.asarray(layers[0]["kernel"]).shape[0]
        for q in range(n_critics):
            for i, layer in enumerate(layers):
                w, b = _linear(layer, q)
                out[f"{prefix}.qf{q}.{2 * i}.weight"], out[f"{prefix}.qf{q}.{2 * i}.bias"] = w, b
    return out


class _SpacesOnly(gym.Env):
    """A gymnasium env with the model's spaces and nothing else: what SB3 needs to build a SAC model."""

    def __init__(self, observation_space, action_space):
        self.observation_space, self.action_space = observation_space, action_space

    def reset(self, *, seed=None, options=None):  # pragma: no cover - never stepped
        super().reset(seed=seed)
        return self.observation_space.sample(), {}

    def step(self, action):  # pragma: no cover - never stepped
        raise RuntimeError("a conversion's placeholder env is not stepped")


def sb3_sac_from_state(state: dict[str, np.ndarray], observation_space, action_space, net_arch_pi: list[int],
                       net_arch_qf: list[int], log_ent_coef: float | None, seed: int = 0):
    """An SB3 SAC model with these networks (``state``: :func:`sac_state_dict`'s entries), loaded strictly."""
    import torch as th
    from stable_baselines3 import SAC
    from stable_baselines3.common.vec_env import DummyVecEnv

    env = DummyVecEnv([lambda: _SpacesOnly(observation_space, action_space)])
    model = SAC("MlpPolicy", env, policy_kwargs={"net_arch": {"pi": list(net_arch_pi), "qf": list(net_arch_qf)}},
                buffer_size=1, learning_starts=0, ent_coef="auto" if log_ent_coef is not None else 0.0,
                device="cpu", seed=seed)
    own = model.policy.state_dict()
    if set(own) != set(state):
        raise ConvertError(f"layers do not match SB3's SAC: missing {sorted(set(own) - set(state))}, "
                           f"extra {sorted(set(state) - set(own))}")
    for k, v in state.items():
        if tuple(own[k].shape) != v.shape:
            raise ConvertError(f"{k}: shape {v.shape} against SB3's {tuple(own[k].shape)}")
    model.policy.load_state_dict({k: th.tensor(v) for k, v in state.items()}, strict=True)
    if log_ent_coef is not None:
        with th.no_grad():
            model.log_ent_coef.fill_(float(log_ent_coef))
    model.replay_buffer = None
    return model


def probe_observations(observation_space, n: int = 512, seed: int = 0) -> np.ndarray:
    """Observations to compare actions on: standard-normal draws (the agents see VecNormalize'd observations)
    clipped to a bounded space's box."""
    rng = np.random.default_rng(seed)
    x = rng.standard_normal((n, *observation_space.shape)).astype(np.float32) * 2.0
    return np.clip(x, observation_space.low, observation_space.high)


def sbx_sac_to_sb3(src_zip: str, dst_zip: str, *, n_probe: int = 512) -> dict:
    """Convert SBX SAC ``src_zip`` into the SB3 SAC zip ``dst_zip``; returns the check's record.

    The two models' deterministic actions are compared on ``n_probe`` observations (:func:`probe_observations`)
    before ``dst_zip`` is written; a difference above :data:`ACTION_TOL` raises :class:`ConvertError` and writes
    nothing.  Needs sbx-rl (``make setup-sbx``)."""
    from agents.algos import algo_class
    from envs.files import atomic_path

    src = algo_class("sbx-sac").load(str(src_zip), device="cpu")
    pol = src.policy
    if pol.use_sde or pol.layer_norm or (pol.dropout_rate or 0.0) > 0 or type(pol.actor).__name__ != \
            "SquashedGaussianActor" or type(pol.qf).__name__ != "VectorCritic":
        raise ConvertError(f"{src_zip}: only SBX's plain SAC converts (no gSDE, layer norm, dropout or Simba "
                           f"networks); this one has use_sde={pol.use_sde}, layer_norm={pol.layer_norm}, "
                           f"dropout_rate={pol.dropout_rate}, actor {type(pol.actor).__name__}")
    state = sac_state_dict(pol.actor_state.params, pol.qf_state.params, pol.qf_state.target_params)
    ent = getattr(src, "ent_coef_state", None)
    log_ent = float(np.asarray(ent.params["log_ent_coef"])) if ent is not None and hasattr(ent, "params") else None
    dst = sb3_sac_from_state(state, src.observation_space, src.action_space, pol.net_arch_pi, pol.net_arch_qf,
                             log_ent)
    obs = probe_observations(src.observation_space, n_probe)
    a_src, a_dst = (dst.policy.scale_action(np.asarray(m.predict(obs, deterministic=True)[0], dtype=np.float64))
                    for m in (src, dst))  # both back in [-1, 1]: the tolerance does not depend on the torque range
    diff = float(np.max(np.abs(a_src - a_dst)))
    if not diff <= ACTION_TOL:
        raise ConvertError(f"{src_zip}: the converted model's actions differ by up to {diff:.3g} "
                           f"(tolerance {ACTION_TOL:g}) on {n_probe} probe observations; nothing written")
    if not str(dst_zip).endswith(".zip"):
        raise ConvertError(f"{dst_zip}: the converted model's file must end in .zip (SB3 adds it otherwise)")
    with atomic_path(dst_zip) as tmp:  # a temporary name ending in .zip: SB3 writes it as named
        dst.save(str(tmp))
    return {"algo": "sbx-sac", "probe_observations": n_probe, "max_abs_action_diff": diff,
            "action_tolerance": ACTION_TOL, "log_ent_coef": log_ent}
