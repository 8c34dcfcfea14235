# All set-up happens here: a new user needs only `make demo` or `make test`.
VENV   ?= .venv
PY     := $(VENV)/bin/python
PIP    := $(VENV)/bin/pip
STAMP  := $(VENV)/.installed-$(shell sha1sum requirements.txt | cut -c1-12)
# the two pins set-up needs before the rest, read from requirements.txt (the one place for every pin)
TORCH_PIN := $(shell grep -m1 -i "^torch==" requirements.txt)
UV_PIN    := $(shell grep -m1 -i "^uv==" requirements.txt)
# `make test` runs one pytest worker per core; TEST_JOBS=1 runs the suite in one process
TEST_JOBS ?= $(shell nproc)
# Importable from any directory: a .pth file in the venv's site-packages naming this checkout (the layout
# stays as it is: the top-level packages are not a wheel, see pyproject.toml). Rewritten by every `make setup`.
PTH    := $(PY) -c 'import os, pathlib, sysconfig; p = pathlib.Path(sysconfig.get_paths()["purelib"], "dip_arm_testbed.pth"); t = p.with_suffix(".tmp"); t.write_text(os.getcwd() + "\n"); os.replace(t, p); print("importable from any directory:", p, "->", os.getcwd())'
# Bytecode: set-up does not compile the venv's ~21,000 .py files (uv --compile-bytecode: about 55 s on 2 cores);
# it imports what the project uses once, in two processes side by side (WARM_A, WARM_B: about 17 s in one),
# which writes their __pycache__, and every target of this file lets Python write the cache of anything else
# on first import, even where PYTHONDONTWRITEBYTECODE is set
export PYTHONDONTWRITEBYTECODE :=
WARM_A := $(PY) -c 'import torch, torch._dynamo, stable_baselines3, sb3_contrib, rl_zoo3, tensorboard, numba, gymnasium, pybullet, mujoco'
WARM_B := $(PY) -c 'import scipy.stats, scipy.signal, ray, ray.tune, ray.cluster_utils, optuna, rliable.metrics, matplotlib.pyplot, imageio, pandas, yaml, control, selenium.webdriver, pytest, xdist'

.PHONY: setup setup-sbx test test-full test-all test-agents browser demo leaderboard leaderboard-check bench bench-executors bench-train figures clean

$(STAMP): requirements.txt
	python3 -m venv $(VENV)
	# torch's pinned CPU build, fetched by pip (its configuration finds the wheel on local disk; an unpinned
	# torch pulls CUDA, and uv does not look there) into a folder both installers read
	$(PIP) download --quiet --no-deps --dest $(VENV)/wheels $(TORCH_PIN)
	# requirements.txt with uv (the same exact pins in a fraction of pip's time); with pip where uv cannot be had
	{ $(PIP) install --quiet $(UV_PIN) && $(VENV)/bin/uv pip install --quiet --python $(PY) \
	    --find-links $(VENV)/wheels -r requirements.txt; } || \
	  { echo "uv unavailable: installing with pip"; $(PIP) install --quiet --upgrade pip && \
	    $(PIP) install --quiet --find-links $(VENV)/wheels -r requirements.txt; }
	rm -rf $(VENV)/wheels
	rm -f $(VENV)/.installed-*
	$(WARM_A) & warm=$$!; $(WARM_B) && wait $$warm
	$(PTH)
	touch $(STAMP)

setup: $(STAMP)
	$(PTH)

# optional: SBX (sbx-rl: JAX) for `python -m train --algo sbx-sac`, with requirements-sbx.txt's exact pins on top of
# requirements.txt (which they leave as it is); docs/pure-agents.md, "Off-policy training throughput"
setup-sbx: $(STAMP)
	$(PIP) install --quiet -r requirements-sbx.txt
	$(PIP) check

test: $(STAMP) browser
	# every test but those marked ray or full (make test-full), one pytest-xdist worker per core
	# (tests/conftest.py: what shares a worker, what starts first); docs/testing.md
	$(PY) -m pytest -q -n $(TEST_JOBS) -m "not ray and not full"

# the tests make test leaves out: those that start a Ray cluster or a local Ray (Tune searches, the two-node
# executor; one at a time) and the end-to-end runs marked full
test-full: $(STAMP)
	$(PY) -m pytest -q -n $(TEST_JOBS) -m "ray or full"

# what CI runs (.ci/run): make test, make test-full and every committed agent's re-score
test-all: test test-full test-agents

# every committed agent re-scored against its manifest record (make test re-scores one agent of each code path)
test-agents: $(STAMP)
	$(PY) -m pytest -q -n $(TEST_JOBS) tests/test_agents.py --all-agents

# headless Chromium for tests/test_report_html.py (Debian's chromium + chromium-driver; skipped where not installable)
browser:
	@sh tests/install_browser.sh

demo: $(STAMP)
	# the quick profile of the paper suite (1-minute target, docs/statistics.md); `python -m eval --suite paper` is the full one
	$(PY) -m eval --suite paper-quick --out runs/demo
	@echo "report: $(CURDIR)/runs/demo/report.html (open it in a browser; report.md beside it)"

# the robustness leaderboard (docs/leaderboard.md and the README's block) from a robustness run's results:
#   make leaderboard RESULTS=runs/robustness      (python -m eval --suite robustness --out runs/robustness)
RESULTS ?= tests/data/leaderboard_results.json
leaderboard: $(STAMP)
	$(PY) -m eval.tools.leaderboard $(RESULTS) $(ARGS)

# every number of the README's leaderboard against the results its block names
leaderboard-check: $(STAMP)
	$(PY) -m eval.tools.leaderboard --check

bench: $(STAMP)
	$(PY) -m eval.tools.bench_envs

bench-executors: $(STAMP)
	$(PY) -m eval.tools.bench_executors $(ARGS)

bench-train: $(STAMP)
	$(PY) -m train.bench $(ARGS)

figures: $(STAMP)
	$(PY) -m eval.tools.paper_figures --out runs/figures

clean:
	rm -rf $(VENV) runs .pytest_cache
