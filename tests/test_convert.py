"""train.convert: SBX SAC's and TQC's networks copied into stable-baselines3's SAC and sb3-contrib's TQC, checked
against the flax forward pass.

The layer mapping is tested without JAX: random parameter trees shaped as SBX's (``Dense_i`` kernels ``(in, out)``;
SAC's critics stacked on a leading axis, TQC's two quantile critics one tree each) against a numpy forward pass
written from sbx.common.policies; the end-to-end conversion of a real SBX model runs where sbx-rl is installed
(``make setup-sbx``).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from gymnasium import spaces

from train.convert import (ACTION_TOL, CRITIC_TOL, ConvertError, probe_actions, probe_observations, sac_state_dict,
                           sb3_sac_from_state, sb3_tqc_from_state, tqc_state_dict)

OBS, ACT, HID = 5, 2, [8, 6]
N_QUANTILES, DROP = 7, 3


def _dense(rng, n_in, n_out, stack=None):
    shape = (n_in, n_out) if stack is None else (stack, n_in, n_out)
    return {"kernel": rng.standard_normal(shape).astype(np.float32) * 0.5,
            "bias": rng.standard_normal(shape[:-2] + (n_out,)).astype(np.float32) * 0.1}


def _trees(seed=0, n_critics=2):
    rng = np.random.default_rng(seed)
    dims = [OBS, *HID]
    actor = {f"Dense_{i}": _dense(rng, dims[i], dims[i + 1]) for i in range(len(HID))}
    actor[f"Dense_{len(HID)}"] = _dense(rng, HID[-1], ACT)          # mean
    actor[f"Dense_{len(HID) + 1}"] = _dense(rng, HID[-1], ACT)      # log std

    def critic():
        qd = [OBS + ACT, *HID, 1]
        return {"VmapContinuousCritic_0": {f"Dense_{i}": _dense(rng, qd[i], qd[i + 1], n_critics)
                                           for i in range(len(qd) - 1)}}
    return {"params": actor}, {"params": critic()}, {"params": critic()}


def _tqc_trees(seed=0):
    """SBX TQC's trees: the SAC actor, and two ContinuousCritic trees (no stacked axis) of N_QUANTILES outputs each,
    for the critics and for their targets."""
    rng = np.random.default_rng(seed)
    actor, _, _ = _trees(seed)
    qd = [OBS + ACT, *HID, N_QUANTILES]

    def critic():
        return {"params": {f"Dense_{i}": _dense(rng, qd[i], qd[i + 1]) for i in range(len(qd) - 1)}}
    return actor, [critic(), critic()], [critic(), critic()]


def _mlp(x, layers, relu_last=False):
    for i, (k, b) in enumerate(layers):
        x = x @ k + b
        if i < len(layers) - 1 or relu_last:
            x = np.maximum(x, 0.0)
    return x


def _flax_action(actor, obs):
    """SquashedGaussianActor's mode: tanh of the mean head over the ReLU hidden layers."""
    a = actor["params"]
    hidden = [(a[f"Dense_{i}"]["kernel"], a[f"Dense_{i}"]["bias"]) for i in range(len(HID))]
    h = _mlp(obs.astype(np.float64), hidden, relu_last=True)
    m = a[f"Dense_{len(HID)}"]
    return np.tanh(h @ m["kernel"] + m["bias"])


def _flax_q(critic, obs, act, q):
    c = critic["params"]["VmapContinuousCritic_0"]
    layers = [(c[f"Dense_{i}"]["kernel"][q], c[f"Dense_{i}"]["bias"][q]) for i in range(len(HID) + 1)]
    return _mlp(np.concatenate([obs, act], -1).astype(np.float64), layers)


def _model(trees, log_ent=-1.5):
    obs_space = spaces.Box(-np.inf, np.inf, (OBS,), np.float32)
    act_space = spaces.Box(-1.0, 1.0, (ACT,), np.float32)
    return sb3_sac_from_state(sac_state_dict(*trees), obs_space, act_space, HID, HID, log_ent), obs_space


