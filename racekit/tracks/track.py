"""The :class:`Track`: a closed road given by its centre line and the two edges, plus the Frenet projection.

Everything a simulator step needs (projection of the cars onto the centre line, on-road test, look-ups along the arc
length) is batched numpy with no Python loop over cars, because it runs every step for every car.

Conventions:

- The centre line is an open polyline in driving order; the loop is closed implicitly by the segment from the last
  vertex back to the first. Segment ``i`` runs from ``centre[i]`` to ``centre[(i + 1) % N]``.
- Arc length ``s`` is measured in the horizontal plane (metres), from ``centre[0]``.
- "Left" is left of the driving direction; the lateral offset ``d`` is positive to the left.
- Headings are radians, counter-clockwise from +x.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numba
import numpy as np
import shapely

from racekit.core.errors import TrackError
from racekit.tracks import _kernels

# Two points closer than this are the same point (metres). Far below any real spacing, far above float noise.
_DUPLICATE_TOL = 1e-9
# A vertex where the line turns back by more than this over a very short segment is a recording glitch (the line
# steps back a few millimetres and goes on), not road geometry; such a vertex is dropped like a duplicate.
_CUSP_TURN = np.deg2rad(150.0)
_CUSP_MAX_FRACTION = 0.1  # "very short": shorter than this fraction of the median segment
# The global search builds an (n, N) table; bigger batches are cut into pieces of about this many elements.
_GLOBAL_CHUNK = 1 << 20
# Cars per call from which Track.follow_arrays runs on all cores.
_PARALLEL_FROM = 128
# Neighbouring edge segments (each side of the projected segment) searched by `contains`.
_EDGE_NEIGHBOURS = 2
#: The largest coordinate a track may have, m. No road is 10,000 km from a sensible origin (UTM northings stay below
#: it), so a bigger one is a unit or export mistake (coordinates of 1e12 m), not a place.
MAX_COORDINATE_M = 1e7
# An edge segment that runs backwards against its centre segment by more than this share of the centre segment's
# length (squared, as a dot product) folds the road over itself; smaller is float noise on a coincident pair.
_FOLD_SHARE = 1e-6


@dataclass(frozen=True)
class Projection:
    """Frenet coordinates of a batch of points relative to a track's centre line.

    Args:
        s: (n,) arc length of the nearest centre-line point, in [0, length), metres.
        d: (n,) signed lateral offset from the centre line, left of the driving direction positive, metres.
        index: (n,) int segment index ``i`` of the nearest point (segment from ``centre[i]`` to
            ``centre[(i + 1) % N]``); pass it back as ``hint`` on the next step.
        heading: (n,) heading of that segment, radians, counter-clockwise from +x.
    """

    s: np.ndarray
    d: np.ndarray
    index: np.ndarray
    heading: np.ndarray


#: A hinted search's half-width, m of arc length: one for every loop, one per loop of an atlas, or None (5 % of the
#: loop's length).
WindowArg = float | tuple[float | None, ...] | None


@dataclass(frozen=True)
class _Window:
    """Precomputed tables for a hinted search with one window size (see :meth:`Track.project`)."""

    half: int  # K: the candidates of hint h are the segments h - K .. h + K
    inside: np.ndarray  # (N, 2K+1) bool: candidate h + k - K lies within the window's arc length


def _as_points(name: str, value: object, n: int | None = None) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 2 or (n is not None and arr.shape[0] != n):
        want = f"({n}, 2)" if n is not None else "(N, 2)"
        raise TrackError(f"{name} must have shape {want}, got {arr.shape}")
    return arr


def _as_values(name: str, value: object, n: int) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise TrackError(f"{name} must be a number or have shape ({n},), got {arr.shape}")
    return arr


def _check_finite(name: str, arr: np.ndarray) -> None:
    bad = ~np.isfinite(arr)
    if bad.any():
        row = int(np.argwhere(bad)[0][0])
        raise TrackError(f"{name} has a NaN or infinite value at point {row}")


def _check_scale(name: str, arr: np.ndarray) -> None:
    """Coordinates (or widths) within :data:`MAX_COORDINATE_M` of the origin."""
    far = np.abs(arr) > MAX_COORDINATE_M
    if far.any():
        row = int(np.argwhere(far)[0][0])
        raise TrackError(
            f"{name} has a value of {float(arr[far][0]):.3g} m at point {row}: "
            f"more than {MAX_COORDINATE_M:g} m (10,000 km) from the origin; give metres relative to the track"
        )


def folded_segments(centre: np.ndarray, edge: np.ndarray) -> np.ndarray:
    """Segments where an edge runs backwards against the centre line: there the road is wider than the bend's
    radius on the inside of the bend and folds over itself (its edge crosses the centre of the bend).

    Args:
        centre: (N, 2) closed polyline, no repeated closing point, metres.
        edge: (N, 2) the edge points beside each centre point, metres.

    Returns:
        Indices ``i`` of the segments ``i -> (i + 1) % N`` that fold.
    """
    d_centre = np.roll(centre, -1, axis=0) - centre
    d_edge = np.roll(edge, -1, axis=0) - edge
    along = np.sum(d_centre * d_edge, axis=1)
    return np.flatnonzero(along < -_FOLD_SHARE * np.sum(d_centre * d_centre, axis=1))


def signed_area(ring: np.ndarray) -> float:
    """Shoelace area of a closed polygon given open (no repeated last point); > 0 when counter-clockwise, m^2."""
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def vertex_normals(centre: np.ndarray) -> np.ndarray:
    """(N, 2) unit left normals at the vertices of a closed polyline: the bisector of the two adjacent segments.

    Args:
        centre: (N, 2) closed polyline without repeated closing point, no zero-length segments, metres.
    """
    seg = np.roll(centre, -1, axis=0) - centre
    u = seg / np.linalg.norm(seg, axis=1, keepdims=True)
    tangent = u + np.roll(u, 1, axis=0)
    norm = np.linalg.norm(tangent, axis=1, keepdims=True)
    # A full reversal (cusp) has no bisector; fall back to the outgoing segment there.
    tangent = np.where(norm > 1e-12, tangent / np.maximum(norm, 1e-300), u)
    return np.stack([-tangent[:, 1], tangent[:, 0]], axis=1)


def menger_curvature(centre: np.ndarray) -> np.ndarray:
    """(N,) signed curvature at the vertices of a closed polyline, 1/m, left turn positive.

    The curvature of the circle through each vertex and its two neighbours, which is exact on circular arcs
    whatever the spacing, then smoothed once with [1, 2, 1] / 4 because measured centre lines are noisy.

    Args:
        centre: (N, 2) closed polyline without repeated closing point, metres.
    """
    a = np.roll(centre, 1, axis=0)
    c = np.roll(centre, -1, axis=0)
    ab = centre - a
    bc = c - centre
    cross = ab[:, 0] * bc[:, 1] - ab[:, 1] * bc[:, 0]
    denom = np.linalg.norm(ab, axis=1) * np.linalg.norm(bc, axis=1) * np.linalg.norm(c - a, axis=1)
    kappa = np.where(denom > 0, 2.0 * cross / np.maximum(denom, 1e-300), 0.0)
    return 0.25 * np.roll(kappa, 1) + 0.5 * kappa + 0.25 * np.roll(kappa, -1)


def geometry_rows(points: np.ndarray) -> np.ndarray:
    """Rows of ``points`` (a closed loop, the closing point optional) that make the geometry.

    Drops consecutive duplicate points, a closing point equal to the first, and glitch vertices where the line
    reverses (turns by more than 150 degrees) over a segment shorter than 10% of the median segment. The first row
    is always kept so the start line does not move.

    Args:
        points: (K, 2) points in order, metres.

    Returns:
        (N,) increasing row indices into ``points``.
    """
    keep = [0]
    for row in range(1, len(points)):
        if np.linalg.norm(points[row] - points[keep[-1]]) > _DUPLICATE_TOL:
            keep.append(row)
    while len(keep) > 1 and np.linalg.norm(points[keep[-1]] - points[keep[0]]) <= _DUPLICATE_TOL:
        keep.pop()
    rows = np.asarray(keep)
    # Glitches are rare and files are small: a plain loop that removes one vertex at a time is clear and cheap.
    while len(rows) >= 4:
        pts = points[rows]
        seg = np.roll(pts, -1, axis=0) - pts
        length = np.linalg.norm(seg, axis=1)
        u = seg / length[:, None]
        u_in = np.roll(u, 1, axis=0)
        turn = np.arccos(np.clip(np.sum(u_in * u, axis=1), -1.0, 1.0))
        short = np.minimum(length, np.roll(length, 1)) < _CUSP_MAX_FRACTION * np.median(length)
        cusps = np.flatnonzero((turn > _CUSP_TURN) & short)
        if cusps.size == 0:
            break
        # Drop the later end of the short segment (as for duplicates), but never the start point.
        vertex = int(cusps[0])
        count = len(rows)
        short_out = length[vertex] <= length[vertex - 1]
        drop = (vertex + 1) % count if short_out else vertex
        if drop == 0:
            drop = vertex if short_out else (vertex - 1) % count
        rows = np.delete(rows, drop)
    return rows


def _where(reason: str) -> str:
    """Turn shapely's "Self-intersection[x y]" into "near (x, y)"."""
    match = re.search(r"\[([-+0-9.eE]+)\s+([-+0-9.eE]+)", reason)
    if match is None:
        return reason
    x, y = (round(float(match.group(i)), 3) + 0.0 for i in (1, 2))  # + 0.0 turns -0.0 into 0.0
    return f"near ({x:.3f}, {y:.3f}) ({reason.split('[')[0]})"


