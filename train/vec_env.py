"""stable-baselines3's ``VecEnv`` over the batched envs of :mod:`envs.vector` (``python -m train --vec batched``).

:class:`BatchedVecEnv` wraps a Gymnasium vector env (made with ``autoreset_mode="disabled"``, wrapped by the
batched forms of the recipe's wrappers, :mod:`agents.wrappers.vector`) and keeps SB3's contract, the one
``DummyVecEnv`` over ``Monitor``-wrapped single envs keeps:

* ``step_wait`` returns ``(obs, rewards, dones, infos)``: ``rewards`` float32, ``dones`` bool, ``infos`` a list of
  one dict per env;
* autoreset: the observation of an env that ended is its new episode's first, the last one in
  ``infos[i]["terminal_observation"]``, ``infos[i]["TimeLimit.truncated"]`` True when the episode was cut by the
  time limit (not terminated);
* episode statistics as ``Monitor`` writes them, ``infos[i]["episode"] = {"r", "l", "t"}`` (return rounded to 6
  digits, length, seconds since the VecEnv was made), read by SB3's logger (``rollout/ep_rew_mean``);
* seeds: ``seed(s)`` gives env i ``s + i`` at the next ``reset()``, as SB3's VecEnvs do (``python -m train``
  seeds ``16·seed``: env i is then seeded as the single env i of the same run).

The envs that ended are reset together by one partial reset (``reset(options={"reset_mask": dones})``): the
only per-env Python work of a step is the infos list (an empty dict per env, filled for the envs that ended).
Env i behaves as ``DummyVecEnv``'s env i over ``gym.make(id, engine="analytic")`` with the same wrappers, seeds
and actions, to round-off (``tests/test_train_vec.py``).

``get_attr`` / ``set_attr`` / ``env_method`` act on the one vector env (its wrappers first, then the vector
env, then its template single env ``proto`` for ``get_attr``), the same value for every index asked; the
per-env form of a setting does not exist here, so ``set_attr`` and ``env_method`` on part of the envs are
refused by name.  Nothing renders (the analytic engine draws nothing).
"""
from __future__ import annotations

import time
from typing import Any, Sequence

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

__all__ = ["BatchedVecEnv", "VecEnvError", "make_batched_vec_env"]


class VecEnvError(ValueError):
    """A call :class:`BatchedVecEnv` cannot honour (part of the envs, rendering, per-env options)."""


