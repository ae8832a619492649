"""The object keys of ``params`` and DeepRacer's crash rule, measured as the simulator measures them.

From ``track_geom/track_data.py`` (``get_object_reward_params``, ``get_collided_object_name``) and
``agent_ctrl/rollout_agent_ctrl.py`` / ``bot_cars_agent_ctrl.py`` (docs/deepracer.md, "Objects"), on the pose before
the step's action and the objects where they stood then (:attr:`ObjectWorld.before`):

- ``objects_location``: each object's position, obstacles first, then bots;
- ``objects_distance``: ``C.project(object)``, metres along the centre line from the start line;
- ``closest_objects``: the objects just behind and just ahead of the model point's ``C.project`` in the objects'
  sorted distances (bisect, wrapped), as indices into ``objects_location``;
- ``objects_left_of_center``: ``Polygon(C, [I]).contains(object)`` XOR the lap is clockwise;
- ``objects_distance_from_center``: ``C.distance(object)``;
- ``objects_heading``, ``objects_speed``: with any bot car in the world, every object's yaw in **radians** and the
  bots' speed (obstacles included, as the simulator's ``_is_bot_car_`` switch does); without, 0.0;
- ``object_in_camera``: whether the object the simulator looks up is in the front camera's frustum. The simulator
  looks up ``next`` in a list that starts with the agent itself, so it tests the object before the next one (the
  agent's own footprint, never visible, when ``next`` is 0); racekit repeats that;
- ``is_crashed``: a corner of the agent's 0.1961 x 0.32352 m rectangle around its origin lies inside an object's
  rectangle (the first in order). A bot car counts only when the agent is behind it (normalised progress); hit
  from ahead, the episode goes on and that world's bots stop for the penalty. Only run steps judge crashes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely

from racekit.api import ObjectWorld
from racekit_deepracer.geometry import MODEL_POINT_AHEAD_M, DeepRacerGeometry

#: The agent's collision rectangle (``ObstacleDimensions.BOT_CAR_DIMENSION``): half length, half width, m.
AGENT_HALF = (0.32352 / 2.0, 0.1961 / 2.0)
#: Heights of the objects' poses (``agent_ctrl/constants.py``): boxes 0.1 m, bot cars 0 m.
OBSTACLE_Z, BOT_Z = 0.1, 0.0
#: The front camera (``cameras/frustum.py``, model version >= 3): offset from the car's origin, m, pitch down, rad,
#: horizontal field of view, rad, aspect, near and far planes, m.
CAMERA_OFFSET = (0.14529379, 0.0, 0.13032555)
CAMERA_PITCH = 0.2618
CAMERA_HFOV = 1.13
CAMERA_ASPECT = 480.0 / 640.0
CAMERA_NEAR, CAMERA_FAR = 0.2, 300.0


@dataclass
class ObjectStep:
    """The object keys of every car's params for one step, and the crash verdicts.

    Args:
        values: per car, the object keys (fresh lists are made for each reward call).
        crashed: ``(N,)`` DeepRacer's ``is_crashed`` (an obstacle, or a bot the agent is behind).
        hit_from_ahead: ``(N,)`` the agent touched a bot while ahead of it (no crash; the bots stop).
    """

    values: list[dict[str, Any]]
    crashed: np.ndarray
    hit_from_ahead: np.ndarray


def _rect(cx: np.ndarray, cy: np.ndarray, yaw: np.ndarray, half_l: Any, half_w: Any) -> np.ndarray:
    """``(..., 4, 2)`` corners of rectangles, in DeepRacer's vertex order (front left, front right, ...); the half
    sizes broadcast against the centres."""
    lx = np.array([1.0, 1.0, -1.0, -1.0]) * np.broadcast_to(half_l, np.shape(cx))[..., None]
    ly = np.array([1.0, -1.0, -1.0, 1.0]) * np.broadcast_to(half_w, np.shape(cx))[..., None]
    c, s = np.cos(yaw)[..., None], np.sin(yaw)[..., None]
    x = cx[..., None] + c * lx - s * ly
    y = cy[..., None] + s * lx + c * ly
    return np.stack([x, y], axis=-1)


def _in_camera(car_x: float, car_y: float, car_yaw: float, points: np.ndarray) -> bool:
    """Whether any of ``points`` ``(K, 3)`` is inside the front camera's frustum (a symmetric pyramid)."""
    c, s = math.cos(car_yaw), math.sin(car_yaw)
    ox, _, oz = CAMERA_OFFSET
    cam = np.array([car_x + c * ox, car_y + s * ox, oz])
    cp, sp = math.cos(CAMERA_PITCH), math.sin(CAMERA_PITCH)
    forward = np.array([cp * c, cp * s, -sp])
    right = np.array([s, -c, 0.0])
    up = np.cross(right, forward)
    rel = points - cam
    depth = rel @ forward
    tan_h = math.tan(CAMERA_HFOV / 2.0)
    inside = (
        (depth >= CAMERA_NEAR)
        & (depth <= CAMERA_FAR)
        & (np.abs(rel @ right) <= depth * tan_h)
        & (np.abs(rel @ up) <= depth * tan_h * CAMERA_ASPECT)
    )
    return bool(inside.any())


