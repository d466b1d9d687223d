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
# REWRITE=1: publish every file of the run, also those that reproduce the committed ones
REWRITE ?=

# nbval's notebook runs write their figures and records here (never into figures/), and share
# a design store in it (each design computed once per test run); the stale check then
# compares them with the committed record.
NBVAL_OUT := build/nbval
# A second numerical environment (another OpenBLAS kernel that every CPU of the architecture
# runs, numpy's SIMD dispatch reduced to its baseline, one thread): `make test-env2`.
ARCH := $(shell uname -m)
ifeq ($(ARCH),aarch64)
ENV2 := OPENBLAS_CORETYPE=ARMV8 NPY_DISABLE_CPU_FEATURES="ASIMDHP ASIMDDP ASIMDFHM"
else
ENV2 := OPENBLAS_CORETYPE=Prescott NPY_DISABLE_CPU_FEATURES="X86_V3 X86_V4 AVX512_ICL AVX512_SPR"
endif
ENV2 += OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1

.PHONY: help venv reproduce test test-env2 lab lock

help:
	@echo "make reproduce [NB=02]  execute notebooks/[0-9][0-9]_*.ipynb (papermill), publish what changed"
	@echo "   [REWRITE=1]          ... and also rewrite the files that the run reproduced"
	@echo "make test               pytest tests/, nbval (--nbval-lax) on notebooks/, stale-record check"
	@echo "make test-env2          make test under a second numerical environment (CI runs both)"
	@echo "make lab                JupyterLab from the venv (notebook runs write to build/scratch/)"
	@echo "make venv               build .venv from environment.lock (pip --require-hashes)"
	@echo "make lock               regenerate environment.lock from requirements.in (needs uv)"

venv: $(STAMP)

$(STAMP): environment.lock
	@if [ ! -x $(PY) ]; then \
	  echo "creating $(VENV) with $$($(PYTHON) --version)"; \
	  $(PYTHON) -m venv $(VENV); \
	fi
	$(PY) -m pip install --disable-pip-version-check --quiet --require-hashes --no-deps -r environment.lock
	@# paperlib itself, editable (kernels are subprocesses: they import it from the venv);
	@# its build backend is the lock's setuptools, so nothing is downloaded.
	$(PY) -m pip install --disable-pip-version-check --quiet --no-deps --no-build-isolation -e .
	$(PY) -m pip check --disable-pip-version-check
	@# Build matplotlib's font cache in .mplconfig/ now, not inside a notebook.
	@$(PY) -c 'import paperlib.figures, matplotlib.font_manager'
	@touch $(STAMP)

reproduce: $(STAMP)
	$(PY) -m paperlib.reproduce $(if $(REWRITE),--rewrite-all) $(NB)

# pytest exit code 5 means "no tests collected" (e.g. no notebooks yet): not a failure here.
test: $(STAMP)
	@rc=0; $(PY) -m pytest tests/ || rc=$$?; \
	  if [ $$rc -eq 5 ]; then echo "pytest: no tests collected in tests/"; elif [ $$rc -ne 0 ]; then exit $$rc; fi
	@rm -rf $(NBVAL_OUT)
	@rc=0; PAPERLIB_OUTPUT_DIR=$(NBVAL_OUT) PAPERLIB_DESIGN_STORE=$(NBVAL_OUT)/designs $(PY) -m pytest --nbval-lax --nbval-current-env notebooks/ || rc=$$?; \
	  if [ $$rc -eq 5 ]; then echo "pytest: no notebooks collected in notebooks/"; elif [ $$rc -ne 0 ]; then exit $$rc; fi
	$(PY) -m paperlib.stale $(NBVAL_OUT)

test-env2: $(STAMP)
	@echo "second numerical environment: $(ENV2)"
	$(ENV2) $(MAKE) --no-print-directory test

lab: $(STAMP)
	$(VENV)/bin/jupyter lab notebooks/

lock:
	uv pip compile requirements.in --generate-hashes --universal --python-version 3.11 -o environment.lock
