"""The speed work's vectorised / restructured routines equal the scalar ones they replaced.

Tests (fast, no env):

* :class:`agents.wrappers.PendulumStateFeedback`'s batched ``transform_action``
  equals the per-row computation it replaced (a Python loop over the batch rows,
  :func:`baselines.pendulum.virtual_state` and ``StateFeedback.gain`` per row)
  to 1e-12, with and without the gate and blend;
* :class:`baselines.pendulum.SwitchingController` and ``StateFeedback`` (one
  virtual-link evaluation per step, scalar math) give the actions of the
  reference formulas (``virtual_state`` / ``virtual_dynamics`` called per use)
  on random observations;
* ``arm-mvc-scheduled``'s per-step path gives the actions of the full re-linearization.

Run as a script, it is the before/after comparison of the speed work
(docs/statistics.md, Speed): ``python tests/test_speed_equivalence.py dump OUT.json``
runs two episodes of every (scenario, controller member) of the ``robustness``
suite's plan (the first two episodes of the first job of each, as
``python -m eval`` plans them) and writes their per-episode metrics;
``python tests/test_speed_equivalence.py compare A.json B.json`` prints the
largest difference per (scenario, controller) and exits 1 unless all are
bit-identical.
"""
from __future__ import annotations

import json
import math
import sys

import numpy as np
import pytest


# ----------------------------------------------------------------- reference (the replaced scalar code)
def _prior_reference(action, obs, scale=0.5, gate=None, blend=False):
    """The per-row PendulumStateFeedback.transform_action before the speed work (verbatim logic)."""
    from agents.wrappers import PendulumStateFeedback, pendulum_lqr_cost_matrix
    from baselines.pendulum import virtual_state
    sfc = PendulumStateFeedback.controller()
    obs = np.asarray(obs, dtype=np.float64)
    flat = obs.reshape(-1, obs.shape[-1])
    xs = [virtual_state(sfc.params, o) for o in flat]
    gains = []
    for o in flat:
        a = abs((float(o[2]) + math.pi) % (2 * math.pi) - math.pi)
        gains.append(np.array([np.interp(a, sfc.grid, sfc.table[:, k]) for k in range(4)]))
    prior = np.array([-k @ x for k, x in zip(gains, xs)]) / sfc.torque_limit
    prior = np.clip(prior, -1.0, 1.0)
    g = np.ones(len(flat))
    if gate is not None:
        P = pendulum_lqr_cost_matrix()
        g = np.exp(-(np.array([x @ P @ x for x in xs]) / gate) ** 2)
    prior = (prior * g).reshape(obs.shape[:-1] + (1,))
    a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
    if blend:
        a = a * (1.0 - g).reshape(obs.shape[:-1] + (1,))
    return np.clip(prior + scale * a, -1.0, 1.0).astype(np.float32), prior


def _pendulum_obs(rng, n):
    """Observations spread over the states an episode visits (and beyond: |θ3| up to 180°)."""
    obs = np.empty((n, 6))
    obs[:, 0] = math.pi / 2 + rng.uniform(-0.3, 0.3, n)
    obs[:, 1] = rng.uniform(-1.0, 1.0, n)
    obs[:, 2] = rng.uniform(-math.pi, math.pi, n) * rng.choice([0.15, 1.0, 1.2], n)
    obs[:, 3:] = rng.normal(0, 2.0, (n, 3))
    return obs


@pytest.mark.parametrize("kw", [{}, {"gate": 2.0}, {"gate": 0.5, "blend": True}, {"scale": 2.0}])
def test_pendulum_prior_batched_equals_per_row(kw):
    from agents.wrappers import PendulumStateFeedback
    rng = np.random.default_rng(7)
    obs = _pendulum_obs(rng, 400).astype(np.float32)   # the policy feeds float32 observations
    act = rng.uniform(-1.3, 1.3, (400, 1)).astype(np.float32)
    want, want_prior = _prior_reference(act, obs, **kw)
    got = PendulumStateFeedback.transform_action(act, obs, **kw)
    assert got.shape == want.shape == (400, 1) and got.dtype == np.float32
    # the float64 prior before the cast: to 1e-12 (float reordering at most)
    got_prior = PendulumStateFeedback.prior(obs, **{k: v for k, v in kw.items() if k == "gate"})
    assert np.max(np.abs(got_prior - want_prior)) <= 1e-12
    # the float32 env action: equal here (measured); a 1e-16 reordering elsewhere may move one float32 ulp
    assert np.max(np.abs(got.astype(np.float64) - want)) <= 2.0 ** -23
    # one observation (no batch axis) and a (2, 3, 6) batch keep their shapes
    one = PendulumStateFeedback.transform_action(act[0], obs[0], **kw)
    assert one.shape == (1,) and abs(float(one[0]) - float(want[0, 0])) <= 2.0 ** -23
    many = PendulumStateFeedback.transform_action(act[:6].reshape(2, 3, 1), obs[:6].reshape(2, 3, 6), **kw)
    assert many.shape == (2, 3, 1) and np.array_equal(many.reshape(6, 1), got[:6])