def object_step(
    geometry: DeepRacerGeometry,
    objects: ObjectWorld,
    cars: np.ndarray,
    car_x: np.ndarray,
    car_y: np.ndarray,
    car_yaw: np.ndarray,
    progress: np.ndarray,
    start: np.ndarray,
    run: np.ndarray,
) -> ObjectStep:
    """The object keys and crash verdicts of cars ``cars`` at their pre-action poses.

    Args:
        geometry: the track as DeepRacer sees it.
        objects: every car's objects (their poses before the step are read).
        cars: ``(N,)`` the batch rows of the cars measured.
        car_x, car_y, car_yaw: ``(N,)`` the cars' origins and headings before the action.
        progress: ``(N,)`` this step's params progress, %.
        start: ``(N,)`` each episode's start, arc fraction.
        run: ``(N,)`` the step is a run step (not the prepare step): only those judge crashes.
    """
    rows = objects.before[cars]
    n, m = rows.shape[0], rows.shape[1]
    ox, oy = rows[..., 0], rows[..., 1]
    oyaw = np.arctan2(rows[..., 3], rows[..., 2])
    kind = objects.kind
    is_bot = kind == ObjectWorld.BOT
    with_bots = bool(is_bot.any())
    bot_speed = objects.settings.bots.speed_mps
    pts = shapely.points(ox.ravel(), oy.ravel())
    pdist = np.asarray(shapely.line_locate_point(geometry.centre, pts)).reshape(n, m)
    from_centre = np.asarray(shapely.distance(geometry.centre, pts)).reshape(n, m)
    left = (np.asarray(shapely.contains(geometry.inner_poly, pts)) ^ (not geometry.is_ccw)).reshape(n, m)
    cos, sin = np.cos(car_yaw), np.sin(car_yaw)
    px, py = car_x + MODEL_POINT_AHEAD_M * cos, car_y + MODEL_POINT_AHEAD_M * sin
    model_pdist = np.asarray(shapely.line_locate_point(geometry.centre, shapely.points(px, py)))
    parked_bots = objects.settings.obstacles.bot_car  # IS_OBSTACLE_BOT_CAR: obstacles posed as bot cars
    z = np.where(is_bot | parked_bots, BOT_Z, OBSTACLE_Z)

    # The crash rule: a corner of the agent's rectangle strictly inside an object's rectangle.
    agent = _rect(car_x, car_y, car_yaw, *AGENT_HALF)  # (N, 4, 2)
    rects = _rect(ox, oy, oyaw, objects.half[None, :, 0], objects.half[None, :, 1])  # (N, M, 4, 2)
    # Polygon.contains on a rectangle: strictly inside both of its axes' extents, in its own frame.
    rel_x = agent[:, None, :, 0] - ox[..., None]
    rel_y = agent[:, None, :, 1] - oy[..., None]
    c, s = np.cos(oyaw)[..., None], np.sin(oyaw)[..., None]
    along, across = rel_x * c + rel_y * s, -rel_x * s + rel_y * c
    inside = (np.abs(along) < objects.half[None, :, 0, None]) & (np.abs(across) < objects.half[None, :, 1, None])
    touched = inside.any(axis=2)  # (N, M)
    crashed = np.zeros(n, dtype=bool)
    ahead = np.zeros(n, dtype=bool)
    values: list[dict[str, Any]] = []
    for r in range(n):
        order = np.argsort(pdist[r])
        ordered = pdist[r][order]
        nxt = int(np.searchsorted(ordered, model_pdist[r], side="right"))
        prev = nxt - 1
        prev = m - 1 if prev == -1 else prev
        nxt = 0 if nxt == m else nxt
        prev_i, next_i = int(order[prev]), int(order[nxt])
        # object_in_camera: the simulator's list starts with the agent, so index next_i is the object before it.
        if next_i == 0:
            seen = np.concatenate([agent[r], np.zeros((4, 1))], axis=1)
        else:
            j = next_i - 1
            seen = np.concatenate([rects[r, j], np.full((4, 1), z[j])], axis=1)
            seen = np.concatenate([seen, [[ox[r, j], oy[r, j], z[j]]]])
        values.append({
            "closest_objects": [prev_i, next_i],
            "objects_location": [[float(a), float(b)] for a, b in zip(ox[r], oy[r], strict=True)],
            "objects_left_of_center": [bool(v) for v in left[r]],
            "objects_speed": [bot_speed if with_bots else 0.0] * m,
            "objects_heading": [float(v) for v in oyaw[r]] if with_bots else [0.0] * m,
            "objects_distance_from_center": [float(v) for v in from_centre[r]],
            "objects_distance": [float(v) for v in pdist[r]],
            "object_in_camera": _in_camera(float(car_x[r]), float(car_y[r]), float(car_yaw[r]), seen),
        })  # fmt: skip
        if not run[r] or not touched[r].any():
            continue
        j = int(np.argmax(touched[r]))  # the first object in order, as get_collided_object_name returns it
        if not is_bot[j]:
            crashed[r] = True
        else:
            # Normalised progress: the agent's from the start line, the bot's front point's.
            mine = (progress[r] + start[r] * 100.0) % 100.0
            bx = ox[r, j] + MODEL_POINT_AHEAD_M * math.cos(oyaw[r, j])
            by = oy[r, j] + MODEL_POINT_AHEAD_M * math.sin(oyaw[r, j])
            theirs = (100.0 * float(geometry.project(np.array([bx]), np.array([by]))[0])) % 100.0
            crashed[r] = mine < theirs
            ahead[r] = mine > theirs
    return ObjectStep(values, crashed, ahead)
