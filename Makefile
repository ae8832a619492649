# The two commands of the README's quick start. Each sets up the virtual environment it needs.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin

.PHONY: setup train test lint clean

$(BIN)/racekit: pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	# torch first and exactly: the local CPU wheel, not a multi-GB CUDA build.
	$(BIN)/pip install --quiet torch==2.13.0
	$(BIN)/pip install --quiet -e ".[dev,launchers]" $(foreach p,$(wildcard plugins/*/pyproject.toml),-e $(dir $(p)))
	touch $(BIN)/racekit

setup: $(BIN)/racekit

train: setup
	$(BIN)/racekit train $(ARGS)

# On every core (pytest-xdist; each test's trainings take one torch and one numba thread).
JOBS ?= auto
test: setup
	$(BIN)/python -m pytest -q -n $(JOBS) $(ARGS)

lint: setup
	$(BIN)/ruff check racekit tests plugins benchmarks
	$(BIN)/ruff format --check racekit tests plugins benchmarks
	$(BIN)/mypy racekit

clean:
	rm -rf $(VENV) outputs
