"""The committed agents: manifest integrity, sha256 refusal, and their recorded scores still reached.

Every committed agent's files are checked against their sha256 and its manifest entry for completeness.
``make test`` re-scores one agent of every *code path* (:func:`code_path`: the task, the engine, the algorithm, the env
kwargs, the observation normalization and the wrappers the Policy runs at inference), the lowest training seed
of the first group, by name, that takes it; ``make test-agents`` (pytest's ``--all-agents``) re-scores every
agent.  The seeds of a group, and the groups of one code path, differ only in their weights and constants: a
change to the envs or the policy code that breaks an agent breaks every agent of its path, so it fails on the
one re-scored (the weights themselves are checked against their sha256 in every run).  Re-scoring the committed
agents costs about 1.5-3.5 CPU s each at 50 Hz and 11-22 s each for the residuals over the adaptive baseline
at 200 Hz, which put ``make test`` over its 5 minutes.
Each agent is re-scored as its manifest entry's ``check`` record was measured when it was recorded
(:func:`agents.score.check`: the first :data:`~agents.score.N_CHECK` committed evaluation seeds, plus the
paper's start for the pendulum, on the engine named in the record's ``env_kwargs``) and must do at least as
well: success not lower, RMS within the tolerances (rollouts are deterministic, so on an unchanged env the
numbers repeat exactly; the tolerances only absorb harmless floating-point drift).  ``make test`` re-scores
the first episode of each start (the pendulum: the paper's start and the first random start; the arm: the
first seed) against the record's per-episode values; ``--all-agents`` re-scores the whole check against its
aggregates.  An episode's numbers do not depend on the others run beside it (the agents pad their batches:
``test_agent_episode_does_not_depend_on_its_batch``).  Every record's aggregates must be what its
per-episode values give (:func:`agents.score.aggregates`); a record without them (a user manifest written
before they were kept) is re-scored whole, with a warning.  A change to the envs that breaks an agent fails here.
The full 20-seed score is in the manifest (``score``), reproduced by ``python -m agents.score NAME``.
"""
from __future__ import annotations

import json
import shutil
import warnings

import numpy as np
import pytest

import agents
from agents.algos import RECURRENT
from agents.policy import baseline_prior
from agents.score import EVAL_SEEDS, N_CHECK, aggregates, score

NAMES = agents.names()
TASKS = ("DoublePendulumBalance-v0", "TwoLinkArmTracking-v0")


def code_path(name: str) -> tuple:
    """What re-scoring agent ``name`` runs: its task, the engine of its check record, algorithm (a recurrent one
    is its own), env kwargs and observation normalization, and, by class, the wrappers of its spec that its Policy applies at inference
    (observation and action transforms, the history and whether it has a long memory, a prior with its baseline, the baseline's kwargs and its gate,
    its feedforward (none, fixed or adaptive), an identified plant with its baseline's kwargs and whether its scales have a fixed encoding); reward shaping and training curricula are left
    out, as the Policy leaves them out."""
    e = agents.entry(name)
    runs = []
    for n, kw in agents.wrappers.normalize_spec(e.get("env_wrapper")):
        cls = agents.wrappers.get_wrapper(n)
        prior = baseline_prior([{n: kw}])
        if prior is not None:   # the baseline, its kwargs and whether a gate and hand-over surround it select code
            runs.append((cls.__name__, prior["controller"], json.dumps(prior["controller_kwargs"], sort_keys=True),
                         prior["gate"] is not None, prior["blend"],
                         None if prior["feedforward"] is None else type(prior["feedforward"]).__name__))
        elif getattr(cls, "carries_controller", False):   # IdentifiedPlant: its baseline, kwargs and encoding
            ckw = cls.check_kwargs(**kw)
            runs.append((cls.__name__, ckw["controller"], json.dumps(ckw["controller_kwargs"], sort_keys=True),
                         ckw["encoding_std"] is not None))
        elif getattr(cls, "stateful", False):   # ObsActionHistory: a long memory shows its buffer at an index
            runs.append((cls.__name__, bool((kw or {}).get("long_steps", 0))))
        elif hasattr(cls, "transform") or hasattr(cls, "transform_action"):
            runs.append(cls.__name__)
    engine = e["check"]["env_kwargs"].get("engine", "pybullet")   # the physics its check record was measured on
    return (e["env_id"], engine, e["algo"], json.dumps(e["env_kwargs"], sort_keys=True),
            json.dumps(e.get("normalize")), tuple(runs))


