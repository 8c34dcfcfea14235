"""Training-time draws per episode: the pendulum's start curriculum, the arm's payload mix, and the
randomization curriculum (the ``randomize`` ranges narrowed early in training)."""
from __future__ import annotations

import gymnasium as gym
import numpy as np

__all__ = ["PendulumStartCurriculum", "ArmPayloadMix", "RandomizationCurriculum"]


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


class RandomizationCurriculum(gym.Wrapper):
    """Training-time curriculum of the ``randomize`` ranges: narrow first, then the recipe's own, with an optional
    share of episodes on the nominal values.

    Each reset draws the episode from the env's ``randomize`` spec narrowed by the fraction
    f = start_fraction + (1 − start_fraction) · steps / ramp_steps, ``steps`` this wrapper's steps so
    far (f = 1, the spec itself, from ``ramp_steps`` on): :func:`envs.randomization.narrow` shrinks
    every range towards the nominal value (plant scales to 1, friction, noise, delay, lag, amplitude
    and frequency to their ranges' low ends, the push probability × f), so the ranges the recipe
    names are never left, only entered gradually.  The env sets it (``set_randomize_fraction``) for
    its next resets without being rebuilt, and draws from its own seeded generator as ever: the
    number of draws does not depend on f, so a seeded run repeats exactly.

    The nominal share: with probability ``nominal_share`` a reset draws its episode on the task itself
    instead (fraction 0 with the env's ``task_centre``: every range [c, c], c the env's own value, clipped
    into the range: plant scales 1.0, the env's friction, noise, delay and lag, the disturbance's own
    amplitude and frequency; no push; a random phase stays random), the others at
    :meth:`current_fraction`.  The nominal values lie inside the ranges, so the ranges are still never
    left (the inside / held-out split is unchanged); only how often their centre is drawn changes.  The
    decision is one ``random()`` per reset from the wrapper's own generator (``default_rng(seed)`` on a
    seeded reset, ``default_rng(0)`` before one), never the env's, so the env's draw stream is the same
    whatever the share; with ``nominal_share == 0`` no number is drawn (today's behaviour, bit for bit).
    :attr:`last_nominal` says whether the current episode was drawn nominal.

    An env without ``randomize`` (the in-training evaluation env of ``python -m train``, made on the
    nominal task) has nothing to narrow: the wrapper passes it through (no decision is drawn,
    :attr:`last_nominal` stays False).  A training-only wrapper: :class:`agents.policy.Policy` has nothing
    to apply; ``EVAL_OFF`` draws from the whole ranges, no nominal share.

    Parameters
    ----------
    env : gym.Env
        An env of this project (``env.unwrapped.set_randomize_fraction``), usually made with ``randomize``.
    start_fraction : float
        The fraction in [0, 1] of the first episodes (0: the nominal values only).
    ramp_steps : int
        Steps (>= 1) over which the fraction grows linearly to 1.
    nominal_share : float
        The probability in [0, 1] that an episode is drawn on the task's own values (the nominal task).
    """

    #: apply_wrappers(evaluation=True): the recipe's whole ranges, no nominal share
    EVAL_OFF = {"start_fraction": 1.0, "nominal_share": 0.0}

    def __init__(self, env: gym.Env, start_fraction: float = 0.0, ramp_steps: int = 200_000,
                 nominal_share: float = 0.0):
        super().__init__(env)
        self.start_fraction, self.ramp_steps, self.nominal_share = self.check_kwargs(
            start_fraction, ramp_steps, nominal_share)
        u = env.unwrapped
        if not hasattr(u, "set_randomize_fraction"):
            raise ValueError(f"RandomizationCurriculum wraps an env of this project (envs), not {u!r}")
        self.active = u.randomize_spec is not None
        self._steps = 0
        self._rng = np.random.default_rng(0)   # the nominal-share decisions (reseeded by a seeded reset)
        self.last_nominal = False              # the current episode drawn at fraction 0 by the share

    @staticmethod
    def check_kwargs(start_fraction, ramp_steps, nominal_share=0.0) -> tuple[float, int, float]:
        """(start_fraction, ramp_steps, nominal_share) checked, or an error naming the bad one."""
        from envs.randomization import check_fraction
        f = check_fraction(start_fraction, "RandomizationCurriculum start_fraction")
        if isinstance(ramp_steps, bool) or not isinstance(ramp_steps, (int, np.integer)) or ramp_steps < 1:
            raise ValueError(f"RandomizationCurriculum ramp_steps must be an int >= 1, got {ramp_steps!r}")
        share = check_fraction(nominal_share, "RandomizationCurriculum nominal_share")
        return f, int(ramp_steps), share

    @staticmethod
    def fraction_at(steps: int, start_fraction: float, ramp_steps: int) -> float:
        """The fraction after ``steps`` steps: linear from ``start_fraction`` to exactly 1 at ``ramp_steps``."""
        if steps >= ramp_steps:
            return 1.0
        return start_fraction + (1.0 - start_fraction) * (steps / ramp_steps)

    def current_fraction(self) -> float:
        """The fraction the next reset draws with (unless the nominal share draws it at 0)."""
        return self.fraction_at(self._steps, self.start_fraction, self.ramp_steps)

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        if self.active:
            self.last_nominal = bool(self.nominal_share > 0.0 and self._rng.random() < self.nominal_share)
            if self.last_nominal:
                self.env.unwrapped.set_randomize_fraction(0.0, centre="task")
            else:
                self.env.unwrapped.set_randomize_fraction(self.current_fraction())
        return self.env.reset(seed=seed, options=options)

    def step(self, action):
        self._steps += 1
        return self.env.step(action)