def _interp_periodic(s: np.ndarray, knots: np.ndarray, values: np.ndarray, length: float) -> np.ndarray:
    """Piecewise-linear periodic interpolation; ``knots`` are the N vertex arc lengths, ``values`` (N,)."""
    return np.asarray(np.interp(np.mod(s, length), knots, values, period=length))


class Loops:
    """The compiled projection over closed loops of centre segments, shared by one :class:`Track` and a track set's
    :class:`~racekit.tracks.atlas.TrackAtlas` (its tracks side by side in one plane): the kernels see one set of
    arrays, and each segment's loop (its first row, its number of rows and its length) keeps a search, a wrap and an
    arc length inside the loop the car drives. A track is an atlas of one loop; nothing is branched on that.

    A subclass sets the arrays below and :meth:`_window`, :meth:`_width_fallback`.
    """

    centre: np.ndarray  # (R, 2) segment starts, m
    seg_len: np.ndarray  # (R,) m
    seg_dir: np.ndarray  # (R, 2) unit tangents
    heading: np.ndarray  # (R,) rad
    _table: np.ndarray  # (5, R) [x0, y0, dx, dy, 1/len^2]
    _s_start: np.ndarray  # (R,) or (R + 1,) arc length of each segment's start within its loop, m
    _edge_table: np.ndarray  # (2, 4, R) per side [x0, y0, bx, by]
    _row_base: np.ndarray  # (R,) int64: the first row of each segment's loop
    _row_count: np.ndarray  # (R,) int64: the rows of that loop
    _row_length: np.ndarray  # (R,) float64: that loop's length, m

    @property
    def row_base(self) -> np.ndarray:
        """``(R,)`` int64: the first row of each segment's loop."""
        return self._row_base

    @property
    def row_count(self) -> np.ndarray:
        """``(R,)`` int64: the number of rows of each segment's loop."""
        return self._row_count

    @property
    def row_length(self) -> np.ndarray:
        """``(R,)``: the length of each segment's loop, m."""
        return self._row_length

    def _window(self, window_m: WindowArg) -> _Window:
        raise NotImplementedError

    def _width_fallback(
        self, s: np.ndarray, d: np.ndarray, on_road: np.ndarray, missed: np.ndarray, seg: np.ndarray
    ) -> None:
        raise NotImplementedError

    def project_xy(self, x: np.ndarray, y: np.ndarray, hint: np.ndarray, window_m: WindowArg = None) -> Projection:
        """:meth:`project` with a hint, for coordinates given as two (n,) arrays (compiled; the env's hot path)."""
        n = len(x)
        if np.shape(hint) != (n,):
            raise ValueError(f"hint must have shape ({n},), got {np.shape(hint)}")
        win = self._window(window_m)
        seg, s, d, heading = np.empty(n, dtype=np.intp), np.empty(n), np.empty(n), np.empty(n)
        _kernels.project_hinted(
            np.ascontiguousarray(x, dtype=np.float64), np.ascontiguousarray(y, dtype=np.float64),
            np.asarray(hint, dtype=np.int64), self._table, win.half, win.inside, self._s_start, self.seg_len,
            self.heading, self._row_base, self._row_count, self._row_length, seg, s, d, heading,
        )  # fmt: skip
        return Projection(s=s, d=d, index=seg, heading=heading)

    def follow_arrays(
        self,
        x: np.ndarray,
        y: np.ndarray,
        yaw: np.ndarray,
        vx: np.ndarray,
        vy: np.ndarray,
        hint: np.ndarray,
        prev_s: np.ndarray,
        prev_distance: np.ndarray,
        window_m: WindowArg = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One compiled call for what an env needs each step, as raw arrays (its hot path, no :class:`Projection`):
        the hinted :meth:`project_xy`, :meth:`contains_xy`, the heading error, the speed along the centre line, the
        speed and the distance driven.

        Args:
            x, y, yaw: (n,) pose, m and rad.
            vx, vy: (n,) body-frame velocity, m/s.
            hint, prev_s, prev_distance: (n,) the previous step's segment, arc position and distance driven.
            window_m: see :meth:`project`.

        Returns:
            ``(7, n)`` rows s, d, heading, heading error, speed along the centre line, speed, distance; ``(n,)``
            segment indices; ``(n,)`` on road.
        """
        n = len(x)
        win = self._window(window_m)
        out = np.empty((7, n))
        seg, on_road, missed = np.empty(n, dtype=np.intp), np.empty(n, dtype=np.bool_), np.empty(n, dtype=np.bool_)
        f64 = np.float64
        # Across the cores for big batches (thread start-up costs more than it saves below that).
        parallel = n >= _PARALLEL_FROM
        (_kernels.follow_parallel if parallel else _kernels.follow)(
            np.ascontiguousarray(x, dtype=f64), np.ascontiguousarray(y, dtype=f64),
            np.ascontiguousarray(yaw, dtype=f64), np.ascontiguousarray(vx, dtype=f64),
            np.ascontiguousarray(vy, dtype=f64), np.asarray(hint, dtype=np.int64), prev_s, prev_distance,
            self._table, win.half, win.inside, self._s_start, self.seg_len, self.heading, self._row_base,
            self._row_count, self._row_length, self.centre,
            self.seg_dir, self._edge_table, _EDGE_NEIGHBOURS, out, seg, on_road, missed,
            *((numba.get_num_threads(),) if parallel else ()),
        )  # fmt: skip
        self._width_fallback(out[0], out[1], on_road, missed, seg)
        return out, seg, on_road

    def follow_rows(
        self,
        rows: np.ndarray,
        state: tuple[np.ndarray, ...],
        hint: np.ndarray,
        window_m: WindowArg,
        into: tuple[np.ndarray, ...],
    ) -> None:
        """:meth:`follow_arrays` for cars ``rows`` starting an episode (distance 0), read from and written to the rows
        ``rows`` of whole-batch arrays in one compiled call (the env's resets).

        Args:
            rows: (k,) the cars.
            state: (n,) x, y, yaw, vx, vy, damage of the whole batch.
            hint: (k,) the cars' start segments.
            window_m: see :meth:`project`.
            into: (n,) x, y, yaw, speed, centreline speed, s, d, heading error, distance, damage (float64), segment
                index (int64), on road (bool), written at ``rows``.
        """
        rows = np.ascontiguousarray(rows, dtype=np.int64)
        win = self._window(window_m)
        missed = np.empty(rows.shape[0], dtype=np.bool_)
        _kernels.follow_rows(
            rows, state[0], state[1], state[2], state[3], state[4], state[5],
            np.ascontiguousarray(hint, dtype=np.int64), self._table, win.half, win.inside, self._s_start,
            self.seg_len, self.heading, self._row_base, self._row_count, self._row_length, self.centre, self.seg_dir,
            self._edge_table, _EDGE_NEIGHBOURS,
            into[:10], into[10], into[11], missed,
        )  # fmt: skip
        if np.count_nonzero(missed):
            where = rows[missed]
            on_road = into[11][where]
            every = np.ones(where.shape[0], dtype=np.bool_)
            self._width_fallback(into[5][where], into[6][where], on_road, every, into[10][where])
            into[11][where] = on_road

    def contains_xy(self, x: np.ndarray, y: np.ndarray, projection: Projection) -> np.ndarray:
        """:meth:`contains` for coordinates given as two (n,) arrays and their projection (compiled)."""
        proj = projection
        n = len(x)
        out, missed = np.empty(n, dtype=np.bool_), np.empty(n, dtype=np.bool_)
        _kernels.contains(
            np.ascontiguousarray(x, dtype=np.float64), np.ascontiguousarray(y, dtype=np.float64),
            proj.index.astype(np.int64, copy=False), proj.s, proj.d, self._s_start, self.seg_len, self.centre,
            self.seg_dir, self._edge_table, _EDGE_NEIGHBOURS, self._row_base, self._row_count, self._row_length, out,
            missed,
        )  # fmt: skip
        self._width_fallback(proj.s, proj.d, out, missed, proj.index)
        return out


class Track(Loops):
    """A closed road: centre line, left/right edges, optional elevation, and the projection onto it.

    Args:
        name: short name for logs and plots.
        centre: (K, 2) centre line in driving order, metres. The loop is always closed; a last point equal to the
            first is allowed (it is the closing point and is dropped for the geometry), as are consecutive
            duplicate points.
        w_left: (K,) or a number: distance from the centre line to the left edge, measured along the vertex
            normal, metres, > 0. Ignored for the side whose edge is given (may then be ``None``).
        w_right: (K,) or a number: the same for the right edge, metres, > 0.
        z: (K,) elevation of the centre line, metres; ``None`` for a flat track.
        left_edge: (K, 2) explicit left border points, metres (DeepRacer files give the borders). Used as they
            are; the left widths are then the distances centre -> edge point.
        right_edge: (K, 2) explicit right border points, metres.
        waypoints_raw: (K', 2) the centre points exactly as in the source file (defaults to ``centre``), kept
            because DeepRacer reward functions hard-code waypoint indices.
        source: where the track came from: a file path or ``"generated:<params>"``.
        license: licence of the source data, e.g. ``"Apache-2.0 (AWS DeepRacer simapp)"``; ``None`` if unknown.
        allow_self_crossing: allow a centre line that crosses itself (a figure-of-eight with a bridge). The road is
            then not a simple polygon: the check that the edges do not cross is skipped, :attr:`polygon` is the
            union of the per-segment road quadrilaterals (valid, for drawing and rough tests only, it cannot tell
            the two levels of the bridge apart), and on-road tests must use a projection made with ``hint`` so
            that a car on the bridge is tested against the bridge, not the road below.
        borders_raw: (K', 4) the source's border rows ``[inner_x, inner_y, outer_x, outer_y]`` beside
            ``waypoints_raw`` (a DeepRacer route's, after any repair), in driving order; ``None`` for other tracks.

    Raises:
        TrackError: NaN/inf values, fewer than 4 distinct points, a width <= 0 (naming the point), an edge point on
            the wrong side of the centre line, or edges that cross themselves or each other (naming where).
    """

    name: str
    centre: np.ndarray  # (N, 2) geometry vertices in driving order, open (no repeated closing point), m
    w_left: np.ndarray  # (N,) distance centre -> left edge, m
    w_right: np.ndarray  # (N,) distance centre -> right edge, m
    left_edge: np.ndarray  # (N, 2) m
    right_edge: np.ndarray  # (N, 2) m
    z: np.ndarray  # (N,) elevation, m; zeros when flat
    has_elevation: bool
    s: np.ndarray  # (N+1,) arc length at the vertices, s[0] = 0, s[N] = length, m
    length: float  # m, closing segment included
    seg_len: np.ndarray  # (N,) m
    seg_dir: np.ndarray  # (N, 2) unit tangent of each segment
    heading: np.ndarray  # (N,) heading of each segment, rad
    curvature: np.ndarray  # (N,) signed curvature at the vertices, 1/m, left turn positive
    grade: np.ndarray  # (N,) slope angle of each segment, rad
    polygon: shapely.Polygon  # the road area between the edges
    edge_segments: np.ndarray  # (2N, 4) [x0, y0, x1, y1]: left edge segments, then right edge segments
    waypoints_raw: np.ndarray  # (K, 2) centre points as in the source, duplicates and closing point kept
    raw_index: np.ndarray  # (N,) int: row of waypoints_raw (= of the input) of each geometry vertex
    borders_raw: np.ndarray | None  # (K, 4) a DeepRacer route's inner and outer border rows beside waypoints_raw
    source: str
    license: str | None
    allow_self_crossing: bool

    def __init__(
        self,
        name: str,
        centre: np.ndarray,
        w_left: np.ndarray | float | None,
        w_right: np.ndarray | float | None,
        z: np.ndarray | None = None,
        left_edge: np.ndarray | None = None,
        right_edge: np.ndarray | None = None,
        waypoints_raw: np.ndarray | None = None,
        source: str = "",
        license: str | None = None,
        allow_self_crossing: bool = False,
        borders_raw: np.ndarray | None = None,
    ) -> None:
        self.name = name
        self.source = source
        self.license = license
        self.allow_self_crossing = allow_self_crossing

        points = _as_points("centre", centre)
        k = len(points)
        _check_finite("centre", points)
        _check_scale("centre", points)
        self.waypoints_raw = points.copy() if waypoints_raw is None else _as_points("waypoints_raw", waypoints_raw)
        self.borders_raw = None
        if borders_raw is not None:
            self.borders_raw = np.array(borders_raw, dtype=np.float64)
            if self.borders_raw.shape != (len(self.waypoints_raw), 4):
                want = f"({len(self.waypoints_raw)}, 4)"
                raise TrackError(f"borders_raw must have shape {want}, got {self.borders_raw.shape}")
            self.borders_raw.setflags(write=False)

        edges: dict[str, np.ndarray | None] = {"left_edge": left_edge, "right_edge": right_edge}
        widths: dict[str, np.ndarray | float | None] = {"w_left": w_left, "w_right": w_right}
        raw_edges: dict[str, np.ndarray] = {}
        raw_widths: dict[str, np.ndarray] = {}
        for (edge_name, edge), (width_name, width) in zip(edges.items(), widths.items(), strict=True):
            if edge is not None:
                raw_edges[edge_name] = _as_points(edge_name, edge, k)
                _check_finite(edge_name, raw_edges[edge_name])
                _check_scale(edge_name, raw_edges[edge_name])
            elif width is None:
                raise TrackError(f"give either {width_name} or {edge_name}")
            else:
                raw_widths[width_name] = _as_values(width_name, width, k)
                _check_finite(width_name, raw_widths[width_name])
                _check_scale(width_name, raw_widths[width_name])
        raw_z = None if z is None else _as_values("z", z, k)
        if raw_z is not None:
            _check_finite("z", raw_z)

        if k < 4:
            raise TrackError(f"a track needs at least 4 centre points, got {k}")
        rows = geometry_rows(points)
        if len(rows) < 4:
            raise TrackError(f"a track needs at least 4 distinct centre points, got {len(rows)} of {k}")
        self.raw_index = rows  # for a loaded track the input rows are the file rows
        self.centre = points[rows]
        n = len(rows)
        self._build_segments()

        normals = vertex_normals(self.centre)
        sides = (("left", 1.0, "left_edge", "w_left"), ("right", -1.0, "right_edge", "w_right"))
        result: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        for side, sign, edge_name, width_name in sides:
            if edge_name in raw_edges:
                edge_pts = raw_edges[edge_name][rows]
                offset = edge_pts - self.centre
                width = np.linalg.norm(offset, axis=1)
                lateral = sign * np.sum(offset * normals, axis=1)
            else:
                width = raw_widths[width_name][rows]
                edge_pts = self.centre + sign * normals * width[:, None]
                lateral = width
            bad = np.flatnonzero(width <= 0.0)
            if bad.size:
                i = int(bad[0])
                raise TrackError(
                    f"{width_name} (distance to the {side} edge) must be > 0, got {width[i]:g} at point {int(rows[i])}"
                )
            wrong = np.flatnonzero(lateral <= 0.0)
            if wrong.size and not allow_self_crossing:
                i = int(wrong[0])
                raise TrackError(
                    f"{edge_name} point {int(rows[i])} at ({edge_pts[i, 0]:.3f}, {edge_pts[i, 1]:.3f}) is not on the "
                    f"{side} of the centre line (are the edges swapped?)"
                )
            result[side] = (edge_pts, width)
        self.left_edge, self.w_left = result["left"]
        self.right_edge, self.w_right = result["right"]

        self.has_elevation = raw_z is not None and bool(np.ptp(raw_z[rows]) > 0.0)
        self.z = raw_z[rows] if raw_z is not None else np.zeros(n)
        self.grade = np.arctan2(np.roll(self.z, -1) - self.z, self.seg_len)
        self.curvature = menger_curvature(self.centre)

        self.edge_segments = np.concatenate(
            [np.concatenate([edge, np.roll(edge, -1, axis=0)], axis=1) for edge in (self.left_edge, self.right_edge)]
        )
        self.polygon = self._build_polygon()
        # After the polygon: an edge that folds back inside a valid polygon (a road wider than its bend's radius all
        # round a bend) passes every test above.
        for side, *_ in sides:
            self._check_folds(side, rows)
        # The arrays are shared with cached projection tables and between tracks: make them read-only.
        for arr in (
            self.centre, self.w_left, self.w_right, self.left_edge, self.right_edge, self.z, self.s, self.seg_len,
            self.seg_dir, self.heading, self.curvature, self.grade, self.edge_segments, self.waypoints_raw,
        ):  # fmt: skip
            arr.setflags(write=False)
        self._windows: dict[float | None, _Window] = {}
        # Edge segments per side [x0, y0, x1 - x0, y1 - y0]; `contains` tests the _EDGE_NEIGHBOURS around the foot.
        edge_table = np.stack([self.edge_segments[:n].T, self.edge_segments[n:].T])  # (2, 4, N)
        edge_table[:, 2:4] -= edge_table[:, 0:2]
        self._edge_table = np.ascontiguousarray(edge_table)  # (2, 4, N), read by the compiled `contains`

    # ------------------------------------------------------------------ construction helpers

    def _check_folds(self, side: str, rows: np.ndarray) -> None:
        """Refuse an edge that runs backwards against the centre line (:func:`folded_segments`).

        Args:
            side: ``"left"`` or ``"right"``.
            rows: the input row of each geometry vertex.
        """
        edge, width = (self.left_edge, self.w_left) if side == "left" else (self.right_edge, self.w_right)
        folds = folded_segments(self.centre, edge)
        if not folds.size:
            return
        i, n = int(folds[0]), len(self.centre)
        radius = 1.0 / max(abs(float(self.curvature[i])), 1e-12)
        raise TrackError(
            f"the {side} edge runs backwards from point {int(rows[i])} to point {int(rows[(i + 1) % n])} "
            f"(near ({self.centre[i, 0]:.3f}, {self.centre[i, 1]:.3f})): the road there is {width[i]:.3g} m "
            f"wide on that side, more than the bend's radius of about {radius:.3g} m, so its edge folds over "
            f"itself ({folds.size} segment{'s' if folds.size > 1 else ''} of {n}); narrow the road or widen the bend"
        )

    def _build_segments(self) -> None:
        c = self.centre
        seg = np.roll(c, -1, axis=0) - c
        self.seg_len = np.linalg.norm(seg, axis=1)
        self.seg_dir = seg / self.seg_len[:, None]
        self.heading = np.arctan2(seg[:, 1], seg[:, 0])
        self.s = np.concatenate([[0.0], np.cumsum(self.seg_len)])
        self.length = float(self.s[-1])
        # One loop (see Loops): every segment's loop starts at row 0, has all N rows and this length.
        n = len(c)
        self._s_start = self.s
        self._row_base, self._row_count = np.zeros(n, dtype=np.int64), np.full(n, n, dtype=np.int64)
        self._row_length = np.full(n, self.length)
        # Per-segment table [x0, y0, dx, dy, 1/len^2], one contiguous row per field, for the projection.
        self._table = np.ascontiguousarray(np.stack([c[:, 0], c[:, 1], seg[:, 0], seg[:, 1], self.seg_len**-2.0]))

    def _build_polygon(self) -> shapely.Polygon:
        if self.allow_self_crossing:
            c_next = np.roll(self.centre, -1, axis=0)
            pieces = []
            for edge in (self.left_edge, self.right_edge):
                e_next = np.roll(edge, -1, axis=0)
                rings = np.stack([self.centre, c_next, e_next, edge], axis=1)  # (N, 4, 2)
                pieces.append(shapely.make_valid(shapely.polygons(rings)))
            return shapely.union_all(np.concatenate(pieces))

        centre_ring = shapely.LinearRing(self.centre)
        if not centre_ring.is_simple:
            where = _where(shapely.is_valid_reason(shapely.Polygon(self.centre)))
            raise TrackError(
                f"the centre line crosses itself {where}; for a figure-of-eight pass allow_self_crossing=True"
            )
        # The edge on the outside of the loop is the shell: the left edge for a clockwise loop.
        ccw = signed_area(self.centre) > 0.0
        outer, inner = (self.right_edge, self.left_edge) if ccw else (self.left_edge, self.right_edge)
        polygon = shapely.Polygon(outer, [inner])
        if not polygon.is_valid:
            raise TrackError(f"the track edges cross {_where(shapely.is_valid_reason(polygon))}")
        return polygon

    # ------------------------------------------------------------------ projection

    def _window(self, window_m: WindowArg) -> _Window:
        """Tables for a hinted search over the segments within ``window_m`` of arc length of the hint (a tuple: the
        one-track atlas's, of one entry)."""
        if isinstance(window_m, tuple):
            (window_m,) = window_m
        cached = self._windows.get(window_m)
        if cached is not None:
            return cached
        n = len(self.centre)
        window = 0.05 * self.length if window_m is None else float(window_m)
        if not window >= 0.0:
            raise ValueError(f"window_m must be >= 0, got {window_m}")
        tiled = np.concatenate([[0.0], np.cumsum(np.tile(self.seg_len, 3))])  # arc length over three laps
        starts = np.arange(n) + n

        def gaps(k: int) -> np.ndarray:
            """(N,) arc length between segment h and segment h + k (end of one to start of the other)."""
            if k > 0:
                return np.asarray(tiled[starts + k] - tiled[starts + 1])
            if k < 0:
                return np.asarray(tiled[starts] - tiled[starts + k + 1])
            return np.zeros(n)

        # K: the farthest offset any hint needs, and at least 3 segments each side whatever the window.
        half = 3
        while half < (n - 1) // 2 and (np.any(gaps(half + 1) <= window) or np.any(gaps(-half - 1) <= window)):
            half += 1
        half = min(half, (n - 1) // 2)
        offsets = range(-half, half + 1)
        inside = np.stack([(gaps(k) <= window) | (abs(k) <= 3) for k in offsets], axis=1)
        win = _Window(half=half, inside=np.ascontiguousarray(inside))
        self._windows[window_m] = win
        return win

    def project(self, xy: np.ndarray, hint: np.ndarray | None = None, window_m: float | None = None) -> Projection:
        """Project points onto the centre line: nearest point, arc length, signed lateral offset.

        Exact: each point gets the nearest point on the searched segments (ties go to the lower candidate).

        Args:
            xy: (n, 2) points, metres.
            hint: (n,) int segment indices from the previous step (``Projection.index``), or ``None`` for a search
                over all segments. With a hint only the segments within ``window_m`` of arc length of the hinted
                segment are searched, which is what keeps ``s`` continuous where a figure-of-eight crosses itself,
                and is much faster on long tracks.
            window_m: half-width of the hinted search window, metres of arc length; default 5% of the length.
                At least 3 segments each side are always searched.

        Returns:
            The :class:`Projection` of the points.
        """
        pts = np.asarray(xy, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise ValueError(f"xy must have shape (n, 2), got {pts.shape}")
        if hint is not None:
            return self.project_xy(pts[:, 0], pts[:, 1], np.asarray(hint), window_m)
        seg, t, ex, ey = self._project_global(pts)
        s = self.s[seg] + t * self.seg_len[seg]
        s = np.where(s >= self.length, s - self.length, s)
        # The side is the sign of cross(segment, point - foot); the size is |point - foot|, which is also right when
        # the foot is a vertex (point outside a bend).
        seg_dir = self.seg_dir[seg]
        cross = seg_dir[:, 0] * ey - seg_dir[:, 1] * ex
        d = np.copysign(np.hypot(ex, ey), cross)
        return Projection(s=s, d=d, index=seg, heading=self.heading[seg])

    @staticmethod
    def _nearest(
        x: np.ndarray, y: np.ndarray, tables: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Nearest candidate per row: (candidate column, t, ex, ey) where (ex, ey) = point - foot.

        Args:
            x, y: (n, 1) point coordinates, m.
            tables: (5, n, m) candidate segments [x0, y0, dx, dy, 1/len^2] per point.
        """
        x0, y0, dx, dy, inv_len2 = tables
        px = x - x0
        py = y - y0
        t = px * dx
        t += py * dy
        t *= inv_len2
        np.maximum(t, 0.0, out=t)
        np.minimum(t, 1.0, out=t)
        ex = px - t * dx
        ey = py - t * dy
        dist2 = ex * ex
        dist2 += ey * ey
        k = dist2.argmin(axis=1)
        rows = np.arange(len(k))
        return k, t[rows, k], ex[rows, k], ey[rows, k]

    def _project_global(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        n = len(pts)
        out = np.empty((4, n))
        step = max(1, _GLOBAL_CHUNK // len(self.centre))
        tables = self._table[:, None, :]
        for lo in range(0, n, step):
            chunk = pts[lo : lo + step]
            k, t, ex, ey = self._nearest(chunk[:, 0:1], chunk[:, 1:2], tables)
            out[:, lo : lo + step] = k, t, ex, ey
        return out[0].astype(np.intp), out[1], out[2], out[3]

    # ------------------------------------------------------------------ look-ups along the arc length

    def _locate(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Segment index and fraction along it for arc lengths ``s`` (taken modulo the length)."""
        s = np.mod(np.asarray(s, dtype=np.float64), self.length)
        seg = np.searchsorted(self.s, s, side="right") - 1
        seg = np.clip(seg, 0, len(self.centre) - 1)
        t = (s - self.s[seg]) / self.seg_len[seg]
        return seg, t

    def frame_at(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Everything a start position needs at arc lengths ``s`` (n,), from one segment look-up.

        Returns:
            (points (n, 2), headings (n,), w_left (n,), w_right (n,), segment indices (n,)), as :meth:`point_at`,
            :meth:`heading_at` and :meth:`widths_at` give them.
        """
        arc = np.ascontiguousarray(s, dtype=np.float64).reshape(-1)
        n = arc.shape[0]
        points, heading, w_left, w_right = np.empty((n, 2)), np.empty(n), np.empty(n), np.empty(n)
        seg = np.empty(n, dtype=np.intp)
        # Compiled: the env calls this for every reset, where a dozen numpy calls cost more than the arithmetic.
        _kernels.frame(
            arc, self.s, self.seg_len, self.centre, self.seg_dir, self.heading, self.w_left, self.w_right,
            self.length, points, heading, w_left, w_right, seg,
        )  # fmt: skip
        return points, heading, w_left, w_right, seg

    def point_at(self, s: np.ndarray) -> np.ndarray:
        """(n, 2) centre-line points at arc lengths ``s`` (n,), metres, taken modulo the length."""
        seg, t = self._locate(s)
        return np.asarray(self.centre[seg] + t[..., None] * (self.seg_dir[seg] * self.seg_len[seg][..., None]))

    def heading_at(self, s: np.ndarray) -> np.ndarray:
        """(n,) heading of the centre-line segment at arc lengths ``s``, radians (piecewise constant)."""
        seg, _ = self._locate(s)
        return np.asarray(self.heading[seg])

    def widths_at(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(w_left, w_right), each (n,), linearly interpolated between vertices at arc lengths ``s``, metres."""
        knots = self.s[:-1]
        return (
            _interp_periodic(np.asarray(s, dtype=np.float64), knots, self.w_left, self.length),
            _interp_periodic(np.asarray(s, dtype=np.float64), knots, self.w_right, self.length),
        )

    def grade_at(self, s: np.ndarray) -> np.ndarray:
        """(n,) slope angle of the segment at arc lengths ``s``, radians, uphill positive (piecewise constant)."""
        seg, _ = self._locate(s)
        return np.asarray(self.grade[seg])

    def elevation_at(self, s: np.ndarray) -> np.ndarray:
        """(n,) centre-line elevation at arc lengths ``s``, metres, linearly interpolated."""
        return _interp_periodic(np.asarray(s, dtype=np.float64), self.s[:-1], self.z, self.length)

    def curvature_at(self, s: np.ndarray) -> np.ndarray:
        """(n,) signed curvature at arc lengths ``s``, 1/m, left turn positive, linearly interpolated."""
        return _interp_periodic(np.asarray(s, dtype=np.float64), self.s[:-1], self.curvature, self.length)

    # ------------------------------------------------------------------ on-road test

    def contains(self, xy: np.ndarray, projection: Projection | None = None) -> np.ndarray:
        """(n,) bool: whether each point is on the road (edges included).

        The test is ``-w_right <= d <= w_left`` where the width is measured along the line from the projected
        centre-line point through the car, up to where that line meets the actual edge polyline (searched on the
        neighbouring edge segments). So it follows the edges exactly instead of interpolating the vertex widths, and
        agrees with :attr:`polygon` up to rounding.

        Args:
            xy: (n, 2) points, metres.
            projection: the projection of ``xy`` if already computed (pass the hinted one on a figure-of-eight);
                computed with a global search when ``None``.
        """
        pts = np.asarray(xy, dtype=np.float64)
        proj = self.project(pts) if projection is None else projection
        return self.contains_xy(pts[:, 0], pts[:, 1], proj)

    def _width_fallback(
        self, s: np.ndarray, d: np.ndarray, on_road: np.ndarray, missed: np.ndarray, seg: np.ndarray
    ) -> None:
        """Where the compiled edge test met no nearby edge segment (only with odd geometry), judge ``on_road`` by
        the interpolated vertex widths at arc positions ``s`` and offsets ``d`` instead, in place (``seg``, the
        segments, is for an atlas of several loops)."""
        if np.count_nonzero(missed):  # several times cheaper than .any() on small arrays
            w_left, w_right = self.widths_at(s[missed])
            on_road[missed] = np.abs(d[missed]) <= np.where(d[missed] >= 0.0, w_left, w_right)

    # ------------------------------------------------------------------ other

    def narrowed(self, scale: float, wave_m: float | None = None) -> Track:
        """The same centre line on a narrower road: each side's width times a share (the edges moved towards the
        centre line; a DeepRacer route's border rows too, so its ``params`` see the narrower road).

        Args:
            scale: the share of each width kept, in (0, 1]; with ``wave_m``, the share where the road is narrowest.
            wave_m: None: the share is ``scale`` everywhere. Else it varies along the lap, a cosine from 1 at the
                start line down to ``scale`` and back, in a whole number of waves about ``wave_m`` metres long
                (at least one a lap): the road narrows and widens again, as a real route's does (a wide straight into
                a narrow bend), so that a policy learns to keep off the edges rather than at a fixed offset.

        Raises:
            TrackError: ``scale`` outside (0, 1], or ``wave_m`` not positive.
        """
        if not 0.0 < scale <= 1.0:
            raise TrackError(f"width_scale must be in (0, 1], got {scale:g}")
        if wave_m is not None and not wave_m > 0.0:
            raise TrackError(f"width_wave_m must be positive, got {wave_m:g}")
        if scale == 1.0:
            return self
        waves = max(1, round(self.length / wave_m)) if wave_m is not None else 0

        def share(s: np.ndarray) -> np.ndarray:
            """The share of the width kept at arc lengths ``s``, as an (n, 1) column."""
            if not waves:
                return np.full((len(s), 1), scale)
            dip = 0.5 * (1.0 - np.cos(2.0 * np.pi * waves * np.asarray(s) / self.length))
            return (1.0 - (1.0 - scale) * dip)[:, None]

        borders = self.borders_raw
        if borders is not None:
            raw = np.concatenate([self.waypoints_raw, self.waypoints_raw], axis=1)  # beside inner and outer
            borders = raw + share(self.project(self.waypoints_raw).s) * (borders - raw)
        k = share(self.s[:-1])
        wave = f"_{wave_m:g}m" if wave_m is not None else ""
        track = Track(
            name=f"{self.name}_w{scale:g}{wave}",
            centre=self.centre,
            w_left=None,
            w_right=None,
            z=self.z if self.has_elevation else None,
            left_edge=self.centre + k * (self.left_edge - self.centre),
            right_edge=self.centre + k * (self.right_edge - self.centre),
            waypoints_raw=self.waypoints_raw,
            borders_raw=borders,
            source=f"{self.source} (width x {scale:g}{f' at the narrowest, in {waves} waves a lap' if waves else ''})",
            license=self.license,
            allow_self_crossing=self.allow_self_crossing,
        )
        track.raw_index = self.raw_index.copy()  # the geometry rows are this track's, not the raw file's
        return track

    def reversed(self) -> Track:
        """The same road driven the other way: same start point, left and right swapped."""
        order = np.roll(np.arange(len(self.centre))[::-1], 1)  # 0, N-1, N-2, ..., 1
        raw = self.waypoints_raw
        closed = len(raw) > 1 and bool(np.all(raw[0] == raw[-1]))
        raw_rev = raw[::-1].copy() if closed else np.roll(raw[::-1], 1, axis=0)
        borders = self.borders_raw
        if borders is not None:  # reversed like the centre rows, as DeepRacer reverses every array
            borders = borders[::-1].copy() if closed else np.roll(borders[::-1], 1, axis=0)
        track = Track(
            name=self.name[: -len("_reversed")] if self.name.endswith("_reversed") else f"{self.name}_reversed",
            centre=self.centre[order],
            w_left=None,
            w_right=None,
            z=self.z[order] if self.has_elevation else None,
            left_edge=self.right_edge[order],
            right_edge=self.left_edge[order],
            waypoints_raw=raw_rev,
            borders_raw=borders,
            source=self.source,
            license=self.license,
            allow_self_crossing=self.allow_self_crossing,
        )
        # Point the vertices at the rows of the reversed raw waypoints (the closing row maps to row 0).
        rows = self.raw_index[order]
        period = len(raw) - 1 if closed else len(raw)
        track.raw_index = ((len(raw) - 1 - rows) if closed else (len(raw) - rows)) % period
        return track

    def __repr__(self) -> str:
        return (
            f"Track(name={self.name!r}, points={len(self.centre)}, length={self.length:.3f} m, "
            f"width={np.mean(self.w_left + self.w_right):.3f} m, source={self.source!r})"
        )
