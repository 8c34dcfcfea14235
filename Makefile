# All set-up happens here: a new user needs only `make demo` or `make test`.
VENV   ?= .venv
PY     := $(VENV)/bin/python
PIP    := $(VENV)/bin/pip
STAMP  := $(VENV)/.installed-$(shell sha1sum requirements.txt | cut -c1-12)

.PHONY: setup test demo bench figures clean

$(STAMP): requirements.txt
	python3 -m venv $(VENV)
	$(PIP) install --quiet --upgrade pip
	# torch first, pinned: the CPU build on local disk (an unpinned torch pulls CUDA).
	$(PIP) install --quiet torch==2.13.0
	$(PIP) install --quiet -r requirements.txt
	rm -f $(VENV)/.installed-*
	touch $(STAMP)

setup: $(STAMP)

test: $(STAMP)
	$(PY) -m pytest -q

demo: $(STAMP)
	# the quick profile of the paper suite (3-minute budget); `python -m eval --suite paper` is the full one
	$(PY) -m eval --suite paper-quick --out runs/demo

bench: $(STAMP)
	$(PY) -m eval.bench_envs

figures: $(STAMP)
	$(PY) -m eval.paper_figures --out runs/figures

clean:
	rm -rf $(VENV) runs .pytest_cache
