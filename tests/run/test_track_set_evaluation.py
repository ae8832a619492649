"""Evaluation on track sets: real laps of tiny trained models on two short tracks (the oval, the generated
kilometre), each track alone, its numbers those of the one-track evaluation; trained and unseen tracks told apart;
the selection on a set; the report's per-track section. And the set's arithmetic on its own."""

from __future__ import annotations

import csv
import json
import math
import subprocess
from pathlib import Path
from typing import Any

import pytest

from racekit.core.config import load_spec
from racekit.run.rundir import RunDir
from racekit.run.set_selection import selection_score, spread
from racekit.run.summary import TrackResult
from racekit.run.track_sets import folder_name, format_set_summary, median_ratio, set_summary, training_tracks
from racekit.tools.cli import _evaluation_plan, _load_run, as_typed
from racekit.tools.cli import main as cli_main
from racekit.tools.report import build_report
from tests.conftest import SHARED_RUN, TINY, copy_of_tiny_run

SET = "track=[oval,generated]"
# What a one-track evaluation and the same track's entry in a set's evaluation must agree on.
SAME = ("episodes", "completion", "laps_completed", "lap_time_s", "t_ref_s", "ratio", "track", "track_length_m")


def _summary(path: Path) -> dict[str, Any]:
    return dict(json.loads(path.read_text()))


def _same_laps(one: dict[str, Any], member: dict[str, Any]) -> None:
    """The set's member was driven as the one-track evaluation drives it: the same numbers, lap for lap."""
    assert {k: one[k] for k in SAME} == {k: member[k] for k in SAME}
    assert one["per_episode"] == member["per_episode"]


# -------------------------------------------------------------------------------------------- the arithmetic


def _result(name: str, ratio: float | None, trained: bool) -> TrackResult:
    return {
        "name": name, "trained": trained, "completion": 1.0 if ratio else 0.4, "laps_completed": 1 if ratio else 0,
        "lap_time_s": 30.0 * ratio if ratio else None, "t_ref_s": 30.0, "ratio": ratio, "track_length_m": 800.0,
        "summary": f"tracks/{name}/summary.json",
    }  # fmt: skip


def test_a_median_counts_a_track_without_a_lap_as_infinitely_slow() -> None:
    assert median_ratio([1.2, 1.1, 1.4]) == pytest.approx(1.2)
    assert median_ratio([1.2, None, 1.1]) == pytest.approx(1.2)  # the lapless one is the slowest of three
    assert median_ratio([1.2, None]) is None and median_ratio([]) is None


def test_the_set_summary_splits_trained_from_unseen_tracks() -> None:
    spec = load_spec(["experiment=thesis_formulation", SET])
    results = [_result("a", 1.1, True), _result("b", 1.3, True), _result("c", 1.5, False), _result("d", None, False)]
    summary = set_summary(spec, results, episodes=1, limit_estimated=False)
    result = summary["track_set"]
    assert result["trained"] == {"tracks": 2, "completed": 2, "median_ratio": pytest.approx(1.2)}
    assert result["unseen"] == {"tracks": 2, "completed": 1, "median_ratio": None}  # one of two without a lap
    assert (result["tracks"], result["completed"]) == (4, 3)
    assert summary["ratio"] == pytest.approx(1.4) and summary["completion"] == pytest.approx(0.85)
    assert summary["lap_time_s"] is None and summary["t_ref_s"] is None and summary["track"] == "set:oval,generated"
    text = format_set_summary(summary)
    assert "trained tracks: 2/2 completed, median ratio 1.200" in text and "unseen tracks: 1/2 completed" in text


def test_selections_drive_the_same_spread_of_tracks_and_prefer_laps_then_pace() -> None:
    assert spread(15, 4) == [0, 3, 7, 11] and spread(3, 4) == [0, 1, 2] and spread(99, 1) == [0]
    full, slow, partial = ({"completion": c, "pace": p} for c, p in ((1.0, 1.2), (1.0, 1.5), (0.9, 1.1)))
    assert selection_score(full) > selection_score(slow) > selection_score(partial)
    assert selection_score(partial) > selection_score({"completion": 0.5, "pace": None})


def test_folder_names_and_the_typed_overrides() -> None:
    assert folder_name("file:/data/my track.csv") == "file_-data-my_track.csv"
    assert as_typed(["track_set.tracks=[a,b]", "track_set.name=null", "seed=1"]) == ["track=[a,b]", "seed=1"]
    plan, _ = _evaluation_plan(["track=[oval,generated]", "vehicle=bastion,legran"])
    assert plan == [["track=[oval,generated]", "vehicle=bastion"], ["track=[oval,generated]", "vehicle=legran"]]


