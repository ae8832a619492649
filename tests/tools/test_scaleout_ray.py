"""A ``racekit train -m`` sweep on a real Ray cluster: a head started here with ``ray start --head``, the members
submitted as Ray tasks by racekit's Ray launcher (``hydra/launcher=racekit_ray``, racekit's ``ray`` extra)."""

from __future__ import annotations

import contextlib
import importlib.util
import json
import os
import re
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml

from tests.conftest import TINY, run_racekit

# Found, not imported: importing Ray costs seconds of the suite's collection.
pytestmark = pytest.mark.skipif(
    importlib.util.find_spec("ray") is None, reason="Ray is not installed (pip install -e '.[ray]'; in `make setup`)"
)


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def _stop(head: subprocess.Popen[bytes]) -> None:
    """Stop a head and every process of its group (Ray's daemons and workers), by the group's id."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(head.pid, signal.SIGTERM)  # --block stops the processes it started
    with contextlib.suppress(subprocess.TimeoutExpired):
        head.wait(timeout=10)
    with contextlib.suppress(ProcessLookupError):
        os.killpg(head.pid, signal.SIGKILL)  # what is left of the group (Ray's workers, a slow raylet)
    head.wait(timeout=10)


def _start_head(temp: Path, env: dict[str, str]) -> tuple[subprocess.Popen[bytes], int, str]:
    """``ray start --head --block`` in its own session; the process, its port, and its log (once started or not)."""
    port = _free_port()
    log = temp / f"head-{port}.log"
    command = [
        str(Path(sys.executable).with_name("ray")), "start", "--head", "--block", f"--port={port}",
        "--node-ip-address=127.0.0.1", "--num-cpus=2", "--include-dashboard=false", "--disable-usage-stats",
        "--object-store-memory=100000000", f"--temp-dir={temp}", f"--ray-client-server-port={_free_port()}",
        f"--dashboard-agent-listen-port={_free_port()}",
    ]  # fmt: skip
    with open(log, "w") as handle:
        head = subprocess.Popen(command, env=env, stdout=handle, stderr=subprocess.STDOUT, start_new_session=True)
    deadline = time.time() + 600  # a busy machine: ray start took 3+ min beside a test suite
    while "Ray runtime started" not in log.read_text() and head.poll() is None and time.time() < deadline:
        time.sleep(0.5)
    return head, port, log.read_text()


@pytest.fixture
def ray_head() -> Iterator[tuple[str, dict[str, str]]]:
    """A one-node Ray cluster, its address and the environment a driver needs to join it (its auth token).

    The head runs ``--block`` in its own session, so every process it starts is stopped through its process group
    (``ray stop`` would stop every Ray on the machine). Ray's workers inherit this environment: the worktree's
    PYTHONPATH and the test session's limit cache.
    """
    # Ray's unix sockets live under the temp dir, and their paths must stay under 108 characters: not tmp_path.
    temp = Path(tempfile.mkdtemp(prefix="rk-ray-"))
    # Ray 2.61 turns token authentication on by default; the head and every driver share this token.
    env = {**os.environ, "RAY_AUTH_TOKEN": secrets.token_hex(32), "OMP_NUM_THREADS": "1", "RAY_DEDUP_LOGS": "0"}
    heads = []
    try:
        # A second try: on a loaded machine Ray's own 60 s deadlines can fail a start ("Failed to get node info").
        for _ in range(2):
            head, port, text = _start_head(temp, env)
            heads.append(head)
            if "Ray runtime started" in text:
                break
            _stop(head)
        assert "Ray runtime started" in text, f"ray start failed twice:\n{text[-3000:]}"
        yield f"127.0.0.1:{port}", {"RAY_AUTH_TOKEN": env["RAY_AUTH_TOKEN"]}
    finally:
        for head in heads:
            _stop(head)
        shutil.rmtree(temp, ignore_errors=True)


@pytest.mark.slow
def test_sweep_runs_as_ray_tasks_on_a_running_cluster(ray_head: tuple[str, dict[str, str]], tmp_path: Path) -> None:
    address, env = ray_head
    sweep = tmp_path / "sweep"
    result = run_racekit(
        "train", "-m", "seed=1,2", *TINY, "budget.steps=120", "hydra/launcher=racekit_ray",
        f"hydra.launcher.address={address}", f"hydra.sweep.dir={sweep}", cwd=tmp_path, env=env, timeout=1500,
    )  # fmt: skip
    out = result.stdout + result.stderr
    assert result.returncode == 0, out[-3000:]
    # Ray names the head by this node's address, whichever of its addresses the driver was given.
    assert re.search(rf"Connecting to existing Ray cluster at address: [\d.]+:{address.rsplit(':', 1)[1]}\b", out)
    # Each member ran in a Ray worker process of the cluster (Ray prefixes a task's output with its function and
    # pid), not in the racekit process: two different workers, as the cluster has two CPUs.
    pids = {line.split("pid=")[1].split(")")[0] for line in out.splitlines() if "(_run_job pid=" in line}
    assert len(pids) == 2, out[-3000:]
    for member, seed in (("0", 1), ("1", 2)):
        run = sweep / member
        assert f"seed={seed}" in yaml.safe_load((run / ".hydra" / "overrides.yaml").read_text())
        # The member's Hydra job id is its Ray task's, on the head's node.
        assert yaml.safe_load((run / ".hydra" / "hydra.yaml").read_text())["hydra"]["job"]["id"].startswith("ray:")
        summary = json.loads((run / "eval" / "summary.json").read_text())
        assert summary["train"]["steps"] == 120 and summary["train"]["stages"] == 2
        assert 0.0 <= summary["completion"] <= 1.0 and summary["track"] == "oval"
        assert (run / "models" / "final.zip").exists() and not (run / "error.json").exists()
    report = run_racekit("report", str(sweep), cwd=tmp_path)
    assert report.returncode == 0, report.stderr[-3000:]
    assert "seed=1" in report.stdout and "seed=2" in report.stdout
