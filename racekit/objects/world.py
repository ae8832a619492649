"""The objects of N cars' worlds: static obstacles and bot cars, placed and moved as DeepRacer's simulator does.

Each car of a batch has its own M objects (as each DeepRacer worker has its own Gazebo world), so one car's
episode resets its objects without touching the others'. Per car and object the world keeps the packed rows
``[x, y, cos(yaw), sin(yaw), half_length, half_width]`` (:attr:`ObjectWorld.packed`, ``(N, M, 6)``) that the
backend's contact test and the LiDAR read, and the same rows before the last step (:attr:`ObjectWorld.before`),
which DeepRacer's ``params`` are measured on.

Placement (``agent_ctrl/obstacles_agent_ctrl.py``, ``agent_ctrl/bot_cars_agent_ctrl.py``):

- obstacles: at fixed ``[progress, lane]`` positions, or evenly spaced from ``min_gap_pct`` per cent of the lap
  to 1 m before the start line, alternately inner and outer lane (inner first); randomised: each obstacle, in a
  shuffled order, drawn uniformly between its neighbours' positions less the gap, in a random lane. The pose is
  the lane's nearest point to the centre-line point, with the lane's central-difference heading;
- bots: the same layout from ``min_distance_m`` (metres) with that gap; each drives its lane at ``speed_mps`` of
  centre-line distance a second. With lane changes, a bot waits a uniform ``lower..upper`` seconds, then moves to
  the other lane over ``lane_change_distance_m`` of centre line, and waits again. A bot hit from ahead stops for
  ``penalty_s`` (:meth:`ObjectWorld.penalise`), and so do the other bots of that world, as in DeepRacer.

Differences from DeepRacer: a bot's lane is the polyline through the lane points (DeepRacer: a cubic spline
through them) and a lane change blends the two lanes with a smoothstep (DeepRacer: a spline through lane points
either side); positions differ by millimetres on the shipped routes.
"""

from __future__ import annotations

import math

import numpy as np

from racekit.core.objects_spec import ObjectsSettings
from racekit.objects.collide import OBJ_COLUMNS, contacts, corners
from racekit.objects.lanes import Lanes
from racekit.tracks import Track

#: Object kinds (:attr:`ObjectWorld.kind`).
OBSTACLE, BOT = 0, 1

#: DeepRacer's collision rectangles, (half length along the heading, half width), m: the box's 0.4 x 0.3 m model
#: plus a 0.1 m buffer each way, and the car's 0.32352 x 0.1961 m (``track_geom/constants.py``
#: ``ObstacleDimensions``, read as ``get_object_bounding_rect`` reads them).
BOX_HALF = (0.25, 0.2)
BOT_HALF = (0.32352 / 2.0, 0.1961 / 2.0)

#: What a camera sees: (length, width, height), m, of each model's SDF (``bundle/models/*/model.sdf``); the bot
#: car's height is DeepRacer's body, approximately.
VISUAL_SIZE = {
    "box_obstacle": (0.4, 0.3, 0.25),
    "deepracer_box_obstacle": (0.36, 0.265, 0.24),
    "amazon_box_obstacle": (0.4, 0.3, 0.25),
    "bot_car": (0.32352, 0.1961, 0.15),
}

# Half the centre-line distance over which a bot's heading is measured (the direction of its path), m.
_HEADING_STEP_M = 0.02


def spread(rng: np.random.Generator, count: int, start: float, end: float, gap: float, randomize: bool) -> np.ndarray:
    """DeepRacer's layout of ``count`` objects along the centre line, m: evenly from ``start`` to ``end``; with
    ``randomize``, each, in a shuffled order, moved to a uniform draw between its neighbours less ``gap``."""
    dists = np.linspace(start, end, count)
    if randomize:
        for i in rng.permutation(count):
            lo = start if i == 0 else dists[i - 1] + gap
            hi = end if i == count - 1 else dists[i + 1] - gap
            if lo < hi:
                dists[i] = rng.uniform(lo, hi)
    return dists


