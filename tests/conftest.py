"""Shared fixtures: specs composed once per option, and a way to run the real ``racekit`` command."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

# The command-line runs are small: keep every run's torch and numba on one thread each, so two pytest workers
# or a busy machine don't oversubscribe the cores.
# They train the thesis's formulation (one car, SAC): the machinery under test is the same for every preset, and
# the default preset (PPO on 128 cars) has its own run in tests/tools/test_default_experiment.py.
# Their SAC is small (64x64, batches of 64): what they test is a run's machinery (stages, checkpoints, resume,
# selection, evaluation), not the network's size, and the preset's 256x256 updates on batches of 256 were most of
# a run's seconds (1.2 of 1.7 CPU s per 100 steps).
SMALL_SAC = ["algo.batch_size=64", "algo.policy_kwargs.net_arch=[64,64]"]
TINY = [
    "experiment=thesis_formulation", "budget.steps=300", "algo.learning_starts=50", "log.progress_bar=false",
    "eval.episodes=1", *SMALL_SAC,
]  # fmt: skip


def run_racekit(
    *args: str, cwd: Path, timeout: float = 600, env: dict[str, str] | None = None
) -> subprocess.CompletedProcess[str]:
    """Run the installed ``racekit`` console script (the real CLI, as a user runs it)."""
    full_env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONUNBUFFERED": "1", **(env or {})}
    exe = Path(sys.executable).with_name("racekit")
    return subprocess.run(
        [str(exe), *args], cwd=cwd, env=full_env, capture_output=True, text=True, timeout=timeout, check=False
    )


@pytest.fixture
def racekit_cli():
    return run_racekit


# The tests that only read or extend one finished tiny run share one (`tiny_run`): each `racekit train` costs a
# process start, a training and an evaluation. Under pytest-xdist (`make test` runs `--dist loadgroup`) they all go
# to one worker, so the run is trained once per suite.
SHARED_RUN = pytest.mark.xdist_group("tiny_run")


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, subprocess.CompletedProcess[str]]:
    """A finished 300-step run of the default experiment (SAC, oval, etk800, two stages) with lap selection every
    50 steps (so it has a ``best.zip``), and the command's output. Read it; to change it, copy it
    (``copy_of_tiny_run``)."""
    root = tmp_path_factory.mktemp("tiny_run")
    run = root / "run"
    result = run_racekit("train", *TINY, "eval.select_every_steps=50", f"hydra.run.dir={run}", cwd=root)
    assert result.returncode == 0, result.stderr[-3000:]
    return run, result


def copy_of_tiny_run(tiny_run: tuple[Path, subprocess.CompletedProcess[str]], tmp_path: Path) -> Path:
    """A copy of the shared run that a test may resume, evaluate or damage."""
    run = tmp_path / "run"
    shutil.copytree(tiny_run[0], run)
    return run


@pytest.fixture(autouse=True, scope="session")
def _limit_cache(tmp_path_factory):
    """Evaluations solve and cache the physical limit: keep the cache in the session's temporary folder, not in
    the user's ``~/.cache``, and solve rather than read the shipped limits."""
    if "RACEKIT_CACHE" not in os.environ:
        base = tmp_path_factory.getbasetemp()
        # pytest-xdist's workers each have a base folder under the run's: they share one cache there (its writes
        # are atomic), so a limit is solved once per run, not once per worker.
        root = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base
        cache = root / "racekit_cache"
        cache.mkdir(exist_ok=True)
        os.environ["RACEKIT_CACHE"] = str(cache)
    # The limits shipped with racekit (racekit.laptime.shipped) are not read: the suite's limits come from its own
    # solves, so the solver's tests test the solver; tests/laptime/test_shipped_limits.py reads them.
    os.environ.setdefault("RACEKIT_SHIPPED_LIMITS", "off")
    yield


@pytest.fixture(autouse=True, scope="session")
def _trust_key(tmp_path_factory):
    """The key that signs the run records of what racekit wrote (racekit.core.trust): the session's own, not the
    user's ``~/.config/racekit/trust.key``."""
    if "RACEKIT_TRUST_KEY" not in os.environ:
        os.environ["RACEKIT_TRUST_KEY"] = str(tmp_path_factory.getbasetemp() / "trust.key")
    yield
