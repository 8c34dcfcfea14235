"""Reward shaping (training only; the evaluation scores the task itself): the pendulum's alive bonus and the arm's
tracking reward."""
from __future__ import annotations

import gymnasium as gym
import numpy as np

from .nominal import pendulum_lqr_cost_matrix

__all__ = ["PENDULUM_BONUS_TERMS", "pendulum_bonus_terms", "pendulum_bonus_sum", "PendulumAliveBonus",
           "ArmTrackingReward", "check_terminate_deg"]

#: the terms of :class:`PendulumAliveBonus`'s reward, in the order they are added (that order fixes the rounding):
#: the env's own reward, the action charge, the alive bonus, the quadratic terms, the fall penalty
PENDULUM_BONUS_TERMS = ("env", "w_action", "alive", "w1", "wv", "w_rate", "w_wall", "w_lqr", "w_dtau", "fall")

_STOP_RAD = np.radians(10.0)             # rad: the ankle stop's |Δθ1| of the nominal plant, the w1 and wall scale
_WV_SCALE = 1.0 - np.cos(np.radians(30.0))   # 1 − cos 30°: the wv term is 1 at |θv| = 30°
_RATE_SCALE = np.radians(60.0)           # rad/s: the w_rate term is 1 at |θ̇1| = 60°/s


def pendulum_bonus_terms(p, r_env, action, d1, theta_v, rate, xpx, tau, tau_prev, torque_limit, term) -> dict:
    """Each term of :class:`PendulumAliveBonus`'s reward for one step (one env) or a batch (arrays, one row per env).

    The one place of the wrapper's arithmetic: :meth:`PendulumAliveBonus.step`,
    :class:`agents.wrappers.vector.VectorPendulumAliveBonus` and ``python -m train.reward_terms`` call it,
    and :func:`pendulum_bonus_sum` adds the terms up in the wrapper's order.

    Parameters
    ----------
    p : PendulumAliveBonus
        The weights and constants (``alive_bonus``, ``w1``, ``wv``, ``w_rate``, ``w_wall``, ``wall`` (rad),
        ``w_lqr``, ``lqr_cap``, ``w_dtau``, ``w_action``, ``fall_penalty``).
    r_env : float or (n,) array
        The env's own reward.
    action : (d,) or (n, d) array
        The action the wrapper received (clipped to [−1, 1] here); read only when ``w_action`` is set.
    d1, theta_v, rate : float or (n,) arrays
        θ1 − 90° (rad), the virtual link's θv (rad), θ̇1 (rad/s) after the step.
    xpx : float, (n,) array or None
        The LQR cost-to-go xᵀPx of the step's virtual-link state; read only when ``w_lqr`` is set.
    tau, tau_prev, torque_limit : floats or (n,) arrays
        The applied torque of this step and of the last one, and the torque limit (N·m); read only when
        ``w_dtau`` is set.
    term : bool or (n,) bool array
        The step ends the episode (a fall, or a touch under ``terminate_on_touch``): ``fall_penalty`` is charged.

    Returns
    -------
    dict
        :data:`PENDULUM_BONUS_TERMS` -> the signed contribution to the reward (a penalty is ≤ 0); a term whose
        weight is 0 is 0.0.
    """
    zero = 0.0 * np.asarray(r_env, dtype=np.float64)
    out = {"env": r_env, "w_action": zero, "alive": p.alive_bonus,
           "w1": -(p.w1 * (d1 / _STOP_RAD) ** 2),
           "wv": -(p.wv * (1.0 - np.cos(theta_v)) / _WV_SCALE),
           "w_rate": -(p.w_rate * (rate / _RATE_SCALE) ** 2),
           "w_wall": -(p.w_wall * (np.maximum(0.0, np.abs(d1) - p.wall) / (_STOP_RAD - p.wall)) ** 2),
           "w_lqr": zero, "w_dtau": zero, "fall": -(p.fall_penalty * np.asarray(term, dtype=np.float64))}
    if p.w_action:
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        a = a.reshape(a.shape[:-1] + (-1,)) if a.ndim > 1 else a.reshape(-1)
        out["w_action"] = -(p.w_action * np.einsum("...i,...i->...", a, a))
    if p.w_lqr:
        out["w_lqr"] = -(p.w_lqr * np.minimum(xpx, p.lqr_cap))
    if p.w_dtau:
        out["w_dtau"] = -(p.w_dtau * ((tau - tau_prev) / torque_limit) ** 2)
    return out


def pendulum_bonus_sum(terms: dict):
    """The reward of :func:`pendulum_bonus_terms`' terms: their sum in the order of :data:`PENDULUM_BONUS_TERMS`."""
    r = terms["env"]
    for k in PENDULUM_BONUS_TERMS[1:]:
        r = r + terms[k]
    return r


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

    The terms are computed by :func:`pendulum_bonus_terms` (also called by the batched form and by
    ``python -m train.reward_terms``) and added up by :func:`pendulum_bonus_sum`; the last step's terms are
    in ``last_terms``.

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
        self.last_terms: dict = {}   # the last step's terms (pendulum_bonus_terms; python -m train.reward_terms)

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._left_stop = not info["on_stop"]
        self._tau_prev = 0.0
        return obs, info

    def step(self, action):
        obs, r, term, trunc, info = self.env.step(action)
        self._total_steps += 1
        if self.terminate_on_touch and self._total_steps > self.touch_from_step and info["time"] > self.touch_grace_s:
            if info["on_stop"] and self._left_stop:
                term, trunc = True, False  # a touch after having left the stop ends the episode: a failure
            self._left_stop = self._left_stop or not info["on_stop"]
        xpx = tau = None
        if self.w_lqr:
            from baselines.pendulum import virtual_state
            x = virtual_state(self.env.unwrapped.nominal_params, np.concatenate([info["qpos"], info["qvel"]]))
            xpx = float(x @ self._P @ x)
        if self.w_dtau:
            tau = float(np.asarray(info["torque"], dtype=float).reshape(-1)[0])
        self.last_terms = pendulum_bonus_terms(
            self, float(r), action, float(info["qpos"][0]) - np.pi / 2, float(info["theta_v"]),
            float(info["qvel"][0]), xpx, tau, self._tau_prev, float(self.env.unwrapped.torque_limit[0]), bool(term))
        if self.w_dtau:
            self._tau_prev = tau
        return obs, float(pendulum_bonus_sum(self.last_terms)), term, trunc, info



def check_terminate_deg(terminate_deg) -> float | None:
    """:class:`ArmTrackingReward`'s training-only band, deg (> 0), or None; anything else a ValueError."""
    if terminate_deg is not None and not float(terminate_deg) > 0:
        raise ValueError(f"ArmTrackingReward terminate_deg must be > 0 deg or None, got {terminate_deg!r}")
    return None if terminate_deg is None else float(terminate_deg)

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
        self.terminate_deg = check_terminate_deg(terminate_deg)

    def step(self, action):
        obs, r, term, trunc, info = self.env.step(action)
        e = float(np.degrees(np.linalg.norm(info["error"])))
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(-1), -1, 1)
        r = 0.5 * np.exp(-e / self.sf) + 0.5 * np.exp(-e / self.sc) - self.tc * float(a @ a)
        if self.terminate_deg is not None and e > self.terminate_deg:
            term, trunc = True, False
        return obs, float(r), term, trunc, info