def test_an_evaluation_s_track_replaces_the_run_s_tracks(tmp_path: Path) -> None:
    run = RunDir(tmp_path)
    run.hydra.mkdir()
    # A run trained on a list (as Hydra records it) on a preset of its own.
    run.overrides.write_text("- experiment=thesis_formulation\n- track_set.tracks=[oval,generated]\n"
                             "- track_set.name=null\n")  # fmt: skip
    trained, _ = _load_run(run, [])
    assert [m.type for m in training_tracks(trained)] == ["oval", "generated"]
    named, _ = _load_run(run, ["track_set=tum_test"])
    assert named.track_set.name == "tum_test" and named.track_set.tracks[0] == "ims"
    alone, _ = _load_run(run, ["track=generated"])
    assert not alone.track_set.enabled and alone.track.type == "generated"
    # A track's own parameters stay for the same track, and go for another.
    run.overrides.write_text("- experiment=thesis_formulation\n- track=generated\n- track.seed=3\n")
    assert _load_run(run, ["track=generated"])[0].track.params.seed == 3
    assert _load_run(run, ["track=[oval,generated]"])[0].track_set.members[1].params.seed == 0
    # A preset that trains on a set: track=NAME still drives that track alone.
    run.overrides.write_text("- experiment=racing_multitrack\n")
    preset, _ = _load_run(run, ["track=oval"])
    assert not preset.track_set.enabled and preset.track.type == "oval"
    assert training_tracks(_load_run(run, [])[0])[0].params.circuit == "Austin"


# -------------------------------------------------------------------------------------------- real laps


@SHARED_RUN
def test_a_one_track_run_on_a_set_its_track_trained_the_other_unseen(
    tiny_run: tuple[Path, subprocess.CompletedProcess[str]],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    run = copy_of_tiny_run(tiny_run, tmp_path)  # trained on the oval alone
    monkeypatch.chdir(tmp_path)
    assert cli_main(["evaluate", str(run), SET]) == 0
    printed = capsys.readouterr().out
    assert "trained tracks: 0/1 completed" in printed and "unseen tracks: 0/1 completed" in printed
    folder = RunDir(run).evaluation("track=[oval,generated]")
    summary = _summary(folder.summary)
    assert summary["overrides"] == [SET] and summary["model"] == "best"
    assert [(t["name"], t["trained"]) for t in summary["tracks"]] == [("oval", True), ("generated", False)]
    oval, generated = (_summary(folder.root / t["summary"]) for t in summary["tracks"])
    assert oval["track"] == "oval" and generated["track"] == "generated" and oval["t_ref_s"] > 20.0
    assert (folder.root / "tracks" / "oval" / "path.png").exists() and (folder.root / "tracks.csv").exists()
    # The oval in the set is the oval of the one-track evaluation, lap for lap.
    assert cli_main(["evaluate", str(run), "track=oval"]) == 0
    _same_laps(_summary(RunDir(run).evaluation("track=oval").summary), oval)
    entry = summary["tracks"][0]
    assert entry["completion"] == oval["completion"] and entry["t_ref_s"] == oval["t_ref_s"]
    assert 0.0 < entry["completion"] < 1.0  # the tiny model drives off somewhere along its first lap
    text, out = build_report(run)
    assert "## Per track" in text and "| track=[oval,generated] | generated | no |" in text
    with open(out / "sets.csv") as handle:
        row = next(r for r in csv.DictReader(handle) if r["evaluation"] == "track=[oval,generated]")
    assert (row["trained_tracks"], row["unseen_tracks"], row["completed"]) == ("1", "1", "0")


@pytest.mark.xdist_group("set_run")
def test_a_run_trained_on_a_set_selects_and_evaluates_on_each_track(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    run_dir = tmp_path / "run"
    assert cli_main(["train", *TINY, SET, "eval.select_every_steps=100", f"hydra.run.dir={run_dir}"]) == 0
    assert "trained tracks: 0/2 completed" in capsys.readouterr().out
    run = RunDir(run_dir)
    summary = _summary(run.summary)
    assert [(t["name"], t["trained"]) for t in summary["tracks"]] == [("oval", True), ("generated", True)]
    assert summary["track_set"]["unseen"]["tracks"] == 0 and summary["train"]["steps"] == 300
    # Selections in the whole-lap stage (150 of its 300 steps): one lap on each of the two tracks each time.
    with open(run.selection_laps) as handle:
        rows = list(csv.DictReader(handle))
    assert rows and all(r["tracks_completed"] == "0/2" and r["lap_time_s"] == "" for r in rows)
    best = json.loads(run.progress.read_text())["best"]
    assert set(best["tracks"]) == {"oval", "generated"} and summary["selection"] == best
    # Each track of the end-of-training evaluation is the one-track evaluation of that track, lap for lap.
    assert cli_main(["evaluate", str(run_dir), "track=generated"]) == 0
    one = _summary(run.evaluation("track=generated").summary)
    assert "track_set" not in one and one["track"] == "generated"  # the one-track summary, as before
    _same_laps(one, _summary(run.eval.root / "tracks" / "generated" / "summary.json"))
    assert math.isclose(summary["completion"], sum(t["completion"] for t in summary["tracks"]) / 2)
