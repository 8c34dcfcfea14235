"""rl-baselines3-zoo trains the same task as python -m train from the same yml.

Each env-id section of agents/hyperparams/*.yml holds its ``env_kwargs``, where rl_zoo3's
ExperimentManager reads them (it ignores a top-level section).  The zoo's run is checked on what it
built: its saved config, and the episodes its Monitor logged (control_hz 50 and episode_s 10 give
at most 500 steps; the default env would run 4000-step episodes, none of which ends in 1000 steps;
terminate_fall_deg 45 ends episodes early).
"""
from __future__ import annotations

import csv
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from train import config as cfgmod

ROOT = Path(__file__).resolve().parent.parent
PEN = "DoublePendulumBalance-v0"


class _ZooLoader(yaml.SafeLoader):
    """Reads the zoo's config.yml (an OrderedDict dump) without constructing arbitrary objects."""


_ZooLoader.add_constructor("tag:yaml.org,2002:python/object/apply:collections.OrderedDict",
                           lambda loader, node: dict(loader.construct_sequence(node.value[0], deep=True)))


@pytest.mark.slow
@pytest.mark.full   # rl_zoo3's own training loop on the project's yml: make test-full
def test_rl_zoo3_trains_the_yml_task(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    cmd = [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", PEN, "-n", "1000", "--gym-packages", "envs",
           "--conf-file", "agents/hyperparams/ppo.yml", "-f", str(tmp_path), "--seed", "0", "--eval-freq", "-1",
           "--hyperparams", "n_envs:2", "n_steps:256", "batch_size:128", "n_epochs:1"]
    p = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-3000:]
    run = tmp_path / "ppo" / f"{PEN}_1"
    saved = yaml.load((run / PEN / "config.yml").read_text(), Loader=_ZooLoader)
    _, ours = cfgmod.load_hyperparams("ppo", PEN)
    assert saved["env_kwargs"] == ours == {"control_hz": 50.0, "episode_s": 10.0, "terminate_fall_deg": 45.0}
    lengths = []
    for f in run.glob("*.monitor.csv"):
        with open(f) as fh:
            next(fh)  # the Monitor's JSON header line
            lengths += [int(r["l"]) for r in csv.DictReader(fh)]
    assert lengths, "the zoo's envs finished no episode in 1000 steps: not the yml's 10 s episodes at 50 Hz"
    assert max(lengths) <= 500 and min(lengths) < 500, lengths  # 50 Hz x 10 s, ended early by the fall limit
    assert (run / f"{PEN}.zip").is_file() and (run / PEN / "vecnormalize.pkl").is_file()
