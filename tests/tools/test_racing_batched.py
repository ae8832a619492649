"""``experiment=racing_batched``: the racing formulation learned by PPO on 128 cars, the fastest preset measured."""

from __future__ import annotations

import json
from pathlib import Path

from racekit.core.config import load_spec
from tests.conftest import run_racekit


def test_the_preset_is_the_racing_formulation_on_128_ppo_cars() -> None:
    spec, racing = load_spec(["experiment=racing_batched"]), load_spec(["experiment=racing"])
    assert spec.algo.type == "ppo" and spec.n_envs == 128 and racing.algo.type == "sac"
    assert spec.observation == racing.observation
    # racing's reward terms and a price on steering swings (reward=racing_smooth)
    assert spec.reward == load_spec(["experiment=racing", "reward=racing_smooth"]).reward
    assert list(spec.reward) == [*racing.reward, "steering"] and spec.reward["steering"].type == "steering_change"
    assert spec.termination == racing.termination
    assert spec.curriculum.random_start == racing.curriculum.random_start
    assert [stage.steps for stage in spec.curriculum.stages] == [15_000_000]
    # its curriculum is a group option: another one replaces it, as on any preset
    assert len(load_spec(["experiment=racing_batched", "curriculum=stages8"]).curriculum.stages) == 8


def test_the_default_is_the_preset() -> None:
    assert load_spec([]) == load_spec(["experiment=racing_batched"])


def test_the_deepracer_preset_rescales_the_racing_formulation_to_the_small_car() -> None:
    spec, batched = load_spec(["experiment=racing_deepracer"]), load_spec(["experiment=racing_batched"])
    assert spec.vehicle.name == "deepracer" and spec.track.params.route == "reinvent_base"  # type: ignore[union-attr]
    assert spec.algo == batched.algo and spec.n_envs == batched.n_envs and spec.termination == batched.termination
    assert spec.env.action_hz == 15.0  # DeepRacer's own control rate, where the oval's car acts at 5 Hz
    ahead, ahead_oval = spec.observation["track_ahead"].params, batched.observation["track_ahead"].params
    assert (ahead.min_m, ahead.horizon_s) == (2.0, 1.5) and (ahead_oval.min_m, ahead_oval.horizon_s) == (20.0, 3.0)
    # A lap's progress keeps about the oval's size: 17.7 m x 4 per metre against 777 m x 0.1.
    assert spec.reward["progress"].params.per_metre == 40 * batched.reward["progress"].params.per_metre


def test_a_short_run_trains_128_cars_and_ends_with_its_lap_and_figures(tmp_path: Path) -> None:
    run = tmp_path / "run"
    result = run_racekit(
        "train", "experiment=racing_batched", "budget.steps=20000", "log.progress_bar=false", f"hydra.run.dir={run}",
        cwd=tmp_path, timeout=900,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr[-3000:]
    assert "threads: torch 1" in result.stdout + result.stderr
    summary = json.loads((run / "eval" / "summary.json").read_text())
    assert 20000 <= summary["train"]["steps"] < 20000 + 128  # the last rollout shortened: every car steps
    assert summary["t_ref_s"] is not None and 0.0 < summary["completion"] <= 1.0
    assert "ratio" in summary and (run / "eval" / "telemetry.png").exists() and (run / "eval" / "path.png").exists()
    assert list((run / "figures").glob("episode_reward*.png"))