def _hybrid_reference_act(ctrl, obs):
    """SwitchingController.act before the speed work (virtual state recomputed per use)."""
    from baselines.pendulum import _wrap, virtual_dynamics, virtual_state
    x = virtual_state(ctrl.params, obs)
    upper = x[2] if ctrl.switch_angles == "virtual" else _wrap(float(obs[1]))
    dev = max(abs(x[0]), abs(upper))
    inside = dev < ctrl.enter
    new = ctrl.mode
    if ctrl.mode is None:
        new = "sfc" if inside else "fuzzy"
    elif ctrl.mode == "fuzzy" and inside:
        new = "sfc"
    elif ctrl.mode == "sfc" and dev > ctrl.exit:
        new = "fuzzy"
    ctrl.mode = new
    if new == "sfc":
        s = ctrl.sfc
        a = abs(_wrap(float(obs[2])))
        k = np.array([np.interp(a, s.grid, s.table[:, j]) for j in range(4)])
        tau = float(-k @ virtual_state(ctrl.params, obs))
    else:
        second = _wrap(float(obs[1])) if ctrl.fuzzy_input == "theta2" else x[2]
        th2d = ctrl.fuzzy(x[0], second)
        n = ctrl.nfc
        d11, d12, d22, n1, n2 = virtual_dynamics(n.params, obs, n.coriolis_form)
        x2 = virtual_state(n.params, obs)
        e, edot = th2d - x2[2], 0.0 - x2[3]
        U = 0.0 + 2 * n.zeta * n.omega_n * edot + n.omega_n ** 2 * e
        from baselines.design import nfc_dbar
        tau = nfc_dbar(d11, d12, d22, n.dbar_form) * U + (n2 - d12 / d11 * n1)
    return np.array([tau / ctrl.torque_limit])


def test_capture_predictions_equal_the_matrix_products_they_replaced():
    """baselines.pendulum.capture_predictions (einsum) gives the floats of the stacked ``predict_rows @ x`` it
    replaced and of the scalar path's ``(201, 2, 4) @ x`` (SwitchingController.predicted_capture), bit for bit:
    one model for the batch and a model per row, on the controller's own transition rows and on random rows
    spanning eight decades."""
    from baselines import pendulum as P
    from envs.models import PendulumParams

    def old(rows, lim, x):
        return np.max(np.abs((rows @ x[:, None, :, None])[..., 0]), axis=1)

    sw = P.SwitchingController(PendulumParams(), 2.0, entry="predicted")
    rng = np.random.default_rng(5)
    cases = [(sw._predict_rows[None], rng.standard_normal((64, 4)) * [0.2, 0.05, 2.0, 0.5])]
    for k in range(12):
        n = int(rng.integers(1, 80))
        m = 1 if k % 3 == 0 else n
        rows = rng.standard_normal((m, 201, 2, 4)) * 10.0 ** rng.uniform(-4, 4, (m, 201, 2, 4))
        cases.append((rows, rng.standard_normal((n, 4)) * 10.0 ** rng.uniform(-4, 3, (n, 4))))
    lim = np.array([math.radians(9.5), 0.3])
    for rows, x in cases:
        want = old(rows, lim, x)
        y = (np.einsum("tij,nj->nti", rows[0], x) if rows.shape[0] == 1 else np.einsum("ntij,nj->nti", rows, x))
        got = np.max(np.abs(y), axis=1)
        assert np.array_equal(got, want)
        assert np.array_equal(P.capture_predictions(rows, lim, x), np.all(want < lim, axis=1))
        if rows.shape[0] == 1:   # the scalar path, one state at a time
            for i in range(min(len(x), 8)):
                assert np.array_equal(np.max(np.abs(rows[0] @ x[i]), axis=0), want[i])


def test_pendulum_baselines_equal_reference_formulas():
    from baselines.pendulum import StateFeedback, SwitchingController, virtual_state
    from envs.params import PendulumParams
    p = PendulumParams()
    rng = np.random.default_rng(3)
    obs = _pendulum_obs(rng, 300)
    obs[::3, :2] = [math.pi / 2 + 0.01, 0.01]   # some inside the SFC box
    sfc = StateFeedback(p, 2.0)
    for o in obs:
        s = abs((float(o[2]) + math.pi) % (2 * math.pi) - math.pi)
        k = np.array([np.interp(s, sfc.grid, sfc.table[:, j]) for j in range(4)])
        assert sfc.act(o)[0] == float(-k @ virtual_state(p, o)) / 2.0
    for kw in ({}, {"fuzzy_input": "theta_v", "switch_angles": "joint"}, {"coriolis_form": "printed"}):
        hyb, ref = SwitchingController(p, 2.0, nfc={k: v for k, v in kw.items() if k == "coriolis_form"},
                                       **{k: v for k, v in kw.items() if k != "coriolis_form"}), None
        ref = SwitchingController(p, 2.0, nfc={k: v for k, v in kw.items() if k == "coriolis_form"},
                                  **{k: v for k, v in kw.items() if k != "coriolis_form"})
        modes = set()
        for o in obs:
            got = hyb.act(o)
            want = _hybrid_reference_act(ref, o)
            assert hyb.mode == ref.mode
            modes.add(hyb.mode)
            assert got[0] == want[0], (o, got, want, hyb.mode)
        assert modes == {"sfc", "fuzzy"}


