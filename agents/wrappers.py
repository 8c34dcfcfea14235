"""Wrappers of the agents: observation transforms and priors (applied identically at training time and
inside :class:`agents.policy.Policy`), and training-only reward shaping and start curricula.

Each wrapper's transform is a pure function of one observation (no state), so
the :class:`~agents.policy.Policy` can apply it to the raw env observation that
the evaluation feeds it, exactly as the training env did.  rl-baselines3-zoo
can use them too (``env_wrapper: agents.wrappers.ArmTrackingError``).
"""
from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces


_LQR_P = None


def pendulum_lqr_cost_matrix() -> np.ndarray:
    """P of the LQR cost-to-go xᵀPx of the nominal virtual-link model, x = (θ1 − 90°, θ̇1, θv, θ̇v).

    Nam & Yi eq. 8 linearized at θ3 = 0 (:func:`baselines.design.pendulum_linearization`),
    Q = diag(5°, 60°/s, 10°, 100°/s)⁻², R = (0.2 N·m)⁻² (python-control's ``lqr``).
    From the paper's start under the default disturbance dip-sfc keeps xᵀPx ≤ 0.47 over the last
    10 s (``python -m agents.score --diagnose dip-sfc``).
    Computed once.
    """
    global _LQR_P
    if _LQR_P is None:
        import control
        from baselines.design import pendulum_linearization
        from envs.params import PendulumParams
        A, B = pendulum_linearization(PendulumParams(), 0.0)
        Q = np.diag(1.0 / np.radians([5.0, 60.0, 10.0, 100.0]) ** 2)
        _, P, _ = control.lqr(A, B, Q, np.array([[1.0 / 0.2 ** 2]]))
        _LQR_P = np.asarray(P, dtype=float)
    return _LQR_P


class ArmTrackingError(gym.ObservationWrapper):
    """Append the tracking errors θd − θ and θ̇d − θ̇ to the arm's observation.

    ``TwoLinkArmTracking-v0``'s observation (12 values: θ, θ̇, θd, θ̇d, θ̈d, θp,
    θ̇p) holds the reference and the state separately; a network has to learn
    the difference itself, which at errors well under 1° against a ±57° range
    is hard.  This wrapper appends ``obs[4:6] − obs[0:2]`` and
    ``obs[6:8] − obs[2:4]`` (rad, rad/s), giving 16 values.

    Parameters
    ----------
    env : gym.Env
        A ``TwoLinkArmTracking-v0`` env (12-dimensional observation).
    """

    n_in = 12

    def __init__(self, env: gym.Env):
        super().__init__(env)
        if env.observation_space.shape != (self.n_in,):
            raise ValueError(f"ArmTrackingError needs a {self.n_in}-dim observation, got {env.observation_space.shape}")
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(self.n_in + 4,), dtype=np.float32)

    @staticmethod
    def transform(obs: np.ndarray) -> np.ndarray:
        """The wrapped observation for raw observations of shape (..., 12)."""
        obs = np.asarray(obs, dtype=np.float32)
        err = np.concatenate([obs[..., 4:6] - obs[..., 0:2], obs[..., 6:8] - obs[..., 2:4]], axis=-1)
        return np.concatenate([obs, err], axis=-1).astype(np.float32)

    def observation(self, observation):
        return self.transform(observation)


