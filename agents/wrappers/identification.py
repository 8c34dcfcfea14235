"""What the agent is told about the plant: :class:`IdentifiedPlant` appends the plant a classical identifier has
chosen to the observation; the network decides the whole action (no prior)."""
from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .priors import BaselinePrior, PriorError

__all__ = ["IdentifiedPlant"]


class IdentifiedPlant(gym.Wrapper):
    """Append the plant scales a baseline's online identification has chosen to the observation.

    ``observation = (raw observation, s − 1)``, ``s`` the plant scales of the candidate the baseline has chosen
    after this observation (``dip-hybrid-adaptive``: masses and lengths of links 1 and 2, each in 0.7-1.1, so
    the appended values lie in [−0.3, 0.1]; :mod:`baselines.adaptive`).  The baseline sees every observation of
    the episode, from its first, and its action is not used: the env gets the network's action (after the
    spec's other wrappers), so an agent with this wrapper and no prior is a pure agent whose input holds the
    identified model.  That is the other way "Over the adaptive baseline" (docs/pure-agents.md) names of giving
    a learned controller the identified plant without the adaptive controller's switching design: as an input,
    where :class:`BaselinePrior` with ``controller_kwargs={"base": "sfc"}`` gives it as the prior's gain.

    The scales are a function of the observations so far, like a history, so :class:`agents.policy.Policy`
    carries the baseline as the state of ``predict`` (:class:`agents.policy.PriorState`, one row per episode),
    as it carries a :class:`BaselinePrior`'s.  It must be the innermost wrapper that touches observations or
    actions (curricula may be inside it), so that it sees the raw observation.

    Parameters
    ----------
    env : gym.Env
        An env of the baseline's task.
    controller : str
        A baseline that identifies the plant: it keeps ``candidates`` (a list of scale dicts) and ``model`` (the
        chosen candidate's index per row), as :class:`baselines.adaptive.AdaptiveController` does.
    controller_kwargs : dict, optional
        Its keyword arguments (``baselines.make``), e.g. ``{"base": "sfc"}``, which skips the switching
        controller's capture prediction the action would need (the identification is the same).
    encoding_std : float, optional
        A fixed scale for the appended values: ``(s − 1) / encoding_std`` is appended, and the entries are declared
        to the training's observation normalization as already scaled (``own_fixed_dims``;
        :mod:`agents.normalization`), so VecNormalize leaves them alone (mean 0, variance 1 in its statistics).
        None (default): ``s − 1``, normalized by its spread over training like every other entry, which on a task
        whose plant is mostly nominal is tiny (a 0.1 step then reaches the network at 4-11 training stds:
        docs/pure-agents.md).  With 0.1, one step of the candidates' grid is one unit.
    """

    #: the Policy carries this wrapper's baseline as predict's state (:class:`agents.policy.PriorState`)
    carries_controller = True
    #: not a prior: the network's action reaches the env unchanged by it (:attr:`PriorWrapper.is_prior`)
    is_prior = False

    def __init__(self, env: gym.Env, controller: str = "dip-hybrid-adaptive", controller_kwargs: dict | None = None,
                 encoding_std: float | None = None):
        super().__init__(env)
        self.kw = self.check_kwargs(controller=controller, controller_kwargs=controller_kwargs,
                                    encoding_std=encoding_std)
        self.controller = self.make_controller(self.kw, env)
        self._table = self.scale_table(self.controller, self.kw["encoding_std"])
        self._n_in = int(env.observation_space.shape[0])
        self.observation_space = self.observation_box(env.observation_space, self._table.shape[1],
                                                      self.kw["encoding_std"])

    @staticmethod
    def observation_box(box, k: int, encoding_std: float | None = None) -> spaces.Box:
        """The observation space with ``k`` scales − 1 appended (each in [−1, 1], over ``encoding_std`` if given)."""
        if not isinstance(box, spaces.Box) or len(box.shape) != 1:
            raise PriorError(f"IdentifiedPlant needs a flat Box observation, got {box}")
        b = 1.0 if encoding_std is None else 1.0 / encoding_std
        return spaces.Box(np.concatenate([box.low, np.full(k, -b, np.float32)]),
                          np.concatenate([box.high, np.full(k, b, np.float32)]), dtype=np.float32)

    @staticmethod
    def check_kwargs(controller: str = "dip-hybrid-adaptive", controller_kwargs: dict | None = None,
                     encoding_std: float | None = None) -> dict:
        """The kwargs checked and completed: ``{"controller", "controller_kwargs", "encoding_std"}``."""
        kw = BaselinePrior.check_kwargs(controller=controller, controller_kwargs=controller_kwargs)
        if encoding_std is not None:
            if isinstance(encoding_std, bool) or not isinstance(encoding_std, (int, float)) or not (
                    np.isfinite(encoding_std) and encoding_std > 0):
                raise PriorError(f"IdentifiedPlant encoding_std must be None or a finite number > 0, "
                                 f"got {encoding_std!r}")
            encoding_std = float(encoding_std)
        return {"controller": kw["controller"], "controller_kwargs": kw["controller_kwargs"],
                "encoding_std": encoding_std}

    @staticmethod
    def appended_dims(n_in: int, k: int, encoding_std: float | None) -> tuple[int, ...]:
        """Indices of the appended values in the wrapped observation when they have a fixed scale, else ()."""
        return tuple(range(n_in, n_in + k)) if encoding_std is not None else ()

    def own_fixed_dims(self) -> tuple[int, ...]:
        """The entries this wrapper scales itself (``encoding_std``), for :func:`agents.normalization.fixed_obs_dims`."""
        return self.appended_dims(self._n_in, self._table.shape[1], self.kw["encoding_std"])

    @staticmethod
    def make_controller(kw: dict, env):
        """The baseline for ``env`` (a single env, or a vector env's prototype); refused by name when it does not
        identify the plant."""
        ctrl = BaselinePrior.make_controller(kw, env)
        if not (hasattr(ctrl, "candidates") and hasattr(ctrl, "model")):
            raise PriorError(f"IdentifiedPlant controller {kw['controller']!r} does not identify the plant (it has no "
                             f"candidate plants and chosen model); use dip-hybrid-adaptive")
        return ctrl

    @staticmethod
    def scale_table(controller, encoding_std: float | None = None) -> np.ndarray:
        """The candidates' scales − 1 (over ``encoding_std`` if given), ``(n_candidates, n_scales)`` float32, the
        scales in the candidates' order."""
        keys = list(controller.candidates[0])
        table = np.array([[c[k] for k in keys] for c in controller.candidates], dtype=np.float64) - 1.0
        if encoding_std is not None:
            table = table / encoding_std
        return table.astype(np.float32)

    @staticmethod
    def n_features(kw: dict) -> int:
        """How many values the wrapper appends for its checked kwargs (the baseline's number of plant scales)."""
        from baselines.adaptive import DEFAULT_SCALES
        scales = kw.get("controller_kwargs", {}).get("scales")
        return len(scales if scales is not None else DEFAULT_SCALES)

    @staticmethod
    def observe(controller, table, obs, start) -> np.ndarray:
        """Observations ``(n, d)`` with the identified scales appended, ``(n, d + k)``: the baseline steps on
        ``obs`` (rows with ``start`` begin an episode) and its chosen candidates' scales are read."""
        obs = np.asarray(obs, np.float32)
        controller.predict(obs, episode_start=np.asarray(start, bool))
        feats = table[np.atleast_1d(np.asarray(controller.model, dtype=np.int64))]
        return np.concatenate([obs, feats], axis=-1).astype(np.float32)

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        return self.observe(self.controller, self._table, obs[None], [True])[0], info

    def step(self, action):
        obs, r, term, trunc, info = self.env.step(action)
        return self.observe(self.controller, self._table, obs[None], [False])[0], r, term, trunc, info
