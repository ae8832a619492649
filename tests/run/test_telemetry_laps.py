"""Telemetry beside the limit on real laps of the oval against the real solve: the limit's plan from rest, a slow
follower of the plan, one that is slower still in one bend, and the classical baseline through
``racekit evaluate controller=baseline``.

Measured (etk800 on the oval, T_ref from rest 29.25 s): the follower at 0.8 of the plan's speeds laps in 34.73 s,
+5.48 s, 2.27 s of it in T1 and 2.10 s in T2; the baseline laps in 29.56 s, +0.31 s (0.13 s in T1, 0.15 s in T2).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any, cast

import numpy as np
import pytest

from racekit.core.config import load_spec
from racekit.core.spec import ExperimentSpec
from racekit.envs.core import build_track
from racekit.laptime.drivers.stanley import LineFollower
from racekit.laptime.entry import LimitEntry
from racekit.laptime.limit import evaluation_plan, solve_limit
from racekit.run.evaluation import format_summary, lap_env, run_episodes, summarize, write_evaluation
from racekit.run.limit_hook import limit_for
from racekit.run.rundir import EvalDir, RunDir
from racekit.run.summary import EvalSummary
from racekit.run.telemetry import steering_trace
from racekit.tools.cli import main
from racekit.tools.report import build_report
from racekit.tracks import Track

# One worker under pytest-xdist, so the oval's limit (a module fixture) is read once.
pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("telemetry_laps")]


@pytest.fixture(scope="module")
def oval() -> tuple[ExperimentSpec, Track, LimitEntry]:
    """The oval, the Stanley-type follower's setup (``tracker=stanley``: steering angle at 20 Hz), its limit."""
    spec = load_spec(["track=oval", "action=direct", "env.action_hz=20", "eval.episodes=1"])
    track = build_track(spec)
    # In the session's limit cache (tests/conftest.py): the oval's limit is solved once per suite, not per module.
    return spec, track, solve_limit(track, spec.vehicle, check_mesh=False)


def _drive(oval: tuple[ExperimentSpec, Track, LimitEntry], line: Any, out: Path) -> tuple[EvalSummary, EvalDir]:
    """One lap of the follower at 0.8 of ``line``'s speeds, evaluated into ``out`` as a run directory's ``eval/``."""
    spec, track, _ = oval
    env = lap_env(spec, track=track)
    records = run_episodes(spec, LineFollower(env, line, speed_scale=0.8), 1, env=env)
    summary = summarize(spec, records, track)
    run = RunDir(out)
    run.hydra.mkdir(parents=True)
    run.overrides.write_text("[]\n")
    write_evaluation(summary, records, track, run.eval)
    return summary, run.eval


def test_the_plan_laps_from_rest_in_t_ref_along_the_centre_line(oval: tuple[ExperimentSpec, Track, LimitEntry]):
    spec, track, entry = oval
    plan = limit_for(spec, track).plan
    assert plan is not None and plan.source == "t_ref"
    assert plan.s[0] == 0.0 and plan.s[-1] == track.length and np.all(np.diff(plan.s) > 0)
    assert plan.t[0] == 0.0 and plan.t[-1] == pytest.approx(entry["t_ref_standing_s"], rel=1e-12)
    assert np.all(np.diff(plan.t) > 0)
    # From rest it launches (never above the flying plan) until it meets the flying plan, which it then drives.
    assert plan.v[0] == 0.0 and np.all(plan.v <= plan.v_flying + 1e-9)
    meet = int(np.argmax(plan.v >= plan.v_flying))
    assert 0 < meet < len(plan.s) // 2
    np.testing.assert_allclose(plan.v[meet:], plan.v_flying[meet:])
    # Past the launch it is T_ref's solution on time, the standing start's loss behind it (T_ref's own time on its
    # own line: the centre line's distance at the line's speeds would be 4 % slower, the line cuts the bends).
    behind = plan.t[:-1][meet:] - np.asarray(entry["line"]["t"])[meet:]
    assert np.ptp(behind) < 0.005 and behind[0] == pytest.approx(entry["standing_start_loss_s"], abs=0.005)
    # An estimated limit keeps no solution: its plan is the QSS line (no times of its own) at the limit's pace.
    qss_line = {"source": "qss", **{k: entry["line"][k] for k in ("s", "x", "y", "speed")}}
    t_pm = entry["t_pm_s"]
    assert t_pm is not None
    qss = evaluation_plan(
        cast(LimitEntry, {**entry, "line": qss_line}), track, t_pm, t_pm + entry["standing_start_loss_s"]
    )
    assert qss is not None and qss.source == "qss"
    assert qss.t[-1] == pytest.approx(t_pm + entry["standing_start_loss_s"], rel=1e-12)
    assert qss.v[0] == 0.0 and np.all(np.diff(qss.t) > 0)


