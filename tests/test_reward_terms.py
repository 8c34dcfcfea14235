"""python -m train.reward_terms: PendulumAliveBonus's reward split into its terms, on a recipe's training episodes."""
import gymnasium as gym
import numpy as np
import pytest

from agents.wrappers import PendulumAliveBonus
from agents.wrappers.rewards import PENDULUM_BONUS_TERMS
from train import reward_terms as rt

RECIPE = "agents/hyperparams/randomized/ppo-res.yml"
SHORT = {"episode_s": 4.0}   # 200 steps at the recipe's 50 Hz: a quick test
#: every term on (the recipe has w_lqr, w_action and fall_penalty off), so that each is exercised
ALL_TERMS = {"w_lqr": 0.3, "lqr_cap": 6.0, "w_action": 0.1, "fall_penalty": 50.0}


class _EnvReward(gym.Wrapper):
    """Keeps the env's own rewards (under the bonus), to check the ``env`` term against."""

    def reset(self, **kw):
        self.rewards = []
        return self.env.reset(**kw)

    def step(self, action):
        out = self.env.step(action)
        self.rewards.append(float(out[1]))
        return out


@pytest.mark.parametrize("name,seed,falls", [("dip-hybrid", 700000, False), ("zero", 700001, True)])
def test_terms_sum_to_the_wrappers_reward(name, seed, falls):
    """Step by step the terms add up to the wrapper's reward; the env term is the env's reward.

    Measured on these seeds (randomized draw, 4 s): dip-hybrid runs the 200 steps with link 1 on the stop
    0.44 of them (wall term charged); zero torque falls in 16 steps (fall penalty charged once).
    """
    rec = rt.load_recipe(RECIPE, SHORT)
    rec.bonus_kwargs = dict(rec.bonus_kwargs, **ALL_TERMS)
    base = _EnvReward(gym.make("DoublePendulumBalance-v0", engine="analytic", **rec.env_kwargs))
    env = rt.TermLog(PendulumAliveBonus(base, **rec.bonus_kwargs))
    ep = rt.run_episode(env, rt.build_controller(name, env, rec), seed, rec.gamma)
    assert len(env.terms) == len(env.rewards) == ep["steps"] > 0
    for t, (terms, r) in enumerate(zip(env.terms, env.rewards)):
        assert list(terms) == list(PENDULUM_BONUS_TERMS)
        assert abs(sum(terms.values()) - r) <= 1e-9, (t, terms, r)
        assert terms["env"] == base.rewards[t] and terms["alive"] == rec.bonus_kwargs["alive_bonus"]
    assert ep["sum_error"] <= 1e-9
    assert ep["fell"] is falls
    assert ep["on_stop_frac"] > 0.1 and ep["terms"]["w_wall"] < 0    # it touched the stop
    assert ep["terms"]["w_lqr"] < 0 and ep["terms"]["w1"] < 0 and ep["terms"]["wv"] < 0
    fall = [tm["fall"] for tm in env.terms]
    if falls:
        assert fall[-1] == -50.0 and not any(fall[:-1]) and ep["steps"] < 200
    else:
        assert not any(fall) and ep["steps"] == 200 and ep["terms"]["w_action"] < 0 and ep["terms"]["w_dtau"] < 0
    disc = 0.99 ** np.arange(ep["steps"])
    assert ep["discounted_return"] == pytest.approx(sum(ep["discounted"].values()), abs=1e-9)
    assert ep["discounted_return"] == pytest.approx(float(disc @ np.array(env.rewards)), abs=1e-12)


def test_cli_refuses_bad_recipe_and_unknown_controller(tmp_path, capsys):
    """A recipe without a pendulum section or without the bonus, and an unknown controller: exit 2, named."""
    no_pen = tmp_path / "arm.yml"
    no_pen.write_text("TwoLinkArmTracking-v0:\n  n_envs: 1\n")
    no_bonus = tmp_path / "nobonus.yml"
    no_bonus.write_text("DoublePendulumBalance-v0:\n  env_wrapper:\n    - agents.wrappers.PendulumStartCurriculum\n")
    bad_kw = tmp_path / "badkw.yml"
    bad_kw.write_text("DoublePendulumBalance-v0:\n  env_wrapper:\n    - agents.wrappers.PendulumAliveBonus\n"
                      "  env_kwargs: {control_hz: 50.0, no_such_kwarg: 1}\n")
    for path, words in ((no_pen, "no hyperparameters for 'DoublePendulumBalance-v0'"),
                        (no_bonus, "0 agents.wrappers.PendulumAliveBonus"), (bad_kw, "no_such_kwarg"),
                        (tmp_path / "missing.yml", "not found")):
        assert rt.main([str(path), "--controllers", "zero", "--quiet"]) == 2
        assert words in capsys.readouterr().err
    assert rt.main([RECIPE, "--controllers", "zero", "dip-nonesuch", "--quiet"]) == 2
    assert "unknown controller 'dip-nonesuch'" in capsys.readouterr().err
    assert rt.main([RECIPE, "--controllers", "ppo-arm-s0", "--quiet"]) == 2     # an arm agent
    assert "runs on TwoLinkArmTracking-v0" in capsys.readouterr().err
    assert rt.main([RECIPE, "--controllers", "zero", "--episodes", "0", "--quiet"]) == 2
    assert "episodes must be >= 1" in capsys.readouterr().err


def test_same_seed_same_table(tmp_path, capsys):
    """Two runs of the same command print the same tables and write the same JSON; another seed differs."""
    import json
    argv = [RECIPE, "--controllers", "zero", "dip-hybrid", "--episodes", "2", "--first-seed", "700000",
            "--env-kwargs", "episode_s:2.0", "--quiet"]
    outs, docs = [], []
    for k in range(2):
        assert rt.main(argv + ["--json", str(tmp_path / f"r{k}.json")]) == 0
        outs.append(capsys.readouterr().out)
        docs.append(json.loads((tmp_path / f"r{k}.json").read_text()))
    assert outs[0] == outs[1] and docs[0] == docs[1]
    assert "### dip-hybrid" in outs[0] and "| alive |" in outs[0] and '"episode_s": 2.0' in outs[0]
    assert docs[0]["seeds"] == [700000, 700001] and docs[0]["env_overrides"] == {"episode_s": 2.0}
    ps, eps = docs[0]["draws"]["per_step"], [e for n in ("zero", "dip-hybrid") for e in docs[0]["episodes"][n]]
    n_on, n_off = ps["on_stop_steps"], ps["off_stop_steps"]
    assert n_on + n_off == sum(e["steps"] for e in eps) and n_on > 0 and n_off > 0
    assert ps["on_stop"]["total"] * n_on + ps["off_stop"]["total"] * n_off == pytest.approx(
        sum(e["return"] for e in eps), abs=1e-6)
    # the recipe's ordering: a step on the stop pays less than one off it (measured 1.6 against 3.7 on these
    # episodes: the stop penalty 1, w_wall's 1.5 and w1's 0.5 against the off-stop steps' rate and torque terms)
    assert ps["on_stop"]["total"] < ps["off_stop"]["total"] - 1.0
    assert rt.main(argv[:-4] + ["700100", "--env-kwargs", "episode_s:2.0", "--quiet"]) == 0
    assert capsys.readouterr().out != outs[0]
