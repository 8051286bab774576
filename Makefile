# vbi-oma: the README's two commands are `make book` and `make test`.
#
#   make book    set up .venv (if needed), execute the chapters, build the Jupyter Book into book/_build/html
#   make test    set up .venv (if needed), run pytest on tests/, then nbval on book/*.ipynb
#   make execute re-execute notebooks in place, keeping outputs (NB=book/01_bridge_model.ipynb for one)
#   make bench   python -m vbi bench
#   make lock    regenerate environment.lock from requirements.in (needs uv)
#   make clean   remove build outputs and caches (keeps .venv); `make distclean` also .venv
#
# Setup is a stamp: .venv is (re)installed from environment.lock only when the lock (or
# pyproject.toml) is newer than $(STAMP).  Every tool runs through the venv's python.
# Targets are safe under `make -j`: the setup runs once and the book and nbval runs share
# the simulation cache (vbi/cache.py writes atomically under a lock).

SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
.DELETE_ON_ERROR:
MAKEFLAGS += --no-builtin-rules

PYTHON ?= python3
UV ?= $(if $(wildcard $(VENV)/bin/uv),$(VENV)/bin/uv,uv)
VENV ?= .venv
VENV_PY := $(VENV)/bin/python
STAMP := $(VENV)/.vbi-installed
PIP := $(VENV_PY) -m pip --disable-pip-version-check --no-input

