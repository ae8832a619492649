"""racekit bench learning: real trainings for a wall-clock budget, their selection laps as curves, a table."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from racekit.tools.learning_bench import RunResult, best_so_far, preset_overrides, trains_on_a_set, write_results


def test_best_so_far_is_the_best_completed_lap_up_to_each_point() -> None:
    laps = [(1000, 10.0, 0.4, None), (2000, 20.0, 1.0, 60.0), (3000, 30.0, 1.0, 70.0), (4000, 40.0, 1.0, 45.0)]
    result = RunResult("p", 0, laps, {"t_ref_s": 30.0})
    by_wall = best_so_far(result, np.array([5.0, 15.0, 25.0, 35.0, 45.0]), "wall")
    np.testing.assert_allclose(by_wall, [np.nan, np.nan, 2.0, 2.0, 1.5])
    by_steps = best_so_far(result, np.array([2000.0, 4000.0]), "steps")
    np.testing.assert_allclose(by_steps, [2.0, 1.5])
    assert np.isnan(best_so_far(RunResult("p", 0, laps, {"t_ref_s": None}), np.array([50.0]), "wall")).all()


def test_presets_name_experiments_and_joined_overrides() -> None:
    assert preset_overrides("default") == []
    assert preset_overrides("thesis") == ["experiment=thesis"]
    assert preset_overrides("racing+reward=progress+n_envs=4") == ["experiment=racing", "reward=progress", "n_envs=4"]


@pytest.mark.slow
def test_bench_learning_trains_each_seed_for_its_wall_budget_and_writes_curves(tmp_path: Path) -> None:
    out = tmp_path / "bench"
    args = [
        sys.executable, "-m", "racekit.tools.cli", "bench", "learning", "presets=racing", "seeds=2", "wall_s=6",
        "every=25", "track=oval", f"out={out}", "algo.learning_starts=50",
    ]  # fmt: skip
    done = subprocess.run(args, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stdout + done.stderr
    for seed in (0, 1):
        run = out / "runs" / "racing" / f"seed{seed}"
        summary = json.loads((run / "eval" / "summary.json").read_text())
        # Stopped by the wall clock, far short of the preset's step budget, after several selection laps (a
        # selection lap every 25 steps: at least two even where a busy machine leaves the run ~100 steps in 6 s).
        assert 50 < summary["train"]["steps"] < 20000
        with open(run / "logs" / "selection_laps.csv") as handle:
            rows = list(csv.DictReader(handle))
        assert len(rows) >= 2 and all(float(r["wall_s"]) <= 6.0 + 30.0 for r in rows)
        assert [int(r["step"]) for r in rows] == sorted(int(r["step"]) for r in rows)
    table = (out / "learning.md").read_text()
    assert "| racing | 0 |" in table and "| racing | 1 |" in table and "median" in table
    assert (out / "learning_wall.png").stat().st_size > 10_000 and (out / "learning_steps.png").exists()
    with open(out / "learning.csv") as handle:
        assert {r["seed"] for r in csv.DictReader(handle)} == {"0", "1"}


def test_a_set_run_s_curve_is_its_selections_median_ratio() -> None:
    laps = [(1000, 10.0, 0.5, None), (2000, 20.0, 1.0, None), (3000, 30.0, 1.0, None)]
    result = RunResult("p", 0, laps, {"t_ref_s": None, "track_set": {}}, ratios=[None, 1.4, 1.6])
    np.testing.assert_allclose(best_so_far(result, np.array([15.0, 25.0, 35.0]), "wall"), [np.nan, 1.4, 1.4])


def test_presets_on_a_set_are_told_apart() -> None:
    assert trains_on_a_set("racing_multitrack", [])
    assert not trains_on_a_set("racing_multitrack", ["track_set=none"])
    assert not trains_on_a_set("racing", []) and trains_on_a_set("racing+track=[oval,generated]", [])


def test_the_table_gives_each_seed_s_unseen_median_and_the_median_over_seeds(tmp_path: Path) -> None:
    def test_summary(ratio: float | None, completed: int) -> dict:
        return {"track": "set:tum_test", "track_set": {"unseen": {"tracks": 5, "completed": completed,
                                                                  "median_ratio": ratio}}}  # fmt: skip

    final = {"ratio": 1.3, "track_set": {"tracks": 15}, "train": {"steps": 9000}, "completion": 1.0}
    results = [
        RunResult("multi", seed, [(1000, 10.0, 1.0, None)], final, [1.3], test_summary(ratio, done))
        for seed, (ratio, done) in enumerate([(1.2, 5), (None, 2), (1.4, 4)])
    ]
    meta = {"track": "the preset track sets", "wall_s": 60.0, "jobs": 1, "load_before": "1", "load_after": "1",
            "command": "racekit bench learning", "machine": "test"}  # fmt: skip
    text = write_results(results, tmp_path, None, meta)
    assert "unseen median ratio | unseen completed |" in text and "set:tum_test" in text
    assert "| multi | 0 | 9000 | set |  | 1.300 | 1.300 | 1.200 | 5/5 |" in text
    assert "| none | 2/5 |" in text
    assert "| **multi** | median | | | | **1.300** | **1.300** | **1.400** | |" in text  # 1.2, 1.4 and a none


@pytest.mark.slow
def test_bench_learning_evaluates_each_run_on_a_test_set(tmp_path: Path) -> None:
    """A preset on a set (the project's own set of two short tracks), evaluated on another set once trained."""
    (tmp_path / "conf" / "track_set").mkdir(parents=True)
    sets = tmp_path / "conf" / "track_set"
    (sets / "short_test.yaml").write_text("name: short_test\ntracks: [generated, oval]\n")
    (sets / "short_train.yaml").write_text("name: short_train\ntracks: [oval]\n")
    out = tmp_path / "bench"
    args = [
        sys.executable, "-m", "racekit.tools.cli", "bench", "learning", "presets=racing+track_set=short_train",
        "seeds=1", "wall_s=5", "every=25", f"out={out}", "eval_track_set=short_test", "algo.learning_starts=50",
    ]  # fmt: skip
    done = subprocess.run(args, capture_output=True, text=True, timeout=900, cwd=tmp_path)
    assert done.returncode == 0, done.stdout + done.stderr
    run = out / "runs" / "racing+track_set=short_train" / "seed0"
    test = json.loads((run / "eval" / "track_set=short_test" / "summary.json").read_text())
    assert [(t["name"], t["trained"]) for t in test["tracks"]] == [("generated", False), ("oval", True)]
    table = (out / "learning.md").read_text()
    assert "unseen median ratio" in table and "/1 |" in table and "No baseline ratio." in table