def test_converted_actor_and_critics_compute_the_flax_networks():
    import torch as th
    trees = _trees()
    model, obs_space = _model(trees)
    obs = probe_observations(obs_space, 256, seed=1)
    got, _ = model.predict(obs, deterministic=True)
    want = _flax_action(trees[0], obs)
    assert np.max(np.abs(got - want)) < ACTION_TOL
    act = np.random.default_rng(2).uniform(-1, 1, (256, ACT)).astype(np.float32)
    with th.no_grad():
        qs = model.critic(th.as_tensor(obs), th.as_tensor(act))
        qt = model.critic_target(th.as_tensor(obs), th.as_tensor(act))
    for q in range(2):
        assert np.max(np.abs(qs[q].numpy() - _flax_q(trees[1], obs, act, q))) < 1e-4
        assert np.max(np.abs(qt[q].numpy() - _flax_q(trees[2], obs, act, q))) < 1e-4
    assert abs(float(model.log_ent_coef.detach()) - (-1.5)) < 1e-7
    # the critics are two different networks, each copied into its own slot
    assert np.max(np.abs(qs[0].numpy() - qs[1].numpy())) > 1e-3


def _flax_quantiles(critic, obs, act):
    c = critic["params"]
    layers = [(c[f"Dense_{i}"]["kernel"], c[f"Dense_{i}"]["bias"]) for i in range(len(HID) + 1)]
    return _mlp(np.concatenate([obs, act], -1).astype(np.float64), layers)


def test_converted_tqc_computes_the_flax_actor_and_quantile_critics():
    """tqc_state_dict into sb3-contrib's TQC: the actions, each critic's and target critic's quantiles (critic i in
    slot i), the entropy coefficient and the truncation carried."""
    import torch as th
    actor, qfs, qts = _tqc_trees()
    obs_space = spaces.Box(-np.inf, np.inf, (OBS,), np.float32)
    model = sb3_tqc_from_state(tqc_state_dict(actor, qfs, qts), obs_space, spaces.Box(-1.0, 1.0, (ACT,), np.float32),
                               HID, HID, -0.7, n_quantiles=N_QUANTILES, top_quantiles_to_drop_per_net=DROP)
    obs, act = probe_observations(obs_space, 256, seed=1), probe_actions(model.action_space, 256, seed=2)
    got, _ = model.predict(obs, deterministic=True)
    assert np.max(np.abs(got - _flax_action(actor, obs))) < ACTION_TOL
    with th.no_grad():
        qs = model.critic(th.as_tensor(obs), th.as_tensor(act)).numpy()
        qt = model.critic_target(th.as_tensor(obs), th.as_tensor(act)).numpy()
    assert qs.shape == qt.shape == (256, 2, N_QUANTILES)
    for q in range(2):
        assert np.max(np.abs(qs[:, q] - _flax_quantiles(qfs[q], obs, act))) < 1e-4
        assert np.max(np.abs(qt[:, q] - _flax_quantiles(qts[q], obs, act))) < 1e-4
    assert np.max(np.abs(qs[:, 0] - qs[:, 1])) > 1e-3 and np.max(np.abs(qs - qt)) > 1e-3
    assert abs(float(model.log_ent_coef.detach()) - (-0.7)) < 1e-7
    assert model.top_quantiles_to_drop_per_net == DROP and model.critic.n_quantiles == N_QUANTILES


def test_tqc_trees_of_other_networks_are_refused_by_name():
    actor, qfs, qts = _tqc_trees()
    with pytest.raises(ConvertError, match="Dense_0"):
        tqc_state_dict(actor, [qfs[0], {"params": {**qfs[1]["params"], "LayerNorm_0": {}}}], qts)
    with pytest.raises(ConvertError, match="target critics"):
        tqc_state_dict(actor, qfs, qts[:1])
    obs_space = spaces.Box(-np.inf, np.inf, (OBS,), np.float32)
    with pytest.raises(ConvertError, match="shape"):  # another n_quantiles than the trees have
        sb3_tqc_from_state(tqc_state_dict(actor, qfs, qts), obs_space, spaces.Box(-1.0, 1.0, (ACT,), np.float32),
                           HID, HID, None, n_quantiles=N_QUANTILES + 1, top_quantiles_to_drop_per_net=DROP)


