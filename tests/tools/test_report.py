"""``racekit evaluate`` (per-episode table, zoomed path, per-stage models, several cars) and ``racekit report`` over a
run and over a real multirun (Hydra's submitit launcher, locally) with a member that fails."""

from __future__ import annotations

import csv
import json
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image

from racekit.run.evaluation import TRAJECTORY_FIELDS, episode_rows, format_episodes, zoom_section
from racekit.run.figures import section_around, tightest_section
from racekit.tools.cli import main as cli_main
from racekit.tools.report import _ratio, build_report, thesis_results
from racekit.tracks.generator import oval_track
from racekit.tracks.loaders import deepracer_route, tum_circuit
from tests.conftest import SHARED_RUN, copy_of_tiny_run, run_racekit

QUICK = ["experiment=thesis_formulation", "budget.steps=120", "algo.learning_starts=50", "log.progress_bar=false"]


def _csv(path: Path) -> list[dict[str, str]]:
    with open(path) as handle:
        return list(csv.DictReader(handle))


def _window_turning(track, s0: float, length: float) -> float:
    """Total |curvature| ds over [s0, s0 + length), summed segment by segment (wrapping)."""
    s = np.asarray(track.s[:-1])
    rel = (s - s0) % track.length
    inside = rel < length
    return float(np.sum(np.abs(track.curvature[inside]) * track.seg_len[inside]))


def test_tightest_section_turns_the_most() -> None:
    # On an oval the most turning in a window shorter than a half circle is inside a half circle: length / radius.
    oval = oval_track()
    s0, s1 = tightest_section(oval, 100.0)
    assert (s1 - s0) % oval.length == pytest.approx(100.0)
    curv = np.abs(oval.curvature_at(np.linspace(s0, s0 + 100.0, 20) % oval.length))
    radius = 1.0 / np.median(curv)
    assert _window_turning(oval, s0, 100.0) == pytest.approx(100.0 / radius, rel=0.05)
    # On a real circuit no other start of the window turns more.
    track = tum_circuit("oschersleben")
    s0, _ = tightest_section(track, 300.0)
    best = _window_turning(track, s0, 300.0)
    others = [_window_turning(track, s, 300.0) for s in np.arange(0.0, track.length, 10.0)]
    assert best >= max(others) - 1e-9
    assert best > 2.0 * np.median(others)  # and it is a real corner complex, not a straight


def test_a_short_track_zooms_on_a_quarter_of_its_lap_at_most() -> None:
    # 150 m at least on a circuit (the oval, 777 m), but a DeepRacer route (reinvent2018, ~18 m) is shorter than
    # that: its window is a quarter of the lap, not the whole lap (which once framed a single point).
    oval = oval_track()
    s0, s1 = tightest_section(oval)
    assert (s1 - s0) % oval.length == pytest.approx(150.0)
    route = deepracer_route("reinvent_base")
    s0, s1 = tightest_section(route)
    assert (s1 - s0) % route.length == pytest.approx(0.25 * route.length)
    quarter = 0.25 * route.length
    others = [_window_turning(route, s, quarter) for s in np.linspace(0.0, route.length, 60, endpoint=False)]
    assert _window_turning(route, s0, quarter) >= max(others) - 1e-9


def test_a_lap_that_left_the_road_zooms_on_its_approach() -> None:
    oval = oval_track()
    s0, s1 = section_around(oval, 10.0)  # across the start line: 100 m before, 50 m after
    assert (10.0 - s0) % oval.length == pytest.approx(100.0) and (s1 - 10.0) % oval.length == pytest.approx(50.0)
    at = TRAJECTORY_FIELDS.index("s")
    rows = [[0.0] * len(TRAJECTORY_FIELDS) for _ in range(3)]
    for row, s in zip(rows, (0.0, 150.0, 300.0), strict=True):
        row[at] = s
    off = [{"lap_time_s": None, "trajectory": rows}, {"lap_time_s": None, "trajectory": rows[:2]}]
    assert zoom_section(off, oval) == section_around(oval, 300.0)  # where the first episode ended
    lapped = [{**off[0], "lap_time_s": 40.0}, off[1]]
    assert zoom_section(lapped, oval) == tightest_section(oval)  # a lap: the track's tightest section