NOTEBOOKS := $(sort $(wildcard book/*.ipynb))
# nbval executes and checks chapters 00-05 (the model, Tables 2, 6 and 7); the ensemble
# chapters 06 onward run in tests/test_chapters.py with the small sizes of
# tests/chapter_smoke.yaml (papermill), and at full size only in `make book`.
NBVAL_NOTEBOOKS := $(sort $(wildcard book/0[0-5]_*.ipynb))
# Outputs in book/_build/.jupyter_cache depend on vbi/ and parameters/, which jupyter-cache
# does not see (it hashes the notebook's code cells only); a change there drops that cache.
BOOK_INPUTS := $(wildcard vbi/*.py vbi/*/*.py) $(shell find parameters -name '*.yaml' 2>/dev/null) environment.lock
BOOK_SOURCES_STAMP := book/_build/.vbi-sources

# Kernels must be the venv's python (jupyter_client maps kernel.json's "python" to
# sys.executable; prefer the venv's kernelspecs over any in ~/.local).
export JUPYTER_PREFER_ENV_PATH := 1
export JUPYTER_PLATFORM_DIRS := 1
export PYDEVD_DISABLE_FILE_VALIDATION := 1

.PHONY: help setup book test test-unit test-notebooks execute bench lock clean distclean
.DEFAULT_GOAL := help

help:
	@sed -n '3,9p' $(firstword $(MAKEFILE_LIST)) | sed 's/^# \{0,1\}//'

setup: $(STAMP)

$(STAMP): environment.lock pyproject.toml
	test -x $(VENV_PY) || $(PYTHON) -m venv $(VENV)
	@$(VENV_PY) -c 'import sys; v = "%d.%d" % sys.version_info[:2]; sys.exit(v != "3.11" and f"make: environment.lock is pinned for Python 3.11, $(VENV) has {v}: remove $(VENV), rerun with PYTHON=python3.11")'
	@# uv (pinned and hashed in environment.lock) installs the lock in ~10 s, pip in ~2 min:
	@# pip installs uv from its own lines of the lock, uv the rest; pip alone if that fails.
	awk '/^uv==/{p=1; print; next} p && /^    /{print; next} {p=0}' environment.lock > $(VENV)/uv-requirement.txt
	{ $(PIP) install --progress-bar off --require-hashes -r $(VENV)/uv-requirement.txt \
	  && UV_LINK_MODE=copy $(VENV)/bin/uv pip install --python $(VENV_PY) --require-hashes -r environment.lock; } \
	|| $(PIP) install --progress-bar off --require-hashes -r environment.lock
	$(PIP) install --progress-bar off --no-deps --no-build-isolation -e .
	@# bytecode of the installed packages, once: where PYTHONDONTWRITEBYTECODE is set (this
	@# project's machines) neither installer writes it and Python never caches it, so every
	@# process compiled scipy, matplotlib & co. from source again (imports 3.5 s instead of 1.5 s)
	$(VENV_PY) -m compileall -q -j 0 $(VENV)/lib > /dev/null \
	  || echo "make: compileall could not compile some installed files; they compile on import" >&2
	@# the venv's python3 kernelspec: kernels over IPC sockets (vbi/notebook_kernel.py)
	$(VENV_PY) -m vbi.notebook_kernel install
	@# build matplotlib's font cache now, not on stderr inside the first notebook
	$(VENV_PY) -c 'import matplotlib.pyplot'
	touch $@

$(BOOK_SOURCES_STAMP): $(BOOK_INPUTS)
	rm -rf book/_build/.jupyter_cache
	mkdir -p $(@D)
	touch $@

# --all: fresh Sphinx environment, so a page whose notebook failed earlier is re-read (and
# fails again) instead of being served from the environment; executed notebooks still come
# from the jupyter cache.  -W: a failing cell (allow_errors: false) or a cell writing to
# stderr (stderr_output: remove-warn) fails the build.
# book/run_chapters.py first executes the chapters missing from the jupyter cache, the
# single-core ones side by side (book/schedule.yml); the build then reads them from there.
book: $(STAMP) $(BOOK_SOURCES_STAMP)
	$(VENV_PY) book/run_chapters.py
	$(VENV_PY) $(VENV)/bin/jupyter-book build --all --warningiserror --keep-going book/
	@echo "book: open book/_build/html/index.html"

# pytest exits 5 when it collects nothing; say so instead of failing without a reason.
define run_pytest
$(VENV_PY) -m pytest $(1) || { rc=$$?; \
  if [ $$rc -eq 5 ]; then echo "make: pytest collected no tests from: $(strip $(1))" >&2; fi; exit $$rc; }
endef

# --nbval-lax: every cell must run without error; only cells tagged nbval-check-output (or
# holding a `# NBVAL_CHECK_OUTPUT` comment) must reproduce their stored output.
NBVAL_ARGS = -p no:cacheprovider --nbval-lax --nbval-current-env --nbval-sanitize-with book/nbval_sanitize.cfg

test: $(STAMP)
	$(call run_pytest,tests)
	@test -n "$(NBVAL_NOTEBOOKS)" || { echo "make test: no notebooks book/0[0-5]_*.ipynb" >&2; exit 1; }
	$(call run_pytest,$(NBVAL_ARGS) $(NBVAL_NOTEBOOKS))

test-unit: $(STAMP)
	$(call run_pytest,tests)

test-notebooks: $(STAMP)
	$(call run_pytest,$(NBVAL_ARGS) $(NBVAL_NOTEBOOKS))

# Stored outputs are what nbval compares and what readers of the repository see: after
# editing a chapter, re-execute it here (cwd = book/, no timing metadata) and commit it.
NB ?= $(NOTEBOOKS)
execute: $(STAMP)
	$(VENV_PY) $(VENV)/bin/jupyter-execute --inplace --timeout=1200 --NotebookClient.record_timing=False $(NB)

bench: $(STAMP)
	$(VENV_PY) -m vbi bench

lock:
	@command -v $(UV) >/dev/null || { echo "make lock: needs uv (https://docs.astral.sh/uv/)" >&2; exit 1; }
	$(UV) pip compile --generate-hashes --python-version 3.11.7 requirements.in -o environment.lock

clean:
	rm -rf book/_build .pytest_cache .cache/vbi sweeps vbi.egg-info
	find . -path ./$(VENV) -prune -o -name __pycache__ -type d -prune -exec rm -rf {} +

distclean: clean
	rm -rf $(VENV)
