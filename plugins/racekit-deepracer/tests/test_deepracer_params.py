"""The reward function's params on the real route files, against values worked out by hand from the file rows and
docs/deepracer.md's rules (model point 0.14 m ahead, progress wrap, bisection, per-step width, left of centre with the
driving direction, four wheel centres, steps counting the prepare step)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from drhelpers import deepracer_spec, params_at, route, start_line_core
from racekit_deepracer import Session
from racekit_deepracer.params import DEEPRACER_WHEELS, progress_rule

from racekit.envs import RaceCore


def _start_frame(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Start point, unit tangent towards waypoint 1 and left normal, from the file's first two rows."""
    p0, p1 = rows[0, 0:2], rows[1, 0:2]
    t = (p1 - p0) / np.linalg.norm(p1 - p0)
    return p0, t, np.array([-t[1], t[0]])


def test_first_steps_on_reinvent2018_by_hand() -> None:
    rows = route("reinvent_base")
    core = start_line_core(deepracer_spec())
    first = params_at(core, *rows[0, 0:2, None], [math.atan2(*(rows[1, 1::-1] - rows[0, 1::-1]))])
    p0, t, _ = _start_frame(rows)
    d = first.as_dict(0)
    # The model point is 0.14 m ahead of the car along its heading; on the first (straight) segment it projects at
    # 0.14 m of a 17.70916 m lap: 0.7906 % progress.
    assert (d["x"], d["y"]) == pytest.approx(tuple(p0 + 0.14 * t), abs=1e-9)
    assert d["track_length"] == pytest.approx(17.70916, abs=1e-5)
    assert d["progress"] == pytest.approx(100 * 0.14 / 17.70916, abs=1e-4)
    assert d["projection_distance"] == pytest.approx(0.14, abs=1e-9)
    assert d["distance_from_center"] == pytest.approx(0.0, abs=1e-9)
    assert d["heading"] == pytest.approx(math.degrees(math.atan2(t[1], t[0])), abs=1e-9)
    # Width between the borders' nearest points to the centre point (rows 0 and 1 are 0.762 m wide).
    assert d["track_width"] == pytest.approx(np.linalg.norm(rows[0, 2:4] - rows[0, 4:6]), abs=2e-3)
    assert d["closest_waypoints"] == [0, 1]
    assert len(d["waypoints"]) == 119 and d["waypoints"][0] == tuple(rows[0, 0:2]) == d["waypoints"][-1]
    assert d["all_wheels_on_track"] and not d["is_offtrack"] and not d["is_reversed"] and not d["is_crashed"]
    assert d["closest_objects"] == [0, 0] and d["objects_location"] == [] and d["object_in_camera"] is False


def test_steps_count_the_prepare_step_and_params_use_the_pose_before_the_action() -> None:
    core = start_line_core(deepracer_spec())  # one step done: the prepare step, steps == 1
    session_steps = []
    xs_before = []
    for _ in range(4):
        xs_before.append(float(core.snap.x[0] + 0.14 * math.cos(core.snap.yaw[0])))
        core.step(np.array([[0.0, 1.0]]))
        last = Session.of(core.world).last
        session_steps.append(float(last.steps[0]))
        assert last.x[0] == pytest.approx(xs_before[-1], abs=1e-12)  # the pre-action pose
    assert session_steps == [2.0, 3.0, 4.0, 5.0]
    p0, t, _ = _start_frame(route("reinvent_base"))
    # The prepare step sent speed 0: at step 2 the car is still where it was placed; then it moves.
    assert xs_before[0] == pytest.approx(p0[0] + 0.14 * t[0], abs=1e-12)
    assert xs_before[3] > xs_before[2] > xs_before[1] > xs_before[0]


def test_commanded_speed_and_steering_are_the_scaled_action() -> None:
    core = start_line_core(deepracer_spec("action.speed_low=0.5", "action.speed_high=1.0"))
    core.step(np.array([[0.5, 0.0]]))
    last = Session.of(core.world).last
    # [-1, 1] -> [low, high] linearly: steering 0.5 -> 15 deg, speed 0 -> 0.75 m/s; not clipped in params.
    assert last.steering_angle[0] == pytest.approx(15.0) and last.speed[0] == pytest.approx(0.75)
    assert last.action_label == ["[15.0 0.8]"]


