"""What the agent's action becomes: a scale (:class:`ActionScale`) and the model priors the network adds a
residual to (:class:`ArmComputedTorque`, :class:`PendulumStateFeedback`); :class:`agents.policy.Policy` applies the
same ``transform_action`` at evaluation time."""
from __future__ import annotations

import gymnasium as gym
import numpy as np

from .nominal import nominal_arm, pendulum_lqr_cost_matrix

__all__ = ["ActionScale", "PriorWrapper", "ArmComputedTorque", "PendulumStateFeedback", "BaselinePrior",
           "PriorError"]


class PriorError(ValueError):
    """Bad kwargs of a prior wrapper, or an env it cannot take."""


class ActionScale(gym.ActionWrapper):
    """The agent's own output range: env action = ``scale`` × agent action (both in [−1, 1]).

    ``DoublePendulumBalance-v0`` allows ±2 N·m, but balancing needs about 0.1 N·m
    (the paper's state feedback: RMS 0.07 N·m once upright, peak 0.82 N·m from
    the paper's start, measured at 50 Hz).  With the full range, early policies
    learn bang-bang torques whose reaction kicks the passive link 1 from −2° to
    the stop within 40 ms and bounce on it.  Scaling the output (0.5: ±1 N·m) is
    part of the agent, so :class:`agents.policy.Policy` applies it too
    (:meth:`transform_action`).
    """

    def __init__(self, env: gym.Env, scale: float = 0.5):
        super().__init__(env)
        if not 0 < float(scale) <= 1:
            raise ValueError(f"ActionScale scale must be in (0, 1], got {scale!r}")
        self.scale = float(scale)

    @staticmethod
    def transform_action(action: np.ndarray, scale: float = 0.5) -> np.ndarray:
        return (np.clip(np.asarray(action, dtype=np.float32), -1.0, 1.0) * np.float32(scale)).astype(np.float32)

    def action(self, action):
        return self.transform_action(action, self.scale)


class PriorWrapper(gym.Wrapper):
    """Common part of the agents' priors: remember the last observation, send the prior plus the action.

    Subclasses define ``transform_action(action, obs, **kw)`` and set ``self.kw``;
    :class:`agents.policy.Policy` calls the same ``transform_action`` at evaluation time.
    """

    needs_obs = True
    #: a controller inside the agent, the network adding a residual (the one definition of a prior: the
    #: leaderboard's "residual" family, train.export's default group, tests/test_agents.py read it)
    is_prior = True

    def __init__(self, env: gym.Env):
        super().__init__(env)
        self._obs = None

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._obs = obs
        return obs, info

    def step(self, action):
        if self._obs is None:
            raise RuntimeError(f"{type(self).__name__}: step() before reset()")
        obs, r, term, trunc, info = self.env.step(self.transform_action(action, self._obs, **self.kw))
        self._obs = obs
        return obs, r, term, trunc, info