class BatchedVecEnv(VecEnv):
    """SB3 ``VecEnv`` over a Gymnasium vector env (see the module docstring).

    Parameters
    ----------
    venv : gymnasium.vector.VectorEnv
        A vector env of :mod:`envs.vector` made with ``autoreset_mode="disabled"``, possibly wrapped by
        :func:`agents.wrappers.vector.apply_vector_wrappers`.
    """

    def __init__(self, venv):
        from gymnasium.vector import AutoresetMode
        if venv.metadata.get("autoreset_mode") != AutoresetMode.DISABLED:
            raise VecEnvError(f"BatchedVecEnv needs a vector env made with autoreset_mode='disabled' (it resets the "
                              f"envs that ended itself), got {venv.metadata.get('autoreset_mode')!r}")
        self.venv = venv
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        n = self.num_envs
        self._actions = None
        self._ep_return = np.zeros(n)
        self._ep_length = np.zeros(n, np.int64)
        self._t0 = time.time()
        self._obs = None

    # -- SB3's VecEnv interface --------------------------------------------------------
    def reset(self):
        seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
        opts = self._options[0]
        if any(o != opts for o in self._options):
            raise VecEnvError("BatchedVecEnv: reset options must be the same for every env (set_options(dict))")
        obs, _ = self.venv.reset(seed=seeds, options=dict(opts) or None)
        self._reset_seeds()
        self._reset_options()
        self._ep_return[:] = 0.0
        self._ep_length[:] = 0
        self._obs = obs
        return np.array(obs, copy=True)

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self):
        obs, rew, term, trunc, _ = self.venv.step(self._actions)
        dones = np.logical_or(term, trunc)
        self._ep_return += rew
        self._ep_length += 1
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        if dones.any():
            t = round(time.time() - self._t0, 6)
            for i in np.flatnonzero(dones).tolist():
                infos[i]["terminal_observation"] = obs[i].copy()
                infos[i]["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
                infos[i]["episode"] = {"r": round(float(self._ep_return[i]), 6), "l": int(self._ep_length[i]), "t": t}
            self._ep_return[dones] = 0.0
            self._ep_length[dones] = 0
            obs, _ = self.venv.reset(options={"reset_mask": dones})
        self._obs = obs
        return np.array(obs, copy=True), np.asarray(rew, dtype=np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        raise VecEnvError("BatchedVecEnv: the analytic engine does not render (train on single envs of another "
                          "engine for images)")

    def render(self, mode: str | None = None):
        self.get_images()

    # -- attributes and methods: one vector env ----------------------------------------
    def _all(self, indices, what: str) -> list[int]:
        idx = list(self._get_indices(indices))
        if sorted(idx) != list(range(self.num_envs)):
            raise VecEnvError(f"BatchedVecEnv: {what} acts on the one vector env, so on every env at once; "
                              f"got indices {idx}")
        return idx

    def _owner(self, name: str):
        env = self.venv
        while True:
            if name in vars(env) or hasattr(type(env), name):
                return env
            inner = getattr(env, "env", None)
            if inner is None:
                proto = getattr(env, "proto", None)
                if proto is not None and hasattr(proto, name):
                    return proto
                raise AttributeError(f"BatchedVecEnv: no attribute {name!r} on the vector env, its wrappers or its "
                                     f"template env")
            env = inner

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        if attr_name == "render_mode":
            return [None] * len(list(self._get_indices(indices)))
        value = getattr(self._owner(attr_name), attr_name)
        return [value] * len(list(self._get_indices(indices)))

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        self._all(indices, f"set_attr({attr_name!r})")
        setattr(self._owner(attr_name), attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        idx = self._all(indices, f"env_method({method_name!r})")
        out = getattr(self._owner(method_name), method_name)(*method_args, **method_kwargs)
        return [out] * len(idx)

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        """True for ``Monitor`` (its statistics are in the infos) and for a wrapper whose batched form is in
        the stack; False otherwise."""
        from stable_baselines3.common.monitor import Monitor
        found = issubclass(Monitor, wrapper_class) if isinstance(wrapper_class, type) else False
        env = self.venv
        while not found and env is not None:
            found = getattr(env, "single_cls", None) is wrapper_class
            env = getattr(env, "env", None)
        return [found] * len(list(self._get_indices(indices)))


def make_batched_vec_env(env_id: str, env_kwargs: dict, wrapper, n_envs: int, seed: int | None,
                         evaluation: bool = False) -> BatchedVecEnv:
    """The batched training VecEnv: ``gym.make_vec(env_id, n_envs, "vector_entry_point", autoreset_mode="disabled",
    **env_kwargs)``, the recipe's wrappers in batched form, env i seeded ``seed + i`` at the first reset.

    ``evaluation``: the wrappers' training-only episode rules off (:func:`agents.wrappers.apply_wrappers`).

    Raises
    ------
    ValueError or envs.engines.EngineError
        A kwarg the vector env refuses (an engine other than ``analytic``, ...) or a wrapper with no batched form.
    """
    import gymnasium as gym
    import envs  # noqa: F401  (registers the ids)
    from agents.wrappers.vector import apply_vector_wrappers
    kw = dict(env_kwargs)
    kw.setdefault("engine", "analytic")
    venv = gym.make_vec(env_id, num_envs=int(n_envs), vectorization_mode="vector_entry_point",
                        autoreset_mode="disabled", **kw)
    try:
        venv = apply_vector_wrappers(venv, wrapper, evaluation=evaluation)
    except Exception:
        venv.close()
        raise
    out = BatchedVecEnv(venv)
    out.seed(seed)
    return out