@pytest.mark.parametrize("offset, left", [(0.1, True), (-0.1, False)])
def test_left_of_centre_follows_the_driving_direction(offset: float, left: bool) -> None:
    rows = route("reinvent_base")
    p0, t, nrm = _start_frame(rows)
    heading = math.atan2(t[1], t[0])
    # Forward: a car 0.1 m to the left of the centre line (seen along the driving direction) is left of centre.
    car = p0 + 0.5 * (rows[1, 0:2] - p0) + offset * nrm - 0.14 * t
    fwd = params_at(start_line_core(deepracer_spec()), [car[0]], [car[1]], [heading])
    assert bool(fwd.is_left_of_center[0]) is left
    assert fwd.distance_from_center[0] == pytest.approx(abs(offset), abs=1e-6)
    # Reversed: the same side of the road is now on the right; the car drives the other way.
    rev = params_at(start_line_core(deepracer_spec("track.reverse=true")), [car[0]], [car[1]], [heading + math.pi])
    assert bool(rev.is_left_of_center[0]) is not left
    assert rev.geometry.is_reversed and rev.geometry.waypoints[1] == tuple(rows[-2, 0:2])


@pytest.mark.parametrize("offset, all_on, off", [(0.25, True, False), (0.33, False, False), (0.50, False, True)])
def test_wheel_centres_decide_all_wheels_on_track_and_offtrack(offset: float, all_on: bool, off: bool) -> None:
    """Half width 0.381 m; the URDF's left wheel centres are 0.08105 and 0.0796 m left of the car, the right ones as
    far right: at 0.33 m left the left wheels (0.41 m) are off and the right ones (0.25 m) on; at 0.50 m all four
    (>= 0.419 m) are off."""
    rows = route("reinvent_base")
    p0, t, nrm = _start_frame(rows)
    car = p0 + 0.5 * (rows[1, 0:2] - p0) + offset * nrm
    got = params_at(start_line_core(deepracer_spec()), [car[0]], [car[1]], [math.atan2(t[1], t[0])])
    assert bool(got.all_wheels_on_track[0]) is all_on and bool(got.is_offtrack[0]) is off
    assert np.abs(DEEPRACER_WHEELS[:, 1]).min() == pytest.approx(0.0796)


def test_closest_waypoints_by_bisection_wrap_to_the_duplicate_of_point_zero() -> None:
    rows = route("reinvent_base")
    core = start_line_core(deepracer_spec())
    got = []
    for k in (5, 60, 117):  # model point in the middle of segment k (the last one ends at row 118 == row 0)
        mid = 0.5 * (rows[k, 0:2] + rows[k + 1, 0:2])
        t = (rows[k + 1, 0:2] - rows[k, 0:2]) / np.linalg.norm(rows[k + 1, 0:2] - rows[k, 0:2])
        car = mid - 0.14 * t
        got.append(params_at(core, [car[0]], [car[1]], [math.atan2(t[1], t[0])]).closest_waypoints[0].tolist())
    assert got == [[5, 6], [60, 61], [117, 118]]


def test_duplicate_waypoints_are_kept_and_bisection_steps_over_them() -> None:
    """track.dedupe=false: the 2018-2020 console's indexing, every row of the file a waypoint."""
    for name, option, n in (
        ("reinvent_base_2020", "reinvent2018_2020", 71),
        ("reInvent2019_track", "reinvent2019", 155),
    ):
        core = start_line_core(deepracer_spec(f"track={option}", "track.dedupe=false"))
        waypoints = Session.of(core.world).last.as_dict(0)["waypoints"]
        assert len(waypoints) == n == len(route(name))
    rows = route("reInvent2019_track")
    assert waypoints[38] == waypoints[39] == tuple(rows[38, 0:2])  # the file's duplicate rows, both kept
    # Rows 38 and 39 share one arc position: bisect_right puts a point just past them at [39, 40], one just before
    # at [37, 38], as DeepRacer's code does.
    assert _closest_around_the_duplicate(core, rows) == [[37, 38], [39, 40]]


