"""The ``params`` dict a DeepRacer reward function receives, computed as the DeepRacer simulator computes it.

One :class:`Session` per env (kept in ``world.shared``) is read by the plugin's reward term, terminations, action
spaces and sim-trace log. Each step it measures every car from the pose **before** the action took effect
(``ctx.before``), as DeepRacer's ``update_agent`` does with physics paused, plus the commanded action. The rules
(docs/deepracer.md s1.2-1.5):

- ``x``, ``y``: the model point, 0.14 m ahead of the car's reference point along its heading;
- ``progress``: ``100 * (C.project(P) - start)``, +100 if <= 0, then +-100 against the previous step's value when
  they differ by more than 50, capped at 100; ``start`` is where the episode began;
- ``closest_waypoints``: bisection of the projected arc fraction in the waypoints' arc fractions, wrapped;
- ``track_width``: the distance between the inner and outer borders' nearest points to the centre point;
- ``is_left_of_center``: nearer the inner border than the outer one, XOR the driving direction is clockwise;
- ``all_wheels_on_track`` / ``is_offtrack``: the four wheel centres in the road polygon (all / none);
- ``steps``: counts the prepare step, so the first reward call sees 2.0;
- ``speed`` / ``steering_angle``: the commanded values of the DeepRacer action spaces (for other action spaces:
  the car's speed and road-wheel angle);
- the object keys: their no-object defaults without objects; with them (the ``objects`` section), measured as
  the simulator measures them, and ``is_crashed`` by its rule (:mod:`racekit_deepracer.objects`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely

from racekit.api import StepContext, World
from racekit_deepracer.geometry import MODEL_POINT_AHEAD_M, DeepRacerGeometry
from racekit_deepracer.objects import object_step

SESSION_KEY = "deepracer"

#: Wheel-link origins of the DeepRacer URDF relative to ``base_link`` (x forward, y left), m: left rear, left
#: front, right rear, right front, the order of DeepRacer's wheel links.
DEEPRACER_WHEELS = np.array([[-0.0817, 0.08105], [0.0823, 0.0796], [-0.0817, -0.08105], [0.0823, -0.0796]])

#: Defaults of the keys that only objects (bot cars, obstacles) set (agent_ctrl/constants.py RewardParam).
OBJECT_DEFAULTS: dict[str, Any] = {
    "closest_objects": [0, 0],
    "objects_location": [],
    "objects_distance": [],
    "objects_distance_from_center": [],
    "objects_left_of_center": [],
    "objects_heading": [],
    "objects_speed": [],
    "object_in_camera": False,
}


def wheel_offsets(world: World) -> np.ndarray:
    """``(4, 2)`` wheel centres in the body frame: the URDF's for ``vehicle=deepracer``, else from the car's
    wheelbase, centre-of-mass position and track."""
    v = world.vehicle
    if v.name == "deepracer":
        return DEEPRACER_WHEELS.copy()
    half = 0.5 * v.track_m
    front, rear = v.cg_to_front_m, -v.cg_to_rear_m
    return np.array([[rear, half], [front, half], [rear, -half], [front, -half]])


def progress_rule(nd: np.ndarray, start: np.ndarray, prev: np.ndarray) -> np.ndarray:
    """DeepRacer's progress, %, from the model point's arc fraction ``nd``, the episode's start fraction and the
    previous step's progress (agent_ctrl/utils.py): the start line may lie inside the episode."""
    p = 100.0 * (np.asarray(nd, dtype=np.float64) - start)
    p = np.where(p <= 0.0, p + 100.0, p)
    p = np.where(prev > p + 50.0, p + 100.0, p)
    p = np.where(p > prev + 50.0, p - 100.0, p)
    return np.minimum(p, 100.0)


@dataclass
class Commanded:
    """What the DeepRacer action spaces commanded this step, per car.

    Args:
        speed: commanded speed as in params (not clipped), m/s.
        steering_angle: commanded steering as in params (not clipped), degrees, left positive.
        label: the sim-trace ``action`` field: the discrete index, or ``"[steer speed]"`` for continuous spaces.
    """

    speed: np.ndarray
    steering_angle: np.ndarray
    label: list[str]


