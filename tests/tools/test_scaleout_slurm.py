"""SLURM through Hydra's submitit launcher: without SLURM racekit says so in one line; with Debian's SLURM packages
installed (``apt-get install slurmctld slurmd slurm-client munge``) a private single-node cluster is started here
(munged, slurmctld, slurmd on free ports, in a temporary folder) and a real ``racekit train -m`` sweep runs on it as
a SLURM job array, its job script checked for the partition, time, CPUs and memory the user gave."""

from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml

from tests.conftest import TINY, run_racekit

DAEMONS = ("munged", "slurmctld", "slurmd", "sbatch", "srun", "sinfo", "squeue")


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def test_submitit_slurm_without_slurm_says_so(tmp_path: Path) -> None:
    empty = tmp_path / "bin"
    empty.mkdir()
    result = run_racekit("train", "-m", "seed=1,2", "hydra/launcher=submitit_slurm",
                         f"hydra.sweep.dir={tmp_path / 'sweep'}", cwd=tmp_path, env={"PATH": str(empty)})  # fmt: skip
    assert result.returncode == 2, result.stderr[-3000:]
    assert result.stderr.strip() == (
        "racekit: error: hydra/launcher=submitit_slurm: sbatch and srun not found on PATH: run the sweep on a "
        "SLURM login node (or a machine with SLURM's client commands and a reachable controller)"
    )
    assert not (tmp_path / "sweep").exists()


def _start(command: list[str], log: Path, env: dict[str, str]) -> subprocess.Popen[bytes]:
    with open(log, "w") as handle:
        return subprocess.Popen(command, env=env, stdout=handle, stderr=subprocess.STDOUT, start_new_session=True)


@pytest.fixture
def slurm_cluster() -> Iterator[dict[str, str]]:
    """A one-node SLURM cluster (partition ``cpu``, 2 CPUs) of this machine, and the environment its clients need.

    Every daemon runs in the foreground in its own session and is stopped through its process group; nothing is
    read from or written to /etc/slurm or /run/munge.
    """
    missing = [d for d in DAEMONS if shutil.which(d) is None]
    if missing:
        pytest.skip(f"SLURM is not installed ({', '.join(missing)}; Debian: apt-get install slurmctld slurmd "
                    "slurm-client munge)")  # fmt: skip
    if os.geteuid() != 0:
        pytest.skip("a private SLURM cluster needs root here (slurmd starts the jobs as their user)")
    # munged's socket and SLURM's spool paths must stay short (unix sockets): not tmp_path.
    root = Path(tempfile.mkdtemp(prefix="rk-slurm-"))
    root.chmod(0o711)  # munged refuses a socket folder others cannot traverse
    host = socket.gethostname().split(".")[0]
    key = root / "munge.key"
    key.write_bytes(os.urandom(1024))
    key.chmod(0o400)
    for sub in ("state", "spool"):
        (root / sub).mkdir()
    conf = root / "slurm.conf"
    conf.write_text(
        "\n".join(
            [
                "ClusterName=racekit",
                f"SlurmctldHost={host}",
                f"SlurmctldPort={_free_port()}",
                f"SlurmdPort={_free_port()}",
                "AuthType=auth/munge",
                "CredType=cred/munge",
                f"AuthInfo=socket={root / 'munge.sock'}",
                "SlurmUser=root",
                "SlurmdUser=root",
                f"StateSaveLocation={root / 'state'}",
                f"SlurmdSpoolDir={root / 'spool'}",
                f"SlurmctldPidFile={root / 'slurmctld.pid'}",
                f"SlurmdPidFile={root / 'slurmd.pid'}",
                f"SlurmctldLogFile={root / 'slurmctld.log'}",
                f"SlurmdLogFile={root / 'slurmd.log'}",
                "ProctrackType=proctrack/linuxproc",
                "TaskPlugin=task/none",
                "MpiDefault=none",
                "SchedulerType=sched/backfill",
                "SelectType=select/cons_tres",
                "SelectTypeParameters=CR_Core_Memory",
                "ReturnToService=2",
                "AccountingStorageType=accounting_storage/none",
                "JobAcctGatherType=jobacct_gather/none",
                "JobCompType=jobcomp/none",
                f"NodeName={host} CPUs=2 RealMemory=4000 State=UNKNOWN",
                f"PartitionName=cpu Nodes={host} Default=YES MaxTime=INFINITE State=UP",
            ]
        )
        + "\n"
    )
    env = {**os.environ, "SLURM_CONF": str(conf)}
    daemons = [
        _start(["munged", "-F", "-f", f"--socket={root / 'munge.sock'}", f"--key-file={key}",
                f"--pid-file={root / 'munged.pid'}", f"--log-file={root / 'munged.log'}",
                f"--seed-file={root / 'munged.seed'}"], root / "munged.out", env),
    ]  # fmt: skip
    try:
        deadline = time.time() + 60
        while not (root / "munge.sock").exists():
            assert time.time() < deadline, (root / "munged.out").read_text()
            time.sleep(0.2)
        daemons.append(_start(["slurmctld", "-D", "-f", str(conf)], root / "slurmctld.out", env))
        daemons.append(_start(["slurmd", "-D", "-f", str(conf)], root / "slurmd.out", env))
        state = ""
        while state != "idle":
            assert time.time() < deadline, (root / "slurmctld.out").read_text() + (root / "slurmd.out").read_text()
            time.sleep(0.5)
            probe = subprocess.run(["sinfo", "-h", "-o", "%T"], env=env, capture_output=True, text=True, check=False)
            state = probe.stdout.strip()
        yield {"SLURM_CONF": str(conf)}
        # Let the jobs' slurmstepd processes (not in the daemons' process groups) report and end before slurmd goes.
        deadline = time.time() + 120
        while time.time() < deadline:
            queue = subprocess.run(["squeue", "-h"], env=env, capture_output=True, text=True, check=False)
            if queue.returncode == 0 and not queue.stdout.strip():
                break
            time.sleep(1)
    finally:
        for daemon in reversed(daemons):
            with contextlib.suppress(ProcessLookupError):
                os.killpg(daemon.pid, signal.SIGTERM)
            try:
                daemon.wait(timeout=20)
            except subprocess.TimeoutExpired:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(daemon.pid, signal.SIGKILL)
                daemon.wait(timeout=10)
        shutil.rmtree(root, ignore_errors=True)