class PendulumAliveBonus(gym.Wrapper):
    """Training-time reward shaping for ``DoublePendulumBalance-v0``: an alive bonus and a wide quadratic.

    ``r' = r + alive_bonus − w1·(Δθ1 / 10°)² − wv·(1 − cos θv)/(1 − cos 30°) − w_rate·(θ̇1 / 60°/s)²
    − w_wall·(max(0, |Δθ1| − wall_deg) / (10° − wall_deg))² − w_dtau·((τ_t − τ_{t−1}) / τmax)²
    − w_lqr·min(xᵀPx, lqr_cap) − w_action·a²``,
    minus ``fall_penalty`` on the step that terminates the episode, with ``r`` the
    env's reward (its narrow Gaussian, its stop penalty -- raise it with the env's
    ``stop_penalty`` kwarg -- and torque cost unchanged).
    Meant with the env's ``terminate_fall_deg``: the bonus makes every surviving
    step worth more than the zero of a terminated episode, so falling never
    pays (with the env's reward alone, mostly ≤ 0 away from upright,
    terminating would), while the ordering "balanced > off the stop > on the
    stop" of the env's reward is kept: on the stop a step is worth about
    ``alive_bonus − 1``, balanced about ``alive_bonus + 1``.  The quadratic
    terms give a gradient where the env's Gaussian (σ1 = 3°) is flat; the wall term
    (off by default) rises from 0 at ``wall_deg`` to ``w_wall`` on the stop, a dense
    warning before the touch that the stop penalty only charges once it happens.
    The ``w_dtau`` term (off by default) charges step-to-step changes of the applied
    torque: the plain agents balance with a chatter at the 25 Hz Nyquist rate
    (ppo-dip-s0: torque RMS 0.9 N·m, mean |Δτ| 1.1 N·m; dip-sfc needs 0.07 N·m) whose
    reaction kicks the passive link 1 into the stop; the env's torque cost is too
    small to notice it.
    The ``w_lqr`` term (off by default) charges the LQR cost-to-go xᵀPx of the
    virtual-link state x = (θ1 − 90°, θ̇1, θv, θ̇v) (:func:`pendulum_lqr_cost_matrix`,
    Nam & Yi eq. 8 linearized at θ3 = 0, Q = diag(5°, 60°/s, 10°, 100°/s)⁻²,
    R = (0.2 N·m)⁻²).  It sees the passive ankle's unstable mode building up
    long before the stop does: dip-sfc keeps xᵀPx ≤ 0.47, while ppo-dip-s0's is
    above 5 for the 0.3 s before its link 1 hits the stop
    (``python -m agents.score --diagnose --n-seeds 1 dip-sfc ppo-dip-s0``).  Model knowledge in the training
    reward only; the policy stays a plain network.
    The ``w_action`` term charges the square of the action this wrapper receives
    (the network's own output when it is the outermost wrapper): for a residual
    agent (:class:`PendulumStateFeedback`) it keeps the network quiet where the
    prior balances on its own.

    With ``terminate_on_touch``, touching the stop again once link 1 has left it
    ends the episode (with ``fall_penalty``): bouncing off the stop, which early
    policies learn because a touch lasts only a step or two and costs only the
    stop penalty per step, becomes a failure like falling, as in SPEC's success.
    Starting on the stop (the paper's start) is not a failure, nor is a touch in
    the first ``touch_grace_s`` of an episode (recovering from a random start
    may need one; SPEC judges only the last 10 s), nor any touch before this
    env's ``touch_from_step``-th step (a curriculum: first learn to stay up,
    then to stay off the stop; the count is per env instance, so deterministic).

    A training-only wrapper: :class:`agents.policy.Policy` has nothing to apply at
    evaluation time, where the env's own reward and SPEC's success are used.
    """

    EVAL_OFF = {"terminate_on_touch": False}   # apply_wrappers(evaluation=True)

    def __init__(self, env: gym.Env, alive_bonus: float = 2.0, w1: float = 0.5, wv: float = 0.5,
                 w_rate: float = 0.0, fall_penalty: float = 0.0, terminate_on_touch: bool = False,
                 touch_grace_s: float = 0.0, touch_from_step: int = 0, w_wall: float = 0.0,
                 wall_deg: float = 5.0, w_dtau: float = 0.0, w_lqr: float = 0.0, lqr_cap: float = 6.0,
                 w_action: float = 0.0):
        super().__init__(env)
        self.w_action = float(w_action)
        self.w_dtau, self.w_lqr, self.lqr_cap = float(w_dtau), float(w_lqr), float(lqr_cap)
        self._P = pendulum_lqr_cost_matrix() if self.w_lqr else None
        self._tau_prev = 0.0
        if not 0.0 <= float(wall_deg) < 10.0:
            raise ValueError(f"PendulumAliveBonus wall_deg must be in [0, 10) deg, got {wall_deg!r}")
        self.w_wall, self.wall = float(w_wall), np.radians(float(wall_deg))
        self.alive_bonus, self.w1, self.wv = float(alive_bonus), float(w1), float(wv)
        self.w_rate, self.fall_penalty = float(w_rate), float(fall_penalty)
        self.terminate_on_touch = bool(terminate_on_touch)
        self.touch_grace_s, self.touch_from_step = float(touch_grace_s), int(touch_from_step)
        self._left_stop = False
        self._total_steps = 0

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._left_stop = not info["on_stop"]
        self._tau_prev = 0.0
        return obs, info

    def step(self, action):
        obs, r, term, trunc, info = self.env.step(action)
        self._total_steps += 1
        if self.w_action:
            a = np.clip(np.asarray(action, dtype=np.float64).reshape(-1), -1.0, 1.0)
            r -= self.w_action * float(a @ a)
        if self.terminate_on_touch and self._total_steps > self.touch_from_step and info["time"] > self.touch_grace_s:
            if info["on_stop"] and self._left_stop:
                term, trunc = True, False  # a touch after having left the stop ends the episode: a failure
            self._left_stop = self._left_stop or not info["on_stop"]
        d1 = float(info["qpos"][0]) - np.pi / 2
        tv = float(info["theta_v"])
        rate = float(info["qvel"][0])
        r = (r + self.alive_bonus - self.w1 * (d1 / np.radians(10.0)) ** 2
             - self.wv * (1.0 - np.cos(tv)) / (1.0 - np.cos(np.radians(30.0)))
             - self.w_rate * (rate / np.radians(60.0)) ** 2
             - self.w_wall * (max(0.0, abs(d1) - self.wall) / (np.radians(10.0) - self.wall)) ** 2)
        if self.w_lqr:
            from baselines.pendulum import virtual_state
            x = virtual_state(self.env.unwrapped.nominal_params, np.concatenate([info["qpos"], info["qvel"]]))
            r -= self.w_lqr * min(float(x @ self._P @ x), self.lqr_cap)
        if self.w_dtau:
            tau = float(np.asarray(info["torque"], dtype=float).reshape(-1)[0])
            r -= self.w_dtau * ((tau - self._tau_prev) / float(self.env.unwrapped.torque_limit[0])) ** 2
            self._tau_prev = tau
        if term:
            r -= self.fall_penalty
        return obs, float(r), term, trunc, info