def test_a_swapped_mapping_would_fail():
    """The check has teeth: the mean and log-std heads swapped give other actions."""
    actor, qf, qt = _trees(seed=3)
    a = actor["params"]
    swapped = {"params": {**a, f"Dense_{len(HID)}": a[f"Dense_{len(HID) + 1}"],
                          f"Dense_{len(HID) + 1}": a[f"Dense_{len(HID)}"]}}
    model, obs_space = _model((swapped, qf, qt))
    obs = probe_observations(obs_space, 64, seed=4)
    got, _ = model.predict(obs, deterministic=True)
    assert np.max(np.abs(got - _flax_action(actor, obs))) > 0.1


def test_other_architectures_are_refused_by_name():
    actor, qf, qt = _trees()
    with_norm = {"params": {**actor["params"], "LayerNorm_0": {"scale": np.ones(8, np.float32)}}}
    with pytest.raises(ConvertError, match="Dense_0"):
        sac_state_dict(with_norm, qf, qt)
    with pytest.raises(ConvertError, match="VmapContinuousCritic_0"):
        sac_state_dict(actor, {"params": {"SimbaCritic_0": {}}}, qt)
    wide = _trees()
    model_state = sac_state_dict(*wide)
    obs_space = spaces.Box(-np.inf, np.inf, (OBS,), np.float32)
    with pytest.raises(ConvertError, match="shape"):
        sb3_sac_from_state(model_state, obs_space, spaces.Box(-1.0, 1.0, (ACT,), np.float32), HID, [8, 7], -1.0)


def test_a_real_sbx_model_converts_within_tolerance(tmp_path):
    sbx = pytest.importorskip("sbx", reason="sbx-rl is optional (make setup-sbx)")
    import gymnasium as gym
    from stable_baselines3 import SAC

    from train.convert import sbx_sac_to_sb3
    src = sbx.SAC("MlpPolicy", gym.make("Pendulum-v1"), policy_kwargs={"net_arch": [16, 16]}, seed=0, learning_starts=10)
    src.learn(200)
    src.save(tmp_path / "sbx.zip")
    rec = sbx_sac_to_sb3(str(tmp_path / "sbx.zip"), str(tmp_path / "sb3.zip"))
    assert rec["max_abs_action_diff"] <= ACTION_TOL
    dst = SAC.load(tmp_path / "sb3.zip", device="cpu")
    obs = probe_observations(src.observation_space, 128, seed=5)
    a1, _ = src.predict(obs, deterministic=True)
    a2, _ = dst.predict(obs, deterministic=True)
    assert np.max(np.abs(a1 - a2)) <= ACTION_TOL * 2          # the tolerance is in [-1, 1]; Pendulum's torque is ±2
    with pytest.raises(ConvertError, match=".zip"):
        sbx_sac_to_sb3(str(tmp_path / "sbx.zip"), str(tmp_path / "no-suffix"))


