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


class _StepLog(gym.Wrapper):
    """Keeps each step's action, env reward and info (under the bonus), to rebuild the reward from its formula."""

    def reset(self, **kw):
        self.log = []
        return self.env.reset(**kw)

    def step(self, action):
        out = self.env.step(action)
        self.log.append((np.asarray(action, dtype=np.float64).reshape(-1), float(out[1]), bool(out[2]), out[4]))
        return out


def test_reward_is_the_documented_formula():
    """The wrapper's reward, step by step, against PendulumAliveBonus's docstring formula written out here
    (every term on; dip-hybrid's randomized episode above, which touches the stop and changes its torque):
    r' = r + bonus − w1(Δθ1/10°)² − wv(1 − cos θv)/(1 − cos 30°) − w_rate(θ̇1/(60°/s))²
    − w_wall(max(0, |Δθ1| − wall)/(10° − wall))² − w_dtau((τ_t − τ_{t−1})/τmax)² − w_lqr·min(xᵀPx, cap) − w_action·a²
    − fall_penalty on the terminating step."""
    from agents.wrappers import pendulum_lqr_cost_matrix
    from baselines.pendulum import virtual_state
    rec = rt.load_recipe(RECIPE, SHORT)
    kw = dict(rec.bonus_kwargs, **ALL_TERMS)
    base = _StepLog(gym.make("DoublePendulumBalance-v0", engine="analytic", **rec.env_kwargs))
    env = rt.TermLog(PendulumAliveBonus(base, **kw))
    rt.run_episode(env, rt.build_controller("dip-hybrid", env, rec), 700000, rec.gamma)
    u, P = base.unwrapped, pendulum_lqr_cost_matrix()
    stop, wall, tau_max = np.radians(10.0), np.radians(kw["wall_deg"]), float(u.torque_limit[0])
    tau_prev, worst = 0.0, 0.0
    for (a, r_env, term, info), r in zip(base.log, env.rewards):
        d1, tv, rate = info["qpos"][0] - np.pi / 2, info["theta_v"], info["qvel"][0]
        tau = float(np.asarray(info["torque"]).reshape(-1)[0])
        x = virtual_state(u.nominal_params, np.concatenate([info["qpos"], info["qvel"]]))
        a = np.clip(a, -1.0, 1.0)
        want = (r_env + kw["alive_bonus"] - kw["w1"] * (d1 / stop) ** 2
                - kw["wv"] * (1 - np.cos(tv)) / (1 - np.cos(np.radians(30.0)))
                - kw["w_rate"] * (rate / np.radians(60.0)) ** 2
                - kw["w_wall"] * (max(0.0, abs(d1) - wall) / (stop - wall)) ** 2
                - kw["w_dtau"] * ((tau - tau_prev) / tau_max) ** 2 - kw["w_lqr"] * min(float(x @ P @ x), kw["lqr_cap"])
                - kw["w_action"] * float(a @ a) - kw["fall_penalty"] * term)
        worst = max(worst, abs(want - r))
        tau_prev = tau
    assert len(base.log) == 200 and worst <= 1e-9, worst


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


def test_touch_rule_as_at_the_end_of_training_whatever_the_order():
    """A recipe whose touch rule starts at a later step (ppo-hist-1f.yml: each env's 20,000th) is audited with the
    rule on from the first step, so that a controller's episodes do not depend on how many steps the controllers
    before it ran: the same episode, first or after another controller, and a touch after the grace ends it."""
    rec = rt.load_recipe("agents/hyperparams/randomized/ppo-hist-1f.yml", {"episode_s": 6.0, "randomize": None})
    assert rec.bonus_kwargs["touch_from_step"] == 0 and rec.bonus_kwargs["terminate_on_touch"]
    env = rt.make_audit_env(rec)
    try:
        alone = rt.run_episode(env, rt.build_controller("dip-sfc", env, rec), 700002, rec.gamma)
        rt.run_episode(env, rt.build_controller("zero", env, rec), 700003, rec.gamma)
        after = rt.run_episode(env, rt.build_controller("dip-sfc", env, rec), 700002, rec.gamma)
    finally:
        env.close()
    assert alone == after
    assert alone["steps"] < 300 and alone["fell"], alone["steps"]   # dip-sfc touches the stop after the 3 s grace: ended