class ArmTrackingReward(gym.Wrapper):
    """Training-time reward for ``TwoLinkArmTracking-v0``: two Laplace kernels of the tracking error.

    ``r' = ½·exp(−‖e‖/σ_fine) + ½·exp(−‖e‖/σ_coarse) − c_τ‖a‖²`` with ``e = θd − θ``
    (``info["error"]``, deg), σ_fine = 0.5°, σ_coarse = 10° by default.  The
    env's Gaussian exp(−(‖e‖/σ)²) is flat at zero error (no incentive to go from
    0.5° to 0.1°) and flat far away; a Laplace kernel has a slope at zero, and
    the coarse one keeps a gradient at tens of degrees.  This wrapper replaces
    the env's reward and applies its own ``torque_cost``.

    With ``terminate_deg`` (off by default), a training episode ends as soon as
    ‖e‖ exceeds it: an untrained policy drops the arm and swings it round (errors of
    hundreds of degrees, RMS in the thousands after the angles wind up), and every
    step spent there teaches nothing about tracking.  Every surviving step is
    worth ≥ 0 (less the small torque cost), so leaving the band costs all the
    remaining reward, as touching the stop does in :class:`PendulumAliveBonus`.
    Training-only: nothing to apply at evaluation time, where the env never
    terminates on the error.
    """

    EVAL_OFF = {"terminate_deg": None}   # apply_wrappers(evaluation=True)

    def __init__(self, env: gym.Env, sigma_fine_deg: float = 0.5, sigma_coarse_deg: float = 10.0,
                 torque_cost: float = 0.001, terminate_deg: float | None = None):
        super().__init__(env)
        self.sf, self.sc, self.tc = float(sigma_fine_deg), float(sigma_coarse_deg), float(torque_cost)
        if terminate_deg is not None and not float(terminate_deg) > 0:
            raise ValueError(f"ArmTrackingReward terminate_deg must be > 0 deg or None, got {terminate_deg!r}")
        self.terminate_deg = None if terminate_deg is None else float(terminate_deg)

    def step(self, action):
        obs, r, term, trunc, info = self.env.step(action)
        e = float(np.degrees(np.linalg.norm(info["error"])))
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(-1), -1, 1)
        r = 0.5 * np.exp(-e / self.sf) + 0.5 * np.exp(-e / self.sc) - self.tc * float(a @ a)
        if self.terminate_deg is not None and e > self.terminate_deg:
            term, trunc = True, False
        return obs, float(r), term, trunc, info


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