class ArmComputedTorque(PriorWrapper):
    """A computed-torque prior inside the agent for ``TwoLinkArmTracking-v0``; the network adds a residual.

    ``τ = M(θ)(θ̈d + 2ζω ė + ω² e) + N(θ, θ̇) + G(θ) + F θ̇ + scale · a · τmax`` with
    ``e = θd − θ`` from the observation, M, N, G of Han & Hong eq. (40) on the
    *nominal* arm (no payload: :func:`envs.models.arm_eq40`), F the nominal
    viscous friction, τmax the torque limit and ``a`` the network's action in
    [−1, 1]; the env receives ``clip(τ / τmax, −1, 1)``.  This is residual
    reinforcement learning (Johannink et al. 2019; Silver et al. 2018): the
    prior is a fixed, model-based PD (natural frequency ``omega`` rad/s, damping
    ``zeta``; ``omega=0`` leaves the pure feed-forward ``M θ̈d + N + G + F θ̇``),
    the network learns what it misses -- chiefly the payload's reaction, which
    the nominal model does not know but the observation (θp, θ̇p) shows.

    It is part of the agent, not of the env: :class:`agents.policy.Policy` applies
    :meth:`transform_action` to the network's action with the observation it
    acted on, so an evaluation feeds the agent the env's raw observation and
    action space like any controller.  It uses the first 12 entries of the
    observation it sees (:class:`ArmTrackingError` only appends).
    Measured without a network (``a = 0``), payload on, 100 Hz, ω = 80 rad/s:
    RMS error 0.03° / 0.17° (joints 1 / 2).

    Parameters
    ----------
    env : gym.Env
        A ``TwoLinkArmTracking-v0`` env (or one wrapped by observation appenders).
    omega, zeta : float
        The prior's PD natural frequency (rad/s, ≥ 0) and damping ratio (> 0).
    scale : float
        The residual's range as a fraction of the torque limit, in (0, 1].
    """


    def __init__(self, env: gym.Env, omega: float = 80.0, zeta: float = 0.9, scale: float = 0.1):
        super().__init__(env)
        self.kw = self.check_kwargs(omega=omega, zeta=zeta, scale=scale)
        u = env.unwrapped
        if getattr(u, "env_id", None) != "TwoLinkArmTracking-v0":
            raise ValueError(f"ArmComputedTorque wraps TwoLinkArmTracking-v0, not {getattr(u, 'env_id', env)!r}")
        nominal = nominal_arm()
        if not np.allclose(u.torque_limit, nominal.torque_limit):
            raise ValueError(f"ArmComputedTorque assumes the nominal torque limits {nominal.torque_limit}, "
                             f"the env has {tuple(u.torque_limit)}")

    @staticmethod
    def check_kwargs(omega: float = 80.0, zeta: float = 0.9, scale: float = 0.1) -> dict:
        omega, zeta, scale = float(omega), float(zeta), float(scale)
        if not (np.isfinite(omega) and omega >= 0):
            raise ValueError(f"ArmComputedTorque omega must be >= 0 rad/s, got {omega!r}")
        if not (np.isfinite(zeta) and zeta > 0):
            raise ValueError(f"ArmComputedTorque zeta must be > 0, got {zeta!r}")
        if not 0 < scale <= 1:
            raise ValueError(f"ArmComputedTorque scale must be in (0, 1], got {scale!r}")
        return {"omega": omega, "zeta": zeta, "scale": scale}

    @staticmethod
    def transform_action(action: np.ndarray, obs: np.ndarray, omega: float = 80.0, zeta: float = 0.9,
                         scale: float = 0.1) -> np.ndarray:
        """Env action(s) for network action(s) ``(..., 2)`` and observation(s) ``(..., ≥12)``."""
        from envs.models import arm_eq40
        p = nominal_arm()
        lim = np.asarray(p.torque_limit, dtype=np.float64)
        obs = np.asarray(obs, dtype=np.float64)
        q, qd, qr, qdr, qddr = obs[..., 0:2], obs[..., 2:4], obs[..., 4:6], obs[..., 6:8], obs[..., 8:10]
        M, N, G = arm_eq40(p, q, qd)
        v = qddr + 2.0 * zeta * omega * (qdr - qd) + omega**2 * (qr - q)
        tau = np.einsum("...ij,...j->...i", M, v) + N + G + np.asarray(p.friction, dtype=np.float64) * qd
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        return np.clip(tau / lim + scale * a, -1.0, 1.0).astype(np.float32)