@dataclass
class StepParams:
    """Every car's params of one step as arrays (``(N,)`` unless noted). :meth:`as_dict` gives one car's dict."""

    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    speed: np.ndarray
    steering_angle: np.ndarray
    steps: np.ndarray
    progress: np.ndarray
    track_width: np.ndarray
    distance_from_center: np.ndarray
    is_left_of_center: np.ndarray
    closest_waypoints: np.ndarray  # (N, 2)
    all_wheels_on_track: np.ndarray
    is_offtrack: np.ndarray
    is_crashed: np.ndarray
    projection_distance: np.ndarray
    sim_time: float
    action_label: list[str]
    geometry: DeepRacerGeometry
    objects: list[dict[str, Any]] | None = None  # per car, the object keys (None: no objects, the defaults)

    def as_dict(self, i: int) -> dict[str, Any]:
        """Car ``i``'s params, fresh objects throughout (the function may change them, as with DeepRacer's deep
        copy)."""
        g = self.geometry
        params: dict[str, Any] = {
            "all_wheels_on_track": bool(self.all_wheels_on_track[i]),
            "x": float(self.x[i]),
            "y": float(self.y[i]),
            "heading": float(self.heading[i]),
            "distance_from_center": float(self.distance_from_center[i]),
            "projection_distance": float(self.projection_distance[i]),
            "progress": float(self.progress[i]),
            "steps": float(self.steps[i]),
            "speed": float(self.speed[i]),
            "steering_angle": float(self.steering_angle[i]),
            "track_width": float(self.track_width[i]),
            "track_length": g.length,
            "waypoints": list(g.waypoints),
            "closest_waypoints": [int(self.closest_waypoints[i, 0]), int(self.closest_waypoints[i, 1])],
            "is_left_of_center": bool(self.is_left_of_center[i]),
            "is_crashed": bool(self.is_crashed[i]),
            "is_offtrack": bool(self.is_offtrack[i]),
            "is_reversed": g.is_reversed,
            "sim_time": self.sim_time,
        }
        if self.objects is None:
            for key, value in OBJECT_DEFAULTS.items():
                params[key] = list(value) if isinstance(value, list) else value
            return params
        for key, value in self.objects[i].items():
            params[key] = [list(v) if isinstance(v, list) else v for v in value] if isinstance(value, list) else value
        return params


