# boxpush: `make test` builds .venv when needed and runs the whole suite.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
EXAMPLES := build/examples
EXAMPLES_STAMP := $(EXAMPLES)/.installed

.PHONY: venv demo lock test test-suite test-beside test-outputs check check-outputs lint bench reproduce html docs-check clean

# `make venv` installs requirements.lock (every package pinned, with its hashes: the versions
# that computed the committed results) and then the project itself, editable, without
# touching those pins. `make venv LOCKED=0` installs from pyproject.toml's ranges instead.
# `make lock` re-resolves the lock with uv (the newest versions within the ranges, for every
# platform, CPython 3.11+) and regenerates environment.yml and requirements-run.lock from it
# (tools/lock.py).
# Each step says what it does; pip shows its own progress (a bar per download on a terminal,
# a line per package in a log). The project is installed in setuptools' "compat" editable mode
# (a path in a .pth file, not an import hook): a script saved beside the clone, which Python
# lets see the clone's folder as an empty namespace package named boxpush, then still finds
# the real package.
LOCKED ?= 1
PIP := $(BIN)/python -m pip install --no-warn-script-location --disable-pip-version-check
QUIET_PIP := $(PIP) --quiet
EDITABLE := --config-settings editable_mode=compat -e
venv: $(STAMP)

$(STAMP): pyproject.toml requirements.lock
	@echo "make venv: [1/3] a virtual environment in $(VENV) ($(PYTHON))"
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
ifeq ($(LOCKED),1)
	@echo "make venv: [2/3] the pinned packages of requirements.lock from PyPI (about 1 GB the first time; a few minutes)"
	$(PIP) --require-hashes -r requirements.lock
	@echo "make venv: [3/3] boxpush itself, editable"
	PYTHONWARNINGS=ignore $(QUIET_PIP) --no-deps --no-build-isolation $(EDITABLE) .
else
	@echo "make venv: [2/3] boxpush and its dependencies within pyproject.toml's ranges, from PyPI"
	PYTHONWARNINGS=ignore $(PIP) $(EDITABLE) ".[test,notebooks,cluster,docs]"
	@echo "make venv: [3/3] (nothing more: LOCKED=0 installs both at once)"
endif
	@touch $(STAMP)
	@echo "make venv: done; activate it with 'source $(VENV)/bin/activate' or call $(BIN)/python"

# `make demo`: the shipped paper-scale tables of single-agent Q tested on a held-out map (a
# success rate, and one round as an animated GIF whose path it prints). Where .venv is not
# installed yet it installs only what boxpush itself needs (requirements-run.lock: the part
# of requirements.lock that pyproject.toml's [project] dependencies need, the same pins and
# hashes; tools/lock.py writes it); `make venv` adds the rest.
RUN_STAMP := $(VENV)/.installed-run
demo: $(if $(wildcard $(STAMP)),$(STAMP),$(RUN_STAMP))
	$(BIN)/python -m boxpush demo --force

$(RUN_STAMP): pyproject.toml requirements-run.lock
	@echo "make demo: [1/3] a virtual environment in $(VENV) ($(PYTHON))"
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	@echo "make demo: [2/3] the pinned packages boxpush itself needs (requirements-run.lock) from PyPI"
	$(PIP) --require-hashes -r requirements-run.lock
	@echo "make demo: [3/3] boxpush itself, editable"
	PYTHONWARNINGS=ignore $(QUIET_PIP) --no-deps --no-build-isolation $(EDITABLE) .
	@touch $(RUN_STAMP)

lock: $(STAMP)
	$(QUIET_PIP) "uv>=0.5"
	$(BIN)/uv pip compile --quiet pyproject.toml --extra test --extra notebooks --extra cluster --extra docs \
	    --generate-hashes --universal --python-version 3.11 -o requirements.lock
	$(BIN)/python tools/lock.py