_ARM = None


def _nominal_arm():
    """The nominal ArmParams, built once (the prior runs at every control step)."""
    global _ARM
    if _ARM is None:
        from envs.params import ArmParams
        _ARM = ArmParams()
    return _ARM


class _PriorWrapper(gym.Wrapper):
    """Common part of the agents' priors: remember the last observation, send the prior plus the action.

    Subclasses define ``transform_action(action, obs, **kw)`` and set ``self.kw``;
    :class:`agents.policy.Policy` calls the same ``transform_action`` at evaluation time.
    """

    needs_obs = True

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


class ArmComputedTorque(_PriorWrapper):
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
        nominal = _nominal_arm()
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
        p = _nominal_arm()
        lim = np.asarray(p.torque_limit, dtype=np.float64)
        obs = np.asarray(obs, dtype=np.float64)
        q, qd, qr, qdr, qddr = obs[..., 0:2], obs[..., 2:4], obs[..., 4:6], obs[..., 6:8], obs[..., 8:10]
        M, N, G = arm_eq40(p, q, qd)
        v = qddr + 2.0 * zeta * omega * (qdr - qd) + omega**2 * (qr - q)
        tau = np.einsum("...ij,...j->...i", M, v) + N + G + np.asarray(p.friction, dtype=np.float64) * qd
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        return np.clip(tau / lim + scale * a, -1.0, 1.0).astype(np.float32)


class PendulumStateFeedback(_PriorWrapper):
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
    def _prior_and_gate(cls, obs, gate):
        from envs.models import virtual_angle
        sfc = cls.controller()
        obs = np.asarray(obs, dtype=np.float64)
        flat = obs.reshape(-1, obs.shape[-1])
        C1, C2, C3 = sfc._C
        vl = np.array([virtual_angle(C1, C2, C3, t3, w3) for t3, w3 in flat[:, [2, 5]].tolist()]).reshape(-1, 2)
        xs = np.empty((len(flat), 4))
        xs[:, 0] = flat[:, 0] - np.pi / 2
        xs[:, 1] = flat[:, 3]
        xs[:, 2] = (flat[:, 1] + vl[:, 0] + np.pi) % (2 * np.pi) - np.pi   # baselines.pendulum._wrap
        xs[:, 3] = flat[:, 4] + vl[:, 1]
        K = sfc.gains(flat[:, 2])                                      # (n, 4)
        prior = -np.matmul(K[:, None, :], xs[:, :, None])[:, 0, 0] / sfc.torque_limit  # dip-sfc's torque
        prior = np.clip(prior, -1.0, 1.0)  # dip-sfc's own saturation, so the residual keeps its authority
        g = np.ones(len(flat))
        if gate is not None:
            P = pendulum_lqr_cost_matrix()
            q = np.matmul(np.matmul(xs[:, None, :], P), xs[:, :, None])[:, 0, 0]   # xᵀPx per row
            g = np.exp(-(q / gate) ** 2)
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


