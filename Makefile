# Two commands: `make reproduce` (run every notebook, byte-identical output) and `make test`.
# Both build .venv from the hashed environment.lock first if it is missing or older than the lock.
SHELL := /bin/bash
.DEFAULT_GOAL := help

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
# Stamp inside the venv: rebuilt (re-synced) whenever environment.lock changes.
STAMP  := $(VENV)/.environment.lock.stamp
# Subset of notebooks for `make reproduce`, by number prefix: make reproduce NB="02 03"
NB     ?=

.PHONY: help venv reproduce test lock

help:
	@echo "make reproduce [NB=02]  execute notebooks/[0-9][0-9]_*.ipynb in order (papermill), normalise metadata"
	@echo "make test               pytest tests/ and nbval (--nbval-lax) on notebooks/"
	@echo "make venv               build .venv from environment.lock (pip --require-hashes)"
	@echo "make lock               regenerate environment.lock from requirements.in (needs uv)"

venv: $(STAMP)

$(STAMP): environment.lock
	@if [ ! -x $(PY) ]; then \
	  echo "creating $(VENV) with $$($(PYTHON) --version)"; \
	  $(PYTHON) -m venv $(VENV); \
	fi
	$(PY) -m pip install --disable-pip-version-check --quiet --require-hashes --no-deps -r environment.lock
	$(PY) -m pip check --disable-pip-version-check
	@# Kernels are subprocesses: make `paperlib` importable there through a .pth file.
	@$(PY) -c 'import pathlib, sysconfig; p = pathlib.Path(sysconfig.get_paths()["purelib"], "paperlib-repo.pth"); p.write_text("$(CURDIR)\n"); print("wrote", p)'
	@# Build matplotlib's font cache in .mplconfig/ now, not inside a notebook.
	@$(PY) -c 'import paperlib.figures, matplotlib.font_manager'
	@touch $(STAMP)

reproduce: $(STAMP)
	$(PY) -m paperlib.reproduce $(NB)

# pytest exit code 5 means "no tests collected" (e.g. no notebooks yet): not a failure here.
test: $(STAMP)
	@rc=0; $(PY) -m pytest tests/ || rc=$$?; \
	  if [ $$rc -eq 5 ]; then echo "pytest: no tests collected in tests/"; elif [ $$rc -ne 0 ]; then exit $$rc; fi
	@rc=0; $(PY) -m pytest --nbval-lax --nbval-current-env notebooks/ || rc=$$?; \
	  if [ $$rc -eq 5 ]; then echo "pytest: no notebooks collected in notebooks/"; elif [ $$rc -ne 0 ]; then exit $$rc; fi

lock:
	uv pip compile requirements.in --generate-hashes --universal --python-version 3.11 -o environment.lock