#: the lowest training seed of each group on each task (a group name can span both tasks)
FIRST_SEEDS = [members[0] for env_id in TASKS for members in agents.groups(env_id).values()]
#: one agent per code path, re-scored by make test (every agent with --all-agents)
RESCORED = frozenset({code_path(n): n for n in sorted(FIRST_SEEDS, reverse=True)}.values())
RMS_TOL_DEG = 0.1
# Relative part of the RMS tolerance: numbers measured on one x86-64 CPU are repeated by another only to the
# last bits (torch's and numba's kernels pick other vector paths), and an agent that does not solve its task
# amplifies those bits over an episode: measured on PyBullet, with the checks recorded on an Intel Xeon and
# re-run on an AMD EPYC, ppo-dip-s0 3.39 deg against its recorded 3.29 (+3.2 %), td3-arm-s2 1.380 against
# 1.339 (+3.1 %), every other agent within the absolute tolerance.  5 % keeps a broken env (errors of tens of
# percent or a lost success) failing here.
RMS_REL_TOL = 0.05
PEN = "DoublePendulumBalance-v0"


def test_manifest_entries_complete():
    doc = agents.read_manifest()
    assert doc["agents"], "no committed agents"
    assert doc["eval_seeds"]["list"] == list(EVAL_SEEDS)
    train_seeds = {s for e in doc["agents"].values() for s in range(16 * e["seed"], 16 * e["seed"] + 16)}
    assert not train_seeds & set(EVAL_SEEDS), "evaluation seeds overlap training env seeds"
    for name, e in doc["agents"].items():
        group = e.get("group", e["algo"])
        assert group == e["algo"] or group.startswith(f"{e['algo']}-"), (name, group)  # e.g. ppo, ppo-res, ppo-res-mix
        assert name == f"{group}-{agents.ENV_SHORT[e['env_id']]}-s{e['seed']}"
        if "-res" in group:  # a residual agent: its prior is in its wrapper spec, so the Policy applies it
            assert agents.wrappers.has_prior(e["env_wrapper"]), name
        for key in ("command", "wall_time_s", "timesteps", "env_steps_per_s", "hardware", "versions", "score",
                    "check", "env_kwargs"):
            assert key in e, f"{name}: manifest lacks {key}"
        assert e["command"].startswith("python -m train ") and f"--seed {e['seed']}" in e["command"]
        assert set(e["files"]) == {"model", "vecnormalize"}


def test_groups_and_names():
    g = agents.groups("DoublePendulumBalance-v0")
    assert g and all(len(v) >= 1 for v in g.values())
    for group, members in g.items():
        assert all(n.startswith(f"{group}-dip-") for n in members)
    assert sorted(sum(agents.groups().values(), [])) == NAMES
    with pytest.raises(ValueError, match="unknown agent"):
        agents.load("ppo-dip-s99")
    members = g["sac-hist-1f-long-300k"]
    assert agents.expand(["sac-hist-1f-long-300k", "ppo-dip-s0"]) == members + ["ppo-dip-s0"]
    assert [agents.entry(n)["seed"] for n in members] == [0, 1, 2]
    with pytest.raises(ValueError, match=r"unknown agent\(s\) \['ppo-dip-s99'\]"):
        agents.expand(["ppo-dip-s0", "ppo-dip-s99"])


def test_every_committed_agents_files_match_their_sha256():
    for name in NAMES:
        paths = agents.verify(name)   # raises on a missing file or another sha256
        assert set(paths) == {"model", "vecnormalize"} and all(p.is_file() for p in paths.values()), name


