# All set-up happens here: a new user needs only `make demo` or `make test`.
VENV   ?= .venv
PY     := $(VENV)/bin/python
PIP    := $(VENV)/bin/pip
STAMP  := $(VENV)/.installed-$(shell sha1sum requirements.txt | cut -c1-12)
# Importable from any directory: a .pth file in the venv's site-packages naming this checkout (the layout
# stays as it is: the top-level packages are not a wheel, see pyproject.toml). Rewritten by every `make setup`.
PTH    := $(PY) -c 'import os, pathlib, sysconfig; p = pathlib.Path(sysconfig.get_paths()["purelib"], "dip_arm_testbed.pth"); t = p.with_suffix(".tmp"); t.write_text(os.getcwd() + "\n"); os.replace(t, p); print("importable from any directory:", p, "->", os.getcwd())'

.PHONY: setup test demo bench bench-executors figures clean

$(STAMP): requirements.txt
	python3 -m venv $(VENV)
	$(PIP) install --quiet --upgrade pip
	# torch first, pinned: the CPU build on local disk (an unpinned torch pulls CUDA).
	$(PIP) install --quiet torch==2.13.0
	$(PIP) install --quiet -r requirements.txt
	rm -f $(VENV)/.installed-*
	$(PTH)
	touch $(STAMP)

setup: $(STAMP)
	$(PTH)

test: $(STAMP)
	$(PY) -m pytest -q

demo: $(STAMP)
	# the quick profile of the paper suite (1-minute target, docs/statistics.md); `python -m eval --suite paper` is the full one
	$(PY) -m eval --suite paper-quick --out runs/demo

bench: $(STAMP)
	$(PY) -m eval.tools.bench_envs

bench-executors: $(STAMP)
	$(PY) -m eval.tools.bench_executors $(ARGS)

figures: $(STAMP)
	$(PY) -m eval.tools.paper_figures --out runs/figures

clean:
	rm -rf $(VENV) runs .pytest_cache