class PendulumStateFeedback(PriorWrapper):
    """Nam & Yi's state feedback inside the agent for ``DoublePendulumBalance-v0``; the network adds a residual.

    ``τ2 = sat(−k(θ3)·x) + scale · a · τmax`` with x = (θ1 − 90°, θ̇1, θv, θ̇v), sat the
    torque limit (dip-sfc's own saturation, so a residual of ``scale`` = 1 can
    cancel a saturated prior), and k the
    paper's pole-placement gain (eqs. 8, 10, 11; all poles at −7.5, the gain
    table of :class:`baselines.pendulum.StateFeedback`, i.e. ``dip-sfc``) on the
    nominal model; the env receives ``clip(τ2 / τmax, −1, 1)``.  With ``gate`` = V0
    the prior is faded by ``exp(−(xᵀPx / V0)²)`` (P: :func:`pendulum_lqr_cost_matrix`),
    so it acts inside its basin near upright and leaves the network alone far
    from it, where dip-sfc's saturated first kick (at 50 Hz) loses link 2 from
    most random starts.  With ``blend`` the network's share is faded by ``1 − gate``
    too: ``τ2 = g·sat(−k x) + (1 − g)·scale·a·τmax`` -- a smooth hand-over, the
    structure of the paper's switching controller with the network in the place of
    its fuzzy recovery stage.  Residual
    reinforcement learning: the paper's switching controller puts a fuzzy
    reference in front of the same state feedback to recover from starts the
    state feedback alone does not (7/50 random starts); here a network learns
    that part instead.  Part of the agent: :class:`agents.policy.Policy` applies
    :meth:`transform_action`.

    Parameters
    ----------
    env : gym.Env
        A ``DoublePendulumBalance-v0`` env with the nominal torque limit (2 N·m).
    scale : float
        The residual's range as a fraction of the torque limit, in (0, 2]: with 2
        the network can turn a saturated prior into any torque.
    """

    _sfc = None

    def __init__(self, env: gym.Env, scale: float = 0.5, gate: float | None = None, blend: bool = False):
        super().__init__(env)
        self.kw = self.check_kwargs(scale=scale, gate=gate, blend=blend)
        u = env.unwrapped
        if getattr(u, "env_id", None) != "DoublePendulumBalance-v0":
            raise ValueError(f"PendulumStateFeedback wraps DoublePendulumBalance-v0, not {getattr(u, 'env_id', env)!r}")
        from envs.params import PendulumParams
        if not np.allclose(u.torque_limit, PendulumParams().torque_limit):
            raise ValueError(f"PendulumStateFeedback assumes the nominal torque limit {PendulumParams().torque_limit}, "
                             f"the env has {tuple(u.torque_limit)}")

    @staticmethod
    def check_kwargs(scale: float = 0.5, gate: float | None = None, blend: bool = False) -> dict:
        scale = float(scale)
        if not 0 < scale <= 2:
            raise ValueError(f"PendulumStateFeedback scale must be in (0, 2], got {scale!r}")
        if gate is not None and not (np.isfinite(float(gate)) and float(gate) > 0):
            raise ValueError(f"PendulumStateFeedback gate must be None or > 0, got {gate!r}")
        if blend and gate is None:
            raise ValueError("PendulumStateFeedback blend=True needs a gate")
        return {"scale": scale, "gate": None if gate is None else float(gate), "blend": bool(blend)}

    @classmethod
    def controller(cls):
        """The (stateless) nominal ``dip-sfc`` controller, built once."""
        if cls._sfc is None:
            from baselines.pendulum import StateFeedback
            from envs.params import PendulumParams
            p = PendulumParams()
            cls._sfc = StateFeedback(p, p.torque_limit[0])
        return cls._sfc

    @classmethod
    def prior(cls, obs: np.ndarray, gate: float | None = None) -> np.ndarray:
        """The prior's share of the env action, ``g·sat(−k x)/τmax``, shape ``(..., 1)`` (float64).

        Vectorised over the batch (the gain table by ``np.interp`` on arrays, the
        products by stacked ``matmul``); θ2n, θ̇2n per row by the scalar
        :func:`envs.models.virtual_angle` (numpy's ``arctan2`` rounds differently
        from ``math.atan2``).  Equal to the per-row computation it replaced
        (``virtual_state`` and ``StateFeedback.gain`` per row): tests/test_speed_equivalence.py.
        """
        return cls._prior_and_gate(obs, gate)[0]

    @classmethod
    def states(cls, obs) -> np.ndarray:
        """The nominal model's virtual-link state x = (θ1 − 90°, θ̇1, θv, θ̇v) of each observation, ``(n, 4)``
        (float64; observations ``(..., ≥6)`` flattened to rows)."""
        from envs.models import virtual_angle
        C1, C2, C3 = cls.controller()._C
        obs = np.asarray(obs, dtype=np.float64)
        flat = obs.reshape(-1, obs.shape[-1])
        vl = np.array([virtual_angle(C1, C2, C3, t3, w3) for t3, w3 in flat[:, [2, 5]].tolist()]).reshape(-1, 2)
        xs = np.empty((len(flat), 4))
        xs[:, 0] = flat[:, 0] - np.pi / 2
        xs[:, 1] = flat[:, 3]
        xs[:, 2] = (flat[:, 1] + vl[:, 0] + np.pi) % (2 * np.pi) - np.pi   # baselines.pendulum._wrap
        xs[:, 3] = flat[:, 4] + vl[:, 1]
        return xs

    @staticmethod
    def gate_of_states(xs, gate: float | None) -> np.ndarray:
        """The gate ``exp(−(xᵀPx / V0)²)`` of each state row ``(n, 4)``, ``(n,)``; ones for ``gate`` None."""
        if gate is None:
            return np.ones(len(xs))
        P = pendulum_lqr_cost_matrix()
        q = np.matmul(np.matmul(xs[:, None, :], P), xs[:, :, None])[:, 0, 0]   # xᵀPx per row
        return np.exp(-(q / gate) ** 2)

    @classmethod
    def _prior_and_gate(cls, obs, gate):
        sfc = cls.controller()
        obs = np.asarray(obs, dtype=np.float64)
        flat = obs.reshape(-1, obs.shape[-1])
        xs = cls.states(flat)
        K = sfc.gains(flat[:, 2])                                      # (n, 4)
        prior = -np.matmul(K[:, None, :], xs[:, :, None])[:, 0, 0] / sfc.torque_limit  # dip-sfc's torque
        prior = np.clip(prior, -1.0, 1.0)  # dip-sfc's own saturation, so the residual keeps its authority
        g = cls.gate_of_states(xs, gate)
        return (prior * g).reshape(obs.shape[:-1] + (1,)), g

    @classmethod
    def transform_action(cls, action: np.ndarray, obs: np.ndarray, scale: float = 0.5,
                         gate: float | None = None, blend: bool = False) -> np.ndarray:
        """Env action(s) for network action(s) ``(..., 1)`` and observation(s) ``(..., 6)``."""
        obs = np.asarray(obs, dtype=np.float64)
        prior, g = cls._prior_and_gate(obs, gate)
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        if blend:  # hand-over: the network's share fades where the prior's grows
            a = a * (1.0 - g).reshape(obs.shape[:-1] + (1,))
        return np.clip(prior + scale * a, -1.0, 1.0).astype(np.float32)


