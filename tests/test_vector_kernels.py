"""The compiled kernels: the vector envs' (envs/vector.py) call the C library's ``pow`` bit for bit; every
kernel is cached on disk (envs/engines/jit.py)."""
import json
import math
import os
import shutil
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pytest
from numba import njit

from envs import vector
from envs.engines import jit
from envs.arm import step_terms as arm_terms
from envs.pendulum import step_terms as pendulum_terms

ROOT = Path(__file__).resolve().parents[1]


def _with_square(fn, square):
    """``fn`` (plain Python) with its ``square`` replaced."""
    g = dict(fn.__globals__, square=square)
    return types.FunctionType(fn.__code__, g, fn.__name__)


def _x_times_x(x):
    return x * x


def _spread(rng, n):
    """n floats of mixed magnitudes (1e-3 .. 1e3), both signs."""
    return rng.standard_normal(n) * rng.choice([1e-3, 1.0, 10.0, 1e3], n)


def test_compiled_square_is_pythons_pow_bit_for_bit():
    """The kernels' square is C ``pow(x, 2.0)``, Python's ``x ** 2``, on every one of 2,000,000 values, the
    1,699 among them where ``pow`` is not ``x * x`` (1 ulp apart) included; LLVM would have folded a call
    of ``pow`` by its own name into ``x * x`` (measured: all 1,699 then differ)."""
    square = vector._square()

    @njit
    def squares(x, out):
        for i in range(x.shape[0]):
            out[i] = square(x[i])

    x = _spread(np.random.default_rng(0), 2_000_000)
    py = np.array([v ** 2 for v in x.tolist()])
    differ = py != x * x
    assert differ.sum() == 1699  # this seed's sample: about 1 value in 1,180 (the 1-in-1,400 of envs.base.square)
    out = np.empty_like(x)
    squares(x, out)
    assert np.array_equal(out, py) and np.array_equal(out[differ], py[differ])


def test_loops_equal_python_step_terms_bit_for_bit():
    """Both compiled loops against the Python step terms row by row, on states where ``x * x`` for the
    square would change rewards: 34 of the pendulum's 100,000 (measured) and, over sigmas drawn where
    ``pow`` and ``x * x`` differ, 722 of the arm's 6,000 (measured)."""
    rng = np.random.default_rng(1)
    N = 100_000
    q = np.column_stack([math.pi / 2 + rng.uniform(-0.2, 0.2, N), rng.uniform(-0.5, 0.5, N), rng.uniform(-1, 1, N)])
    qd, a = rng.uniform(-3, 3, (N, 3)), rng.uniform(-1, 1, N)
    C, stop_dev = np.tile([0.3, 0.5, 0.2], (N, 1)) * rng.uniform(0.9, 1.1, (N, 3)), np.full(N, 0.16)
    f, b = np.empty((N, 4)), np.empty((N, 2), bool)
    vector._pendulum_loop()(q, qd, a, C, stop_dev, 0.2, 1.0, 0.01, f, b)
    mul = _with_square(pendulum_terms, _x_times_x)
    py, by_mul = [], []
    for e in range(N):
        args = (*q[e], qd[e, 1], qd[e, 2], a[e], *C[e], stop_dev[e], 0.2, 1.0, 0.01)
        py.append(pendulum_terms(*args))
        by_mul.append(mul(*args)[5])
    py = np.array(py, float)
    assert np.array_equal(f, py[:, [0, 1, 2, 5]]) and np.array_equal(b, py[:, [3, 4]].astype(bool))
    assert (np.array(by_mul) != py[:, 5]).sum() == 34

    sigmas = _spread(rng, 200_000)
    pow2 = np.array([v ** 2 for v in sigmas.tolist()])  # Python's pow (numpy's ** 2 is x * x)
    sigmas = np.abs(sigmas[(pow2 != sigmas * sigmas) & (np.abs(sigmas) > 1e-2)])[:60]
    assert len(sigmas) == 60
    n, changed = 100, 0
    loop, mul = vector._arm_loop(), _with_square(arm_terms, _x_times_x)
    for sigma in sigmas.tolist():
        qa, ref, act = rng.uniform(-1, 1, (n, 2)), rng.uniform(-1, 1, (n, 2)), rng.uniform(-1, 1, (n, 2))
        out = np.empty((n, 3))
        loop(qa, ref, act, sigma, 0.01, out)
        args = [(*qa[e], *ref[e], *act[e], sigma, 0.01) for e in range(n)]
        assert np.array_equal(out, np.array([arm_terms(*x) for x in args]))
        changed += sum(mul(*x)[2] != o for x, o in zip(args, out[:, 2]))
    assert changed == 722