def test_a_real_sbx_tqc_converts_within_tolerance(tmp_path, monkeypatch):
    """A few hundred steps of SBX's TQC (a constant entropy coefficient, 5 quantiles, 1 dropped per net) into
    sb3-contrib's TQC: its actions and every critic's and target's quantiles are SBX's within the tolerances; the
    critic check has teeth (the two critics swapped are refused, nothing written)."""
    sbx = pytest.importorskip("sbx", reason="sbx-rl is optional (make setup-sbx)")
    import gymnasium as gym
    import torch as th
    from sb3_contrib import TQC

    from train.convert import sbx_tqc_to_sb3
    src = sbx.TQC("MlpPolicy", gym.make("Pendulum-v1"), policy_kwargs={"net_arch": [16, 16], "n_quantiles": 5},
                  top_quantiles_to_drop_per_net=1, ent_coef=0.05, seed=0, learning_starts=10)
    src.learn(200)
    src.save(tmp_path / "sbx.zip")
    rec = sbx_tqc_to_sb3(str(tmp_path / "sbx.zip"), str(tmp_path / "sb3.zip"))
    assert rec["algo"] == "sbx-tqc" and rec["max_abs_action_diff"] <= ACTION_TOL
    assert rec["max_abs_critic_diff"] <= CRITIC_TOL * rec["critic_scale"] and rec["critic_scale"] >= 1.0
    assert rec["log_ent_coef"] is None and rec["ent_coef"] == pytest.approx(0.05)
    dst = TQC.load(tmp_path / "sb3.zip", device="cpu")
    assert (dst.top_quantiles_to_drop_per_net, dst.critic.n_quantiles, dst.critic.n_critics) == (1, 5, 2)
    assert float(dst.ent_coef_tensor) == pytest.approx(0.05)
    obs, act = probe_observations(src.observation_space, 128, seed=5), probe_actions(src.action_space, 128, seed=6)
    a1, _ = src.predict(obs, deterministic=True)
    a2, _ = dst.predict(obs, deterministic=True)
    assert np.max(np.abs(a1 - a2)) <= ACTION_TOL * 2          # the tolerance is in [-1, 1]; Pendulum's torque is ±2
    pol = src.policy
    with th.no_grad():
        for states, net in (("params", dst.critic), ("target_params", dst.critic_target)):
            want = np.stack([np.asarray(pol.qf.apply(getattr(s, states), obs, act)) for s in (pol.qf1_state,
                                                                                               pol.qf2_state)], 1)
            got = net(th.as_tensor(obs), th.as_tensor(act)).numpy()
            assert got.shape == want.shape == (128, 2, 5)
            assert np.max(np.abs(got - want)) <= CRITIC_TOL * max(1.0, np.max(np.abs(want)))

    import train.convert

    def swapped(*trees):
        st = tqc_state_dict(*trees)
        return {k.replace("qf0", "qfX").replace("qf1", "qf0").replace("qfX", "qf1"): v for k, v in st.items()}
    monkeypatch.setattr(train.convert, "tqc_state_dict", swapped)
    with pytest.raises(ConvertError, match="critics differ"):
        sbx_tqc_to_sb3(str(tmp_path / "sbx.zip"), str(tmp_path / "swapped.zip"))
    assert not (tmp_path / "swapped.zip").exists()


@pytest.mark.parametrize("policy, kwargs, policy_kwargs, named", [
    ("MlpPolicy", {"use_sde": True}, {}, "gSDE"),
    ("MlpPolicy", {}, {"layer_norm": True}, "layer norm"),
    ("MlpPolicy", {}, {"dropout_rate": 0.01}, "dropout"),
    ("MlpPolicy", {}, {"n_critics": 3}, "n_critics=3"),
    ("SimbaPolicy", {}, {}, "actor SimbaSquashedGaussianActor, critic SimbaContinuousCritic"),
])
def test_a_non_plain_sbx_tqc_is_refused_by_name(tmp_path, policy, kwargs, policy_kwargs, named):
    """Untrained SBX TQCs with what sb3-contrib's TQC does not have: refused naming it, nothing written."""
    sbx = pytest.importorskip("sbx", reason="sbx-rl is optional (make setup-sbx)")
    import gymnasium as gym

    from train.convert import sbx_tqc_to_sb3
    sbx.TQC(policy, gym.make("Pendulum-v1"), policy_kwargs={"net_arch": [8], **policy_kwargs}, seed=0,
            **kwargs).save(tmp_path / "s.zip")
    with pytest.raises(ConvertError, match=named):
        sbx_tqc_to_sb3(str(tmp_path / "s.zip"), str(tmp_path / "d.zip"))
    assert not (tmp_path / "d.zip").exists()


@pytest.mark.parametrize("algo, committed, package", [("sbx-sac", "sac", "stable_baselines3.sac"),
                                                      ("sbx-tqc", "tqc", "sb3_contrib.tqc")])