class BaselinePrior(gym.Wrapper):
    """A classical baseline of :mod:`baselines` inside the agent, with its state; the network adds a residual.

    ``env action = clip(b + scale · a, −1, 1)``, ``b`` the baseline's action on the env's raw observation
    (``baselines.make(controller, env)``: it reads the *nominal* model and the control period from the env,
    never the randomized plant) and ``a`` the network's action clipped to [−1, 1].  Unlike the stateless
    priors above (:class:`PendulumStateFeedback`: a fixed gain), the baseline keeps a state across the
    episode: ``dip-hybrid-adaptive``'s bank of 625 candidate plants and its filtered fit errors, its choice,
    its switching mode.  That is the point of this prior: on the pendulum four of the six length errors need
    a controller that identifies the plant (docs/pure-agents.md, "Why lengths"), which a memoryless gain
    cannot do and the adaptive baseline does; the network is left what the baseline lacks (the delay, the
    lag, the disturbance's larger amplitudes).

    The baseline sees every observation of the episode, from its first (``episode_start`` at the first step
    after a reset), in its batch form with one row here, with one row per env in the batched form
    (:class:`agents.wrappers.vector.VectorBaselinePrior`), and with one row per evaluated episode in
    :class:`agents.policy.Policy`, which carries the baseline as the ``state`` of ``predict`` (its rows are
    the episodes of the batch; the baselines' batch form is row for row their scalar form,
    tests/test_baselines_batched.py).  It must be the innermost wrapper that touches observations or
    actions (only curricula, which change the env's draws, may be inside it), so that it sees the raw
    observation and sends the env the final action.

    Parameters
    ----------
    env : gym.Env
        An env of the baseline's task.
    controller : str
        A baseline name of :func:`baselines.names` for the env's task.
    scale : float
        The residual's range as a fraction of the torque limit, in (0, 2] (2: the network can turn any
        baseline action into any other).
    controller_kwargs : dict, optional
        Keyword arguments of the baseline (``baselines.make(controller, env, **controller_kwargs)``), e.g.
        ``{"base": "sfc"}``: dip-hybrid-adaptive's identification with the state feedback designed on the
        chosen candidate in the place of the switching controller.  Refused by name when the baseline does
        not take them.
    gate, blend : float or None, bool
        Pendulum only: :class:`PendulumStateFeedback`'s gate and hand-over, around this baseline.  With
        ``gate`` = V0 the baseline's action, saturated to [−1, 1], is faded by ``g = exp(−(xᵀPx / V0)²)``
        (x the nominal model's virtual-link state of the observation, :meth:`PendulumStateFeedback.states`),
        and with ``blend`` the network's share by ``1 − g`` too: ``clip(g·sat(b) + (1 − g)·scale·a, −1,
        1)``.  ``controller="dip-sfc"`` with a gate is :class:`PendulumStateFeedback` with the same
        kwargs (tests/test_baseline_prior.py).  ``floor`` (with ``blend``; default 0) keeps that share of the
        network's authority where the gate is 1: its share is ``floor + (1 − floor)(1 − g)``, so near upright the
        network can still add up to ``floor·scale`` of the torque limit to the gain.  The baseline sees every
        observation, in the gate or not, so
        a controller that identifies the plant keeps identifying it while the network acts.  Without a gate
        the baseline's action is not saturated first (``clip(b + scale·a, −1, 1)``: the
        ppo-res-adaptive recipes' form).
    feedforward : [c0, c1] or None
        Pendulum only, NOT the papers' (they have no model of the disturbance): ``(c0 θ3 + c1 θ̇3) / τmax`` added to
        the baseline's action before the gate's saturation (N·m per rad and per rad/s of the disturbance link,
        τmax the nominal torque limit), an internal model of the periodic disturbance.  Designed with
        :func:`eval.tools.disturbance_margins.rejection_feedforward` it makes the nominal gain's loop reject the
        disturbance at one frequency (docs/pure-agents.md, "Why the residuals and the classical controllers lose
        the 1 Hz disturbance").  None (default): no feedforward, the action as before.
        ``{"adaptive": {window_s, min_amplitude_deg, min_hz, max_hz}}`` (any of the options, defaults of
        :data:`baselines.disturbance_ff.ADAPTIVE_DEFAULTS`; ``{"adaptive": {}}`` all defaults): the same term with
        (c0, c1) = :func:`~baselines.disturbance_ff.rejection_feedforward` at the disturbance's frequency as
        estimated online per episode from the observed θ3, θ̇3 (:class:`baselines.disturbance_ff.AdaptiveFeedforward`,
        built around the baseline by :meth:`make_controller`, so that this wrapper, the vector one and the Policy
        all have it; 0 until its window is full or while θ3 stays small).  :meth:`check_kwargs` returns its options
        completed, the manifest's record.
    """

    #: the Policy carries this wrapper's baseline as predict's state (:class:`agents.policy.PriorState`)
    carries_controller = True
    #: a controller inside the agent (:attr:`PriorWrapper.is_prior`)
    is_prior = True

    def __init__(self, env: gym.Env, controller: str = "dip-hybrid-adaptive", scale: float = 0.5,
                 controller_kwargs: dict | None = None, gate: float | None = None, blend: bool = False,
                 floor: float = 0.0, feedforward=None):
        super().__init__(env)
        self.kw = self.check_kwargs(controller=controller, scale=scale, controller_kwargs=controller_kwargs,
                                    gate=gate, blend=blend, floor=floor, feedforward=feedforward)
        self.controller = self.make_controller(self.kw, env)
        self._obs = None
        self._start = True

    @staticmethod
    def check_kwargs(controller: str = "dip-hybrid-adaptive", scale: float = 0.5,
                     controller_kwargs: dict | None = None, gate: float | None = None,
                     blend: bool = False, floor: float = 0.0, feedforward=None) -> dict:
        """The kwargs checked and completed: ``{"controller", "scale", "controller_kwargs", "gate", "blend",
        "floor", "feedforward"}`` (``feedforward``: None, [c0, c1] as floats, or {"adaptive": its options completed})."""
        import baselines
        if not isinstance(controller, str) or controller not in baselines.names():
            raise PriorError(f"BaselinePrior controller must be a baseline name, one of {baselines.names()}; "
                             f"got {controller!r}")
        if isinstance(scale, bool) or not isinstance(scale, (int, float, np.integer, np.floating)) \
                or not (np.isfinite(float(scale)) and 0 < float(scale) <= 2):
            raise PriorError(f"BaselinePrior scale must be in (0, 2], got {scale!r}")
        if controller_kwargs is None:
            controller_kwargs = {}
        if not isinstance(controller_kwargs, dict) or not all(isinstance(k, str) for k in controller_kwargs):
            raise PriorError(f"BaselinePrior controller_kwargs must be a mapping of keyword names to values, "
                             f"got {controller_kwargs!r}")
        if gate is not None and (isinstance(gate, bool) or not isinstance(gate, (int, float, np.integer, np.floating))
                                 or not (np.isfinite(float(gate)) and float(gate) > 0)):
            raise PriorError(f"BaselinePrior gate must be None or a number > 0, got {gate!r}")
        if not isinstance(blend, (bool, np.bool_)):
            raise PriorError(f"BaselinePrior blend must be true or false, got {blend!r}")
        if blend and gate is None:
            raise PriorError("BaselinePrior blend=True needs a gate")
        if isinstance(floor, bool) or not isinstance(floor, (int, float, np.integer, np.floating)) \
                or not (0.0 <= float(floor) < 1.0):
            raise PriorError(f"BaselinePrior floor must be in [0, 1), got {floor!r}")
        if float(floor) > 0 and not blend:
            raise PriorError("BaselinePrior floor > 0 needs blend=True (it bounds the hand-over's fade)")
        if gate is not None and baselines.env_id_of(controller) != "DoublePendulumBalance-v0":
            raise PriorError(f"BaselinePrior gate is the pendulum's (xᵀPx near upright); {controller!r} runs on "
                             f"{baselines.env_id_of(controller)}")
        if feedforward is not None:
            if baselines.env_id_of(controller) != "DoublePendulumBalance-v0":
                raise PriorError(f"BaselinePrior feedforward is of the pendulum's disturbance link θ3; {controller!r} "
                                 f"runs on {baselines.env_id_of(controller)}")
            if isinstance(feedforward, dict):
                feedforward = {"adaptive": BaselinePrior.check_adaptive(feedforward)}
            else:
                ok = isinstance(feedforward, (list, tuple)) and len(feedforward) == 2 and all(
                    not isinstance(c, bool) and isinstance(c, (int, float, np.integer, np.floating))
                    and np.isfinite(float(c)) for c in feedforward)
                if not ok:
                    raise PriorError(f"BaselinePrior feedforward must be None or [c0 N·m/rad, c1 N·m·s/rad], two finite "
                                     f"numbers, or {{adaptive: {{options}}}}; got {feedforward!r}")
                feedforward = [float(feedforward[0]), float(feedforward[1])]
        return {"controller": controller, "scale": float(scale), "controller_kwargs": dict(controller_kwargs),
                "gate": None if gate is None else float(gate), "blend": bool(blend), "floor": float(floor),
                "feedforward": feedforward}

    @staticmethod
    def check_adaptive(feedforward: dict) -> dict:
        """The options of ``feedforward={"adaptive": {...}}`` checked and completed
        (:func:`baselines.disturbance_ff.check_adaptive_options`), refused by name with :class:`PriorError`."""
        from baselines.disturbance_ff import ADAPTIVE_DEFAULTS, DisturbanceModelError, check_adaptive_options
        if set(feedforward) != {"adaptive"}:
            raise PriorError(f"BaselinePrior feedforward as a mapping takes the one key 'adaptive' (its options "
                             f"{sorted(ADAPTIVE_DEFAULTS)}), got the key(s) {sorted(map(str, feedforward))}")
        try:
            return check_adaptive_options(feedforward["adaptive"])
        except DisturbanceModelError as e:
            raise PriorError(f"BaselinePrior feedforward: {e}") from e

    @staticmethod
    def make_controller(kw: dict, env):
        """The baseline of the checked kwargs ``kw`` (:meth:`check_kwargs`) for ``env`` (a single env, or a vector
        env's prototype), refused by name when it runs on another task or does not take its kwargs."""
        import baselines
        name = kw["controller"]
        u = getattr(env, "unwrapped", env)
        if baselines.env_id_of(name) != getattr(u, "env_id", None):
            raise PriorError(f"BaselinePrior controller {name!r} runs on {baselines.env_id_of(name)}, not on "
                             f"{getattr(u, 'env_id', env)!r}")
        try:
            ctrl = baselines.make(name, u, **kw.get("controller_kwargs", {}))
        except (TypeError, ValueError) as e:
            raise PriorError(f"BaselinePrior controller_kwargs {kw.get('controller_kwargs')!r} of {name!r}: {e}") from e
        ff = kw.get("feedforward")
        if isinstance(ff, dict):   # the adaptive feedforward: a state per row, so a wrapper of the baseline
            from baselines.disturbance_ff import AdaptiveFeedforward, DisturbanceModelError
            try:
                ctrl = AdaptiveFeedforward(ctrl, u.nominal_params, u.dt,
                                           float(PendulumStateFeedback.controller().torque_limit), **ff["adaptive"])
            except DisturbanceModelError as e:
                raise PriorError(f"BaselinePrior feedforward: {e}") from e
        return ctrl

    @staticmethod
    def combine(prior: np.ndarray, action: np.ndarray, scale: float, obs: np.ndarray | None = None,
                gate: float | None = None, blend: bool = False, floor: float = 0.0, feedforward=None) -> np.ndarray:
        """The env action(s) for the baseline's action(s) ``prior`` and the network's ``action``, both ``(..., n_a)``;
        with a ``gate`` or a ``feedforward``, the raw observation(s) ``obs`` the baseline acted on (class docstring)."""
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        b = np.asarray(prior, dtype=np.float64)
        if feedforward is not None and not isinstance(feedforward, dict):   # the adaptive one is the controller's
            if obs is None:
                raise ValueError("BaselinePrior.combine with a feedforward needs the observation")
            o = np.asarray(obs, dtype=np.float64)
            tau_max = float(PendulumStateFeedback.controller().torque_limit)
            b = b + ((feedforward[0] * o[..., 2] + feedforward[1] * o[..., 5]) / tau_max)[..., None]
        if gate is not None:
            if obs is None:
                raise ValueError("BaselinePrior.combine with a gate needs the observation")
            obs = np.asarray(obs, dtype=np.float64)
            g = PendulumStateFeedback.gate_of_states(PendulumStateFeedback.states(obs), gate)
            g = g.reshape(obs.shape[:-1] + (1,))
            b = np.clip(b, -1.0, 1.0) * g
            if blend:
                a = a * (1.0 - g) if floor == 0 else a * (floor + (1.0 - floor) * (1.0 - g))
        return np.clip(b + float(scale) * a, -1.0, 1.0).astype(np.float32)

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._obs, self._start = obs, True
        return obs, info

    def step(self, action):
        if self._obs is None:
            raise RuntimeError("BaselinePrior: step() before reset()")
        prior, _ = self.controller.predict(np.asarray(self._obs, np.float32)[None], episode_start=np.array([self._start]))
        self._start = False
        kw = self.kw
        obs, r, term, trunc, info = self.env.step(
            self.combine(prior[0], action, kw["scale"], self._obs, kw["gate"], kw["blend"], kw["floor"],
                         kw["feedforward"]))
        self._obs = obs
        return obs, r, term, trunc, info
