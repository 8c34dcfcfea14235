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