class PendulumStartCurriculum(gym.Wrapper):
    """Training-time curriculum of starts for ``DoublePendulumBalance-v0``: near upright first, then wider.

    Each reset draws θ1 − 90° and θ2 uniformly in ±(r1, r2), the half-ranges
    growing linearly from ``start_deg`` to ``full_deg`` over this env instance's
    first ``ramp_steps`` steps (then ``full_deg``, the env's default random start);
    θ1 is clipped to the ankle stop.  Draws come from the wrapper's own generator,
    seeded by the first ``reset(seed=...)``, so a seeded run repeats exactly.
    A training-only wrapper: :class:`agents.policy.Policy` has nothing to apply.
    """

    def __init__(self, env: gym.Env, start_deg=(2.0, 5.0), full_deg=(10.0, 30.0), ramp_steps: int = 100_000):
        super().__init__(env)
        self.start_deg, self.full_deg = np.asarray(start_deg, float), np.asarray(full_deg, float)
        if self.start_deg.shape != (2,) or self.full_deg.shape != (2,) or np.any(self.start_deg < 0) \
                or np.any(self.full_deg < self.start_deg):
            raise ValueError(f"PendulumStartCurriculum needs 0 <= start_deg <= full_deg, two values each; "
                             f"got {start_deg!r}, {full_deg!r}")
        if int(ramp_steps) < 1:
            raise ValueError(f"PendulumStartCurriculum ramp_steps must be >= 1, got {ramp_steps!r}")
        self.ramp_steps = int(ramp_steps)
        self._steps = 0
        self._rng = np.random.default_rng(0)

    def current_range_deg(self) -> np.ndarray:
        frac = min(1.0, self._steps / self.ramp_steps)
        return self.start_deg + frac * (self.full_deg - self.start_deg)

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        if options and ("qpos" in options or "qvel" in options):
            return self.env.reset(seed=seed, options=options)
        r1, r2 = np.radians(self.current_range_deg())
        lim = self.env.unwrapped.plant_params.ankle_limit
        q = [np.pi / 2 + self._rng.uniform(-min(r1, lim), min(r1, lim)), self._rng.uniform(-r2, r2)]
        return self.env.reset(seed=seed, options=dict(options or {}, qpos=q, qvel=[0.0, 0.0]))

    def step(self, action):
        self._steps += 1
        return self.env.step(action)


#: wrapper name (as written in the hyperparameter files) -> class
WRAPPERS = {
    "agents.wrappers.ArmTrackingError": ArmTrackingError,
    "agents.wrappers.PendulumAliveBonus": PendulumAliveBonus,
    "agents.wrappers.ArmTrackingReward": ArmTrackingReward,
    "agents.wrappers.ActionScale": ActionScale,
    "agents.wrappers.ArmComputedTorque": ArmComputedTorque,
    "agents.wrappers.PendulumStateFeedback": PendulumStateFeedback,
    "agents.wrappers.PendulumStartCurriculum": PendulumStartCurriculum,
}


def get_wrapper(name: str | None):
    """The wrapper class for a name from a hyperparameter file (None: no wrapper)."""
    if name is None:
        return None
    if name not in WRAPPERS:
        raise ValueError(f"unknown env_wrapper {name!r}; valid: {sorted(WRAPPERS)}")
    return WRAPPERS[name]


def normalize_spec(spec) -> list[tuple[str, dict]]:
    """A zoo ``env_wrapper`` value (str, {name: kwargs}, or a list of those) -> [(name, kwargs)]."""
    if spec is None:
        return []
    items = spec if isinstance(spec, list) else [spec]
    out = []
    for item in items:
        if isinstance(item, str):
            out.append((item, {}))
        elif isinstance(item, dict) and len(item) == 1:
            (name, kw), = item.items()
            out.append((name, dict(kw or {})))
        else:
            raise ValueError(f"env_wrapper entries must be a class path or {{path: kwargs}}, got {item!r}")
    for name, _ in out:
        get_wrapper(name)
    return out


def apply_wrappers(env: gym.Env, spec, evaluation: bool = False) -> gym.Env:
    """Wrap ``env`` as the hyperparameter file's ``env_wrapper`` says (in order).

    With ``evaluation=True`` (the periodic evaluation env of a training run), each
    wrapper's training-only episode rules are switched off (its ``EVAL_OFF`` kwargs:
    no termination on a touch of the stop or on a tracking error, no payload-off
    episodes), so the evaluation scores whole episodes of the task itself, as
    :mod:`agents.score` and the evaluation suites do; the reward shaping stays (it
    only feeds the logged mean reward).
    """
    for name, kw in normalize_spec(spec):
        cls = get_wrapper(name)
        if evaluation:
            kw = {**kw, **getattr(cls, "EVAL_OFF", {})}
        env = cls(env, **kw)
    return env


def obs_transforms(spec) -> list:
    """The observation transforms of a wrapper spec, in order (what a Policy applies to raw observations)."""
    return [get_wrapper(n).transform for n, _ in normalize_spec(spec) if hasattr(get_wrapper(n), "transform")]


