"""The baseline driver: real laps through ``racekit evaluate controller=baseline`` on the real solve."""

from __future__ import annotations

import json
import math
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from racekit.core.config import load_spec
from racekit.envs.core import build_track
from racekit.tools.cli import main


@pytest.fixture()
def limit_cache(tmp_path: Path):
    old = os.environ.get("RACEKIT_CACHE")
    os.environ["RACEKIT_CACHE"] = str(tmp_path / "limits")
    yield tmp_path / "limits"
    if old is None:
        os.environ.pop("RACEKIT_CACHE", None)
    else:
        os.environ["RACEKIT_CACHE"] = old


# One worker under pytest-xdist, so the module fixture (the deepracer limit on reinvent2018) is built once.
pytestmark = pytest.mark.xdist_group("baseline")


@pytest.fixture(scope="module")
def reinvent_deepracer_cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A limit cache holding the T_ref entry (no mesh check) of deepracer on reinvent2018, solved once for the tests
    that start from it; each copies it (``_seed``) before changing it."""
    from racekit.laptime.limit import solve_limit

    folder = tmp_path_factory.mktemp("reinvent_deepracer_cache")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("RACEKIT_CACHE", str(folder))
        spec = load_spec(["track=reinvent2018", "vehicle=deepracer"])
        solve_limit(build_track(spec), spec.vehicle, check_mesh=False)
    return folder


def _seed(cache: Path, into: Path) -> None:
    """Copy the solved entry into a test's own cache folder (its solve_limit then reads it back)."""
    shutil.copytree(cache, into, dirs_exist_ok=True)


def test_replaying_t_refs_solution_comes_within_3_percent_of_t_ref(tmp_path: Path, limit_cache: Path):
    """The issue's bar: the LQR replay of T_ref's solution drives a flying lap within 3 % of the flying T_ref, and
    its lap from rest (the evaluation's, in summary.json) within 3 % of T_ref from rest; neither beats the limit.
    Measured on reinvent2018 / deepracer: 4.19 s flying against 4.155 s (1.007), 4.74 s from rest against 4.67 s
    (1.014)."""
    out = tmp_path / "base"
    rc = main([
        "evaluate", "controller=baseline", "track=reinvent2018", "vehicle=deepracer", "episodes=1", f"out={out}",
    ])  # fmt: skip
    assert rc == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["completion"] == pytest.approx(1.0, abs=1e-2) and summary["lap_time_s"] is not None
    entry = json.loads(next(limit_cache.rglob("*.json")).read_text())
    flying, t_ref = entry["t_replay_flying_s"], entry["t_ref_s"]
    assert t_ref < flying <= 1.03 * t_ref
    assert entry["t_replay_flying_ratio"] == pytest.approx(flying / t_ref)
    lap, t_ref_standing = summary["lap_time_s"]["best"], entry["t_ref_standing_s"]
    assert t_ref_standing < lap <= 1.03 * t_ref_standing
    assert entry["t_replay_s"] == pytest.approx(lap) and entry["t_replay_ratio"] == pytest.approx(lap / t_ref_standing)
    assert summary["controller"]["type"] == "lqr" and summary["t_replay_flying_ratio"] == entry["t_replay_flying_ratio"]
    # The plan keeps its slip angles inside the tyres' peak and is kept in the cache entry for the next replay.
    assert entry["replay_plan"]["stats"]["success"] and entry["replay_plan"]["setup"]["slip_share"] < 1.0
    # The lap from rest drove the standing plan, kept beside it.
    assert entry["standing_plan"]["stats"]["success"] and entry["standing_plan"]["plan"] is not None


