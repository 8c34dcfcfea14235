"""train.checkpoints: a checkpoint is whole or absent, whatever instant the process dies at."""
from __future__ import annotations

import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3 import PPO  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize  # noqa: E402

from train.checkpoints import latest_checkpoint, save_checkpoint, save_final  # noqa: E402


def _model():
    import gymnasium as gym
    venv = VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")]))
    return PPO("MlpPolicy", venv, n_steps=64, batch_size=64, seed=0, device="cpu")


def test_checkpoint_writes_stats_then_model_and_resume_finds_it(tmp_path):
    model = _model()
    model.num_timesteps = 100
    assert save_checkpoint(model, tmp_path, off_policy=False) == 100
    ck = tmp_path / "checkpoints"
    assert sorted(p.name for p in ck.iterdir()) == ["rl_model_100_steps.zip", "rl_model_vecnormalize_100_steps.pkl"]
    assert latest_checkpoint(tmp_path) == (100, ck / "rl_model_100_steps.zip")
    loaded = PPO.load(ck / "rl_model_100_steps.zip", device="cpu")
    assert loaded.num_timesteps == 100


@pytest.mark.parametrize("dies_in", ["stats", "model"])
def test_a_save_that_dies_leaves_the_previous_checkpoint_newest(tmp_path, monkeypatch, dies_in):
    model = _model()
    model.num_timesteps = 100
    save_checkpoint(model, tmp_path, off_policy=False)
    model.num_timesteps = 200

    def dying_save(self, path, *a, **k):
        with open(path, "wb") as f:        # a partial file, then the process "dies"
            f.write(b"PK\x03\x04 partial")
        raise KeyboardInterrupt

    target = VecNormalize if dies_in == "stats" else PPO
    monkeypatch.setattr(target, "save", dying_save)
    with pytest.raises(KeyboardInterrupt):
        save_checkpoint(model, tmp_path, off_policy=False)
    names = sorted(p.name for p in (tmp_path / "checkpoints").iterdir())
    # no 200-step zip (and no temporary file) is left: resume takes the whole 100-step checkpoint
    assert "rl_model_200_steps.zip" not in names and not any(n.startswith(".") for n in names)
    assert latest_checkpoint(tmp_path)[0] == 100
    if dies_in == "model":  # the statistics written before the model are whole; they are simply unused
        assert "rl_model_vecnormalize_200_steps.pkl" in names


def test_final_save_is_whole_or_keeps_the_old_files(tmp_path, monkeypatch):
    model = _model()
    save_final(model, tmp_path)
    before = (tmp_path / "model.zip").read_bytes()
    assert (tmp_path / "vecnormalize.pkl").is_file()

    def dying_save(self, path, *a, **k):
        open(path, "wb").write(b"partial")
        raise OSError("disk full")

    monkeypatch.setattr(PPO, "save", dying_save)
    with pytest.raises(OSError, match="disk full"):
        save_final(model, tmp_path)
    assert (tmp_path / "model.zip").read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["model.zip", "vecnormalize.pkl"]


def test_in_training_evaluation_files_are_whole_or_kept(tmp_path, monkeypatch):
    """TaskEval's best model and SB3's evaluations.npz: a save that dies leaves the previous file, whole."""
    import gymnasium as gym
    import numpy as np
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.monitor import Monitor
    import envs  # noqa: F401  (registers the tasks)
    from train.callbacks import TaskEval
    pen = "DoublePendulumBalance-v0"
    make = lambda: gym.make(pen, engine="analytic", episode_s=0.2)  # noqa: E731  (10 control steps)
    model = PPO("MlpPolicy", DummyVecEnv([make]), n_steps=64, batch_size=64, seed=0, device="cpu")
    model.set_logger(configure(None, []))
    cb = TaskEval(DummyVecEnv([lambda: Monitor(make())]), seed=0, env_id=pen, n_eval_episodes=1, eval_freq=1, log_path=str(tmp_path),
                  best_model_save_path=str(tmp_path / "best"), deterministic=True, verbose=0)
    cb.init_callback(model)
    assert cb.on_step()                                   # the first evaluation is a new best: both files
    best, npz = tmp_path / "best" / "best_model.zip", tmp_path / "evaluations.npz"
    first = best.read_bytes()
    assert len(np.load(npz)["results"]) == 1

    def partial(path):
        with open(path, "wb") as f:                        # a partial file, then the process "dies"
            f.write(b"PK\x03\x04 partial")
        raise KeyboardInterrupt

    def dying_save(self, path, *a, **k):                   # PPO.save(self, path)
        partial(path)

    def dying_savez(file, *a, **k):                        # np.savez(file) adds ".npz" to a name without it
        partial(file if str(file).endswith(".npz") else f"{file}.npz")

    cb.best_mean_reward = -np.inf                          # the next evaluation is a new best again
    monkeypatch.setattr(PPO, "save", dying_save)
    with pytest.raises(KeyboardInterrupt):
        cb.on_step()
    assert best.read_bytes() == first and PPO.load(best, device="cpu").num_timesteps == model.num_timesteps
    assert len(np.load(npz)["results"]) == 2               # renamed over the old one before the model's save
    monkeypatch.setattr(np, "savez", dying_savez)
    with pytest.raises(KeyboardInterrupt):
        cb.on_step()
    assert len(np.load(npz)["results"]) == 2               # the dying np.savez never touched evaluations.npz
    assert sorted(p.name for p in (tmp_path / "best").iterdir()) == ["best_model.zip"]   # no partial zip left
    assert (tmp_path / ".evaluations.partial.npz").read_bytes().endswith(b"partial")    # the savez's own file