def action_transforms(spec) -> list:
    """The action transforms of a wrapper spec, outermost wrapper first (what a Policy applies to actions).

    Each is ``f(action, obs)``, ``obs`` being the observation the agent acted on
    after the spec's observation transforms and before normalization; wrappers
    with ``needs_obs`` (:class:`ArmComputedTorque`) use it, the others ignore it.
    """
    out = []
    for n, kw in normalize_spec(spec):
        cls = get_wrapper(n)
        if hasattr(cls, "transform_action"):
            if getattr(cls, "needs_obs", False):
                out.append(lambda a, x, cls=cls, kw=kw: cls.transform_action(a, x, **kw))
            else:
                out.append(lambda a, x, cls=cls, kw=kw: cls.transform_action(a, **kw))
    return out[::-1]  # the outermost wrapper sees the agent's action first


def raw_obs_dim(spec, model_obs_dim: int) -> int:
    """The env's observation size before the spec's observation wrappers."""
    obs_wrappers = [get_wrapper(n) for n, _ in normalize_spec(spec) if hasattr(get_wrapper(n), "transform")]
    return obs_wrappers[0].n_in if obs_wrappers else model_obs_dim


class ArmPayloadMix(gym.Wrapper):
    """Training-time mix of conditions for ``TwoLinkArmTracking-v0``: payload on or off, drawn per episode.

    The wrapped env (payload on, as made) and a second one this wrapper owns, made
    with the same kwargs but ``disturbance=None`` (the bare arm), are switched at each
    reset: the bare arm with probability ``p_off``.  The draws come from the
    wrapper's own generator, seeded by the first ``reset(seed=...)`` (which also
    seeds the second env), so a seeded run repeats exactly.  Both envs have the
    same observation space (without the payload, θp = θ̇p = 0) and action space.
    Residual agents trained with the payload always on learned to compensate a
    reaction that the bare arm does not produce; this mix is meant to make them
    beat the baselines in both conditions.  Must be the first wrapper of the spec
    (it needs the env as ``gym.make`` returned it).  A training-only wrapper:
    :class:`agents.policy.Policy` has nothing to apply.

    Parameters
    ----------
    env : gym.Env
        A ``TwoLinkArmTracking-v0`` env made by ``gym.make`` with its payload on.
    p_off : float
        Probability in [0, 1] of an episode on the bare arm.
    """

    EVAL_OFF = {"p_off": 0.0}   # apply_wrappers(evaluation=True): the task's own payload, always on

    def __init__(self, env: gym.Env, p_off: float = 0.5):
        super().__init__(env)
        u = env.unwrapped
        if getattr(u, "env_id", None) != "TwoLinkArmTracking-v0":
            raise ValueError(f"ArmPayloadMix wraps TwoLinkArmTracking-v0, not {getattr(u, 'env_id', env)!r}")
        if getattr(u, "disturbance", None) is None:
            raise ValueError("ArmPayloadMix needs the env with its payload on (disturbance not None)")
        if env.spec is None:
            raise ValueError("ArmPayloadMix needs an env made by gym.make (it reads env.spec.kwargs)")
        p_off = float(p_off)
        if not 0.0 <= p_off <= 1.0:
            raise ValueError(f"ArmPayloadMix p_off must be in [0, 1], got {p_off!r}")
        self.p_off = p_off
        kw = dict(env.spec.kwargs or {})
        kw["disturbance"] = None
        bare = gym.make(env.spec.id, **kw)
        if bare.observation_space != env.observation_space or bare.action_space != env.action_space:
            raise ValueError("ArmPayloadMix: the bare arm's spaces differ from the payload arm's")
        if not np.isclose(bare.unwrapped.dt, u.dt):
            raise ValueError("ArmPayloadMix: the bare arm's control period differs")
        self._envs = (env, bare)
        self._rng = np.random.default_rng(0)
        self.payload_on = True

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        off = bool(self._rng.random() < self.p_off)
        self.payload_on = not off
        self.env = self._envs[1 if off else 0]
        if seed is not None:  # seed the other env's generator too
            self._envs[0 if off else 1].reset(seed=seed)
        return self.env.reset(seed=seed, options=options)

    def close(self):
        for e in self._envs:
            e.close()


WRAPPERS["agents.wrappers.ArmPayloadMix"] = ArmPayloadMix


