"""Shared fixtures: specs composed once per option, and a way to run the real ``racekit`` command."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

# The command-line runs are small: keep every run's torch and numba on one thread each, so two pytest workers
# or a busy machine don't oversubscribe the cores.
TINY = ["budget.steps=300", "algo.learning_starts=50", "log.progress_bar=false", "eval.episodes=1"]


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


@pytest.fixture(autouse=True, scope="session")
def _limit_cache(tmp_path_factory):
    """Evaluations solve and cache the physical limit: keep the cache in the session's temporary folder, not in
    the user's ``~/.cache``."""
    if "RACEKIT_CACHE" not in os.environ:
        base = tmp_path_factory.getbasetemp()
        # pytest-xdist's workers each have a base folder under the run's: they share one cache there (its writes
        # are atomic), so a limit is solved once per run, not once per worker.
        root = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base
        cache = root / "racekit_cache"
        cache.mkdir(exist_ok=True)
        os.environ["RACEKIT_CACHE"] = str(cache)
    yield


@pytest.fixture(autouse=True, scope="session")
def _trust_key(tmp_path_factory):
    """The key that signs the run records of what racekit wrote (racekit.core.trust): the session's own, not the
    user's ``~/.config/racekit/trust.key``."""
    if "RACEKIT_TRUST_KEY" not in os.environ:
        os.environ["RACEKIT_TRUST_KEY"] = str(tmp_path_factory.getbasetemp() / "trust.key")
    yield
