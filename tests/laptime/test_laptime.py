"""The physical limit: envelope against its formulas, QSS on a circle, real IPOPT solves, cache, CLI."""

from __future__ import annotations

import csv
import json
import math
import os
from pathlib import Path

import numpy as np
import pytest

from racekit.core.config import load_spec
from racekit.envs.core import build_track
from racekit.laptime import cache
from racekit.laptime.envelope import GRAVITY, Envelope, resistance
from racekit.laptime.limit import solve_limit
from racekit.laptime.qss import lap_time, speed_profile
from racekit.laptime.reference import reference_line
from racekit.run.evaluation import summarize
from racekit.tools.cli import main
from racekit.tracks import Track

# One worker under pytest-xdist, so the module fixture (the oval's limit) is built once.
pytestmark = pytest.mark.xdist_group("laptime")


@pytest.fixture(scope="module")
def oval_spec():
    return load_spec(["track=oval", "vehicle=etk800"])


@pytest.fixture(scope="module")
def limit_cache():
    """The session's limit cache (tests/conftest.py): the oval's limit, solved here or by any run's evaluation
    before, is solved once per suite (twenty seconds), and what this module solves is read back after it."""
    return Path(os.environ["RACEKIT_CACHE"])


@pytest.fixture(scope="module")
def oval_limit(oval_spec, limit_cache):
    return solve_limit(build_track(oval_spec), oval_spec.vehicle)


def test_envelope_lateral_limit_is_mu_g_at_low_speed(oval_spec):
    vehicle = oval_spec.vehicle
    env = Envelope.from_vehicle(vehicle)
    assert env.ay_max[0] == pytest.approx(vehicle.tyres.mu * GRAVITY, rel=1e-9)
    # Drag held by the rear tyres costs lateral grip as speed grows (no downforce on this car).
    assert np.all(np.diff(env.ay_max) <= 1e-12)


def test_envelope_power_limited_acceleration_is_p_over_mv_minus_resistance(oval_spec):
    base = oval_spec.vehicle
    # One gear, a small engine: at 50 m/s the engine runs at ~4,100 rpm where 400 N m would exceed 100 kW.
    vehicle = base.model_copy(
        update={
            "gearbox": base.gearbox.model_copy(update={"ratios": [0.9]}),
            "engine": base.engine.model_copy(update={"max_power_kw": 100.0}),
        }
    )
    env = Envelope.from_vehicle(vehicle)
    v = 50.0
    expected = (100e3 * vehicle.gearbox.efficiency / v - resistance(vehicle, v)) / vehicle.mass_kg
    _, ax_max, _ = env.at(v)
    assert float(ax_max) == pytest.approx(expected, rel=2e-3)  # the table's linear interpolation


def test_envelope_braking_is_brake_force_plus_drag_when_grip_allows(oval_spec):
    base = oval_spec.vehicle
    # Weak brakes (6 kN): both axles stay inside their grip, so the net deceleration is brakes plus resistance.
    vehicle = base.model_copy(update={"brakes": base.brakes.model_copy(update={"max_force_n": 6000.0})})
    v = 30.0
    env = Envelope.from_vehicle(vehicle, n_speeds=301)
    expected = -(vehicle.brakes.max_force_n * math.tanh(v / 0.2) + resistance(vehicle, v)) / vehicle.mass_kg
    assert float(env.at(v)[2]) == pytest.approx(expected, rel=1e-3)
    # The etk800's own 17 kN at 65/35 locks the front axle: grip, not the brakes, limits it.
    assert float(Envelope.from_vehicle(base).at(v)[2]) > -(17000.0 + resistance(base, v)) / base.mass_kg


def test_qss_on_a_circle_is_sqrt_ay_r(oval_spec):
    radius = 80.0
    theta = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    circle = Track("circle", np.stack([radius * np.cos(theta), radius * np.sin(theta)], axis=1), 5.0, 5.0)
    env = Envelope.from_vehicle(oval_spec.vehicle)
    ref = reference_line(circle, 2.0, smooth_m=0.0)
    assert np.allclose(ref.kappa, 1.0 / radius, rtol=1e-4)
    # The ellipse alone holds the lateral limit (with the cornering drag this engine cannot: test_cornering_drag.py).
    v = speed_profile(ref.kappa, ref.ds, env, cornering_drag=False)
    ay = np.interp(v, env.speeds_mps, env.ay_max)
    assert np.allclose(v**2 * ref.kappa, ay, rtol=1e-6)
    assert v[0] == pytest.approx(math.sqrt(oval_spec.vehicle.tyres.mu * GRAVITY * radius), rel=0.01)
    assert lap_time(v, ref.ds) == pytest.approx(2 * np.pi * radius / v[0], rel=1e-4)


def test_oval_limit_passes_its_checks(oval_limit):
    e = oval_limit
    assert e["stats"]["pm"]["success"] and e["stats"]["ref"]["success"]
    assert e["t_pm_s"] < e["t_ref_s"]
    assert abs(e["t_qss_s"] / e["t_ref_s"] - 1) <= 0.03
    assert abs(e["checks"]["mesh"]["value"]) < 0.002
    assert e["checks_ok"]
    # The centre line at the limit is slower than the optimum; a standing start costs time.
    assert e["t_centre_qss_s"] > e["t_qss_s"]
    assert e["t_ref_standing_s"] > e["t_ref_s"]
    # The line stays on the road with the margin (the env's off-road rule judges the reference point).
    track = build_track(load_spec(["track=oval"]))
    xy = np.stack([e["line"]["x"], e["line"]["y"]], axis=1)
    assert track.contains(xy).all()