def test_an_sbx_run_exports_as_sb3_and_acts_as_trained(tmp_path, algo, committed, package):
    """python -m train --algo sbx-sac / sbx-tqc, then python -m train.export: the entry is algo sac / tqc with
    converted_from (the trained zip's sha256, the check's gaps), and the exported agent, an SB3 / sb3-contrib model,
    acts as the SBX run within the tolerance."""
    pytest.importorskip("sbx", reason="sbx-rl is optional (make setup-sbx)")
    import json

    import agents
    from agents.policy import sha256_of
    from train.export import main as export_main
    out = tmp_path / "run"
    _train_tiny(algo, out, 300)
    manifest = tmp_path / "user" / "manifest.json"
    assert export_main([str(out), "--name", "sbx-dip-s3", "--manifest", str(manifest), "--no-score"]) == 0
    entry = json.loads(manifest.read_text())["agents"]["sbx-dip-s3"]
    assert entry["algo"] == committed and f"--algo {algo}" in entry["command"]
    conv = entry["converted_from"]
    assert conv["algo"] == algo and conv["model_sha256"] == sha256_of(out / "model.zip")
    assert 0 <= conv["max_abs_action_diff"] <= ACTION_TOL
    assert 0 <= conv["max_abs_critic_diff"] <= CRITIC_TOL * conv["critic_scale"]
    exported, trained = agents.load("sbx-dip-s3", manifest=manifest), agents.load_run(out)
    obs = (2.0 * np.random.default_rng(6).standard_normal((64, exported.obs_dim))).astype(np.float32)
    a1, _ = exported.predict(obs)
    a2, _ = trained.predict(obs)
    assert type(exported.model).__module__.startswith(package)
    assert np.max(np.abs(a1 - a2)) <= 4 * ACTION_TOL


@pytest.mark.parametrize("algo, converter", [("sbx-sac", "sbx_sac_to_sb3"), ("sbx-tqc", "sbx_tqc_to_sb3")])
def test_exporting_an_sbx_run_without_sbx_is_a_clear_error(tmp_path, monkeypatch, algo, converter):
    """Without sbx-rl the trained zip cannot be read: python -m train.export stops naming the run and the package,
    and writes nothing (here an SB3 SAC run relabelled sbx-sac / sbx-tqc, the reader made to fail as a missing
    sbx-rl does)."""
    import yaml

    import train.convert
    from agents.algos import MissingPackageError
    from train.export import ExportArgs, ExportError, export
    out = tmp_path / "run"
    _train_tiny("sac", out, 200)
    cfg = yaml.safe_load((out / "config.yml").read_text())
    (out / "config.yml").write_text(yaml.safe_dump({**cfg, "algo": algo}))

    def no_sbx(src, dst, **kw):
        raise MissingPackageError(f"--algo {algo} needs the optional package sbx-rl: make setup-sbx")
    monkeypatch.setattr(train.convert, converter, no_sbx)
    user = tmp_path / "user"
    with pytest.raises(ExportError, match=r"run: .*sbx-rl"):
        export(ExportArgs(run_dir=str(out), name="x-s3", manifest=str(user / "manifest.json"), no_score=True))
    assert not (user / "manifest.json").exists() and not (user / "x-s3.zip").exists()


def _train_tiny(algo: str, out: Path, steps: int) -> None:
    """A few hundred steps of sac-tuned-dip's recipe with ``algo`` into ``out`` (python -m train's entry)."""
    from train.__main__ import main
    conf = Path(__file__).resolve().parents[1] / "agents" / "hyperparams" / "tuned" / "sac.yml"
    assert main(["--algo", algo, "--env", "DoublePendulumBalance-v0", "--seed", "3", "--out", str(out),
                 "--conf-file", str(conf), "--timesteps", str(steps), "--hyperparams", "learning_starts:100",
                 "--eval-freq", str(steps), "--eval-episodes", "1", "--save-freq", str(steps),
                 "--env-kwargs", "episode_s:2.0", "--no-progress-bar"]) == 0