def test_the_standing_plan_starts_from_the_launch_and_loses_what_the_qss_estimate_says(
    limit_cache: Path, reinvent_deepracer_cache: Path
):
    """The standing plan (an open grid from the launch's end to the lap's) holds the start state it is given and
    costs, against the flying plan, the standing-start loss the QSS profile estimates for ``t_ref_standing_s``
    within 10 %: two independent computations of the same loss (the OCP's is the plan's, with its slip limit and
    wider margin). Measured: 0.546 s against 0.516 s on reinvent2018 (ims/etk800 7.54 s against 7.33 s, sepang
    6.33 against 6.22)."""
    from racekit.laptime.drivers.replay import replay_plan, standing_plan
    from racekit.laptime.envelope import Envelope
    from racekit.laptime.limit import launch_lag, solve_limit

    _seed(reinvent_deepracer_cache, limit_cache)
    spec = load_spec(["track=reinvent2018", "vehicle=deepracer"])
    track = build_track(spec)
    entry = solve_limit(track, spec.vehicle, check_mesh=False)
    plan, fly = replay_plan(track, spec.vehicle, entry)
    assert plan is not None
    standing, stats = standing_plan(track, spec.vehicle, entry, plan, start_n=0.01, start_xi=0.02)
    assert standing is not None and stats["success"]
    k0 = stats["launch_points"]
    assert standing.states["n"][k0] == pytest.approx(0.01, abs=1e-9)
    assert standing.states["xi"][k0] == pytest.approx(0.02, abs=1e-9)
    assert standing.states["vx"][k0] == pytest.approx(stats["start_speed_mps"], abs=1e-9)
    assert abs(standing.states["vy"][k0]) < 1e-9 and abs(standing.states["r"][k0]) < 1e-9
    # The launch: constant acceleration at the traction limit from rest over the launch's points, in closed form.
    a0 = float(Envelope.from_vehicle(spec.vehicle).ax_max[0])
    h = plan.length / len(plan.heading)
    assert stats["start_speed_mps"] ** 2 == pytest.approx(2 * a0 * k0 * h, rel=1e-9)
    assert stats["launch_s"] == pytest.approx(
        2 * k0 * h / stats["start_speed_mps"] + launch_lag(spec.vehicle, Envelope.from_vehicle(spec.vehicle))
    )
    loss = stats["lap_s"] - fly["lap_s"]
    assert loss == pytest.approx(entry["standing_start_loss_s"], rel=0.10)
    # Half way round the standing start no longer shows: the two plans drive the same speeds there.
    half = slice(len(plan.heading) // 2, 9 * len(plan.heading) // 10)
    assert np.max(np.abs(standing.states["vx"][half] - plan.states["vx"][half])) < 0.02 * np.max(plan.states["vx"])
    # Kept in the entry, with its start: asked again, it is read back, not solved.
    again, stats_again = standing_plan(track, spec.vehicle, entry, plan, start_n=0.01, start_xi=0.02)
    assert stats_again is stats and again is not None


def test_baseline_rejects_a_speed_scale_or_tracker_outside_its_range(capsys: pytest.CaptureFixture[str]):
    rc = main(["evaluate", "controller=baseline", "track=oval", "vehicle=etk800", "speed_scale=0"])
    assert rc == 2 and "speed_scale=0" in capsys.readouterr().err
    rc = main(["evaluate", "controller=baseline", "track=oval", "vehicle=etk800", "tracker=mpc"])
    assert rc == 2 and "tracker=mpc" in capsys.readouterr().err


def test_a_recorded_baseline_lap_survives_a_recompute_of_its_entry(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, reinvent_deepracer_cache: Path
) -> None:
    """solve_limit recomputes an entry that lacks the mesh check; a baseline lap recorded on it stays, and so do the
    replay's plans (the same key's problem: solving them again would cost a circuit minutes)."""
    monkeypatch.setenv("RACEKIT_CACHE", str(tmp_path))  # its own cache: the lap written here is made up
    _seed(reinvent_deepracer_cache, tmp_path)
    from racekit.core.config import load_spec
    from racekit.envs.core import build_track
    from racekit.laptime import cache
    from racekit.laptime.limit import solve_limit

    # The smallest shipped problem (124 grid points; the oval's 310 take three times as long to solve twice).
    spec = load_spec(["track=reinvent2018", "vehicle=deepracer"])
    track = build_track(spec)
    entry = solve_limit(track, spec.vehicle, check_mesh=False)
    entry["t_replay_s"] = 1.25 * entry["t_ref_standing_s"]
    entry["t_replay_flying_s"] = 1.02 * entry["t_ref_s"]
    entry["replay_plan"] = {"setup": {"slip_share": 0.7}, "stats": {"lap_s": 4.2}, "plan": None}
    cache.store(entry["key"], entry)
    again = solve_limit(track, spec.vehicle, check_mesh=True)
    assert again["replay_plan"] == entry["replay_plan"] and "standing_plan" not in again
    assert "mesh" in again["checks"] and again["stats"]["cache_hit"] is False
    assert again["t_replay_s"] == entry["t_replay_s"] and again["t_replay_flying_s"] == entry["t_replay_flying_s"]
    assert abs(again["t_replay_ratio"] - again["t_replay_s"] / again["t_ref_standing_s"]) < 1e-12
    assert abs(again["t_replay_flying_ratio"] - again["t_replay_flying_s"] / again["t_ref_s"]) < 1e-12


def test_a_replay_plan_that_stalls_is_solved_again_from_a_coarse_grid(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, reinvent_deepracer_cache: Path
) -> None:
    """Where the plan warm-started from T_ref does not converge within its cap (budapest/etk800 ran IPOPT's 3,000
    iterations), replay_plan solves it on a grid twice as coarse from a point-mass lap inside the plan's margin,
    then on the full grid from that: the same plan within 0.5 %, and the stats say which warm start gave it."""
    from racekit.core.config import load_spec
    from racekit.envs.core import build_track
    from racekit.laptime.drivers import replay
    from racekit.laptime.limit import solve_limit

    monkeypatch.setenv("RACEKIT_CACHE", str(tmp_path))
    _seed(reinvent_deepracer_cache, tmp_path)
    spec = load_spec(["track=reinvent2018", "vehicle=deepracer"])
    track = build_track(spec)
    entry = solve_limit(track, spec.vehicle, check_mesh=False)
    plan, stats = replay.replay_plan(track, spec.vehicle, dict(entry))
    assert plan is not None and stats["warm_start"] == {
        "from": "t_ref", "status": "Solve_Succeeded", "iterations": stats["warm_start"]["iterations"]
    }  # fmt: skip
    monkeypatch.setattr(replay, "FIRST_ATTEMPT_MAX_ITER", 2)  # the first attempt cannot converge in 2 iterations
    stalled = dict(entry)
    plan_pm, stats_pm = replay.replay_plan(track, spec.vehicle, stalled)
    assert stats_pm["warm_start"]["status"] == "Maximum_Iterations_Exceeded"
    assert stats_pm["warm_start"]["then"] == "coarse_grid" and plan_pm is not None and stats_pm["success"]
    assert stats_pm["warm_start"]["coarse_status"] == "Solve_Succeeded"
    assert len(plan_pm.heading) == len(plan.heading)  # the plan is on the full grid
    assert stats_pm["lap_s"] == pytest.approx(stats["lap_s"], rel=5e-3)
    assert stats_pm["lap_s"] > entry["t_ref_s"]  # the slip limit and the wider margin cost time
    # A failure kept from before this fallback existed is solved again, not read back.
    old_failure = {"status": "Maximum_Iterations_Exceeded", "warm_start": {"then": "point_mass"}}
    stalled["replay_plan"] = {**stalled["replay_plan"], "plan": None, "stats": old_failure}
    plan_again, _ = replay.replay_plan(track, spec.vehicle, stalled)
    assert plan_again is not None


def test_the_follower_steers_back_to_a_distant_line_at_a_capped_course() -> None:
    """A DeepRacer car at rest at the centre of the 12 m oval with its line 4 m to the left: the cross-track term
    is capped at a 45 degree course, so the car drives onto the line (it used to ask for full lock at 1.6 m/s and
    circle on the spot for the whole episode)."""
    from racekit.laptime.drivers.stanley import MAX_APPROACH_RAD, LineFollower
    from racekit.run.evaluation import lap_env

    spec = load_spec(["track=oval", "vehicle=deepracer", "action=direct", "env.action_hz=50"])
    env = lap_env(spec)
    centre = np.asarray(build_track(spec).centre)
    tangent = np.gradient(centre, axis=0)
    left = np.stack([-tangent[:, 1], tangent[:, 0]], axis=1) / np.linalg.norm(tangent, axis=1)[:, None]
    line_xy = centre + 4.0 * left
    line = {"x": line_xy[:, 0], "y": line_xy[:, 1], "speed": np.full(len(centre), 2.0)}
    follower = LineFollower(env, line, edge_margin=0.0)
    env.reset(seed=0)
    courses = []
    for _ in range(600):  # 12 s
        st = env.core.backend.state
        courses.append(math.atan2(float(st.vy[0]), float(st.vx[0])) + float(st.yaw[0]))
        env.step(follower(np.zeros(1)))
    st = env.core.backend.state
    i = int(np.argmin(np.hypot(line_xy[:, 0] - st.x[0], line_xy[:, 1] - st.y[0])))
    offset = abs(float(np.dot(np.array([st.x[0], st.y[0]]) - line_xy[i], left[i])))  # across the line
    assert offset < 0.2 and 1.8 < float(st.vx[0]) < 2.2
    # The course against the (straight) line never steeper than the cap plus the overshoot of the lags.
    start_heading = math.atan2(tangent[0, 1], tangent[0, 0])
    assert max(abs(math.remainder(c - start_heading, math.tau)) for c in courses) < MAX_APPROACH_RAD + 0.15
