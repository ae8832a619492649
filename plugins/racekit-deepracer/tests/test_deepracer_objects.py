"""Objects in ``params``: the object keys against DeepRacer's own formulas (shapely on the route file, as
``track_data.py`` computes them), the crash rule (obstacles; bot cars only from behind), the camera frustum, and
AWS's object-avoidance example training unchanged on both race types' presets."""

from __future__ import annotations

import bisect
import json
import math
from pathlib import Path

import numpy as np
import pytest
from drhelpers import deepracer_spec, params_at, route, start_line_core
from racekit_deepracer import Session
from racekit_deepracer.objects import _in_camera
from racekit_deepracer.reward import SAMPLES_DIR, load_reward_function
from shapely.geometry import LinearRing, Point, Polygon

from racekit.core.config import load_spec
from racekit.tools.cli import main

BOXES = ["objects=deepracer_boxes", "objects.obstacles.positions=[[0.3,1],[0.6,-1],[0.05,-1]]"]


def test_object_keys_are_deepracer_s_formulas() -> None:
    core = start_line_core(deepracer_spec(*BOXES))
    wp = route("reinvent_base")
    centre, inner = LinearRing(wp[:, 0:2]), LinearRing(wp[:, 2:4])
    inner_lane, outer_lane = LinearRing((wp[:, 2:4] + wp[:, 0:2]) / 2), LinearRing((wp[:, 4:6] + wp[:, 0:2]) / 2)
    # DeepRacer's obstacle poses: the lane's nearest point to the centre point at progress x length.
    for (progress, lane), got in zip([(0.3, 1), (0.6, -1), (0.05, -1)], core.objects.packed[0], strict=True):
        ring = outer_lane if lane == -1 else inner_lane
        at = ring.interpolate(ring.project(centre.interpolate(progress * centre.length)))
        assert got[:2] == pytest.approx([at.x, at.y], abs=1e-9)
    # A car at 40 % of the lap, 0.1 m left of the centre line, heading along it.
    c = centre.interpolate(0.4 * centre.length)
    ahead = centre.interpolate(0.4 * centre.length + 0.01)
    yaw = math.atan2(ahead.y - c.y, ahead.x - c.x)
    x, y = c.x - 0.1 * math.sin(yaw) - 0.14 * math.cos(yaw), c.y + 0.1 * math.cos(yaw) - 0.14 * math.sin(yaw)
    p = params_at(core, np.array([x]), np.array([y]), np.array([yaw])).as_dict(0)
    locations = [Point(o) for o in p["objects_location"]]
    assert [list(o) for o in p["objects_location"]] == [list(v) for v in core.objects.packed[0, :, :2]]
    pdists = [centre.project(o) for o in locations]
    assert p["objects_distance"] == pytest.approx(pdists, abs=1e-12)
    assert p["objects_distance_from_center"] == pytest.approx([centre.distance(o) for o in locations], abs=1e-12)
    inner_poly = Polygon(centre, [inner])
    assert p["objects_left_of_center"] == [inner_poly.contains(o) ^ (not centre.is_ccw) for o in locations]
    assert p["objects_left_of_center"] == [True, False, False]  # inner lane = left on this counter-clockwise loop
    order = np.argsort(pdists)
    nxt = bisect.bisect_right([pdists[i] for i in order], centre.project(Point(p["x"], p["y"])))
    assert p["closest_objects"] == [int(order[nxt - 1]), int(order[nxt % 3])] == [0, 1]
    assert p["objects_heading"] == [0.0] * 3 and p["objects_speed"] == [0.0] * 3  # no bot car in this world
    # AWS's example 4 on these params: inside the borders (+1), the next object (index 1, outer lane) not in the
    # car's lane (+4), plus 1e-3.
    function = load_reward_function(SAMPLES_DIR / "object_avoidance.py")
    assert function(p) == pytest.approx(5.001)


def test_with_bot_cars_every_object_reports_its_yaw_in_radians_and_the_bot_speed() -> None:
    core = start_line_core(deepracer_spec("objects=deepracer_bots", "objects.obstacles.positions=[[0.5,1]]"))
    core.step(np.zeros((1, 2)))
    last = Session.of(core.world).last
    assert last is not None
    p = last.as_dict(0)
    yaws = np.arctan2(core.objects.before[0, :, 3], core.objects.before[0, :, 2])
    assert p["objects_heading"] == pytest.approx(list(yaws), abs=1e-12)  # the box too (the simulator's switch)
    assert p["objects_speed"] == [0.2] * 4
    assert len(p["objects_location"]) == 4  # obstacles first, then bots