def _closest_around_the_duplicate(core: RaceCore, rows: np.ndarray) -> list[list[int]]:
    """closest_waypoints with the model point mid-way along the file's segments 37-38 and 39-40."""
    got = []
    for a, b in ((37, 38), (39, 40)):
        mid = 0.5 * (rows[a, 0:2] + rows[b, 0:2])
        t = (rows[b, 0:2] - rows[a, 0:2]) / np.linalg.norm(rows[b, 0:2] - rows[a, 0:2])
        car = mid - 0.14 * t
        got.append(params_at(core, [car[0]], [car[1]], [math.atan2(t[1], t[0])]).closest_waypoints[0].tolist())
    return got


def test_dedupe_drops_the_repeated_waypoint_as_today_s_simulator() -> None:
    """The default (track.dedupe=true): DeepRacer's _sanitize_waypoints drops row 39 (= row 38), so every index
    after it is one lower than the console's; the road, progress and the rest are the same."""
    rows = route("reInvent2019_track")
    today = start_line_core(deepracer_spec("track=reinvent2019"))
    console = start_line_core(deepracer_spec("track=reinvent2019", "track.dedupe=false"))
    now, then = (Session.of(c.world).last.as_dict(0) for c in (today, console))
    assert len(now["waypoints"]) == 154 and len(then["waypoints"]) == 155
    assert now["waypoints"] == then["waypoints"][:39] + then["waypoints"][40:]
    assert _closest_around_the_duplicate(today, rows) == [[37, 38], [38, 39]]
    assert _closest_around_the_duplicate(console, rows) == [[37, 38], [39, 40]]
    assert now["progress"] == then["progress"] and now["track_length"] == then["track_length"]


def test_progress_rule_by_hand() -> None:
    # Start at 0.95 of the lap: the start line lies inside the episode.
    assert progress_rule(np.array([0.96]), 0.95, np.array([0.0]))[0] == pytest.approx(1.0)
    assert progress_rule(np.array([0.01]), 0.95, np.array([5.0]))[0] == pytest.approx(6.0)  # -94 + 100
    # Slightly behind the start: -0.5 (p <= 0 -> +100 = 99.5, then more than 50 above prev 0 -> -100).
    assert progress_rule(np.array([0.945]), 0.95, np.array([0.0]))[0] == pytest.approx(-0.5)
    assert progress_rule(np.array([0.949]), 0.95, np.array([99.8]))[0] == pytest.approx(99.9)  # no false wrap
    assert progress_rule(np.array([0.951]), 0.95, np.array([99.8]))[0] == pytest.approx(100.0)  # capped at 100


def test_round_robin_starts_advance_five_percent_and_progress_restarts() -> None:
    """Training episodes start 5 % of the lap apart; each one's progress starts at 0.14 m / lap again."""

    spec = deepracer_spec()
    core = RaceCore(spec, n=3, seed=0)  # the curriculum's round robin: episodes 0, 1, 2 at 0, 5, 10 %
    core.reset()
    core.step(np.zeros((3, 2)))
    last = Session.of(core.world).last
    assert np.allclose(last.projection_distance - 0.14, np.array([0.0, 0.05, 0.10]) * 17.70916, atol=1e-6)
    assert np.allclose(last.progress, 100 * 0.14 / 17.70916, atol=1e-6)


def test_works_on_a_racekit_track_that_is_not_deepracers() -> None:
    core = start_line_core(deepracer_spec("track=oval", "vehicle=etk800", "action=deepracer_continuous"))
    d = Session.of(core.world).last.as_dict(0)
    assert d["waypoints"][0] == d["waypoints"][-1]  # closed like DeepRacer's loops
    assert d["track_length"] == pytest.approx(core.track.length, rel=1e-9)
    assert d["track_width"] == pytest.approx(float(core.track.w_left[0] + core.track.w_right[0]), rel=1e-3)
    assert d["closest_waypoints"] == [0, 1] and d["all_wheels_on_track"]