class Session:
    """Per-env DeepRacer state: the geometry, the commanded actions, and the per-car episode memory (start
    position, previous progress, immobilized and reversed counters).

    Args:
        world: the env's world.
    """

    def __init__(self, world: World) -> None:
        self.world = world
        self.geometry = DeepRacerGeometry(world.track)
        self.wheels = wheel_offsets(world)
        self.commanded: Commanded | None = None
        self.last_reward: np.ndarray | None = None  # the reward function's values this step (for the sim trace)
        self.clock = 0.0
        self._ctx: StepContext | None = None
        self._params: StepParams | None = None
        self._n = 0

    @classmethod
    def of(cls, world: World) -> Session:
        """The world's session (made on first use)."""
        session = world.shared.get(SESSION_KEY)
        if session is None:
            session = world.shared[SESSION_KEY] = cls(world)
        return session  # type: ignore[no-any-return]

    def _ensure(self, n: int) -> None:
        if n == self._n:
            return
        self._n = n
        self.start = np.zeros(n)
        self.prev_progress = np.zeros(n)
        self.last_x, self.last_y = np.zeros(n), np.zeros(n)
        self.immobile = np.zeros(n, dtype=np.int64)
        self.backwards = np.zeros(n, dtype=np.int64)

    @property
    def last(self) -> StepParams | None:
        """The params of the latest step (None before the first)."""
        return self._params

    def params(self, ctx: StepContext) -> StepParams:
        """This step's params for every car (computed once per step, whoever asks first)."""
        if ctx is self._ctx and self._params is not None:
            return self._params
        self._params = self._compute(ctx)
        self._ctx = ctx
        return self._params

    def _compute(self, ctx: StepContext) -> StepParams:
        g, b = self.geometry, ctx.before
        n = b.x.shape[0]
        self._ensure(n)
        cos, sin = np.cos(b.yaw), np.sin(b.yaw)
        px, py = b.x + MODEL_POINT_AHEAD_M * cos, b.y + MODEL_POINT_AHEAD_M * sin
        fresh = ctx.steps <= 1
        if fresh.any():  # a new episode: its start is where the car's reference point was placed
            self.start[fresh] = g.project(b.x[fresh], b.y[fresh])
            self.prev_progress[fresh] = 0.0
            self.immobile[fresh] = 0
            self.backwards[fresh] = 0
            self.last_x[fresh], self.last_y[fresh] = px[fresh], py[fresh]

        nd = g.project(px, py)
        prev = self.prev_progress
        progress = progress_rule(nd, self.start, prev)

        points = shapely.points(px, py)
        c = g.centre_point(nd)
        i_pt, o_pt = g.nearest_on(g.inner, c), g.nearest_on(g.outer, c)
        track_width = shapely.distance(i_pt, o_pt)
        nearer_inner = shapely.distance(points, i_pt) < shapely.distance(points, o_pt)
        is_left = nearer_inner ^ (not g.is_ccw)

        wx = b.x[:, None] + cos[:, None] * self.wheels[None, :, 0] - sin[:, None] * self.wheels[None, :, 1]
        wy = b.y[:, None] + sin[:, None] * self.wheels[None, :, 0] + cos[:, None] * self.wheels[None, :, 1]
        wheels_on = g.on_road(wx, wy)

        if self.commanded is not None and self.commanded.speed.shape[0] == n:
            speed, steer, label = self.commanded.speed, self.commanded.steering_angle, self.commanded.label
        else:  # not a DeepRacer action space: what the car does
            speed, steer = b.speed, np.degrees(ctx.state.steer)
            label = ["-1"] * n

        # Counters of the reset rules, over RUN steps (the prepare step, steps == 1, does not count).
        run = ctx.steps >= 2
        moved = np.hypot(px - self.last_x, py - self.last_y)
        self.immobile = np.where(run & (moved <= 0.0003), self.immobile + 1, 0)
        self.backwards = np.where(run & (progress < prev), self.backwards + 1, 0)
        self.last_x, self.last_y = px, py
        self.prev_progress = np.where(progress >= 100.0, 0.0, progress)

        crashed = b.damage > 0.0
        per_car_objects = None
        objects = self.world.objects
        if objects is not None:
            cars = np.arange(n) if ctx.cars is None else np.asarray(ctx.cars)
            found = object_step(g, objects, cars, b.x, b.y, b.yaw, progress, self.start, run)
            per_car_objects = found.values
            crashed = crashed | found.crashed
            if found.hit_from_ahead.any():  # DeepRacer's bots stop for the penalty when hit from behind by the agent
                objects.penalise(cars[found.hit_from_ahead])

        sim_time = self.clock
        self.clock += ctx.dt
        heading = np.degrees((b.yaw + math.pi) % (2.0 * math.pi) - math.pi)
        return StepParams(
            x=px, y=py, heading=heading, speed=np.asarray(speed, dtype=np.float64),
            steering_angle=np.asarray(steer, dtype=np.float64), steps=ctx.steps.astype(np.float64),
            progress=progress, track_width=np.asarray(track_width), distance_from_center=shapely.distance(points, c),
            is_left_of_center=np.asarray(is_left), closest_waypoints=g.closest_waypoints(nd),
            all_wheels_on_track=np.asarray(wheels_on.all(axis=1)), is_offtrack=np.asarray(~wheels_on.any(axis=1)),
            is_crashed=crashed, projection_distance=nd * g.length, sim_time=sim_time, action_label=list(label),
            geometry=g, objects=per_car_objects,
        )  # fmt: skip
