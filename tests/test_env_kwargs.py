"""Every keyword argument of both envs: a wrong type and a wrong value are refused by name.

The cases are keyed by the envs' defaults dicts (``envs.base.COMMON_DEFAULTS`` and each
env's own), so a kwarg added without a case here -- and without its validation -- fails
``test_every_kwarg_has_a_case``.  Each case is ``(wrong type, wrong value)``; the error must
be a TypeError or ValueError whose message names the kwarg (and, for the wrong type, gives
the right form).
"""
import gymnasium as gym
import pytest

import envs
from envs.arm import ARM_DEFAULTS, TwoLinkArmTrackingEnv
from envs.base import COMMON_DEFAULTS
from envs.pendulum import PENDULUM_DEFAULTS, DoublePendulumBalanceEnv

COMMON_CASES = {
    "disturbance": (3.0, "strong"),
    "friction": ("abc", -1.0),
    "torque_limit": ([1.0, "x"], 0.0),
    "control_hz": ("fast", -200.0),
    "physics_hz": ("fast", 1500.0),          # not a whole multiple of 200 Hz
    "episode_s": ("long", -1.0),
    "params": (3.0, {"g": -9.81}),
    "plant_error": (-1.0, {"m2": -1.0}),
    "plant_friction": ("abc", -0.1),
    "obs_noise": (-0.1, (-0.1, 0.0)),
    "action_delay_s": ("x", -0.01),
    "torque_lag_s": ([0.1], float("nan")),
    "torque_pulse": (1.0, {"time_s": 1.0, "duration_s": -0.1, "torque": 1.0}),
    "randomize": (3.0, {"torque_lag_s": [0.02, 0.01]}),   # not a dict; a range with low > high
    "render_mode": (3, "human"),
    "render_size": (320, (8, 8)),
    "engine": (3, "ode"),
    "integrator": (4, "RK5"),
}
ENV_CASES = {
    "DoublePendulumBalance-v0": dict(COMMON_CASES, **{
        "start": (1, "upright"),
        "start_range_deg": (10.0, (10.0, -30.0)),
        "stop_penalty": ("high", -1.0),
        "torque_cost": ("x", -0.01),
        "terminate_fall_deg": ("x", 0.0),
    }),
    "TwoLinkArmTracking-v0": dict(COMMON_CASES, **{
        "reference": (1, "sine"),
        "reference_kwargs": (0.25, {"frequency_hz": -1.0}),
        "start_noise_deg": ("x", -1.0),
        "reward_sigma_deg": ("x", 0.0),
        "torque_cost": ("x", -0.01),
    }),
}
ENV_CLASSES = {"DoublePendulumBalance-v0": DoublePendulumBalanceEnv, "TwoLinkArmTracking-v0": TwoLinkArmTrackingEnv}
DEFAULTS = {"DoublePendulumBalance-v0": PENDULUM_DEFAULTS, "TwoLinkArmTracking-v0": ARM_DEFAULTS}
CASES = [(env_id, key, which, bad[i])
         for env_id, cases in ENV_CASES.items() for key, bad in cases.items()
         for i, which in enumerate(("type", "value"))]


def test_every_kwarg_has_a_case():
    assert set(envs.ENV_IDS) == set(ENV_CASES)
    assert set(COMMON_DEFAULTS) <= set(COMMON_CASES)
    for env_id, defaults in DEFAULTS.items():
        assert set(ENV_CASES[env_id]) == set(defaults), f"{env_id}: kwargs without a bad-input case"


@pytest.mark.parametrize("env_id,key,which,bad", CASES, ids=[f"{e[:6]}-{k}-{w}" for e, k, w, _ in CASES])
def test_bad_kwarg_refused_by_name(env_id, key, which, bad):
    kw = {key: bad}
    if key == "integrator" and which == "value":
        kw["engine"] = "mujoco"   # an unknown integrator of the engine that has integrators
    with pytest.raises((TypeError, ValueError)) as exc:   # the class itself: gym.make adds the kwargs to messages
        ENV_CLASSES[env_id](**kw).close()
    msg = str(exc.value)
    assert key in msg, f"{key}={bad!r}: message does not name the kwarg: {msg}"
    if which == "type":
        assert type(bad).__name__ in msg or repr(bad) in msg, f"message does not show what was given: {msg}"


@pytest.mark.parametrize("env_id", envs.ENV_IDS)
def test_plant_error_and_obs_noise_messages_give_the_right_form(env_id):
    with pytest.raises(TypeError, match=r"plant_error must be a dict \{parameter: factor > 0\}, got -1.0 \(float\)"
                                        r"; valid parameters: \[.*'g'.*\]"):
        gym.make(env_id, plant_error=-1.0)
    with pytest.raises(TypeError, match=r"obs_noise must be \(angle std rad, rate std rad/s\), got -0.1"):
        gym.make(env_id, obs_noise=-0.1)


@pytest.mark.parametrize("env_id", envs.ENV_IDS)
def test_right_forms_accepted(env_id):
    """The forms the docstrings give are accepted (numbers as ints too, one number for every joint)."""
    env = gym.make(env_id, friction=0, plant_friction=0.01, torque_limit=100, obs_noise=[0, 0.01],
                   plant_error={"g": 1.1}, torque_pulse={"time_s": 0.1, "duration_s": 0.1, "torque": [1, 0]},
                   episode_s=1, control_hz=100, physics_hz=1000, render_size=[64, 48])
    env.reset(seed=0)
    env.step(env.action_space.sample())
    env.close()


@pytest.mark.parametrize("env_id", envs.ENV_IDS)
def test_docstring_names_every_kwarg(env_id):
    text = ENV_CLASSES[env_id].__doc__
    missing = [k for k in DEFAULTS[env_id] if f"``{k}``" not in text]
    assert not missing, f"{env_id} docstring does not document {missing}"
