"""Objects on the track: placement as DeepRacer's simulator places them, contact, the LiDAR, bots, the config.

Geometry used throughout: re:Invent 2018 (track=reinvent2018) starts with a 2.5 m straight along +x, 0.762 m wide,
so a lane (half-way between the centre line and a border) is 0.1905 m off the centre line there. DeepRacer's box
collides as a 0.5 m (along the lane) x 0.4 m rectangle; the DeepRacer car's footprint is 0.3235 x 0.1961 m.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from racekit.backends.base import Controls
from racekit.backends.simple2d import Simple2DBackend, Simple2DParams
from racekit.core.config import load_spec
from racekit.core.errors import ConfigError
from racekit.core.spec import ExperimentSpec
from racekit.envs import RaceCore
from racekit.objects import BOX_HALF, ObjectWorld
from racekit.sensors.lidar import LidarGrid, cast_objects, cast_rays

DEEPRACER = ["track=reinvent2018", "vehicle=deepracer", "action=direct", "env.action_hz=15"]


def _spec(*overrides: str) -> ExperimentSpec:
    return load_spec([*DEEPRACER, *overrides])


def _one_box(progress: float, lane: int) -> str:
    return f"objects.obstacles.positions=[[{progress},{lane}]]"


def test_fixed_and_evenly_spaced_obstacles_stand_where_deepracer_puts_them() -> None:
    spec = _spec("objects=deepracer_boxes", "+termination.collision.type=collision")
    track = RaceCore(spec, n=1, seed=0).track
    world = ObjectWorld(spec.objects, track, 2, 0.3235, 0.1961, np.random.default_rng(0))
    lanes = world.lanes
    length = lanes.length
    # 6 boxes evenly from 2 % of the lap to 1 m before the start line, inner lane first, then alternating.
    dists = np.linspace(0.02 * length, length - 1.0, 6)
    for j, d in enumerate(dists):
        lane = lanes.outer if j % 2 else lanes.inner
        expect = lane.interpolate(lane.project(lanes.centre.interpolate([d])))[0]
        np.testing.assert_allclose(world.packed[0, j, :2], expect, atol=1e-12)
    np.testing.assert_array_equal(world.packed[0], world.packed[1])  # not random: every world alike
    # The first box, on the opening straight, stands in the inner (left) lane 0.1905 m off the centre line.
    assert world.packed[0, 0, 1] - lanes.centre.interpolate([dists[0]])[0, 1] == pytest.approx(0.1905, abs=1e-3)

    fixed = _spec("objects=deepracer_boxes", "objects.obstacles.positions=[[0.1,1],[0.5,-1]]")
    world = ObjectWorld(fixed.objects, track, 1, 0.3235, 0.1961)
    assert world.m == 2  # positions replace count
    inner = lanes.inner.interpolate(lanes.inner.project(lanes.centre.interpolate([0.1 * length])))[0]
    np.testing.assert_allclose(world.packed[0, 0, :2], inner, atol=1e-12)
    assert lanes.outer.project(world.packed[0, 1:2, :2])[0] == pytest.approx(
        lanes.outer.project(lanes.centre.interpolate([0.5 * length]))[0], abs=1e-9
    )


def test_randomised_obstacles_keep_the_gap_and_differ_per_car_and_episode() -> None:
    spec = _spec("objects=deepracer_boxes", "objects.obstacles.randomize=true", "objects.obstacles.min_gap_pct=5")
    track = RaceCore(_spec(), n=1).track
    world = ObjectWorld(spec.objects, track, 4, 0.3235, 0.1961, np.random.default_rng(1))
    gap = 0.05 * world.lanes.length
    first = world.packed[:, :, :2].copy()
    for car in range(4):
        d = world.lanes.centre.project(world.packed[car, :, :2])
        assert np.all(np.diff(d) >= gap - 0.05)  # lanes sit beside the centre line: a few cm of projection
        assert d[0] >= gap - 0.05 and d[-1] <= world.lanes.length - 1.0 + 0.05
    assert not np.allclose(first[0], first[1])
    world.reset(np.array([2]), np.random.default_rng(2))
    np.testing.assert_array_equal(world.packed[0, :, :2], first[0])  # other worlds untouched
    assert not np.allclose(world.packed[2, :, :2], first[2])


def test_a_car_driven_straight_into_a_box_touches_it_where_the_rectangles_meet() -> None:
    spec = _spec()
    track = RaceCore(spec, n=1).track
    backend = Simple2DBackend(Simple2DParams(dt=0.001), track, spec.vehicle, 1)
    box_x, half_car = 2.0, 0.5 * spec.vehicle.length_m
    packed = np.array([[[box_x, 0.15, 1.0, 0.0, *BOX_HALF]]])  # 0.15 m to the left: overlaps the car's width
    contact = np.full(1, -1, dtype=np.int64)
    backend.set_objects(packed, contact)
    backend.place(np.array([0]), np.array([0.0]), np.array([0.0]), np.array([0.0]), np.array([2.0]))
    controls = Controls(np.zeros(1), np.zeros(1), np.zeros(1))
    xs = []
    while contact[0] < 0 and backend.state.x[0] < box_x:
        xs.append(float(backend.state.x[0]))
        backend.advance(controls, 0.001)
    # The car's front (x + half its length) reaches the box's back (box_x - 0.25) during the last millisecond.
    touch = box_x - BOX_HALF[0] - half_car
    assert contact[0] == 0
    assert xs[-1] < touch <= backend.state.x[0] < touch + 2.0 * 0.001
    # Beside the box (0.4 m to the left, the rectangles 0.002 m apart) there is no contact.
    packed[0, 0, 1] = 0.5 * spec.vehicle.width_m + BOX_HALF[1] + 0.002
    contact[0] = -1
    backend.place(np.array([0]), np.array([0.0]), np.array([0.0]), np.array([0.0]), np.array([2.0]))
    for _ in range(2000):
        backend.advance(controls, 0.001)
    assert backend.state.x[0] > box_x + 1.0 and contact[0] == -1


def test_collision_ends_the_episode_and_costs_nothing_without_objects() -> None:
    plain = RaceCore(_spec(), n=1, seed=0)
    assert plain.fused is not None and plain.objects is None  # no objects: the compiled step, no object work
    spec = _spec(_one_box(0.1, 1), "+termination.collision.type=collision")
    core = RaceCore(spec, n=1, seed=0)
    assert core.fused is None  # with objects, the generic path (its LiDAR sees them)
    core.set_stage(1.0, random_start=None)
    core.reset()
    box = core.objects.packed[0, 0]
    reason, x = "", 0.0
    for _ in range(200):
        result = core.step(np.array([[0.6, 0.0]]))
        reason, x = str(result.reason[0]), float(core.backend.state.x[0])
        if reason:
            break
    assert reason == "collision"
    # It ended on the step the car's front reached the box's back (at most one step's travel further).
    touch = box[0] - BOX_HALF[0] - 0.5 * spec.vehicle.length_m
    assert touch <= x < touch + core.backend.state.vx[0] * core.dt + 1e-9


def test_the_lidar_reads_the_distance_to_a_box() -> None:
    spec = _spec()
    track = RaceCore(spec, n=1).track
    grid = LidarGrid(track.edge_segments)
    x, y, yaw = np.array([3.2, 3.2]), np.array([0.68, 0.68]), np.array([0.0, 0.6])
    angles = np.radians([-10.0, 0.0, 10.0])
    objs = np.zeros((2, 1, 6))
    objs[:, 0] = [4.5, 0.68, 1.0, 0.0, *BOX_HALF]
    free = cast_rays(grid, x, y, yaw, angles, 5.0)
    dist = cast_objects(x, y, yaw, angles, objs, 5.0, free.copy())
    # Car 0, straight ahead: the box's back face is 4.5 - 0.25 - 3.2 = 1.05 m away; at +-10 degrees the ray meets
    # the same face at 1.05 / cos(10 deg) (it stays within the face's 0.4 m width: 1.05 tan 10 = 0.185 < 0.2).
    assert dist[0, 1] == pytest.approx(1.05, abs=1e-6)
    assert dist[0, 0] == pytest.approx(1.05 / math.cos(math.radians(10.0)), abs=1e-6)
    assert dist[0, 2] == pytest.approx(1.05 / math.cos(math.radians(10.0)), abs=1e-6)
    # Car 1 looks 0.6 rad to the left: its rays pass beside the box (its corners lie within 0.19 rad of straight
    # ahead) and read the track's edges as without it.
    np.testing.assert_array_equal(dist[1], free[1])
    # Through the observation (DeepRacer's: 31 rays over 270 degrees, the middle one straight ahead): a box 10 %
    # of the lap ahead in the inner lane (0.19 m left, 0.2 m half width) covers the centre line, so the middle ray
    # meets its back face.
    core = RaceCore(_spec(_one_box(0.1, 1), "observation=deepracer", "+termination.collision.type=collision"))
    core.set_stage(1.0, random_start=None)
    obs = core.reset()
    names = list(core.spec.observation)
    lidar = core.observers[names.index("lidar")]
    first = sum(o.size for o in core.observers[: names.index("lidar")])
    scale = float(lidar.high[0]) / 5.0
    box, car_x = core.objects.packed[0, 0], float(core.backend.state.x[0])
    # The box stands along its lane (heading box_yaw), the car along the centre line: where the ray meets the
    # line of the box's back face.
    car_yaw, box_yaw = float(core.backend.state.yaw[0]), math.atan2(box[3], box[2])
    normal = np.array([math.cos(box_yaw), math.sin(box_yaw)])
    back = box[:2] - BOX_HALF[0] * normal
    ray = np.array([math.cos(car_yaw), math.sin(car_yaw)])
    origin = np.array([car_x, float(core.backend.state.y[0])])
    assert obs[0, first + 15] / scale == pytest.approx((back - origin) @ normal / (ray @ normal), abs=2e-6)


def test_a_bot_drives_its_lane_at_its_speed_and_changes_lane() -> None:
    spec = _spec(
        "objects=deepracer_bots", "objects.bots.count=1", "objects.bots.speed_mps=0.5",
        "objects.bots.lane_change=true", "objects.bots.lower_lane_change_s=2", "objects.bots.upper_lane_change_s=2",
        "objects.bots.penalty_s=2",
    )  # fmt: skip
    track = RaceCore(_spec(), n=1).track
    world = ObjectWorld(spec.objects, track, 1, 0.3235, 0.1961, np.random.default_rng(0))
    lanes = world.lanes
    start = float(lanes.centre.project(world.packed[0, :, :2])[0])
    assert start == pytest.approx(2.0, abs=0.01)  # the first bot starts min_distance_m from the start line
    dt, offsets, dists = 1.0 / 15.0, [], []
    for _ in range(int(8.0 / dt)):
        world.advance(dt)
        xy = world.packed[0, :, :2]
        offsets.append(float(track.project(xy).d[0]))  # left of the centre line positive
        dists.append(float(lanes.centre.project(xy)[0]))
    t = dt * np.arange(1, len(dists) + 1)
    # 0.5 m of centre line a second (its own lane's points are projected there).
    slope = np.polyfit(t, np.unwrap(np.array(dists), period=lanes.length), 1)[0]
    assert slope == pytest.approx(0.5, rel=0.01)
    offsets = np.array(offsets)
    # Inner (left, +0.19 m) lane for 2 s, the change over 1 m at 0.5 m/s (2 s), then the outer lane (-0.19 m).
    assert np.all(np.abs(offsets[t < 1.9] - 0.1905) < 0.01)
    assert np.all(np.abs(offsets[(t > 4.1) & (t < 5.9)] + 0.1905) < 0.01)
    mid = offsets[(t > 2.9) & (t < 3.1)]
    assert np.all(np.abs(mid) < 0.05)  # half-way across at the middle of the change
    # A penalty stops the bot for penalty_s (2 s).
    before = world.bot_time[0]
    world.penalise(np.array([0]))
    for _ in range(15):
        world.advance(dt)
    assert world.bot_time[0] == before
    for _ in range(31):
        world.advance(dt)
    assert world.bot_time[0] > before


@pytest.mark.parametrize(
    "override, key",
    [
        ("objects.bots.speed_mps=-1", "objects.bots.speed_mps"),
        ("objects.obstacles.positions=[[0.5,2]]", "objects.obstacles.positions"),
        ("objects.bots.upper_lane_change_s=1", "objects.bots"),
        ("+objects.obstacles.colour=red", "objects.obstacles.colour"),
    ],
)
def test_bad_object_settings_name_the_key(override: str, key: str) -> None:
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        _spec("objects=deepracer_bots", override)


def test_objects_without_a_collision_termination_warn() -> None:
    with pytest.warns(UserWarning, match="no termination ends an episode on contact"):
        RaceCore(_spec("objects=deepracer_boxes"), n=1)