def test_rescored_agents_cover_every_code_path():
    """make test re-scores one agent of every code path of every group on each task (the lowest training seed
    of the first group, by name, on that path), and a group's seeds all run one path."""
    assert {code_path(n) for n in RESCORED} == {code_path(n) for n in NAMES}
    for env_id in TASKS:
        for group, members in agents.groups(env_id).items():
            assert {code_path(n) for n in members} == {code_path(members[0])}, group
    # the paths kept apart: the recurrent agent, the history, a prior, the rate (the two adaptive residuals)
    assert code_path("ppo-lstm-rand-mix-arm-s0") != code_path("ppo-rand-mix-arm-s0")
    assert code_path("ppo-hist-rand-mix-arm-s0") != code_path("ppo-rand-mix-arm-s0")
    assert code_path("ppo-res-adaptive-1f-mix-dip-s0") != code_path("ppo-res-adaptive-1f-50hz-dip-s0")
    assert code_path("ppo-res-hist-1f-id-dip-s0") != code_path("ppo-res-adaptive-1f-50hz-dip-s0")   # gate, base sfc
    assert code_path("ppo-res-dip-s0") != code_path("ppo-dip-s0")
    # and joined: training-only wrappers (a nominal share, the reward) do not split a path
    assert code_path("ppo-rand-mix-arm-s0") == code_path("ppo-rand-arm-s0")


def _without_episodes(rec: dict) -> dict:
    """A check record's aggregates alone (its per-episode lists dropped)."""
    return {k: _without_episodes(v) if isinstance(v, dict) else v for k, v in rec.items() if k != "per_episode"}


def test_check_records_aggregates_follow_from_their_episodes():
    """Every check record's aggregates are what its per-episode values give (agents.score.aggregates): what
    make test re-scores, an agent's first episodes, is compared with those values.  A committed record must
    have them; a user agent's record from before they were kept gets a warning (its re-score then runs the
    whole check)."""
    committed = set(agents.read_manifest()["agents"])
    for name in NAMES:
        rec = agents.entry(name)["check"]
        try:
            agg = aggregates(rec)
        except ValueError as err:
            if name in committed:
                raise AssertionError(f"{name}: {err}") from err
            warnings.warn(f"{name}: {err}")
            continue
        stored = {k: v for k, v in _without_episodes(rec).items() if k not in ("env_id", "env_kwargs", "seeds")}
        assert agg == stored, name


def rescored_seeds(name: str, rec: dict, all_agents: bool) -> list[int]:
    """The evaluation seeds test_committed_agent_reaches_recorded_score re-scores agent ``name`` on: the check's
    :data:`~agents.score.N_CHECK` with ``--all-agents``, else the first (for the pendulum: the paper's start and
    the first random start), compared with the record's per-episode values; a record without them (a user
    manifest written before they were kept) gets the whole check and a warning."""
    if all_agents:
        return list(EVAL_SEEDS[:N_CHECK])
    try:
        aggregates(rec)
    except ValueError as err:
        warnings.warn(f"{name}: {err}; re-scoring its whole check instead of its first episodes (re-export the "
                      "agent, python -m train.export, or re-measure a committed one: python -m agents.score "
                      "--update-manifest --checks-only NAME)")
        return list(EVAL_SEEDS[:N_CHECK])
    return list(EVAL_SEEDS[:1])


def test_rescored_seeds_fall_back_to_the_whole_check_without_episodes():
    rec = agents.entry(sorted(RESCORED)[0])["check"]
    assert rescored_seeds("x", rec, all_agents=False) == [EVAL_SEEDS[0]]
    assert rescored_seeds("x", rec, all_agents=True) == list(EVAL_SEEDS[:N_CHECK])
    with pytest.warns(UserWarning, match="no per-episode values.*re-scoring its whole check"):
        assert rescored_seeds("x", _without_episodes(rec), all_agents=False) == list(EVAL_SEEDS[:N_CHECK])
    pen = agents.entry(next(n for n in NAMES if agents.entry(n)["env_id"] == PEN))["check"]
    short = json.loads(json.dumps(pen))
    del short["random"]["per_episode"]["rms_theta1_deg"][-1]
    with pytest.raises(ValueError, match="'random' start.*per_episode must hold"):
        aggregates(short)
    edited = json.loads(json.dumps(pen))
    edited["random"]["rms_theta1_deg_mean"] *= 0.5
    assert aggregates(edited)["random"] != _without_episodes(edited)["random"]