@pytest.mark.slow
def test_sweep_runs_as_a_slurm_job_array(slurm_cluster: dict[str, str], tmp_path: Path) -> None:
    sweep = tmp_path / "sweep"
    result = run_racekit(
        "train", "-m", "seed=1,2", *TINY, "budget.steps=120", "hydra/launcher=submitit_slurm",
        "hydra.launcher.partition=cpu", "hydra.launcher.timeout_min=20", "hydra.launcher.cpus_per_task=1",
        "hydra.launcher.mem_gb=1", "hydra.launcher.array_parallelism=2", f"hydra.sweep.dir={sweep}", cwd=tmp_path,
        env=slurm_cluster, timeout=1500,
    )  # fmt: skip
    assert result.returncode == 0, (result.stdout + result.stderr)[-3000:]
    # The job script submitit generated for the array, as sbatch received it.
    (script,) = sweep.glob(".submitit/*/*_submission.sh")
    job_id = script.parent.name
    lines = set(script.read_text().splitlines())
    for line in ("#SBATCH --partition=cpu", "#SBATCH --time=20", "#SBATCH --cpus-per-task=1", "#SBATCH --mem=1GB",
                 "#SBATCH --array=0-1%2", "#SBATCH --nodes=1"):  # fmt: skip
        assert line in lines, script.read_text()
    assert re.fullmatch(r"\d+", job_id)
    for member, seed in (("0", 1), ("1", 2)):
        run = sweep / member
        assert f"seed={seed}" in yaml.safe_load((run / ".hydra" / "overrides.yaml").read_text())
        # Each member ran as its task of the array: SLURM's job id is the Hydra job's.
        assert yaml.safe_load((run / ".hydra" / "hydra.yaml").read_text())["hydra"]["job"]["id"] == f"{job_id}_{member}"
        summary = json.loads((run / "eval" / "summary.json").read_text())
        assert summary["train"]["steps"] == 120 and 0.0 <= summary["completion"] <= 1.0
        assert not (run / "error.json").exists()
