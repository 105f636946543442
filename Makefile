# boxpush: `make test` builds .venv when needed and runs the whole suite.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: venv test lint bench reproduce clean

venv: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test,notebooks,cluster]"
	touch $(STAMP)

test: $(STAMP)
	$(BIN)/ruff check boxpush tests
	$(BIN)/python -m pytest

lint: $(STAMP)
	$(BIN)/ruff check .

bench: $(STAMP)
	$(BIN)/python benchmarks/bench.py

reproduce: $(STAMP)
	@echo "make reproduce: not yet - the notebooks that regenerate the figures land with the companion issue."
	@exit 1

clean:
	rm -rf $(VENV) .pytest_cache