class PendulumFineObs(gym.ObservationWrapper):
    """Append saturating, magnified copies of the pendulum's small deviations to its observation.

    ``DoublePendulumBalance-v0``'s observation is (θ1, θ2, θ3, θ̇1, θ̇2, θ̇3) in rad, rad/s.
    VecNormalize scales each entry by its spread over training, which random starts
    (±10°, ±30°) and falls make wide: near upright, where the plain agents fail by a drift of
    1-2° (agents/README.md), the network's inputs differ by a few hundredths.  This wrapper
    appends ``tanh(Δθ1 / 2°)``, ``tanh(θ2 / 4°)``, ``tanh((Δθ1 + θ2) / 4°)`` (link 2 from the
    vertical), ``tanh(θ̇1 / 30°/s)`` and ``tanh(θ̇2 / 60°/s)`` (Δθ1 = θ1 − 90°), giving 11
    values: a gain near upright without a model (no virtual link, no controller).  The
    scales are fixed (the transform is a pure function of one observation, applied by
    :class:`agents.policy.Policy` as in training).

    Parameters
    ----------
    env : gym.Env
        A ``DoublePendulumBalance-v0`` env (6-dimensional observation).
    """

    n_in = 6
    SCALES = np.radians([2.0, 4.0, 4.0, 30.0, 60.0])  # rad, rad, rad, rad/s, rad/s

    def __init__(self, env: gym.Env):
        super().__init__(env)
        if env.observation_space.shape != (self.n_in,):
            raise ValueError(f"PendulumFineObs needs a {self.n_in}-dim observation, got {env.observation_space.shape}")
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(self.n_in + 5,), dtype=np.float32)

    @classmethod
    def transform(cls, obs: np.ndarray) -> np.ndarray:
        """The wrapped observation for raw observations of shape (..., 6)."""
        obs = np.asarray(obs, dtype=np.float32)
        d1 = obs[..., 0:1].astype(np.float64) - np.pi / 2
        t2 = obs[..., 1:2].astype(np.float64)
        dev = np.concatenate([d1, t2, d1 + t2, obs[..., 3:4], obs[..., 4:5]], axis=-1)
        return np.concatenate([obs, np.tanh(dev / cls.SCALES).astype(np.float32)], axis=-1).astype(np.float32)

    def observation(self, observation):
        return self.transform(observation)


WRAPPERS["agents.wrappers.PendulumFineObs"] = PendulumFineObs


class ArmFineError(gym.ObservationWrapper):
    """Append saturating, magnified tracking errors to the arm's observation (after :class:`ArmTrackingError`).

    VecNormalize's running statistics keep the spread of the whole training, and an
    early policy's errors of tens of degrees make it wide, so errors of 0.1° reach the
    network as a few thousandths.  This wrapper appends ``tanh(e / 0.5°)`` and
    ``tanh(ė / 10°/s)`` for both joints (e = θd − θ: entries 12-15 that
    :class:`ArmTrackingError` appended), giving 20 values.  A pure function of one
    observation with fixed scales, applied by :class:`agents.policy.Policy` as in training.

    Parameters
    ----------
    env : gym.Env
        A ``TwoLinkArmTracking-v0`` env wrapped by :class:`ArmTrackingError` (16 values).
    """

    n_in = 16
    SCALES = np.radians([0.5, 0.5, 10.0, 10.0])  # rad, rad, rad/s, rad/s

    def __init__(self, env: gym.Env):
        super().__init__(env)
        if env.observation_space.shape != (self.n_in,):
            raise ValueError(f"ArmFineError needs the {self.n_in}-dim observation of ArmTrackingError, "
                             f"got {env.observation_space.shape}")
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(self.n_in + 4,), dtype=np.float32)

    @classmethod
    def transform(cls, obs: np.ndarray) -> np.ndarray:
        """The wrapped observation for observations of shape (..., 16)."""
        obs = np.asarray(obs, dtype=np.float32)
        fine = np.tanh(obs[..., 12:16].astype(np.float64) / cls.SCALES).astype(np.float32)
        return np.concatenate([obs, fine], axis=-1).astype(np.float32)

    def observation(self, observation):
        return self.transform(observation)


WRAPPERS["agents.wrappers.ArmFineError"] = ArmFineError
