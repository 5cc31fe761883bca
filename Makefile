# Two set-up commands (README): `make demo` and `make test`. Each installs
# exactly the versions in uv.lock into .venv (Python 3.11), with uv itself
# pinned and bootstrapped by pip into .uv/ (so only python3.11 + pip are needed).
PYTHON ?= $(shell command -v python3.11 2>/dev/null || command -v python3)
# the interpreter itself, not a launcher such as a pyenv shim (uv would
# otherwise see a different interpreter each time and recreate .venv)
PYEXE  := $(shell $(PYTHON) -c 'import sys; print(sys.executable)' 2>/dev/null)
UV_VERSION := 0.13.8
UVDIR  := .uv
UV     := $(UVDIR)/bin/uv
VENV   := .venv
BIN    := $(VENV)/bin

export UV_PROJECT_ENVIRONMENT := $(VENV)
export UV_PYTHON := $(PYEXE)
export UV_PYTHON_DOWNLOADS := never

.PHONY: demo test test-fast lint sync sync-test check-lock upgrade test-latest install clean
install: sync

$(UV):
	$(PYTHON) -m venv $(UVDIR)
	$(UVDIR)/bin/python -m pip install --quiet --disable-pip-version-check uv==$(UV_VERSION)

# exact: installs what uv.lock says (and removes what it does not), in well
# under a second when .venv already matches
sync: $(UV)
	$(UV) sync --frozen --extra dev

# the test targets also install the `cluster` extra (Ray), so that the tests
# on a local Ray cluster run (tests/test_portfolio.py): +107 MB of wheels,
# +4 s on an empty cache, 0.3 s from a warm one (README, "Developing")
sync-test: $(UV)
	$(UV) sync --frozen --extra dev --extra cluster

demo: sync
	$(BIN)/dissect build examples/lblock.stl examples/box.stl --pieces 12 --resolution 10 \
		--seed 0 --printer prusa-mk4 --voxel-size 8 -o out/demo

# uv.lock must agree with pyproject.toml, and the installed set must be consistent
check-lock: $(UV)
	$(UV) lock --check
	$(UV) pip check --python $(BIN)/python

# on both cores, a test file per worker (module fixtures built once): 6 min here
# against 9 min 50 s on one core from a fresh clone (2026-12-20)
PYTEST := -m pytest -n 2 --dist loadfile

test: sync-test check-lock
	$(BIN)/python $(PYTEST)

# refresh uv.lock to the newest releases that pyproject.toml allows, then test them
upgrade: $(UV)
	$(UV) lock --upgrade
	$(MAKE) test

# the suite against the newest releases, in a throwaway environment (uv.lock untouched)
test-latest: $(UV)
	@set -e; d=$$(mktemp -d); trap 'rm -rf "$$d"' EXIT; \
	$(UV) venv --quiet --python $(PYEXE) "$$d/venv"; \
	$(UV) pip install --quiet --python "$$d/venv/bin/python" --upgrade -e '.[dev,cluster]'; \
	$(UV) pip check --python "$$d/venv/bin/python"; \
	$(UV) pip list --python "$$d/venv/bin/python" | grep -E -i '^(manifold3d|trimesh|numpy|scipy|cadquery|python-sat|ortools|pybullet|libigl|pytest) '; \
	"$$d/venv/bin/python" $(PYTEST) -p no:cacheprovider

# the suite without the tests marked slow (whole designs, fab runs, simulations)
test-fast: sync-test
	$(BIN)/python $(PYTEST) -m "not slow"

# ruff (lint + format check) and the import contracts of docs/architecture.md
lint: sync-test
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/python tests/import_contracts.py

clean:
	rm -rf out .pytest_cache