def test_a_slow_lap_loses_its_lap_time_minus_t_ref_growing_along_the_lap(
    oval: tuple[ExperimentSpec, Track, LimitEntry], tmp_path: Path
):
    _, track, entry = oval
    summary, out = _drive(oval, entry["line"], tmp_path / "slow")
    lap, t_ref = summary["lap_time_s"], summary["t_ref_s"]
    assert lap is not None and t_ref is not None
    telemetry = json.loads(out.summary.read_text())["telemetry"]
    assert telemetry["plan"] == "t_ref" and telemetry["completed"]
    # At the finish the lap has lost its lap time minus the limit's.
    assert telemetry["delta_t_s"] == pytest.approx(lap["best"] - t_ref, abs=1e-4)
    assert 4.0 < telemetry["delta_t_s"] < 7.0  # measured 5.48 s
    with open(out.telemetry) as handle:
        rows = list(csv.DictReader(handle))
    s = np.array([float(r["s_m"]) for r in rows])
    delta = np.array([float(r["delta_t_s"]) for r in rows])
    assert s[0] == 0.0 and s[-1] == pytest.approx(track.length, abs=1e-3)
    assert delta[-1] == pytest.approx(telemetry["delta_t_s"], abs=1e-3)
    # Slower everywhere, so it loses time all along: each quarter of the lap more, and nowhere does it win back
    # more than a few hundredths (the follower's pedal against the plan's launch).
    quarters = np.interp(track.length * np.array([0.25, 0.5, 0.75, 1.0]), s, delta)
    assert np.all(np.diff(quarters) > 0.5)
    assert np.max(np.maximum.accumulate(delta) - delta) < 0.05
    # Both bends are corners, and each costs a share of the loss near its share of the lap.
    names = [c["name"] for c in telemetry["corners"]]
    assert names == ["T1", "T2"]
    lost = {c["name"]: c["time_lost_s"] for c in telemetry["corners"]}
    assert 1.5 < lost["T1"] < 3.0 and 1.5 < lost["T2"] < 3.0
    assert [w["corner"].split()[0] for w in telemetry["worst_corners"]] == sorted(lost, key=lambda k: -lost[k])
    with open(out.plan_trace) as handle:
        plan_rows = list(csv.DictReader(handle))
    assert float(plan_rows[-1]["t_s"]) == pytest.approx(t_ref, abs=1e-3)
    assert out.telemetry_figure.stat().st_size > 20_000
    text = format_summary(summary)
    assert f"time lost against the plan: {telemetry['delta_t_s']:+.2f} s over the lap" in text
    worst = telemetry["worst_corners"][0]
    assert worst["corner"] in text
    # `racekit report` names the worst corner in the run's row.
    report, folder = build_report(tmp_path / "slow")
    with open(folder / "members.csv") as handle:
        (row,) = list(csv.DictReader(handle))
    assert row["worst_corner"] == f"{worst['corner']} {worst['time_lost_s']:+.2f} s"
    assert worst["corner"] in report


def test_the_worst_corner_is_where_the_plan_is_fastest_against_the_lap(
    oval: tuple[ExperimentSpec, Track, LimitEntry], tmp_path: Path
):
    """The follower at 0.8 of the plan's speeds, and at 0.8 x 0.85 through the second bend: that bend loses the most
    and loses more than it did at 0.8; the first bend, driven as before, loses what it did."""
    spec, track, entry = oval
    plan = limit_for(spec, track).plan
    assert plan is not None
    uniform, _ = _drive(oval, entry["line"], tmp_path / "uniform")
    t2 = uniform["telemetry"]["corners"][1]
    line = dict(entry["line"])
    xy = np.stack([line["x"], line["y"]], axis=1)
    s_line = track.project(xy).s
    in_t2 = (s_line >= t2["s_start_m"]) & (s_line <= t2["s_end_m"])
    line["speed"] = np.where(in_t2, 0.85, 1.0) * np.asarray(line["speed"])
    slower, _ = _drive(oval, line, tmp_path / "slower_in_t2")
    assert slower["lap_time_s"] is not None
    before = {c["name"]: c["time_lost_s"] for c in uniform["telemetry"]["corners"]}
    after = {c["name"]: c["time_lost_s"] for c in slower["telemetry"]["corners"]}
    assert after["T1"] == pytest.approx(before["T1"], abs=0.05)
    assert after["T2"] > before["T2"] + 0.5
    assert slower["telemetry"]["worst_corners"][0]["corner"] == t2["label"]
    assert slower["telemetry"]["delta_t_s"] == pytest.approx(slower["lap_time_s"]["best"] - slower["t_ref_s"], abs=1e-4)


def test_the_baselines_lap_loses_a_few_tenths_and_says_where(
    oval: tuple[ExperimentSpec, Track, LimitEntry], tmp_path: Path, capsys: pytest.CaptureFixture[str]
):
    """``racekit evaluate controller=baseline``: the LQR replay of the plan (ratio ~1.01), its telemetry beside it."""
    out = tmp_path / "base"
    assert main(["evaluate", "controller=baseline", "track=oval", "episodes=1", f"out={out}"]) == 0
    printed = capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    telemetry, lap, t_ref = summary["telemetry"], summary["lap_time_s"]["best"], summary["t_ref_s"]
    assert 1.0 < summary["ratio"] < 1.03  # measured 1.011
    assert telemetry["delta_t_s"] == pytest.approx(lap - t_ref, abs=1e-4)
    with open(EvalDir(out).telemetry) as handle:
        delta = np.array([float(r["delta_t_s"]) for r in csv.DictReader(handle)])
    assert np.max(np.abs(delta)) < 0.03 * t_ref  # it drives the plan: never far behind or ahead
    assert sum(c["time_lost_s"] for c in telemetry["corners"]) <= telemetry["delta_t_s"] + 0.05
    assert f"time lost against the plan: {telemetry['delta_t_s']:+.2f} s over the lap" in printed
    written = EvalDir(out)
    assert written.telemetry.exists() and written.plan_trace.exists() and written.telemetry_figure.exists()
    # The road-wheel angle of every step is in trajectories.csv; the summary counts its reversals from it.
    with open(written.trajectories) as handle:
        rows = list(csv.DictReader(handle))
    t = np.array([float(r["t"]) for r in rows])
    steer = np.array([float(r["steer_deg"]) for r in rows])
    assert steering_trace(t, steer).reversals_per_s == pytest.approx(telemetry["steering"]["reversals_per_s"], abs=1e-3)
    assert np.max(np.abs(steer)) > 1.0  # it steers through the bends
    assert telemetry["steering"]["reversals_per_s"] < 1.0  # and does not saw at the wheel on the way