def lanes_for(rng: np.random.Generator, count: int, randomize: bool) -> np.ndarray:
    """Outer lane (True) or inner: alternating from the inner one, or each drawn at random."""
    if randomize:
        return rng.random(count) < 0.5
    return np.arange(count) % 2 == 1


class ObjectWorld:
    """M objects in each of N cars' worlds.

    Args:
        settings: the validated ``objects`` section.
        track: the track.
        n: number of cars.
        car_length_m, car_width_m: the cars' footprint (a rectangle around the reference point), m.
        rng: draws the first layout and the waits between lane changes until a :meth:`reset` hands another.

    Attributes for a renderer (a camera, a plot): :attr:`kind` ``(M,)``, :attr:`visual_size` ``(M, 3)``,
    :meth:`footprints` ``(N, M, 4, 2)``, :attr:`yaw` and :attr:`speed` ``(N, M)``.
    """

    #: :attr:`kind` of a static obstacle and of a bot car.
    OBSTACLE = OBSTACLE
    BOT = BOT

    def __init__(
        self,
        settings: ObjectsSettings,
        track: Track,
        n: int,
        car_length_m: float,
        car_width_m: float,
        rng: np.random.Generator | None = None,
    ) -> None:
        self.settings = settings
        self.lanes = Lanes(track)
        self.n = n
        ob, bots = settings.obstacles, settings.bots
        self.n_obstacles, self.n_bots = ob.number, bots.count
        self.m = self.n_obstacles + self.n_bots
        self.kind = np.array([OBSTACLE] * self.n_obstacles + [BOT] * self.n_bots, dtype=np.int64)
        obstacle_half = BOT_HALF if ob.bot_car else BOX_HALF
        half = np.array([obstacle_half] * self.n_obstacles + [BOT_HALF] * self.n_bots, dtype=np.float64)
        self.half = half.reshape(self.m, 2)
        look = "bot_car" if ob.bot_car else ob.type
        self.visual_size = np.array(
            [VISUAL_SIZE[look]] * self.n_obstacles + [VISUAL_SIZE["bot_car"]] * self.n_bots, dtype=np.float64
        ).reshape(self.m, 3)
        self.car_half = (0.5 * car_length_m, 0.5 * car_width_m)
        self.packed = np.zeros((n, self.m, OBJ_COLUMNS))
        self.packed[..., 4:6] = self.half[None]
        self.before = self.packed.copy()
        self.yaw = np.zeros((n, self.m))
        self.speed = np.zeros((n, self.m))
        self.speed[:, self.n_obstacles :] = bots.speed_mps
        self.outer = np.zeros((n, self.m), dtype=bool)  # the lane each object is in (a changing bot: the one left)
        nb = self.n_bots
        self.bot_start = np.zeros((n, nb))  # centre-line distance at bot time 0, m
        self.bot_time = np.zeros(n)  # seconds each world's bots have driven this episode
        self.pause = np.zeros(n)  # seconds each world's bots still stand (a penalty)
        self.change_start = np.full((n, nb), math.inf)  # bot time a lane change starts and ends, s
        self.change_end = np.full((n, nb), math.inf)
        self._change_s = bots.lane_change_distance_m / bots.speed_mps
        #: ``(N,)`` the first object each car touched during the last step, -1 for none (the backend fills it).
        self.contact = np.full(n, -1, dtype=np.int64)
        self.reset(np.arange(n), rng if rng is not None else np.random.default_rng())

    # -- layout ------------------------------------------------------------------------------------------------

    def reset(self, idx: np.ndarray, rng: np.random.Generator) -> None:
        """New episodes in the worlds of cars ``idx``: obstacles and bots laid out afresh (random where configured),
        bot clocks at zero, no contact."""
        self.rng = rng
        ob, bots = self.settings.obstacles, self.settings.bots
        length = self.lanes.length
        k = self.n_obstacles
        for car in np.atleast_1d(idx):
            if k:
                if ob.positions:
                    dists = np.array([p * length for p, _ in ob.positions])
                    outer = np.array([lane == -1 for _, lane in ob.positions])
                else:
                    gap = ob.min_gap_pct / 100.0 * length
                    dists = spread(rng, k, gap, length - 1.0, gap, ob.randomize)
                    outer = lanes_for(rng, k, ob.randomize)
                for side in (False, True):
                    pick = np.flatnonzero(outer == side)
                    if pick.size:
                        xy, yaw = self.lanes.lane_pose(side, dists[pick])
                        self._set(car, pick, xy, yaw)
                self.outer[car, :k] = outer
            if self.n_bots:
                d0 = bots.min_distance_m
                self.bot_start[car] = spread(rng, self.n_bots, d0, length - 1.0, d0, bots.randomize)
                self.outer[car, k:] = lanes_for(rng, self.n_bots, bots.randomize)
                self.bot_time[car] = 0.0
                self.pause[car] = 0.0
                if bots.lane_change:
                    wait = rng.uniform(bots.lower_lane_change_s, bots.upper_lane_change_s, self.n_bots)
                    self.change_end[car] = wait + self._change_s
                    self.change_start[car] = wait
                else:
                    self.change_start[car] = self.change_end[car] = math.inf
        if self.n_bots:
            self._place_bots(np.atleast_1d(idx))
        self.before[idx] = self.packed[idx]
        self.contact[idx] = -1

    def _set(self, car: int, objects: np.ndarray, xy: np.ndarray, yaw: np.ndarray) -> None:
        rows = self.packed[car]
        rows[objects, 0], rows[objects, 1] = xy[:, 0], xy[:, 1]
        rows[objects, 2], rows[objects, 3] = np.cos(yaw), np.sin(yaw)
        self.yaw[car, objects] = yaw

    # -- bots --------------------------------------------------------------------------------------------------

    def _bot_xy(self, cars: np.ndarray, t: np.ndarray) -> np.ndarray:
        """``(len(cars), n_bots, 2)`` bot positions at bot times ``t`` ``(len(cars),)``."""
        bots = self.settings.bots
        dist = self.bot_start[cars] + bots.speed_mps * t[:, None]
        outer = self.outer[cars, self.n_obstacles :]
        here = self.lanes.along(outer, dist)
        # Past its end a change counts as done (w = 1) until advance() swaps the lanes, so a heading measured
        # across the end sees the new lane.
        start = self.change_start[cars]
        changing = t[:, None] >= start
        if not np.any(changing):
            return here
        w = np.clip((t[:, None] - start) / self._change_s, 0.0, 1.0)
        w = np.where(changing, w * w * (3.0 - 2.0 * w), 0.0)  # smoothstep: leaves and joins the lanes tangentially
        there = self.lanes.along(~outer, dist)
        return here + w[..., None] * (there - here)

    def _place_bots(self, cars: np.ndarray) -> None:
        k, bots = self.n_obstacles, self.settings.bots
        t = self.bot_time[cars]
        xy = self._bot_xy(cars, t)
        # Heading: the direction of the path, over a couple of centimetres of centre line either side.
        h = _HEADING_STEP_M / bots.speed_mps
        ahead, behind = self._bot_xy(cars, t + h), self._bot_xy(cars, t - h)
        yaw = np.arctan2(ahead[..., 1] - behind[..., 1], ahead[..., 0] - behind[..., 0])
        rows = self.packed[cars]
        rows[:, k:, 0], rows[:, k:, 1] = xy[..., 0], xy[..., 1]
        rows[:, k:, 2], rows[:, k:, 3] = np.cos(yaw), np.sin(yaw)
        self.packed[cars] = rows
        self.yaw[cars, k:] = yaw

    def advance(self, dt: float) -> None:
        """Move every world's bots on by ``dt`` seconds (standing ones count their penalty down instead); the poses
        before move to :attr:`before`."""
        self.before[:] = self.packed
        self.contact[:] = -1
        if not self.n_bots:
            return
        standing = self.pause > 0.0
        self.pause = np.where(standing, np.maximum(self.pause - dt, 0.0), 0.0)
        self.bot_time = np.where(standing, self.bot_time, self.bot_time + dt)
        bots = self.settings.bots
        if bots.lane_change:
            done = self.bot_time[:, None] >= self.change_end
            if np.any(done):
                cars, which = np.nonzero(done)
                self.outer[cars, self.n_obstacles + which] ^= True
                # The next change: a fresh wait from now, then the change itself (DeepRacer draws with Python's
                # random module; here the generator the last reset was given).
                wait = self.rng.uniform(bots.lower_lane_change_s, bots.upper_lane_change_s, cars.size)
                self.change_start[cars, which] = self.bot_time[cars] + wait
                self.change_end[cars, which] = self.bot_time[cars] + wait + self._change_s
        self._place_bots(np.arange(self.n))

    def penalise(self, cars: np.ndarray) -> None:
        """The bots of cars ``cars``' worlds stop for ``penalty_s`` (a car hit one from ahead); a penalty running
        already is not added to (DeepRacer judges bot crashes only while its bots run)."""
        cars = np.atleast_1d(cars)
        running = cars[self.pause[cars] <= 0.0]
        self.pause[running] += self.settings.bots.penalty_s

    def is_inner(self, xy: np.ndarray) -> np.ndarray:
        """Whether points ``(P, 2)`` are nearer the inner border than the outer one, measured as DeepRacer does: at
        each border's nearest point to the centre-line point nearest the point (``get_nearest_points``)."""
        lanes = self.lanes
        c = lanes.centre.interpolate(lanes.centre.project(xy))
        near_in = lanes.inner_border.interpolate(lanes.inner_border.project(c))
        near_out = lanes.outer_border.interpolate(lanes.outer_border.project(c))
        return np.asarray(np.hypot(*(xy - near_in).T) < np.hypot(*(xy - near_out).T))

    def start_lanes(
        self, idx: np.ndarray, xy: np.ndarray, clear_m: float
    ) -> list[tuple[int, tuple[np.ndarray, float]]]:
        """DeepRacer's training starts beside an object (``_get_closest_obj``, ``_get_car_start_model_state``):
        for each car ``idx[r]`` starting at ``xy[r]`` on the centre line, the object nearest along the centre line
        (the gap ``|d_object - d_start| mod length``, as DeepRacer writes it) if under ``clear_m``; the car then
        starts in the lane away from it. Returns ``(r, (point, yaw))`` for the cars that move."""
        lanes, length = self.lanes, self.lanes.length
        start = lanes.centre.project(xy)
        moved: list[tuple[int, tuple[np.ndarray, float]]] = []
        for r, car in enumerate(np.atleast_1d(idx)):
            if not self.m:
                break
            where = self.packed[car, :, :2]
            gaps = np.abs(lanes.centre.project(where) - start[r]) % length
            j = int(np.argmin(gaps))
            if gaps[j] >= clear_m:
                continue
            outer = bool(self.is_inner(where[j : j + 1])[0])
            point, yaw = lanes.start_pose(outer, start[r : r + 1])
            moved.append((r, (point[0], float(yaw[0]))))
        return moved

    # -- contact -----------------------------------------------------------------------------------------------

    def check(self, x: np.ndarray, y: np.ndarray, yaw: np.ndarray) -> np.ndarray:
        """Record in :attr:`contact` (where still -1) the first object each car's footprint at ``(x, y, yaw)``
        touches; returns :attr:`contact`. For backends that do not test contact in their own loop."""
        contacts(
            np.ascontiguousarray(x, dtype=np.float64), np.ascontiguousarray(y, dtype=np.float64),
            np.ascontiguousarray(yaw, dtype=np.float64), self.car_half[0], self.car_half[1], self.packed,
            self.contact,
        )  # fmt: skip
        return self.contact

    def footprints(self, visual: bool = False) -> np.ndarray:
        """``(N, M, 4, 2)`` corners of every object, counter-clockwise from front left: the collision rectangles,
        or with ``visual`` the models' own (a camera draws these, :attr:`visual_size` gives their heights)."""
        if not visual:
            return corners(self.packed)
        rows = self.packed.copy()
        rows[..., 4] = 0.5 * self.visual_size[None, :, 0]
        rows[..., 5] = 0.5 * self.visual_size[None, :, 1]
        return corners(rows)
