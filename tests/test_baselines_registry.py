"""baselines.make / names: every registered baseline builds and acts through the shared interface."""
import gymnasium as gym
import numpy as np
import pytest

import baselines
import envs  # noqa: F401


@pytest.mark.parametrize("name", baselines.names())
def test_every_baseline_builds_and_predicts(name):
    env = gym.make(baselines.env_id_of(name))
    ctrl = baselines.make(name, env)
    obs, _ = env.reset(seed=0)
    a1, state = ctrl.predict(obs, episode_start=np.array([True]))
    assert a1.shape == env.action_space.shape and a1.dtype == np.float32 and np.all(np.abs(a1) <= 1)
    a2, _ = ctrl.predict(obs[None, :], episode_start=np.array([True]))  # vectorized shape
    assert a2.shape == (1,) + env.action_space.shape
    assert np.array_equal(a1, a2[0])  # reset on episode_start: same input, same output
    assert ctrl.name == name
    env.close()


def test_registry_errors_name_the_problem():
    with pytest.raises(ValueError, match="unknown controller 'arm-pid'; valid baselines"):
        baselines.make("arm-pid", None)
    with pytest.raises(ValueError, match="runs on DoublePendulumBalance-v0"):
        baselines.make("dip-sfc", gym.make("TwoLinkArmTracking-v0"))
    assert set(baselines.names("TwoLinkArmTracking-v0")) == {"arm-mvc", "arm-mvc-scheduled", "arm-ecc"}
    assert {"dip-sfc", "dip-hybrid"} <= set(baselines.names("DoublePendulumBalance-v0"))