def test_kernels_compile_in_sources():
    """The cache of each kernel is keyed by every file numba compiles into it (the loops': not only
    envs/vector.py)."""
    from envs.engines import analytic
    names = [[os.path.basename(f) for f in jit.compiled_sources(k)]
             for k in (vector._pendulum_loop(), vector._arm_loop(), analytic.control_step)]
    assert names == [["models.py", "pendulum.py", "vector.py"], ["arm.py", "vector.py"], ["analytic.py"]]


_PROCESS = """
import json, numpy as np
from envs import vector
rng = np.random.default_rng(2)
N = 5
f, b, out = np.empty((N, 4)), np.empty((N, 2), bool), np.empty((N, 3))
pend, arm = vector._pendulum_loop(), vector._arm_loop()
pend(rng.uniform(-1, 2, (N, 3)), rng.uniform(-1, 1, (N, 3)), rng.uniform(-1, 1, N), rng.uniform(0.1, 0.5, (N, 3)),
     np.full(N, 0.16), 0.2, 1.0, 0.01, f, b)
arm(rng.uniform(-1, 1, (N, 3)), rng.uniform(-1, 1, (N, 2)), rng.uniform(-1, 1, (N, 2)), 0.05, 0.01, out)
print(json.dumps({"numbers": [x.hex() for x in np.concatenate([f.ravel(), b.ravel(), out.ravel()]).tolist()],
                  "stats": {k: [sum(v.stats.cache_hits.values()), sum(v.stats.cache_misses.values()),
                                v.stats.cache_path] for k, v in (("pendulum", pend), ("arm", arm))}}))
"""


def _process(src):
    """The loops built and called once in a new process importing ``envs`` from ``src``, numba's default
    cache place (no NUMBA_CACHE_DIR): the numbers (hex) and each loop's [cache hits, misses, cache path]."""
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["PYTHONPATH"] = str(src)
    p = subprocess.run([sys.executable, "-c", _PROCESS], cwd=src, env=env, capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    return json.loads(p.stdout.strip().splitlines()[-1])


def _hits_misses(run):
    return {k: v[:2] for k, v in run["stats"].items()}


def test_second_process_loads_the_kernels_from_the_cache(tmp_path):
    """In a copy of envs/: a process with no cache compiles both loops and writes them beside the source
    (numba's stats: one miss each; the index files in envs/__pycache__), the next loads them (one hit each,
    no miss: nothing compiled; the same numbers), and after an edit of envs/pendulum.py (a file compiled
    into the pendulum's loop, not the loop's own) the pendulum's loop is compiled again, the arm's loaded."""
    shutil.copytree(ROOT / "envs", tmp_path / "envs", ignore=shutil.ignore_patterns("__pycache__"))
    first = _process(tmp_path)
    assert _hits_misses(first) == {"pendulum": [0, 1], "arm": [0, 1]}
    cache = tmp_path / "envs" / "__pycache__"
    assert {Path(v[2]) for v in first["stats"].values()} == {cache}
    assert sorted(p.name.split("-")[0] for p in cache.glob("*.nbi")) == ["vector._arm_rows", "vector._pendulum_rows"]
    second = _process(tmp_path)
    assert _hits_misses(second) == {"pendulum": [1, 0], "arm": [1, 0]}
    assert second["numbers"] == first["numbers"]
    with open(tmp_path / "envs" / "pendulum.py", "a") as f:
        f.write("\n# an edit\n")
    third = _process(tmp_path)
    assert _hits_misses(third) == {"pendulum": [0, 1], "arm": [1, 0]}
    assert third["numbers"] == first["numbers"]


def _twice(x):
    return 2.0 * x


def test_no_writable_cache_compiles(monkeypatch):
    """Where numba finds no writable cache directory the kernel is compiled, as without a cache."""
    from numba.core import caching

    def read_only(self):
        raise PermissionError(f"read-only: {self.get_cache_path()}")
    monkeypatch.setattr(caching._CacheLocator, "ensure_cache_path", read_only)
    kernel = jit.cached_njit(_twice)
    assert kernel(1.5) == 3.0 and kernel.stats.cache_path is None and not kernel.stats.cache_hits
    with pytest.raises(TypeError, match="'cache' is not an option"):
        jit.cached_njit(_twice, cache=True)