def _assert_reaches(got: dict, rec: dict, env_id: str, where) -> None:
    """``got`` does at least as well as ``rec`` (both aggregates, or both one episode's values): the success rate
    not lower, the RMS within the tolerances."""
    if env_id == PEN:
        ok, rms = ("success_rate", "rms_theta1_deg_mean") if "success_rate" in rec else ("success", "rms_theta1_deg")
        assert got[ok] >= rec[ok], (where, got, rec)
        tol = RMS_TOL_DEG
    else:
        rms, tol = ("rms_deg" if "rms_deg" in rec else "rms_error_deg"), RMS_TOL_DEG * 0.1
    r = rec[rms]
    assert got[rms] <= r + max(tol, RMS_REL_TOL * r), (where, got, rec)


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_committed_agent_reaches_recorded_score(name, request):
    all_agents = request.config.getoption("--all-agents")
    if name not in RESCORED and not all_agents:
        pytest.skip("its code path is re-scored on another agent: make test-agents (--all-agents) re-scores every "
                    "agent")
    pol = agents.load(name)  # checks sha256 first
    e = agents.entry(name)
    assert (pol.kind, pol.algo, pol.seed, pol.env_id) == ("agent", e["algo"], e["seed"], e["env_id"])
    assert pol.env_kwargs == e["env_kwargs"]
    rec = e["check"]
    assert rec["seeds"] == [EVAL_SEEDS[0], EVAL_SEEDS[N_CHECK - 1], N_CHECK]
    seeds = rescored_seeds(name, rec, all_agents)
    engine = {"engine": rec["env_kwargs"].get("engine", "pybullet")}
    got = score(pol, env_kwargs=engine, seeds=seeds, per_episode=True)
    parts = ("paper", "random") if pol.env_id == PEN else (None,)
    for part in parts:
        g, r = (got, rec) if part is None else (got[part], rec[part])
        if len(seeds) == N_CHECK:
            _assert_reaches(g, r, pol.env_id, part)
        else:  # the first episode against its recorded values
            g, r = ({k: v[0] for k, v in x["per_episode"].items()} for x in (g, r))
            assert g["seed"] == r["seed"] == EVAL_SEEDS[0], (part, g, r)
            _assert_reaches(g, r, pol.env_id, (part, "first episode"))


def test_tampered_file_is_refused(tmp_path):
    name = NAMES[0]
    e = agents.entry(name)
    for role, info in e["files"].items():
        shutil.copyfile(agents.TRAINED_DIR / info["path"], tmp_path / info["path"])
    manifest = tmp_path / "manifest.json"
    manifest.write_text(json.dumps({"agents": {name: e}}))
    agents.verify(name, manifest)  # the intact copy passes
    p = tmp_path / e["files"]["model"]["path"]
    data = bytearray(p.read_bytes())
    data[len(data) // 2] ^= 0x01
    p.write_bytes(bytes(data))
    with pytest.raises(ValueError, match="sha256 .* refusing to load"):
        agents.load(name, manifest=manifest)
    p.unlink()
    with pytest.raises(ValueError, match="missing"):
        agents.load(name, manifest=manifest)
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ValueError, match="cannot read agent manifest"):
        agents.load(name, manifest=bad)


def test_policy_checks_env_and_batches():
    import gymnasium as gym
    import envs  # noqa: F401
    name = NAMES[0]
    pol = agents.load(name)
    env = gym.make(pol.env_id, **pol.env_kwargs)
    obs, _ = env.reset(seed=EVAL_SEEDS[0])
    agents.load(name, env=env)
    a, _ = pol.predict(obs)
    b, _ = pol.predict(np.stack([obs] * 3))
    assert b.shape == (3,) + a.shape and np.allclose(b[1], a)
    if "control_hz" in pol.env_kwargs:
        other = gym.make(pol.env_id, control_hz=pol.env_kwargs["control_hz"] * 2)
        with pytest.raises(ValueError, match="control_hz"):
            agents.load(name, env=other)


