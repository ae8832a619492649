"""A batched 2D LiDAR: rays from each car against the track's edge segments.

The edges are bucketed once per track into a uniform grid; each ray walks the grid cells it crosses
(Amanatides-Woo traversal) and tests only the segments in them, stopping at the first cell that cannot hold a
nearer hit. Cost grows with the distance to the first hit, not with the number of edge segments, so a
5 km circuit costs about as much as an oval. Cars and rays run in one compiled loop, no Python per ray.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numba
import numpy as np

# Above this many rays per call the cars are cast on all cores; below, thread start-up costs more than it saves.
PARALLEL_FROM_RAYS = 2048


class LidarGrid:
    """Edge segments bucketed into square cells.

    Args:
        segments: ``(M, 4)`` rows ``[x0, y0, x1, y1]``.
        cell_size: cell side, m; default 1.5 mean segment lengths (fastest on ovals, circuits and DeepRacer tracks
            alike, measured over 0.5-8).
    """

    def __init__(self, segments: np.ndarray, cell_size: float | None = None) -> None:
        segments = np.ascontiguousarray(segments, dtype=np.float64)
        lengths = np.hypot(segments[:, 2] - segments[:, 0], segments[:, 3] - segments[:, 1])
        if cell_size is None:
            cell_size = max(1.5 * float(np.mean(lengths)), 1e-3)
        lo = np.minimum(segments[:, :2], segments[:, 2:]).min(axis=0) - cell_size
        hi = np.maximum(segments[:, :2], segments[:, 2:]).max(axis=0) + cell_size
        shape = np.ceil((hi - lo) / cell_size).astype(np.int64)
        self.segments = segments
        self.origin = lo
        self.cell_size = float(cell_size)
        self.nx, self.ny = int(shape[0]), int(shape[1])
        self.cell_start, self.cell_items = _bucket(segments, lo, self.cell_size, self.nx, self.ny)
        self._directions: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def directions(self, angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """cos and sin of the ray angles, cached for the angles of the last call (a LiDAR's never change)."""
        cached = self._directions
        if cached is None or cached[0] is not angles:
            cached = self._directions = (angles, np.cos(angles), np.sin(angles))
        return cached[1], cached[2]


class GridSet:
    """Several tracks' grids as one set of arrays: a track set's cars each cast against their own track's (the
    tracks overlap in the plane). One grid's set holds that grid's own arrays.

    Args:
        grids: one grid per track, in the set's order.

    Attributes:
        segments, cell_start, cell_items: every grid's arrays concatenated, ``cell_items`` numbering the
            concatenated segments and ``cell_start`` the concatenated items: grid ``k``'s CSR list is
            ``cell_start[start_base[k] : start_base[k + 1]]``.
        start_base: ``(T + 1,)`` int64.
        origin_x, origin_y, cell_size: ``(T,)`` each grid's origin and cell side, m.
        nx, ny: ``(T,)`` int64 each grid's cells along x and y.
    """

    def __init__(self, grids: Sequence[LidarGrid]) -> None:
        self.grids = tuple(grids)
        if len(self.grids) == 1:
            only = self.grids[0]
            self.segments, self.cell_start, self.cell_items = only.segments, only.cell_start, only.cell_items
        else:
            seg_base = np.cumsum([0] + [g.segments.shape[0] for g in self.grids])
            item_base = np.cumsum([0] + [g.cell_items.shape[0] for g in self.grids])
            self.segments = np.ascontiguousarray(np.concatenate([g.segments for g in self.grids]))
            items = [g.cell_items + np.int32(b) for g, b in zip(self.grids, seg_base, strict=False)]
            starts = [g.cell_start + np.int32(b) for g, b in zip(self.grids, item_base, strict=False)]
            self.cell_items, self.cell_start = np.concatenate(items), np.concatenate(starts)
        self.start_base = np.cumsum([0] + [g.cell_start.shape[0] for g in self.grids]).astype(np.int64)
        self.origin_x = np.array([g.origin[0] for g in self.grids])
        self.origin_y = np.array([g.origin[1] for g in self.grids])
        self.cell_size = np.array([g.cell_size for g in self.grids])
        self.nx = np.array([g.nx for g in self.grids], dtype=np.int64)
        self.ny = np.array([g.ny for g in self.grids], dtype=np.int64)

    def cast(
        self,
        track: np.ndarray | None,
        x: np.ndarray,
        y: np.ndarray,
        yaw: np.ndarray,
        angles: np.ndarray,
        max_range: float,
    ) -> np.ndarray:
        """:func:`cast_rays` of each car against its own track's grid (``track``: ``(N,)`` each car's index into
        :attr:`grids`; None: the first grid for every car)."""
        if track is None or len(self.grids) == 1:
            return cast_rays(self.grids[0], x, y, yaw, angles, max_range)
        out = np.empty((x.shape[0], angles.shape[0]), dtype=np.float32)
        for k, grid in enumerate(self.grids):
            rows = np.flatnonzero(track == k)
            if rows.size:
                out[rows] = cast_rays(grid, x[rows], y[rows], yaw[rows], angles, max_range)
        return out


def _bucket(segments: np.ndarray, origin: np.ndarray, cell: float, nx: int, ny: int) -> tuple[np.ndarray, np.ndarray]:
    """CSR lists of the segments whose bounding box touches each cell (conservative: never misses a hit)."""
    lo = np.floor((np.minimum(segments[:, :2], segments[:, 2:]) - origin) / cell).astype(np.int64)
    hi = np.floor((np.maximum(segments[:, :2], segments[:, 2:]) - origin) / cell).astype(np.int64)
    cells: list[np.ndarray] = []
    items: list[np.ndarray] = []
    for seg, ((x0, y0), (x1, y1)) in enumerate(zip(lo, hi, strict=True)):
        gx, gy = np.meshgrid(np.arange(x0, x1 + 1), np.arange(y0, y1 + 1), indexing="ij")
        ids = (gx * ny + gy).ravel()
        cells.append(ids)
        items.append(np.full(ids.shape, seg, dtype=np.int64))
    cell_ids = np.concatenate(cells)
    seg_ids = np.concatenate(items)
    order = np.argsort(cell_ids, kind="stable")
    counts = np.bincount(cell_ids, minlength=nx * ny)
    # int32 (a grid holds far fewer than 2**31 entries): half the memory the casts walk through, which matters when
    # a track set's cars cast against a grid per track.
    start = np.zeros(nx * ny + 1, dtype=np.int32)
    np.cumsum(counts, out=start[1:])
    return start, seg_ids[order].astype(np.int32)


def cast_rays(
    grid: LidarGrid,
    x: np.ndarray,
    y: np.ndarray,
    yaw: np.ndarray,
    angles: np.ndarray,
    max_range: float,
    out: np.ndarray | None = None,
) -> np.ndarray:
    """Distance to the first edge along each ray, ``max_range`` where nothing is hit.

    Args:
        grid: the track's bucketed edges.
        x, y, yaw: ``(N,)`` ray origins and headings (rad).
        angles: ``(R,)`` ray angles relative to the heading, rad.
        max_range: m.
        out: ``(N, R)`` array to fill (float32 or float64); default a new float32 array.

    Returns:
        ``(N, R)`` distances.
    """
    if out is None:
        out = np.empty((x.shape[0], angles.shape[0]), dtype=np.float32)
    cos_a, sin_a = grid.directions(angles)
    kernel = _cast_parallel if x.shape[0] * angles.shape[0] >= PARALLEL_FROM_RAYS else _cast
    kernel(
        grid.segments,
        grid.cell_start,
        grid.cell_items,
        grid.origin[0],
        grid.origin[1],
        grid.cell_size,
        grid.nx,
        grid.ny,
        np.ascontiguousarray(x, dtype=np.float64),
        np.ascontiguousarray(y, dtype=np.float64),
        np.ascontiguousarray(yaw, dtype=np.float64),
        cos_a,
        sin_a,
        float(max_range),
        out,
    )
    return out


# racekit/components/fused.py compiles this into its kernels. Numba's cache checks only the caller's own file:
# after editing this function, touch racekit/components/fused.py (or clear its __pycache__), or the fused kernels
# keep the old version.
@numba.njit(cache=True)
def cast_car(
    i: int,
    seg: np.ndarray,
    start: np.ndarray,
    items: np.ndarray,
    gx0: float,
    gy0: float,
    cell: float,
    nx: int,
    ny: int,
    xs: np.ndarray,
    ys: np.ndarray,
    yaws: np.ndarray,
    cos_a: np.ndarray,
    sin_a: np.ndarray,
    max_range: float,
    out: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Cast every ray of car ``i`` into ``out[i]``: the compiled loop body of :func:`cast_rays`, for kernels that
    cast inside their own loop over the cars (the env's compiled step, :mod:`racekit.components.fused`).

    Args:
        i: the car.
        seg, start, items: the grid's ``segments`` ``(M, 4)``, ``cell_start`` and ``cell_items`` (a
            :class:`LidarGrid`'s CSR lists).
        gx0, gy0: the grid's origin, m.
        cell: its cell side, m.
        nx, ny: its number of cells along x and y.
        xs, ys, yaws: ``(N,)`` ray origins and headings (rad).
        cos_a, sin_a: ``(R,)`` cos and sin of the ray angles relative to the heading (:meth:`LidarGrid.directions`).
        max_range: m; a ray that hits nothing reads this.
        out: ``(N, R)`` distances (float32 or float64); row ``i`` is written.
    """
    big = 1e300
    cos_yaw = math.cos(yaws[i])
    sin_yaw = math.sin(yaws[i])
    ox = xs[i]
    oy = ys[i]
    for j in range(cos_a.shape[0]):
        # Ray direction: the car's heading rotated by the ray angle (one cos/sin per car, not per ray).
        dx = cos_yaw * cos_a[j] - sin_yaw * sin_a[j]
        dy = sin_yaw * cos_a[j] + cos_yaw * sin_a[j]
        best = max_range
        # Enter the grid (the origin may lie outside it when a car is far off the road).
        lx = (ox - gx0) / cell
        ly = (oy - gy0) / cell
        t0 = 0.0
        if lx < 0.0 or ly < 0.0 or lx >= nx or ly >= ny:
            t_lo = 0.0
            t_hi = big
            if dx != 0.0:
                ta = (0.0 - lx) / dx
                tb = (nx - lx) / dx
                t_lo = max(t_lo, min(ta, tb))
                t_hi = min(t_hi, max(ta, tb))
            elif lx < 0.0 or lx >= nx:
                t_hi = -1.0
            if dy != 0.0:
                ta = (0.0 - ly) / dy
                tb = (ny - ly) / dy
                t_lo = max(t_lo, min(ta, tb))
                t_hi = min(t_hi, max(ta, tb))
            elif ly < 0.0 or ly >= ny:
                t_hi = -1.0
            if t_hi < t_lo or t_lo * cell > max_range:
                out[i, j] = best
                continue
            t0 = t_lo + 1e-9
        cx = math.floor(lx + dx * t0)
        cy = math.floor(ly + dy * t0)
        cx = min(max(cx, 0), nx - 1)
        cy = min(max(cy, 0), ny - 1)
        step_x = 1 if dx > 0.0 else -1
        step_y = 1 if dy > 0.0 else -1
        # Ray parameter (in metres) where it crosses the next vertical / horizontal cell boundary.
        if dx != 0.0:
            next_x = gx0 + (cx + (1 if dx > 0.0 else 0)) * cell
            t_max_x = (next_x - ox) / dx
            t_delta_x = cell / abs(dx)
        else:
            t_max_x = big
            t_delta_x = big
        if dy != 0.0:
            next_y = gy0 + (cy + (1 if dy > 0.0 else 0)) * cell
            t_max_y = (next_y - oy) / dy
            t_delta_y = cell / abs(dy)
        else:
            t_max_y = big
            t_delta_y = big
        while True:
            c = cx * ny + cy
            for k in range(start[c], start[c + 1]):
                s = items[k]
                ex = seg[s, 2] - seg[s, 0]
                ey = seg[s, 3] - seg[s, 1]
                denom = dx * ey - dy * ex
                if denom == 0.0:
                    continue
                qx = seg[s, 0] - ox
                qy = seg[s, 1] - oy
                t = (qx * ey - qy * ex) / denom
                u = (qx * dy - qy * dx) / denom
                if t >= 0.0 and t < best and u >= 0.0 and u <= 1.0:
                    best = t
            t_exit = min(t_max_x, t_max_y)
            if best <= t_exit or t_exit > max_range:
                break
            if t_max_x < t_max_y:
                cx += step_x
                t_max_x += t_delta_x
                if cx < 0 or cx >= nx:
                    break
            else:
                cy += step_y
                t_max_y += t_delta_y
                if cy < 0 or cy >= ny:
                    break
        out[i, j] = best


@numba.njit(cache=True)
def _cast(
    seg: np.ndarray,
    start: np.ndarray,
    items: np.ndarray,
    gx0: float,
    gy0: float,
    cell: float,
    nx: int,
    ny: int,
    xs: np.ndarray,
    ys: np.ndarray,
    yaws: np.ndarray,
    cos_a: np.ndarray,
    sin_a: np.ndarray,
    max_range: float,
    out: np.ndarray,
) -> None:  # pragma: no cover - compiled
    for i in range(xs.shape[0]):
        cast_car(i, seg, start, items, gx0, gy0, cell, nx, ny, xs, ys, yaws, cos_a, sin_a, max_range, out)


@numba.njit(cache=True, parallel=True)
def _cast_parallel(
    seg: np.ndarray,
    start: np.ndarray,
    items: np.ndarray,
    gx0: float,
    gy0: float,
    cell: float,
    nx: int,
    ny: int,
    xs: np.ndarray,
    ys: np.ndarray,
    yaws: np.ndarray,
    cos_a: np.ndarray,
    sin_a: np.ndarray,
    max_range: float,
    out: np.ndarray,
) -> None:  # pragma: no cover - compiled
    for i in numba.prange(xs.shape[0]):
        cast_car(i, seg, start, items, gx0, gy0, cell, nx, ny, xs, ys, yaws, cos_a, sin_a, max_range, out)


def cast_objects(
    x: np.ndarray,
    y: np.ndarray,
    yaw: np.ndarray,
    angles: np.ndarray,
    objects: np.ndarray,
    max_range: float,
    out: np.ndarray,
) -> np.ndarray:
    """Shorten the rays of :func:`cast_rays` to the nearest object rectangle each one meets, in place.

    Args:
        x, y, yaw: ``(N,)`` ray origins and headings (rad), as given to :func:`cast_rays`.
        angles: ``(R,)`` ray angles relative to the heading, rad.
        objects: ``(N, M, 6)`` each car's rectangles, rows ``[x, y, cos(yaw), sin(yaw), half_length,
            half_width]`` (:attr:`racekit.objects.ObjectWorld.packed`); car i's rays see only row i's.
        max_range: m.
        out: ``(N, R)`` distances to the track edges, overwritten where an object is nearer.

    Returns:
        ``out``.
    """
    if objects.shape[1] == 0:
        return out
    _cast_objects(
        np.ascontiguousarray(x, dtype=np.float64),
        np.ascontiguousarray(y, dtype=np.float64),
        np.ascontiguousarray(yaw, dtype=np.float64),
        np.cos(angles),
        np.sin(angles),
        objects,
        float(max_range),
        out,
    )
    return out


@numba.njit(cache=True)
def _cast_objects(
    xs: np.ndarray,
    ys: np.ndarray,
    yaws: np.ndarray,
    cos_a: np.ndarray,
    sin_a: np.ndarray,
    objs: np.ndarray,
    max_range: float,
    out: np.ndarray,
) -> None:  # pragma: no cover - compiled
    for i in range(xs.shape[0]):
        cos_yaw = math.cos(yaws[i])
        sin_yaw = math.sin(yaws[i])
        for j in range(cos_a.shape[0]):
            dx = cos_yaw * cos_a[j] - sin_yaw * sin_a[j]
            dy = sin_yaw * cos_a[j] + cos_yaw * sin_a[j]
            best = min(float(out[i, j]), max_range)
            for k in range(objs.shape[1]):
                o = objs[i, k]
                # The ray in the rectangle's frame, then the slab test against its half extents.
                rx, ry = xs[i] - o[0], ys[i] - o[1]
                px, py = rx * o[2] + ry * o[3], -rx * o[3] + ry * o[2]
                qx, qy = dx * o[2] + dy * o[3], -dx * o[3] + dy * o[2]
                t_in, t_out = -1e300, 1e300
                inside = True
                for axis in range(2):
                    p, q, h = (px, qx, o[4]) if axis == 0 else (py, qy, o[5])
                    if q == 0.0:
                        if abs(p) > h:
                            inside = False
                        continue
                    t1, t2 = (-h - p) / q, (h - p) / q
                    t_in = max(t_in, min(t1, t2))
                    t_out = min(t_out, max(t1, t2))
                if not inside or t_in > t_out or t_out < 0.0:
                    continue
                t = max(t_in, 0.0)
                if t < best:
                    best = t
            out[i, j] = best
