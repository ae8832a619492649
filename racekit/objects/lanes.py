"""The lanes objects drive and stand in: closed polylines built from the track as DeepRacer's simulator builds them.

DeepRacer (``track_geom/track_data.py``) has a centre ring from the route's centre rows, inner and outer border
rings, and two lanes, each the row-wise midpoint of the centre and one border. Bots follow a lane parameterised
by the centre-line distance of its points (``track_geom/spline/track_spline.py``). :class:`Ring` gives the few
shapely calls this needs (``project``, ``interpolate``) in numpy, so the core does not depend on shapely.
"""

from __future__ import annotations

import math

import numpy as np

from racekit.tracks import Track
from racekit.tracks.track import signed_area


class Ring:
    """A closed polyline (first point repeated last), measured by arc length from its first point.

    Args:
        points: ``(K, 2)`` points; closed here if the last is not the first.
    """

    def __init__(self, points: np.ndarray) -> None:
        pts = np.asarray(points, dtype=np.float64)
        if not np.array_equal(pts[0], pts[-1]):
            pts = np.concatenate([pts, pts[:1]])
        self.points = pts
        self._d = np.diff(pts, axis=0)
        self._len = np.hypot(self._d[:, 0], self._d[:, 1])
        self._cum = np.concatenate([[0.0], np.cumsum(self._len)])
        self.length = float(self._cum[-1])
        # Arc fractions of the points (the closing one 1.0), as DeepRacer's TrackLine.ndists.
        self.ndists = np.concatenate([self.project(pts[:-1]) / self.length, [1.0]])

    def project(self, xy: np.ndarray) -> np.ndarray:
        """Arc distance of the nearest point of the ring to each of ``xy`` ``(P, 2)``: shapely's ``project`` (the
        first segment wins a tie)."""
        xy = np.atleast_2d(np.asarray(xy, dtype=np.float64))
        rel = xy[:, None, :] - self.points[None, :-1, :]
        len2 = np.where(self._len > 0.0, self._len**2, 1.0)
        t = np.clip((rel * self._d[None]).sum(axis=2) / len2, 0.0, 1.0)
        t = np.where(self._len[None] > 0.0, t, 0.0)
        near = self.points[None, :-1, :] + t[..., None] * self._d[None]
        dist2 = ((xy[:, None, :] - near) ** 2).sum(axis=2)
        j = np.argmin(dist2, axis=1)
        rows = np.arange(xy.shape[0])
        return np.asarray(self._cum[j] + t[rows, j] * self._len[j])

    def interpolate(self, dist: np.ndarray) -> np.ndarray:
        """``(P, 2)`` points at arc distances ``dist`` (clamped to the ring, as shapely clamps)."""
        dist = np.clip(np.atleast_1d(np.asarray(dist, dtype=np.float64)), 0.0, self.length)
        j = np.clip(np.searchsorted(self._cum, dist, side="right") - 1, 0, len(self._len) - 1)
        t = np.where(self._len[j] > 0.0, (dist - self._cum[j]) / np.where(self._len[j] > 0.0, self._len[j], 1.0), 0.0)
        return self.points[j] + t[:, None] * self._d[j]

    def prev_next(self, dist: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Indices of the points before and after arc distances ``dist``: DeepRacer's ``find_prev_next`` on the arc
        fractions (``bisect_right``, wrapped)."""
        n = len(self.ndists)
        nxt = np.searchsorted(self.ndists, np.asarray(dist) / self.length, side="right")
        prev = np.where(nxt - 1 == -1, n - 1, nxt - 1)
        nxt = np.where(nxt == n, 0, nxt)
        return prev, nxt

    def yaw_central(self, dist: np.ndarray) -> np.ndarray:
        """DeepRacer's ``interpolate_yaw`` with the central difference: the direction from the point before to
        the point after, rad."""
        prev, nxt = self.prev_next(dist)
        d = self.points[nxt] - self.points[prev]
        return np.arctan2(d[:, 1], d[:, 0])

    def yaw_forward(self, dist: np.ndarray, at: np.ndarray) -> np.ndarray:
        """DeepRacer's ``interpolate_yaw`` with the forward difference: the direction from ``at`` ``(P, 2)`` to the
        point after, rad."""
        _, nxt = self.prev_next(dist)
        d = self.points[nxt] - at
        return np.arctan2(d[:, 1], d[:, 0])


class Lanes:
    """The centre ring, the borders and the two lanes of a track, in the driving direction.

    Args:
        track: any racekit track. A DeepRacer route uses its source rows (``waypoints_raw``, ``borders_raw``)
            as the simulator does; another track its centre line and edges. Inner and outer are geometric (for a
            counter-clockwise loop the inner side is the left).
    """

    def __init__(self, track: Track) -> None:
        borders = track.borders_raw
        if borders is not None and len(borders) == len(track.waypoints_raw):
            centre = np.asarray(track.waypoints_raw, dtype=np.float64)
            inner, outer = np.asarray(borders[:, 0:2]), np.asarray(borders[:, 2:4])
        else:
            centre = np.asarray(track.centre, dtype=np.float64)
            ccw = signed_area(centre) > 0.0
            inner, outer = (track.left_edge, track.right_edge) if ccw else (track.right_edge, track.left_edge)
            inner, outer = np.asarray(inner), np.asarray(outer)
        self.is_ccw = bool(signed_area(centre[:-1] if np.array_equal(centre[0], centre[-1]) else centre) > 0.0)
        self.centre = Ring(centre)
        self.inner_border = Ring(inner)
        self.outer_border = Ring(outer)
        n = min(len(centre), len(inner), len(outer))
        self.inner = Ring((inner[:n] + centre[:n]) / 2.0)
        self.outer = Ring((outer[:n] + centre[:n]) / 2.0)
        self.length = self.centre.length
        # Each lane as a function of centre-line distance (bots): the centre-line distance of its points, made
        # monotonic across the start line as DeepRacer's TrackSpline does.
        self._paths = [self._path(self.inner), self._path(self.outer)]

    def lane(self, outer: bool) -> Ring:
        """The inner (False) or outer (True) lane."""
        return self.outer if outer else self.inner

    def _path(self, lane: Ring) -> tuple[np.ndarray, np.ndarray]:
        length = self.length
        u = self.centre.project(lane.points)
        for i in range(len(u)):  # points at the start that project past half the lap belong before it
            if u[i] < 0.5 * length:
                break
            u[i] -= length
        for i in range(len(u) - 1, 0, -1):  # and points at the end that project near the start, after it
            if u[i] > 0.5 * length:
                break
            u[i] += length
        u, first = np.unique(u, return_index=True)
        xy = lane.points[first]
        return u, xy

    def along(self, outer: np.ndarray, dist: np.ndarray) -> np.ndarray:
        """``(P, 2)`` points of the lanes (``outer`` per point) at centre-line distances ``dist`` (wrapped onto the
        lap): linear between the lane's points (DeepRacer: a cubic spline through them)."""
        dist = np.asarray(dist, dtype=np.float64) % self.length
        outer = np.broadcast_to(np.asarray(outer, dtype=bool), dist.shape)
        out = np.empty((*dist.shape, 2))
        for side in (False, True):
            pick = outer == side
            if not np.any(pick):
                continue
            u, xy = self._paths[int(side)]
            period = self.length
            # Periodic: the path's first and last points bracket the whole lap.
            uu = np.concatenate([u - period, u, u + period])
            xx = np.concatenate([xy[:, 0]] * 3)
            yy = np.concatenate([xy[:, 1]] * 3)
            out[pick, 0] = np.interp(dist[pick], uu, xx)
            out[pick, 1] = np.interp(dist[pick], uu, yy)
        return out

    def lane_pose(self, outer: bool, centre_dist: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """DeepRacer's obstacle pose: the lane's nearest point to the centre-line point at ``centre_dist``, with the
        lane's central-difference yaw there (``obstacles_agent_ctrl.py``). Returns ``(P, 2)`` points and yaws."""
        lane = self.lane(outer)
        ld = lane.project(self.centre.interpolate(centre_dist))
        return lane.interpolate(ld), lane.yaw_central(ld)

    def start_pose(self, outer: bool, centre_dist: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """DeepRacer's start in a lane: the lane's nearest point to the centre-line point at ``centre_dist``, heading
        to the lane's next point (``rollout_agent_ctrl.py`` ``_get_car_start_model_state``)."""
        lane = self.lane(outer)
        ld = lane.project(self.centre.interpolate(centre_dist))
        at = lane.interpolate(ld)
        return at, lane.yaw_forward(ld, at)


def wrap(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped to [-pi, pi)."""
    return (np.asarray(angle) + math.pi) % (2.0 * math.pi) - math.pi
