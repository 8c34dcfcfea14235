"""A training run's checkpoints: where they are, how they are written, which one a resume takes.

A checkpoint at ``n`` env steps is, in ``RUN_DIR/checkpoints/``:

* ``rl_model_vecnormalize_{n}_steps.pkl`` -- the VecNormalize statistics (runs that normalize);
* ``rl_model_replay_buffer_{n}_steps.pkl`` -- the replay buffer (off-policy algorithms; only the newest
  is kept, each is tens of MB);
* ``rl_model_{n}_steps.zip`` -- the model, written **last**.

Every file is written atomically (:func:`envs.files.atomic_path`: whole or not at all) and the model's
zip after the files that go with it, so a process killed at any instant leaves either a whole
checkpoint or none at ``n``: a zip found in the folder always has its statistics beside it, and
:func:`latest_checkpoint` (what ``--resume`` reads) never picks a half-written one.  stable-baselines3's
own ``CheckpointCallback`` writes the model first and in place, so a kill while it saves (SIGKILL, a
full disk) could leave a truncated zip, or a zip without its statistics, as the newest checkpoint.

The same goes for a finished run's ``model.zip`` and ``vecnormalize.pkl`` (:func:`save_final`).
"""
from __future__ import annotations

import re
from pathlib import Path

from stable_baselines3.common.callbacks import BaseCallback

from envs.files import atomic_path

__all__ = ["CHECKPOINTS", "latest_checkpoint", "save_checkpoint", "save_final", "prune_replay_buffers",
           "Checkpoints"]

#: the checkpoint folder inside a run folder
CHECKPOINTS = "checkpoints"

_MODEL = re.compile(r"rl_model_(\d+)_steps\.zip")
_BUFFER = re.compile(r"rl_model_replay_buffer_(\d+)_steps\.pkl")


def latest_checkpoint(run_dir) -> tuple[int, Path] | None:
    """``(steps, model zip)`` of the newest checkpoint in ``run_dir/checkpoints``, or None."""
    best = None
    for p in (Path(run_dir) / CHECKPOINTS).glob("rl_model_*_steps.zip"):
        m = _MODEL.fullmatch(p.name)
        if m and (best is None or int(m.group(1)) > best[0]):
            best = (int(m.group(1)), p)
    return best


def prune_replay_buffers(run_dir) -> None:
    """Delete all but the newest replay-buffer checkpoint in ``run_dir/checkpoints``."""
    bufs = []
    for p in (Path(run_dir) / CHECKPOINTS).glob("rl_model_replay_buffer_*_steps.pkl"):
        m = _BUFFER.fullmatch(p.name)
        if m:
            bufs.append((int(m.group(1)), p))
    for _, p in sorted(bufs)[:-1]:
        p.unlink()


def _save_model(model, path: Path) -> None:
    with atomic_path(path) as tmp:  # tmp ends in ".zip": SB3 adds no suffix
        model.save(tmp)


def _save_stats(model, path: Path) -> None:
    vn = model.get_vec_normalize_env()
    if vn is not None:
        with atomic_path(path) as tmp:
            vn.save(str(tmp))


def save_checkpoint(model, run_dir, off_policy: bool) -> int:
    """Write a whole checkpoint of ``model`` at its ``num_timesteps`` (module notes); return the steps.

    Parameters
    ----------
    model : stable_baselines3.common.base_class.BaseAlgorithm
        The model being trained (its VecNormalize, if any, is saved with it).
    run_dir : str or os.PathLike
        The run folder; the checkpoint goes to its ``checkpoints/``.
    off_policy : bool
        Save the replay buffer too (and prune the older ones).
    """
    ck = Path(run_dir) / CHECKPOINTS
    n = int(model.num_timesteps)
    _save_stats(model, ck / f"rl_model_vecnormalize_{n}_steps.pkl")
    if off_policy:
        with atomic_path(ck / f"rl_model_replay_buffer_{n}_steps.pkl") as tmp:  # ends in ".pkl": kept as is
            model.save_replay_buffer(tmp)
    _save_model(model, ck / f"rl_model_{n}_steps.zip")
    if off_policy:
        prune_replay_buffers(run_dir)
    return n


def save_final(model, run_dir) -> None:
    """Write a finished run's ``vecnormalize.pkl`` (if it normalizes) and then its ``model.zip``, atomically."""
    run_dir = Path(run_dir)
    _save_stats(model, run_dir / "vecnormalize.pkl")
    _save_model(model, run_dir / "model.zip")


class Checkpoints(BaseCallback):
    """A whole checkpoint (:func:`save_checkpoint`) every ``save_freq`` calls (a call is one step of the
    ``n_envs`` envs, so every ``save_freq * n_envs`` env steps, as ``CheckpointCallback`` counts)."""

    def __init__(self, save_freq: int, run_dir, off_policy: bool):
        super().__init__()
        if int(save_freq) < 1:
            raise ValueError(f"save_freq must be >= 1, got {save_freq!r}")
        self.save_freq, self.run_dir, self.off_policy = int(save_freq), Path(run_dir), bool(off_policy)

    def _on_step(self) -> bool:
        if self.n_calls % self.save_freq == 0:
            save_checkpoint(self.model, self.run_dir, self.off_policy)
        return True