def test_diagnose_tells_the_plain_agents_failure_from_dip_sfc():
    """agents.score.diagnose, the numbers behind agents/README.md's account of the plain pendulum agents:
    from the paper's start dip-sfc never touches the stop, needs a torque RMS of 0.07 N·m and keeps the LQR
    cost-to-go at 0.47 or below; ppo-dip-s0 chatters (torque RMS 0.9 N·m, mean |Δτ| 1.1 N·m) and touches,
    its cost-to-go above 5 for the steps before the touch (measured values; bounds with margin)."""
    import gymnasium as gym

    import baselines
    from agents.score import diagnose
    (sfc,) = diagnose(baselines.make("dip-sfc", gym.make(PEN)), PEN, seeds=[900000], starts=("paper",))
    assert sfc["stop_steps"] == 0 and sfc["torque_rms"] < 0.1 and sfc["max_lqr_cost"] < 0.6 and not sfc["before_touch"]
    (ppo,) = diagnose(agents.load("ppo-dip-s0"), seeds=[900000], starts=("paper",))
    assert ppo["stop_steps"] > 0 and ppo["torque_rms"] > 0.5 and ppo["mean_dtau"] > 0.5
    assert min(row[3] for row in ppo["before_touch"][:-1]) > 5.0
    (arm,) = diagnose(agents.load("ppo-res-arm-s0"), seeds=[900000])
    assert max(arm["rms_after_1s_deg"]) < 0.02 < max(arm["max_first_1s_deg"])


def test_agent_episode_does_not_depend_on_its_batch():
    """A feed-forward agent pads its network's input to PAD_ROWS rows itself (agents.policy.Policy._feedforward;
    so it is rows_independent and the episode loop does not pad it), a recurrent one is padded by envs.episode:
    an agent's episode is the same alone, in a batch of 2 and in a batch of 3 (without the padding a 2- and a
    4-row batch differed by 0.5 rad: float32 products round differently per batch size and the pendulum is
    chaotic)."""
    from envs.episode import PAD_ROWS, _pad_rows, make_env, rollout, rollout_batch
    pol = agents.load("ppo-dip-s0")
    lstm = agents.load(next(n for n in agents.names() if agents.entry(n)["algo"] in RECURRENT))
    assert (_pad_rows(pol), _pad_rows(lstm)) == (1, PAD_ROWS)
    mk = lambda: make_env(PEN, dict(pol.env_kwargs, episode_s=6.0))  # noqa: E731
    alone = rollout(mk(), pol, EVAL_SEEDS[1])[0]["qpos"]
    two = rollout_batch([mk(), mk()], pol, list(EVAL_SEEDS[:2]))[0][1]["qpos"]
    three = rollout_batch([mk(), mk(), mk()], pol, list(EVAL_SEEDS[:3]))[0][1]["qpos"]
    assert np.array_equal(alone, two) and np.array_equal(alone, three)


def test_deterministic_actor_is_model_predict_bit_for_bit():
    """agents.inference.deterministic_actor, the shortcut Policy.predict takes for PPO, SAC and TD3: the same
    float32 actions as SB3's ``model.predict(deterministic=True)``, bit for bit, for one committed agent of each
    algorithm on batches of 1, 3 and 8 observations (wide enough to reach the clip and the tanh's tails); a
    model it does not know (here PPO with gSDE, RecurrentPPO) gets None, so Policy calls model.predict."""
    import gymnasium as gym
    from stable_baselines3 import PPO

    import envs  # noqa: F401
    from agents.inference import deterministic_actor
    from sb3_contrib import RecurrentPPO
    rng = np.random.default_rng(0)
    first = {}
    for name in NAMES:
        first.setdefault(agents.entry(name)["algo"], name)
    assert {"ppo", "sac", "td3"} <= set(first)
    for algo in ("ppo", "sac", "td3"):
        pol = agents.load(first[algo])
        act = deterministic_actor(pol.model)
        assert act is not None and pol._act is not None, algo
        for rows in (1, 3, 8):
            x = (3.0 * rng.standard_normal((rows, pol.model.observation_space.shape[0]))).astype(np.float32)
            want, _ = pol.model.predict(x, deterministic=True)
            got = act(x)
            assert got.dtype == want.dtype and np.array_equal(got, want), (algo, rows)
    env = gym.make(PEN)
    assert deterministic_actor(PPO("MlpPolicy", env, use_sde=True, n_steps=64, device="cpu")) is None
    assert deterministic_actor(RecurrentPPO("MlpLstmPolicy", env, n_steps=64, device="cpu")) is None