def test_second_call_is_a_cache_hit(oval_spec, oval_limit, limit_cache):
    again = solve_limit(build_track(oval_spec), oval_spec.vehicle)
    assert again["stats"]["cache_hit"] is True
    assert again["t_ref_s"] == oval_limit["t_ref_s"]
    assert list((limit_cache / "limits").glob("*.json"))


def test_summary_reports_t_ref_and_ratio_from_the_cache(oval_spec, oval_limit):
    lap = 1.25 * oval_limit["t_ref_standing_s"]
    record = {"episode": 0, "completion": 1.0, "lap_time_s": lap, "termination": "lap", "return": 0.0, "steps": 1}
    summary = summarize(oval_spec, [record])
    assert summary["t_ref_s"] == oval_limit["t_ref_standing_s"]
    assert summary["t_ref_flying_s"] == oval_limit["t_ref_s"]
    assert summary["ratio"] == pytest.approx(1.25)


def test_ipopt_without_convergence_reports_no_number(oval_spec, limit_cache):
    e = solve_limit(build_track(oval_spec), oval_spec.vehicle, max_iter=1, check_mesh=False, use_cache=False)
    assert e["t_pm_s"] is None and e["t_ref_s"] is None and e["t_ref_standing_s"] is None
    assert e["stats"]["pm"]["success"] is False
    assert not e["checks_ok"]
    assert e["t_qss_s"] > 0  # the QSS estimate needs no iterative solver


def test_cache_key_changes_with_the_vehicle(oval_spec):
    track = build_track(oval_spec)
    other = oval_spec.vehicle.model_copy(update={"mass_kg": 1800.0})
    assert cache.cache_key(track, oval_spec.vehicle, 2.5, 0.2) != cache.cache_key(track, other, 2.5, 0.2)


def test_optimal_command_writes_json_csv_and_figure(racekit_cli, tmp_path, limit_cache, capsys):
    out = tmp_path / "opt"
    env = {"RACEKIT_CACHE": str(limit_cache)}
    result = racekit_cli("optimal", "track=oval", "vehicle=etk800", f"out={out}", cwd=tmp_path, env=env)
    assert result.returncode == 0, result.stderr
    assert "T_ref" in result.stdout and "check mesh: ok" in result.stdout
    limit = json.loads((out / "limit.json").read_text())
    for key in ("t_qss_s", "t_pm_s", "t_ref_s", "stats", "checks"):
        assert key in limit
    with open(out / "line.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) > 100 and float(rows[0]["speed"]) > 0
    assert (out / "line.png").stat().st_size > 1000
    # Bad input in this process, through the console script's entry point (a process start added seconds).
    assert main(["optimal", "track=oval", "ds=abc"]) == 2
    assert "ds=abc" in capsys.readouterr().err


def test_optimal_on_a_set_solves_every_track_side_by_side_and_a_run_reads_them_cached(
    racekit_cli, tmp_path, limit_cache, capsys
):
    from racekit.laptime.limit import cached_limit

    out = tmp_path / "set"
    env = {"RACEKIT_CACHE": str(limit_cache)}
    args = ("optimal", "track=[oval,generated]", "check_mesh=false", "jobs=2", f"out={out}")
    result = racekit_cli(*args, cwd=tmp_path, env=env)
    assert result.returncode == 0, result.stderr[-3000:]
    assert "2 tracks of set, 2 at a time" in result.stdout and "2/2" in result.stdout
    with open(out / "limits.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert [r["track"] for r in rows] == ["oval", "generated"]  # the set's order, whichever finished first
    for row, (name, alone) in zip(rows, load_spec(["track=[oval,generated]"]).per_track(), strict=True):
        # What an evaluation (and a training start) of that track reads from the cache: the same limit.
        entry = cached_limit(build_track(alone), alone.vehicle)
        assert entry is not None and float(row["t_ref_standing_s"]) == pytest.approx(entry["t_ref_standing_s"])
        assert json.loads((out / name / "limit.json").read_text())["track"] == entry["track"]
        assert (out / name / "line.csv").exists()
    again = racekit_cli(*args, cwd=tmp_path, env=env)
    assert again.returncode == 0 and again.stdout.count("(cached)") == 2
    for bad, said in (("jobs=0", "jobs=0: solves side by side"), ("check_mesh=maybe", "must be true or false")):
        assert main(["optimal", "track=[oval,generated]", bad]) == 2
        assert said in capsys.readouterr().err


@pytest.mark.slow
def test_baseline_driver_writes_an_evaluation_summary(racekit_cli, tmp_path, limit_cache):
    out = tmp_path / "base"
    env = {"RACEKIT_CACHE": str(limit_cache)}
    result = racekit_cli(
        "evaluate", "controller=baseline", "tracker=stanley", "track=oval", "vehicle=etk800", "episodes=1",
        f"out={out}", cwd=tmp_path, env=env,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["model"] == "baseline" and summary["t_ref_s"] > 0
    assert summary["controller"] == {"type": "stanley", "line": "t_ref", "speed_scale": 0.8}
    assert 0.0 < summary["completion"] <= 1.0
    assert (out / "trajectories.csv").exists() and (out / "path.png").exists()
