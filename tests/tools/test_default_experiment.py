"""``racekit train`` with no overrides: the racing formulation learned by PPO on 128 cars (experiment=racing_batched)."""

from __future__ import annotations

import json
from pathlib import Path

from racekit.core.config import load_spec
from tests.conftest import run_racekit


def test_the_default_is_the_racing_batched_preset() -> None:
    default, preset = load_spec([]), load_spec(["experiment=racing_batched"])
    assert default == preset
    assert default.algo.type == "ppo" and default.n_envs == 128
    assert default.observation["track_ahead"].type == "track_ahead"
    assert default.curriculum.random_start.from_plan


def test_a_short_default_run_trains_128_cars_and_ends_with_its_lap_and_figures(tmp_path: Path) -> None:
    run = tmp_path / "run"
    result = run_racekit(
        "train", "budget.steps=20000", "log.progress_bar=false", f"hydra.run.dir={run}", cwd=tmp_path, timeout=900
    )
    assert result.returncode == 0, result.stderr[-3000:]
    assert "threads: torch 1" in result.stdout + result.stderr
    summary = json.loads((run / "eval" / "summary.json").read_text())
    assert summary["train"]["steps"] == 20000  # the last rollout shortened to the budget (128 x 156 + 32 cars)
    assert summary["t_ref_s"] is not None and 0.0 < summary["completion"] <= 1.0
    assert "ratio" in summary and (run / "eval" / "telemetry.png").exists() and (run / "eval" / "path.png").exists()
    assert list((run / "figures").glob("episode_reward*.png"))