def test_ratio_to_the_limit_is_read_from_the_summary() -> None:
    """Per episode, lap / t_ref_s once the limit is known; "—" without a lap or without a limit."""
    episodes = [
        {"episode": 0, "completion": 1.0, "lap_time_s": 60.0, "termination": "lap_done", "steps": 300, "return": 9.0},
        {"episode": 1, "completion": 0.4, "lap_time_s": None, "termination": "off_road", "steps": 90, "return": 1.0},
    ]
    known = {"t_ref_s": 48.0, "ratio": 1.25, "lap_time_s": {"best": 60.0, "mean": 60.0}, "per_episode": episodes}
    assert [r["ratio"] for r in episode_rows(known)] == [pytest.approx(1.25), None]
    assert _ratio(known) == 1.25 and _ratio({**known, "ratio": None}) == pytest.approx(60.0 / 48.0)
    unknown = {**known, "t_ref_s": None, "ratio": None}
    assert [r["ratio"] for r in episode_rows(unknown)] == [None, None] and _ratio(unknown) is None
    lines = format_episodes(unknown).splitlines()
    assert "60.00 s" in lines[1] and "—" in lines[1] and "lap_done" in lines[1]
    assert "off_road" in lines[2] and lines[2].count("—") == 2


@SHARED_RUN
def test_evaluate_tables_figures_and_report_of_one_run(
    tiny_run: tuple[Path, subprocess.CompletedProcess[str]], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = copy_of_tiny_run(tiny_run, tmp_path)  # 300 steps, two stages
    # Every command in this process, through the console script's entry point (a process start each added seconds).
    code = cli_main(["evaluate", str(run), "model=stages", "vehicle=etk800,bastion", "episodes=2", "zoom=0.1:0.3",
                     "gif=true"])  # fmt: skip
    stdout, stderr = capsys.readouterr()
    assert code == 0, stderr[-3000:]
    folders = sorted(p.name for p in (run / "eval").iterdir() if p.is_dir())
    assert folders == [f"model=stage_{i}_vehicle={v}_episodes=2" for i in (0, 1) for v in ("bastion", "etk800")]
    for name in folders:
        out = run / "eval" / name
        summary = json.loads((out / "summary.json").read_text())
        assert summary["episodes"] == 2 and summary["model"] == name.split("_vehicle")[0][6:]
        # The per-episode table: one row per episode, the summary's numbers, "why it ended" from the run.
        rows = _csv(out / "episodes.csv")
        assert [int(r["episode"]) for r in rows] == [0, 1]
        for row, episode in zip(rows, summary["per_episode"], strict=True):
            assert float(row["completion"]) == pytest.approx(episode["completion"])
            assert row["termination"] == episode["termination"] != ""
            assert row["ratio"] == ""  # no physical limit yet (t_ref_s null): no ratio
        assert (out / "path.png").stat().st_size > 5_000 and (out / "path_zoom.png").stat().st_size > 5_000
        with Image.open(out / "lap.gif") as gif:  # the first episode, one frame per step and the start
            assert gif.n_frames == summary["per_episode"][0]["steps"] + 1
    assert "ended by" in stdout and "—" in stdout
    assert cli_main(["evaluate", str(run), "zoom=1000:2000"]) == 2  # the oval is 777 m long
    assert "zoom=1000:2000: the track is only 777 m long" in capsys.readouterr().err
    # Figures of training per stage (the thesis's 5.1-5.7).
    assert (run / "figures" / "episode_reward_stage_0.png").exists()
    assert (run / "figures" / "episode_reward_stage_1.png").exists()

    assert cli_main(["report", str(run)]) == 0
    stdout, stderr = capsys.readouterr()
    members = _csv(run / "report" / "members.csv")
    main = json.loads((run / "eval" / "summary.json").read_text())
    assert len(members) == 1 and members[0]["status"] == "ok"
    assert float(members[0]["completion"]) == pytest.approx(main["completion"])
    assert int(members[0]["steps"]) == 300 and members[0]["ratio"] == ""
    stages = _csv(run / "report" / "stages.csv")
    assert [int(r["stage"]) for r in stages] == [0, 1]
    for row in stages:
        folder = run / "eval" / f"model=stage_{row['stage']}_vehicle=etk800_episodes=2"
        own = json.loads((folder / "summary.json").read_text())
        assert float(row["completion"]) == pytest.approx(own["completion"])
        assert row.get("thesis_completion", "") == ""  # not experiment=thesis: no thesis column at all
    with open(run / "logs" / "episodes.csv") as handle:
        logged = list(csv.DictReader(handle))
    assert sum(int(r["train_episodes"]) for r in stages) == len(logged)
    transfer = _csv(run / "report" / "transfer.csv")
    assert {(r["model"], r["vehicle"]) for r in transfer} >= {("stage_1", "bastion"), ("stage_0", "bastion")}
    assert "## Per stage" in stdout and "## Per car" in stdout
    for figure in ("members.png", "stages.png", "transfer.png"):
        assert (run / "report" / figure).stat().st_size > 5_000


def test_report_over_a_submitit_multirun_with_a_failed_member(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    sweep = tmp_path / "sweep"
    result = run_racekit(
        "train", "-m", "observation.lidar.rays=31,0", *QUICK, "hydra/launcher=submitit_local",
        f"hydra.sweep.dir={sweep}", cwd=tmp_path,
    )  # fmt: skip
    # The sweep ends in exit 2 naming the failed member (issue 17: it exited 0); the other member ran to its end.
    assert result.returncode == 2, result.stderr[-3000:]
    assert f"1 sweep member(s) failed: {sweep / '1'}" in result.stderr
    assert (sweep / "0" / "eval" / "summary.json").exists()
    assert "observation.lidar.rays" in json.loads((sweep / "1" / "error.json").read_text())["error"]
    assert cli_main(["report", str(sweep)]) == 0  # in this process, through the console script's entry point
    stdout = capsys.readouterr().out
    rows = {r["member"]: r for r in _csv(sweep / "report" / "members.csv")}
    assert rows["0"]["status"] == "ok" and rows["0"]["overrides"] == "observation.lidar.rays=31"
    summary = json.loads((sweep / "0" / "eval" / "summary.json").read_text())
    assert float(rows["0"]["completion"]) == pytest.approx(summary["completion"])
    assert rows["1"]["status"] == "failed" and "observation.lidar.rays" in rows["1"]["error"]
    assert rows["1"]["completion"] == ""
    assert "| 1 | observation.lidar.rays=0 | failed |" in stdout
    assert (sweep / "report" / "report.md").read_text() in stdout


@pytest.mark.slow
def test_thesis_pipeline_report_sets_the_thesis_tables_beside(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    run = tmp_path / "run"
    # The limit on a 3.7 km circuit takes minutes per car to solve, and these tables do not depend on it.
    monkeypatch.setenv("RACEKIT_LIMIT", "off")
    # The pipeline's four commands in this process, through the console script's entry point (a process start each
    # added seconds and no check).
    commands = [
        ["train", "experiment=thesis", "budget.steps=160", "algo.learning_starts=50", "log.progress_bar=false",
         f"hydra.run.dir={run}"],
        ["evaluate", str(run), "model=stages"],
        ["evaluate", str(run), "model=stage_6", "vehicle=legran,k_series"],
        ["report", str(run)],
    ]  # fmt: skip
    for command in commands:
        code = cli_main(command)
        report_stdout, err = capsys.readouterr()  # the last command's: the report's
        assert code == 0, (command, err[-3000:])
        if command[0] == "train":
            assert json.loads((run / "eval" / "summary.json").read_text())["track"] == "Oschersleben"
    thesis = thesis_results()
    stages = _csv(run / "report" / "stages.csv")
    assert len(stages) == 8
    best = min(st["lap_time_s"] for st in thesis["stages"])
    for row, st in zip(stages, thesis["stages"], strict=True):
        assert float(row["fraction"]) == pytest.approx(st["fraction"])
        assert float(row["thesis_completion"]) == pytest.approx(st["completion"])
        assert float(row["thesis_lap_vs_best_stage"]) == pytest.approx(st["lap_time_s"] / best)
        own = json.loads((run / "eval" / f"model=stage_{row['stage']}" / "summary.json").read_text())
        assert float(row["completion"]) == pytest.approx(own["completion"])
    transfer = {r["vehicle"]: r for r in _csv(run / "report" / "transfer.csv")}
    assert set(transfer) == {"etk800", "legran", "k_series"}
    assert float(transfer["legran"]["thesis_completion"]) == pytest.approx(0.115)
    assert float(transfer["k_series"]["thesis_lap_s"]) == pytest.approx(140.9)
    assert "thesis completion" in report_stdout


def _fake_run(root: Path, config: dict[str, object], overrides: list[str], stages: int = 2) -> Path:
    """A run directory with what the report reads: config, overrides, training episodes and a summary per stage."""
    (root / ".hydra").mkdir(parents=True)
    (root / ".hydra" / "config.yaml").write_text(yaml.safe_dump(config))
    (root / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump(overrides))
    (root / "logs").mkdir()
    lines = ["step,stage,reward"] + [f"{10 * (k + 1)},{k},{float(k)}" for k in range(stages)]
    (root / "logs" / "episodes.csv").write_text("\n".join(lines) + "\n")
    lap = {"best": 60.0, "mean": 61.0}
    base = {"episodes": 1, "completion": 1.0, "laps_completed": 1, "lap_time_s": lap, "vehicle": "etk800"}
    (root / "eval").mkdir()
    (root / "eval" / "summary.json").write_text(json.dumps({**base, "model": "final"}))
    for k in range(stages):
        (root / "eval" / f"model=stage_{k}").mkdir()
        (root / "eval" / f"model=stage_{k}" / "summary.json").write_text(json.dumps({**base, "model": f"stage_{k}"}))
    return root


def test_report_shows_what_the_experiment_declares(tmp_path: Path) -> None:
    """A run declaring `references: [thesis]` gets the thesis's columns; one declaring a file of its own gets that
    file's, under its label; one declaring none gets racekit's numbers only, with nothing about the thesis."""
    own = tmp_path / "paper.yaml"
    own.write_text("label: paper\nsource: a paper\nstages: [{stage: 0, completion: 0.5, lap_time_s: 100.0}]\n")
    runs = {
        "thesis": _fake_run(tmp_path / "thesis", {"name": "x", "references": ["thesis"]}, []),
        "paper": _fake_run(tmp_path / "paper", {"name": "x", "references": [str(own)]}, []),
        "none": _fake_run(tmp_path / "none", {"name": "thesis"}, []),  # a name alone declares nothing
        # recorded before `references` existed: what its experiment= preset declares now
        "old": _fake_run(tmp_path / "old", {"name": "thesis"}, ["experiment=thesis"]),
    }
    stages = {k: _csv(build_report(run)[1] / "stages.csv") for k, run in runs.items()}
    thesis = thesis_results()
    for key in ("thesis", "old"):
        assert [float(r["thesis_completion"]) for r in stages[key]] == [st["completion"] for st in thesis["stages"][:2]]
    assert "paper_completion" in stages["paper"][0] and "thesis_completion" not in stages["paper"][0]
    assert float(stages["paper"][0]["paper_completion"]) == 0.5 and stages["paper"][1]["paper_completion"] == ""
    assert not any("thesis" in column for column in stages["none"][0])
    text = (runs["none"] / "report" / "report.md").read_text()
    assert "thesis" not in text.lower() and "## Per stage\n" in text
    assert "## Per stage (the thesis's table 5)" in (runs["thesis"] / "report" / "report.md").read_text()


def test_a_missing_reference_file_names_the_key_and_the_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    # In this process, through the console script's entry point (a process start added seconds).
    monkeypatch.chdir(tmp_path)
    assert cli_main(["train", "+references=[thesis,no_such_results]", "budget.steps=1"]) == 2
    err = capsys.readouterr().err
    assert "references[1]" in err and "racekit/data/no_such_results.yaml" in err
