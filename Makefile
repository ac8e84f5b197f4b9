# Granular workbench: `make demo` sets up and runs the main job, `make test` runs the tests.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: setup demo test lint bench clean cli-reference

setup: $(STAMP)
	@command -v liggghts >/dev/null 2>&1 || { \
	  echo "installing Debian's liggghts (apt-get)"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq --no-install-recommends liggghts >/dev/null; }
	@command -v liggghts >/dev/null 2>&1 || { echo "liggghts could not be installed"; exit 1; }

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e ".[test,lammps]"
	touch $(STAMP)

demo: setup
	$(BIN)/workbench sweep demo --runs runs --progress
	$(BIN)/workbench profiles runs/report-demo --material runs/report-demo/fits/liggghts-walls/material.toml --out runs/report-demo/profiles

# two workers, one per core (whole files per worker); then the tests that use both cores
# themselves (MPI ranks, parallel sweeps, a Dask cluster), alone
test: setup
	@runs=$$(mktemp -d) && export WORKBENCH_TEST_RUNS=$$runs && \
	$(BIN)/python -m pytest -q -n 2 --dist loadfile -m "not serial" --durations=15 && \
	$(BIN)/python -m pytest -q -m serial --durations=5; rc=$$?; rm -rf $$runs; exit $$rc

lint: setup
	$(BIN)/ruff check .

# the README's command-line reference, from the parser (tests/test_cli.py checks it is current)
cli-reference: setup
	$(BIN)/python -m workbench.cli.reference

bench: setup
	$(BIN)/python -m benchmarks

clean:
	rm -rf runs .pytest_cache
