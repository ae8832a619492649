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

# JOBS=2 (the default and CI's, a 2-core machine): two pytest-xdist workers; JOBS=auto: one per core; JOBS=0: one
# process. loadgroup keeps the tests that share one trained run or one module's costly fixture
# (@pytest.mark.xdist_group) on one worker, so it is built once. --durations: the slowest tests, where CI's
# 10-minute aim is won or lost.
JOBS ?= 2
test: setup
	$(BIN)/python -m pytest -q -n $(JOBS) --dist loadgroup --durations=15 $(ARGS)

lint: setup
	$(BIN)/ruff check racekit tests plugins benchmarks
	$(BIN)/ruff format --check racekit tests plugins benchmarks
	$(BIN)/mypy racekit

clean:
	rm -rf $(VENV) outputs
