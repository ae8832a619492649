"""Telemetry beside the limit, without a solve: the corner finder and the lap's trace on profiles whose answers are
known in closed form, and a real lap on a backend-less limit (``RACEKIT_LIMIT=off``): the lap's trace only."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from racekit.core.config import load_spec
from racekit.envs.core import build_track
from racekit.run.evaluation import format_summary, lap_env, run_episodes, summarize, write_evaluation
from racekit.run.limit_hook import LimitPlan
from racekit.run.rundir import EvalDir
from racekit.run.telemetry import REVERSAL_GAP_DEG, find_corners, lap_trace, steering_trace

LENGTH = 800.0


def _bump(s: np.ndarray, centre: float, width: float) -> np.ndarray:
    """A periodic Gaussian dip of unit depth on the 800 m lap."""
    d = (s - centre + LENGTH / 2) % LENGTH - LENGTH / 2
    return np.exp(-0.5 * (d / width) ** 2)


def _profile() -> tuple[np.ndarray, np.ndarray]:
    """Two corners (apexes at 200 m, 22 m/s, and 600 m, 28 m/s) on a 40 m/s lap, a 0.3 m/s ripple on the straight
    between them (not a corner: under a tenth of the speed range)."""
    s = np.linspace(0.0, LENGTH, 801)
    v = 40.0 - 18.0 * _bump(s, 200.0, 40.0) - 12.0 * _bump(s, 600.0, 30.0) - 0.3 * _bump(s, 400.0, 5.0)
    return s, v


def test_corners_are_the_plans_braking_zones_named_in_order_along_the_lap() -> None:
    s, v = _profile()
    corners = find_corners(s, v)
    assert [c.name for c in corners] == ["T1", "T2"]
    t1, t2 = corners
    assert t1.apex == pytest.approx(200.0) and t1.v_apex == pytest.approx(22.0, abs=0.01)
    assert t2.apex == pytest.approx(600.0) and t2.v_apex == pytest.approx(28.0, abs=0.01)
    # Exit: half the speed regained, where the Gaussian is at 1/2: apex + width * sqrt(2 ln 2).
    assert t1.s_end == pytest.approx(200.0 + 40.0 * np.sqrt(2 * np.log(2)), abs=1.5)
    assert t2.s_end == pytest.approx(600.0 + 30.0 * np.sqrt(2 * np.log(2)), abs=1.5)
    # Braking points: the fastest point before each apex (past the ripple for T2; before the start line, at the
    # fastest point of the lap, for T1, which starts at the line since a lap from rest launches there).
    assert 400.0 < t2.s_start < 500.0
    assert t1.s_start == 0.0
    assert t1.label() == f"T1 (s=0-{t1.s_end:.0f} m)"


def test_a_governed_cars_braking_point_is_the_end_of_its_top_speed_plateau() -> None:
    s = np.linspace(0.0, LENGTH, 801)
    v = np.minimum(40.0 - 30.0 * _bump(s, 500.0, 60.0), 30.0)  # the governor holds 30 m/s
    (corner,) = find_corners(s, v)
    # The plateau ends where 40 - 30 g = 30, g = 1/3: 500 - 60 sqrt(2 ln 3).
    assert corner.s_start == pytest.approx(500.0 - 60.0 * np.sqrt(2 * np.log(3)), abs=1.5)
    assert find_corners(s, np.full_like(s, 30.0)) == []


def _plan() -> LimitPlan:
    s, v = _profile()
    v_rest = np.minimum(v, np.sqrt(2 * 6.0 * s))  # a 6 m/s^2 launch
    dt = 2 * np.diff(s) / (v_rest[1:] + v_rest[:-1])
    return LimitPlan(s=s, v=v_rest, t=np.concatenate([[0.0], np.cumsum(dt)]), v_flying=v, source="t_ref")


def test_a_lap_at_a_fixed_share_of_the_plans_pace_loses_that_share_of_its_time_everywhere() -> None:
    plan = _plan()
    rows_t = plan.t / 0.8  # the plan's pace times 0.8: every distance reached 1.25 times later
    trace = lap_trace(rows_t, plan.s, plan.v * 0.8, LENGTH, plan, completed=True)
    assert trace.distance_m == LENGTH and trace.s[-1] == LENGTH
    assert trace.delta is not None
    np.testing.assert_allclose(trace.delta, 0.25 * trace.t_plan, rtol=1e-9, atol=1e-9)
    assert trace.delta_at(LENGTH) == pytest.approx(rows_t[-1] - plan.t[-1], rel=1e-12)


def test_a_lap_that_rolls_back_counts_each_distance_once_and_ends_where_it_stopped() -> None:
    plan = _plan()
    t = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
    distance = np.array([0.0, 10.0, 6.0, 8.0, 30.0, 50.0])  # rolls back from 10 m to 6 m, passes 10 m again at 3.09 s
    trace = lap_trace(t, distance, np.full(6, 5.0), LENGTH, plan, completed=False)
    assert trace.distance_m == 50.0 and trace.s[-1] == 50.0 and not trace.completed
    assert np.all(np.diff(trace.t) >= 0.0)
    assert float(np.interp(10.0, trace.s, trace.t)) == pytest.approx(1.0)  # first reached at 1 s, not 3.1 s
    assert float(np.interp(8.0, trace.s, trace.t)) == pytest.approx(0.8)
    assert float(np.interp(20.0, trace.s, trace.t)) == pytest.approx(3.0 + 12.0 / 22.0)  # 8 m at 3 s, 30 m at 4 s


def test_without_a_limit_an_evaluation_writes_the_laps_trace_only_and_says_so(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """A real lap (full throttle, wheels straight: off the road in the first bend) where no limit is asked for."""
    monkeypatch.setenv("RACEKIT_LIMIT", "off")
    spec = load_spec(["track=oval", "action=direct", "eval.episodes=1"])
    track = build_track(spec)
    records = run_episodes(spec, lambda obs: np.array([1.0, 0.0]), 1, env=lap_env(spec, track=track))
    summary = summarize(spec, records, track)
    out = EvalDir(tmp_path / "eval")
    write_evaluation(summary, records, track, out)
    telemetry = json.loads(out.summary.read_text())["telemetry"]
    assert telemetry["plan"] is None and telemetry["delta_t_s"] is None
    assert telemetry["corners"] == [] and telemetry["worst_corners"] == []
    assert "no limit" in telemetry["note"]
    # The trace covers the distance driven (the lap ended off the road, before the first bend's end).
    assert not telemetry["completed"]
    driven = records[0]["completion"] * track.length
    assert telemetry["distance_m"] == pytest.approx(driven, abs=0.01)
    assert 100.0 < driven < track.length / 2
    with open(out.telemetry) as handle:
        rows = list(csv.DictReader(handle))
    assert float(rows[-1]["s_m"]) == pytest.approx(driven, abs=1e-3)
    assert all(r["t_plan_s"] == "" and r["delta_t_s"] == "" for r in rows)
    speeds = np.array([float(r["speed_mps"]) for r in rows])
    assert speeds[0] == 0.0 and speeds.max() > 20.0  # the car launched down the straight at full throttle
    assert not out.plan_trace.exists()
    assert out.telemetry_figure.stat().st_size > 10_000
    print(format_summary(summary))
    assert "telemetry: no limit for this car and backend: the lap's trace only" in capsys.readouterr().out


def test_sawing_at_the_wheel_between_actions_reverses_at_every_action() -> None:
    """+-15 deg on alternate actions at 5 Hz for 10 s: a turning point at each of the 49 inner actions, 30 deg of
    travel per action (150 deg/s)."""
    t = np.arange(51) * 0.2
    saw = steering_trace(t, np.where(np.arange(51) % 2 == 0, 15.0, -15.0))
    assert saw.reversals == 49
    assert saw.reversals_per_s == pytest.approx(4.9)
    assert saw.mean_rate_deg_s == pytest.approx(150.0)


def test_a_slow_weave_reverses_twice_a_period_and_tracking_noise_not_at_all() -> None:
    """A 0.25 Hz sine of 5 deg over 20 s turns back twice per period (10 reversals: 2 f T, 0.5/s) and travels
    4 A f = 5 deg/s; a ripple under the gap around a held angle is no reversal."""
    t = np.linspace(0.0, 20.0, 2001)
    weave = steering_trace(t, 5.0 * np.sin(2.0 * np.pi * 0.25 * t))
    assert weave.reversals == 10
    assert weave.reversals_per_s == pytest.approx(0.5)
    assert weave.mean_rate_deg_s == pytest.approx(5.0, rel=1e-3)
    ripple = 3.0 + 0.45 * REVERSAL_GAP_DEG * np.sin(2.0 * np.pi * 2.0 * t)
    assert steering_trace(t, ripple).reversals == 0
