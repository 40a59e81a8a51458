# Two commands: `make demo` and `make test`. Each creates .venv if missing and installs the project.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test lint bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $(STAMP)

demo: $(STAMP)
	rm -rf results/demo
	$(BIN)/proxops run ibs-deorbit --preset quick --out results/demo --quiet

test: $(STAMP)
	$(BIN)/ruff check src tests examples
	$(BIN)/python -m pytest -n 2 -q tests

lint: $(STAMP)
	$(BIN)/ruff check src tests examples

bench: $(STAMP)
	$(BIN)/proxops bench beam --json

clean:
	rm -rf $(VENV) results .pytest_cache