# Unit tests (tests/test_hostile.py attacks every input), then the kernel and engine tests
# again with numba's bounds checks on (its own cache folder, so the bounds-checked
# compilations never mix with the normal ones), then every notebook executed at quick scale
# under nbval: --nbval-lax fails on any error and compares the outputs of the cells marked
# `# NBVAL_CHECK_OUTPUT` (those whose text does not depend on the scale) with the stored
# notebooks; then check-outputs (below: the committed notebooks and figures are what
# `make reproduce` writes) and the book.
# Two stages at once: the unit tests (`test-suite`, their progress on the terminal, spread by
# pytest-xdist over TEST_WORKERS processes, a test file each at a time, so a file's fixtures
# are made once) beside the bounds-checked tests, check-outputs and the book (`test-outputs`,
# its output in build/test-outputs.log, shown if it fails), which share nothing with them
# (their own numba cache; data/cache read only; build/check; build/docs-check). nbval comes
# last: it reads the quick-scale results the unit tests compute into build/quick/cache
# (computing them twice at once would waste the CPU); its notebooks run TEST_WORKERS at a
# time, each whole in one process. The worked examples' venv (below) installs beside the
# first stage (`-j3`: mostly downloading and unpacking, little CPU), and their test runs last.
# The tests leave the user's home alone: trained tables in build/tables (never
# ~/.cache/boxpush), numba's compiled kernels beside the package (boxpush.engine.jitcache),
# matplotlib's font list, IPython's and Jupyter's kernel files in build/home-caches
# (tests/conftest.py sets the same for a bare `pytest`; tests/io/test_tablestore.py checks).
HOME_CACHES := build/home-caches
TEST_WORKERS ?= 2
TESTING := test test-suite test-beside test-outputs check check-outputs docs-check
$(TESTING): export BOXPUSH_TABLES ?= $(CURDIR)/build/tables
$(TESTING): export MPLCONFIGDIR ?= $(CURDIR)/$(HOME_CACHES)/matplotlib
$(TESTING): export IPYTHONDIR ?= $(CURDIR)/$(HOME_CACHES)/ipython
$(TESTING): export JUPYTER_RUNTIME_DIR ?= $(CURDIR)/$(HOME_CACHES)/jupyter-runtime
test: $(STAMP)
	$(BIN)/ruff check boxpush tests
	$(MAKE) --no-print-directory -j3 test-suite test-beside $(EXAMPLES_STAMP)
	BOXPUSH_SCALE=quick $(BIN)/python -m pytest -p no:cacheprovider -n $(TEST_WORKERS) --dist loadfile --nbval-lax --nbval-current-env notebooks
	$(EXAMPLES)/bin/python -m pytest -q -p no:cacheprovider tests/test_env_examples.py

test-suite: $(STAMP)
	$(BIN)/python -m pytest -n $(TEST_WORKERS) --dist loadfile

TEST_LOG := build/test-outputs.log
test-beside: $(STAMP)
	@mkdir -p build && echo "make test: beside the unit tests, the bounds-checked tests, check-outputs and the book (in $(TEST_LOG))"
	@$(MAKE) --no-print-directory test-outputs > $(TEST_LOG) 2>&1 \
	    && echo "make test: the bounds-checked tests, check-outputs and the book passed ($(TEST_LOG))" \
	    || { cat $(TEST_LOG); echo "make test: the bounds-checked tests, check-outputs or the book failed (above)"; exit 1; }

test-outputs: $(STAMP)
	NUMBA_BOUNDSCHECK=1 NUMBA_CACHE_DIR=build/numba-boundscheck $(BIN)/python -m pytest -q -p no:cacheprovider \
	    tests/engine/test_kernels.py tests/learners/test_learner_kernels.py tests/engine/test_fused.py \
	    tests/test_training.py tests/engine/test_world.py tests/test_evaluation.py \
	    tests/test_hostile.py -k "not flip and not sigint and not second_process and not full_disk"
	$(MAKE) --no-print-directory check-outputs
	$(DOCS_CHECK)

# The worked examples of docs/extending.md (tests/test_env_examples.py: Stable-Baselines3 PPO, skrl's IPPO and the
# comparison with the companion's learners) need torch, SB3 and skrl, which boxpush does not. They get their own
# venv, $(EXAMPLES), layered on .venv: a .pth file there adds .venv's site-packages (boxpush and the pinned
# packages are the very ones of .venv, and requirements.lock stays free of torch, whose CPU and CUDA builds differ
# by platform), and requirements-examples.txt is installed under the constraint of .venv's versions (pip freeze),
# so it replaces none of them. It adds about 0.9 GB (torch's CPU build 750 MB) and a minute or two the first time.
$(EXAMPLES_STAMP): $(STAMP) requirements-examples.txt
	@echo "make test: the examples' environment in $(EXAMPLES) (torch's CPU build, SB3, skrl: about 0.9 GB the first time)"
	@test -x $(EXAMPLES)/bin/python || $(BIN)/python -m venv $(EXAMPLES)
	@$(BIN)/python -c "import sysconfig; print(f'import site; site.addsitedir({sysconfig.get_path(\"purelib\")!r})')" \
	    > "$$($(EXAMPLES)/bin/python -c 'import sysconfig; print(sysconfig.get_path("purelib"))')/boxpush-venv.pth"
	@$(BIN)/python -m pip freeze --exclude-editable --disable-pip-version-check > $(EXAMPLES)/constraints.txt
	$(EXAMPLES)/bin/python -m pip install --no-warn-script-location --disable-pip-version-check --quiet \
	    -c $(EXAMPLES)/constraints.txt -r requirements-examples.txt
	@touch $@

# `make check`: the fast inner loop while you work (lint and the unit tests not marked slow,
# tests/conftest.py); `make test` runs everything, as CI does.
check: $(STAMP)
	$(BIN)/ruff check boxpush tests
	$(BIN)/python -m pytest -q -m "not slow"

lint: $(STAMP)
	$(BIN)/ruff check .

bench: $(STAMP)
	$(BIN)/python benchmarks/bench.py
	$(BIN)/python benchmarks/learners_speed.py
	-$(BIN)/python benchmarks/physics_share.py --tests --study-batch --repeats 3 --symbols

