"""The ``racekit`` command on pybullet (in this process, through the console script's entry point: a process start
each added seconds and no check): a tiny training run completes and writes its evaluation, and a policy trained on
the built-in 2D backend is evaluated on pybullet."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

from racekit.tools.cli import main
from tests.conftest import SHARED_RUN, TINY, copy_of_tiny_run


def test_tiny_training_on_pybullet(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    run = tmp_path / "run"
    assert main(["train", "backend=pybullet", *TINY, f"hydra.run.dir={run}"]) == 0, capsys.readouterr().err[-2000:]
    progress = json.loads((run / "models" / "progress.json").read_text())
    assert progress["total_steps"] == 300
    summary = json.loads((run / "eval" / "summary.json").read_text())
    assert summary["backend"] == "pybullet" and summary["episodes"] == 1
    assert 0.0 <= summary["completion"] <= 1.0


@SHARED_RUN
def test_a_policy_trained_on_simple2d_is_evaluated_on_pybullet(
    tiny_run: tuple[Path, subprocess.CompletedProcess[str]], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = copy_of_tiny_run(tiny_run, tmp_path)  # trained on simple2d
    assert main(["evaluate", str(run), "backend=pybullet", "episodes=2"]) == 0, capsys.readouterr().err[-2000:]
    summary = json.loads((run / "eval" / "backend=pybullet_episodes=2" / "summary.json").read_text())
    assert summary["backend"] == "pybullet" and summary["episodes"] == 2
    assert summary["vehicle"] == "etk800"
    assert len(summary["per_episode"]) == 2
    # On pybullet the limit is the estimated one (T_pm in an envelope identified in pybullet), labelled so.
    assert summary["limit_estimated"] is True and summary["t_ref_s"] > summary["t_ref_flying_s"] > 0.0