def test_scheduled_mvc_equals_full_relinearization():
    """arm-mvc-scheduled's per-step path (M(q), T_p, decoupling gains) gives the actions of the full
    re-linearization (MultivariableController._gains_at every step), bit for bit."""
    from baselines.arm import MultivariableController
    from envs.models import arm_chain
    from envs.params import ArmParams

    class Full(MultivariableController):
        def _scheduled_gains_at(self, q, qd):
            self._gains_at(q, qd)

    chain = arm_chain(ArmParams())
    fast, full = (C(chain, 0.005, (1e6, 1e6), scheduled=True) for C in (MultivariableController, Full))  # no saturation
    rng = np.random.default_rng(11)
    obs = np.zeros((300, 12))
    obs[:, :8] = rng.uniform(-1.5, 1.5, (300, 8))
    for k, o in enumerate(obs):
        a, _ = fast.predict(o, episode_start=k == 0)
        b, _ = full.predict(o, episode_start=k == 0)
        assert np.array_equal(a, b) and np.array_equal(fast.gamma, full.gamma)
        assert np.array_equal(fast.Q_P, full.Q_P) and np.array_equal(fast.T_p, full.T_p)


# ----------------------------------------------------------------- the before/after comparison (a script)
def dump(out_path: str, episodes_per_key: int = 2, suite: str = "robustness") -> None:
    """Per-episode metrics of ``episodes_per_key`` episodes of every (scenario, kind, controller) of ``suite``."""
    from eval.run.prepare import EvalArgs, prepare
    from eval.run.rollout import run_job
    _, _, jobs, _ = prepare(EvalArgs(suite=suite, out="/nonexistent", quiet=True), [])
    first: dict = {}
    for j in jobs:
        for ep in j["episodes"]:
            key = (ep["scenario"], j["kind"], j["controller"])
            first.setdefault(key, dict(j, episodes=[]))
            if len(first[key]["episodes"]) < episodes_per_key:
                first[key]["episodes"].append(dict(ep, showcase=False))
    rows = []
    for key, job in first.items():
        _, res, cpu = run_job(job)
        rows.append({"key": list(key), "cpu_s": cpu,
                     "episodes": [{"seed": r["seed"], "condition_index": r["condition_index"],
                                   "metrics": {k: repr(v) for k, v in r["metrics"].items()}} for r in res]})
        print(f"{key}: {len(res)} episodes, {cpu:.2f} CPU s", flush=True)
    with open(out_path, "w") as f:
        json.dump(rows, f, indent=1)


def compare(a_path: str, b_path: str) -> int:
    a, b = (json.load(open(p)) for p in (a_path, b_path))
    bad = 0
    bk = {tuple(r["key"]): r for r in b}
    for r in a:
        key = tuple(r["key"])
        other = bk.get(key)
        if other is None:
            print(f"{key}: missing in {b_path}")
            bad += 1
            continue
        diffs = []
        for ea, eb in zip(r["episodes"], other["episodes"]):
            for m, va in ea["metrics"].items():
                vb = eb["metrics"].get(m)
                if va != vb:
                    diffs.append(f"{m}: {va} != {vb}")
        n = sum(len(e["metrics"]) for e in r["episodes"])
        print(f"{'/'.join(key):<60} {len(r['episodes'])} episodes, {n} metrics: "
              + ("bit-identical" if not diffs else f"{len(diffs)} differ: {diffs[:3]}")
              + f"   CPU s {r['cpu_s']:.2f} -> {other['cpu_s']:.2f}")
        bad += bool(diffs)
    print("ALL BIT-IDENTICAL" if not bad else f"{bad} (scenario, controller) keys differ")
    return 1 if bad else 0


if __name__ == "__main__":
    if len(sys.argv) >= 3 and sys.argv[1] == "dump":
        dump(sys.argv[2], *(int(x) for x in sys.argv[3:4]))
    elif len(sys.argv) == 4 and sys.argv[1] == "compare":
        raise SystemExit(compare(sys.argv[2], sys.argv[3]))
    else:
        raise SystemExit("usage: python tests/test_speed_equivalence.py dump OUT.json [EPISODES] | compare A.json B.json")