# --- the companion -----------------------------------------------------------------------
# `make reproduce` computes every experiment into data/cache (python -m boxpush.study.companion,
# all cores, progress on stderr), then executes each notebook with papermill: its text form
# notebooks/NN_*.py is the source; jupytext converts it, papermill runs it in notebooks/,
# nbtools.py drops papermill's injected cell and timings. One pattern rule per notebook, so
# `make -j` runs notebooks in parallel and only stale ones rerun.
#   make reproduce            paper scale: notebooks/NN_*.ipynb and figures/ (committed)
#   make reproduce QUICK=1    quick scale: build/quick/cache, build/quick/notebooks and build/quick/figures
#   make reproduce SCHEDULER=tcp://HOST:PORT   the experiments on a Dask cluster
#   make html                 the book: the committed notebooks, decisions, references, API (build/html)
ifdef QUICK
SCALE := quick
endif
SCALE ?= paper
ifeq ($(SCALE),paper)
NB_OUT := notebooks
FIG_DIR := figures
else
NB_OUT := build/$(SCALE)/notebooks
FIG_DIR := build/$(SCALE)/figures
endif
NB_SRC := $(sort $(wildcard notebooks/[0-9][0-9]_*.py))
NB_RUN := $(patsubst notebooks/%.py,$(NB_OUT)/%.ipynb,$(NB_SRC))
NB_TMP := build/$(SCALE)/tmp
EXPERIMENTS := build/$(SCALE)/experiments.done
# what the notebooks read besides the results and the package: notebook 08 quotes docs/decisions.md
NB_READS := docs/decisions.md

# `make check-outputs` (part of `make test`): every notebook executed again at paper scale
# from the committed data/cache into build/check (computing nothing: the companion runs with
# --cached-only and fails if a result is missing), then compared with the committed
# notebooks/*.ipynb (cells and outputs, not metadata) and figures/ (bytes); it fails naming
# each notebook cell or figure that `make reproduce` would change, and each fragment of the
# answer in README.md and docs/findings.md that differs from what data/cache gives.
CHECK := build/check
check-outputs: $(STAMP)
	rm -rf $(CHECK)
	$(MAKE) --no-print-directory -j2 SCALE=paper NB_OUT=$(CHECK)/notebooks FIG_DIR=$(CHECK)/figures \
	    NB_TMP=$(CHECK)/tmp EXPERIMENTS=$(CHECK)/experiments.done COMPANION_FLAGS=--cached-only ANSWER= reproduce
	$(BIN)/python notebooks/nbtools.py compare notebooks $(CHECK)/notebooks figures $(CHECK)/figures
	$(BIN)/python -m boxpush.study.answer --check

# At paper scale `make reproduce` ends by writing the answer's numbers into README.md and
# docs/findings.md from data/cache (boxpush.study.answer: the fragments between the
# <!--answer:NAME--> markers); check-outputs runs it with --check instead (ANSWER empty).
ANSWER ?= --write
reproduce: $(NB_RUN)
	$(if $(and $(filter paper,$(SCALE)),$(ANSWER)),$(BIN)/python -m boxpush.study.answer $(ANSWER))

$(EXPERIMENTS): $(STAMP) $(wildcard boxpush/*.py boxpush/*/*.py) $(wildcard boxpush/data/maps/*.json boxpush/data/maps/families/*.json)
	$(BIN)/python -m boxpush.study.companion --scale $(SCALE) $(if $(SCHEDULER),--scheduler $(SCHEDULER)) $(COMPANION_FLAGS)
	@mkdir -p $(@D) && touch $@

# (quiet recipes: nbtools says which notebook starts, of how many, with its ETA, and when it ends)
$(NB_OUT)/%.ipynb: notebooks/%.py $(EXPERIMENTS) notebooks/nbtools.py $(NB_READS)
	@mkdir -p $(NB_TMP) $(NB_OUT)
	@$(BIN)/jupytext --quiet --to ipynb --output $(NB_TMP)/$*.ipynb $<
	@BOXPUSH_SCALE=$(SCALE) $(BIN)/python notebooks/nbtools.py execute \
	    $(NB_TMP)/$*.ipynb $(NB_TMP)/$*.run.ipynb notebooks $(SCALE) ../$(FIG_DIR)
	@$(BIN)/python notebooks/nbtools.py finalize $(NB_TMP)/$*.run.ipynb $@

# The book: Sphinx + MyST-NB + sphinx-book-theme over docs/ (docs/notebooks links to the
# committed executed notebooks, rendered as they are: nb_execution_mode = "off", so run
# `make reproduce` first to refresh them), docs/decisions.md, the bibliography
# (docs/references.bib) and the API reference from the docstrings. `docs-check` is the same
# build with warnings as errors (-W --keep-going) plus a check that every image has alt
# text; `make test` runs it, so CI fails on a broken link, figure or cross-reference.
SPHINX := $(BIN)/python -m sphinx
DOCS_CHECK := $(SPHINX) -b html -q -W --keep-going -E docs build/docs-check && \
	$(BIN)/python docs/check_html.py build/docs-check
html: $(STAMP)
	$(SPHINX) -b html -q docs build/html
	@echo "open build/html/index.html"

docs-check: $(STAMP)
	$(DOCS_CHECK)

clean:
	rm -rf $(VENV) .pytest_cache build boxpush/__pycache__/numba
