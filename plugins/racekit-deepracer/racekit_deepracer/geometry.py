"""The track as the DeepRacer simulator sees it: centre, inner and outer rings, waypoint arc positions, road polygon.

Built from any racekit :class:`~racekit.tracks.Track`. The centre ring is the track's ``waypoints_raw`` (the source
file's rows, duplicates and closing row kept, so hard-coded waypoint indices stay valid), closed if the source was
open. The borders are the track's edges: inner/outer are geometric (for a counter-clockwise loop the inner border
is the left edge). All measurements use the same shapely calls as the simulator's ``track_data.py``
(``project``/``interpolate``/``contains``), vectorised over the cars (docs/deepracer.md s1.2).
"""

from __future__ import annotations

import numpy as np
import shapely

from racekit.api import Track, signed_area

#: Model point: ``x``, ``y`` in params are this far ahead of the car's reference point along its heading, m.
MODEL_POINT_AHEAD_M = 0.14


def _route_borders(track: Track) -> tuple[np.ndarray, np.ndarray] | None:
    """``(inner, outer)`` border rows of the DeepRacer route the track was loaded from, in driving order and beside
    its waypoints (repaired where the loader repaired the file); None for other tracks."""
    borders = getattr(track, "borders_raw", None)
    if borders is None or len(borders) != len(track.waypoints_raw):
        return None
    return np.asarray(borders[:, 0:2]), np.asarray(borders[:, 2:4])


class DeepRacerGeometry:
    """Shapely rings and tables of one track, in the driving direction.

    Args:
        track: any racekit track (a DeepRacer route or not). A reversed track (``track.reverse=true``, its name
            ending in ``_reversed``) is driven the other way, as DeepRacer's ``REVERSE_DIR``.
    """

    def __init__(self, track: Track) -> None:
        raw = np.asarray(track.waypoints_raw, dtype=np.float64)
        if not np.all(raw[0] == raw[-1]):
            raw = np.concatenate([raw, raw[:1]])  # DeepRacer loops repeat the first point last
        self.waypoints: list[tuple[float, float]] = [(float(x), float(y)) for x, y in raw]
        self.n_waypoints = len(self.waypoints)
        self.centre = shapely.LinearRing(raw)
        # Driving direction: counter-clockwise or not. DeepRacer: ring orientation XOR reverse_dir, which is the
        # orientation of the ring in driving order, what racekit's (possibly reversed) track holds.
        self.is_ccw = bool(signed_area(np.asarray(track.centre)) > 0.0)
        inner, outer = (track.left_edge, track.right_edge) if self.is_ccw else (track.right_edge, track.left_edge)
        borders = _route_borders(track)
        if borders is not None:  # a DeepRacer route: its own border rows, every one (racekit merges repeated points)
            inner, outer = borders
        self.inner = shapely.LinearRing(np.asarray(inner))
        self.outer = shapely.LinearRing(np.asarray(outer))
        self.road = shapely.Polygon(self.outer, [self.inner])
        shapely.prepare(self.road)
        # Between the centre line and the inner border: objects_left_of_center tests containment in it.
        self.inner_poly = shapely.Polygon(self.centre, [self.inner])
        shapely.prepare(self.inner_poly)
        self.length = float(self.centre.length)
        self.is_reversed = track.name.endswith("_reversed")
        # Arc positions of the waypoints (the closing one is 1.0), for closest_waypoints by bisection.
        pts = shapely.points(raw[:-1])
        self.ndists = np.concatenate([shapely.line_locate_point(self.centre, pts, normalized=True), [1.0]])

    def project(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """``C.project(P, normalized=True)`` for each point: arc fraction of the nearest centre point, 0-1."""
        return np.asarray(shapely.line_locate_point(self.centre, shapely.points(x, y), normalized=True))

    def closest_waypoints(self, nd: np.ndarray) -> np.ndarray:
        """``[prev, next]`` waypoint indices, ``(N, 2)`` int: ``next = bisect_right(ndists, nd)``, wrapped."""
        nxt = np.searchsorted(self.ndists, nd, side="right")
        prev = nxt - 1
        prev = np.where(prev == -1, self.n_waypoints - 1, prev)
        nxt = np.where(nxt == self.n_waypoints, 0, nxt)
        return np.stack([prev, nxt], axis=1).astype(np.int64)

    def centre_point(self, nd: np.ndarray) -> np.ndarray:
        """``C.interpolate(nd, normalized=True)`` as shapely points."""
        return shapely.line_interpolate_point(self.centre, nd, normalized=True)

    @staticmethod
    def nearest_on(ring: shapely.LinearRing, points: np.ndarray) -> np.ndarray:
        """``ring.interpolate(ring.project(p))``: the nearest point of ``ring`` to each point."""
        return shapely.line_interpolate_point(ring, shapely.line_locate_point(ring, points))

    def on_road(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """``road_poly.contains(point)`` for each point (bool array of the same shape)."""
        return np.asarray(shapely.contains_xy(self.road, x, y))
