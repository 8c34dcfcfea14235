"""Training-only wrappers: the episode rules they add end episodes exactly where they say."""
from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import envs  # noqa: F401  (registers the env ids)
from agents.wrappers import ArmTrackingReward


def _fall(env, n):
    """Zero torque: the arm (no gravity feed-forward) falls from its start; the error per step (deg)."""
    env.reset(seed=7)
    errs, ends = [], []
    for _ in range(n):
        _, r, term, trunc, info = env.step(np.zeros(2, dtype=np.float32))
        errs.append(float(np.degrees(np.linalg.norm(info["error"]))))
        ends.append(term)
        assert 0.0 <= r <= 1.0
        if term or trunc:
            break
    return np.array(errs), ends


def test_arm_tracking_reward_terminates_only_outside_the_band():
    plain = ArmTrackingReward(gym.make("TwoLinkArmTracking-v0", control_hz=100.0).unwrapped)
    errs, ends = _fall(plain, 200)
    assert not any(ends) and errs.max() > 30.0          # falling under gravity: far out within 2 s
    env = ArmTrackingReward(gym.make("TwoLinkArmTracking-v0", control_hz=100.0).unwrapped, terminate_deg=10.0)
    errs2, ends2 = _fall(env, 200)
    k = len(errs2) - 1
    assert ends2[-1] and errs2[k] > 10.0 and np.all(errs2[:k] <= 10.0)
    assert np.allclose(errs2, errs[:len(errs2)])       # the rule ends the episode, it changes nothing else
    with pytest.raises(ValueError, match="terminate_deg"):
        ArmTrackingReward(gym.make("TwoLinkArmTracking-v0").unwrapped, terminate_deg=0.0)


def test_evaluation_env_switches_training_only_episode_rules_off():
    """The periodic evaluation of a training run scores whole episodes (train.run builds it with evaluation=True)."""
    from agents.wrappers import apply_wrappers
    spec = ["agents.wrappers.ArmTrackingError",
            {"agents.wrappers.ArmTrackingReward": {"sigma_fine_deg": 0.3, "terminate_deg": 10.0}}]
    train_env = apply_wrappers(gym.make("TwoLinkArmTracking-v0", control_hz=100.0).unwrapped, spec)
    eval_env = apply_wrappers(gym.make("TwoLinkArmTracking-v0", control_hz=100.0).unwrapped, spec, evaluation=True)
    assert train_env.terminate_deg == 10.0 and eval_env.terminate_deg is None and eval_env.sf == 0.3
    errs, ends = _fall(eval_env, 200)
    assert not any(ends) and len(errs) == 200 and errs.max() > 30.0
    pen = [{"agents.wrappers.PendulumAliveBonus": {"terminate_on_touch": True, "alive_bonus": 3.0}}]
    env = apply_wrappers(gym.make("DoublePendulumBalance-v0").unwrapped, pen, evaluation=True)
    assert env.terminate_on_touch is False and env.alive_bonus == 3.0