def test_a_corner_inside_a_box_is_a_crash_and_ends_the_episode() -> None:
    core = start_line_core(deepracer_spec(*BOXES))
    box = core.objects.packed[0, 2]  # 5 % of the lap, outer lane, on the opening straight (heading +x)
    # The car's origin 0.41 m behind the box's centre: its front corners (0.1618 m ahead) are 0.0018 m inside
    # the box's 0.25 m half length.
    x, y = box[0] - 0.41, box[1]
    p = params_at(core, np.array([x]), np.array([y]), np.array([0.0]))
    assert bool(p.is_crashed[0]) and p.as_dict(0)["is_crashed"]
    core = start_line_core(deepracer_spec(*BOXES))
    p = params_at(core, np.array([x - 0.004]), np.array([y]), np.array([0.0]))  # 0.002 m short of it
    assert not p.is_crashed[0]


def test_a_bot_hit_from_behind_is_a_crash_and_from_ahead_stops_the_bots() -> None:
    spec = deepracer_spec("objects=deepracer_bots", "objects.bots.count=1")
    core = start_line_core(spec)
    bot = core.objects.packed[0, 0]
    yaw = math.atan2(bot[3], bot[2])
    # Behind the bot, the car's front corners inside its rectangle (0.3235 m long: 0.30 m between the centres).
    behind = params_at(core, np.array([bot[0] - 0.30 * math.cos(yaw)]), np.array([bot[1] - 0.30 * math.sin(yaw)]),
                       np.array([yaw]))  # fmt: skip
    assert behind.is_crashed[0]
    core = start_line_core(spec)
    bot = core.objects.packed[0, 0]
    ahead = params_at(core, np.array([bot[0] + 0.30 * math.cos(yaw)]), np.array([bot[1] + 0.30 * math.sin(yaw)]),
                      np.array([yaw]))  # fmt: skip
    assert not ahead.is_crashed[0]
    assert core.objects.pause[0] == pytest.approx(spec.objects.bots.penalty_s)  # the bots stand for the penalty


def test_the_camera_frustum() -> None:
    # The camera: 0.145 m ahead of the origin, 0.130 m up, pitched 15 degrees down, 1.13 rad wide, 4:3.
    at = [(1.0, 0.0, 0.1, True), (-1.0, 0.0, 0.1, False), (1.0, 1.0, 0.1, False), (1.0, 0.5, 0.1, True),
          (0.2, 0.0, 0.0, False), (5.0, 0.0, 0.0, True)]  # fmt: skip
    for px, py, pz, seen in at:
        assert _in_camera(0.0, 0.0, 0.0, np.array([[px, py, pz]])) is seen, (px, py, pz)
    # Turned by the car's heading.
    assert _in_camera(0.0, 0.0, math.pi / 2, np.array([[0.0, 1.0, 0.1]]))


@pytest.mark.slow
@pytest.mark.parametrize("race", ["deepracer_object_avoidance", "deepracer_head_to_bot"])
def test_aws_object_avoidance_example_trains_unchanged_on_both_presets(
    tmp_path: Path, race: str, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = load_spec([f"experiment={race}"])
    assert spec.reward["deepracer"].params.sample == "object_avoidance" and spec.objects.enabled
    run = tmp_path / "run"
    # In this process, through the console script's entry point (a process start added seconds and no check).
    code = main(["train", f"experiment={race}", "budget.steps=300", "algo.n_steps=150", "algo.batch_size=50",
                 "eval.select_every_steps=null", "log.progress_bar=false", f"hydra.run.dir={run}"])  # fmt: skip
    assert code == 0, capsys.readouterr().err[-3000:]
    summary = json.loads((run / "eval" / "summary.json").read_text())
    assert summary["train"]["steps"] == 300
    trace = (run / "deepracer" / "training-simtrace" / "0-iteration.csv").read_text().splitlines()
    rewards = [float(row.split(",")[8]) for row in trace[1:]]
    # Example 4's values: 1e-3 on the prepare step's 0 aside, 1e-3 + {1, 1e-3} + 4 x {1, 0.5, 0.2, 1e-3}.
    allowed = {round(1e-3 + lane + 4.0 * avoid, 9) for lane in (1.0, 1e-3) for avoid in (1.0, 0.5, 0.2, 1e-3)}
    assert {round(r, 9) for r in rewards} - {0.0} <= allowed
