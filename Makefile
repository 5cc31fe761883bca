# Two set-up commands (README): `make demo` and `make test`. Each creates
# .venv with Python 3.11 and installs the project into it when needed.
PYTHON ?= $(shell command -v python3.11 2>/dev/null || command -v python3)
VENV   := .venv
STAMP  := $(VENV)/.installed
BIN    := $(VENV)/bin

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e .
	touch $(STAMP)

.PHONY: demo test test-fast lint install clean
install: $(STAMP)

demo: $(STAMP)
	$(BIN)/dissect build examples/sofa.obj examples/bottle.obj --up-a y --up-b y --pieces 5 \
		--resolution 10 --seed 2 --printer prusa-mk4 --voxel-size 10 -o out/demo

test: $(STAMP)
	$(BIN)/python -m pytest

# the suite without the tests marked slow (whole designs, fab runs, simulations)
test-fast: $(STAMP)
	$(BIN)/python -m pytest -m "not slow"

# ruff (lint + format check) and the import contracts of docs/architecture.md
lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/python tests/import_contracts.py

clean:
	rm -rf out .pytest_cache
