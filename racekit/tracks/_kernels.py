"""Compiled twins of :meth:`Track.project` (hinted) and :meth:`Track.contains`.

They compute exactly what the numpy versions compute (same candidates, same tie-break, same edge test) in one
loop per point, without the dozen temporary arrays a numpy call chain needs: the env calls them every step, where
numpy's per-call overhead, not arithmetic, was the cost.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from racekit.tracks.angles import wrap_angle

# The one wrap, compiled into the kernels. cache=True does not notice a change in angles.py: clear the numba cache
# (__pycache__/*.nbi) after editing it.
_wrap_angle = numba.njit(inline="always", cache=True)(wrap_angle)


@numba.njit(cache=True)
def project_hinted(
    px: np.ndarray,
    py: np.ndarray,
    hint: np.ndarray,
    table: np.ndarray,
    half: int,
    inside: np.ndarray,
    s_vertex: np.ndarray,
    seg_len: np.ndarray,
    heading: np.ndarray,
    row_base: np.ndarray,
    row_count: np.ndarray,
    row_length: np.ndarray,
    seg_out: np.ndarray,
    s_out: np.ndarray,
    d_out: np.ndarray,
    heading_out: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Nearest point on the segments within the window of each hint, as (segment, s, d, heading).

    The segments may hold several loops one after the other (a track set's, :class:`~racekit.tracks.atlas
    .TrackAtlas`): each segment's ``row_base`` and ``row_count`` say where its loop's rows start and how many there
    are, so the window wraps within the hint's loop; ``row_length`` is that loop's length. One track: 0, N, length.

    Args:
        px, py: (n,) points.
        hint: (n,) segment indices.
        table: (5, N) [x0, y0, dx, dy, 1/len^2] per centre segment.
        half: window half-width in segments.
        inside: (N, 2 half + 1) which offsets of the window are within its arc length.
        s_vertex, seg_len, heading: the track's arrays (``s_vertex``: the arc length of each segment's start within
            its loop).
        row_base, row_count, row_length: (N,) per segment, its loop's first row, number of rows and length.
        seg_out, s_out, d_out, heading_out: (n,) outputs, as in :class:`Projection`.
    """
    n_seg = table.shape[1]
    for i in range(px.shape[0]):
        h = hint[i] % n_seg
        base, count = row_base[h], row_count[h]
        first = h - base - half  # the window's first offset within the loop
        best = np.inf
        best_j, best_t, best_ex, best_ey = h, 0.0, 0.0, 0.0
        for k in range(2 * half + 1):
            if not inside[h, k]:
                continue
            j = base + (first + k) % count
            qx = px[i] - table[0, j]
            qy = py[i] - table[1, j]
            t = (qx * table[2, j] + qy * table[3, j]) * table[4, j]
            t = min(max(t, 0.0), 1.0)
            ex = qx - t * table[2, j]
            ey = qy - t * table[3, j]
            d2 = ex * ex + ey * ey
            if d2 < best:
                best, best_j, best_t, best_ex, best_ey = d2, j, t, ex, ey
        s = s_vertex[best_j] + best_t * seg_len[best_j]
        length = row_length[best_j]
        if s >= length:
            s -= length
        # The side is the sign of cross(segment, point - foot); the size is |point - foot|.
        cross = table[2, best_j] * best_ey - table[3, best_j] * best_ex
        seg_out[i] = best_j
        s_out[i] = s
        d_out[i] = math.copysign(math.sqrt(best), cross)
        heading_out[i] = heading[best_j]


@numba.njit(cache=True)
def contains(
    px: np.ndarray,
    py: np.ndarray,
    seg: np.ndarray,
    s_proj: np.ndarray,
    d: np.ndarray,
    s_vertex: np.ndarray,
    seg_len: np.ndarray,
    centre: np.ndarray,
    seg_dir: np.ndarray,
    edges: np.ndarray,
    neighbours: int,
    row_base: np.ndarray,
    row_count: np.ndarray,
    row_length: np.ndarray,
    out: np.ndarray,
    missed: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """On-road test along the ray from the centre-line foot through each point (see :meth:`Track.contains`).

    Args:
        edges: (2, 4, N) per side (0 left, 1 right) [x0, y0, bx, by] of each edge segment.
        row_base, row_count, row_length: per segment, its loop's rows and length (see :func:`project_hinted`).
        out: (n,) result.
        missed: (n,) set where no nearby edge segment was met (the caller falls back to interpolated widths).
    """
    for i in range(px.shape[0]):
        j = seg[i]
        base, count = row_base[j], row_count[j]
        ds = s_proj[i] - s_vertex[j]
        if ds < 0.0:
            ds += row_length[j]
        ds = min(ds, seg_len[j])
        dist = abs(d[i])
        missed[i] = False
        if dist <= 1e-12:
            out[i] = True
            continue
        rx = (px[i] - centre[j, 0] - seg_dir[j, 0] * ds) / max(dist, 1e-12)
        ry = (py[i] - centre[j, 1] - seg_dir[j, 1] * ds) / max(dist, 1e-12)
        side = 1 if d[i] < 0.0 else 0
        foot_x = px[i] - rx * dist
        foot_y = py[i] - ry * dist
        reach = np.inf
        for k in range(-neighbours, neighbours + 1):
            e = base + (j - base + k) % count
            ax = edges[side, 0, e] - foot_x
            ay = edges[side, 1, e] - foot_y
            bx = edges[side, 2, e]
            by = edges[side, 3, e]
            denom = rx * by - ry * bx
            if abs(denom) < 1e-15:
                continue
            mu = (ax * by - ay * bx) / denom
            lam = (ax * ry - ay * rx) / denom
            if lam >= 0.0 and lam <= 1.0 and mu > 0.0 and mu < reach:
                reach = mu
        if not math.isfinite(reach):
            missed[i] = True
        out[i] = dist <= reach


@numba.njit(cache=True)
def follow(
    px: np.ndarray,
    py: np.ndarray,
    yaw: np.ndarray,
    vx: np.ndarray,
    vy: np.ndarray,
    hint: np.ndarray,
    prev_s: np.ndarray,
    prev_distance: np.ndarray,
    table: np.ndarray,
    half: int,
    inside: np.ndarray,
    s_vertex: np.ndarray,
    seg_len: np.ndarray,
    heading: np.ndarray,
    row_base: np.ndarray,
    row_count: np.ndarray,
    row_length: np.ndarray,
    centre: np.ndarray,
    seg_dir: np.ndarray,
    edges: np.ndarray,
    neighbours: int,
    out: np.ndarray,
    seg_out: np.ndarray,
    on_out: np.ndarray,
    missed: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """One step of tracking N cars: hinted projection, on-road test, and the quantities every step needs.

    Args:
        px, py, yaw, vx, vy: (n,) pose and body-frame velocity.
        hint, prev_s, prev_distance: (n,) the previous step's segment, arc position and distance driven.
        out: (7, n) rows s, d, heading, heading error, speed along the centre line, speed, distance driven.
        seg_out, on_out, missed: (n,) segment, on road, on-road test fell back to interpolated widths.
    """
    project_hinted(
        px, py, hint, table, half, inside, s_vertex, seg_len, heading, row_base, row_count, row_length, seg_out,
        out[0], out[1], out[2],
    )  # fmt: skip
    contains(
        px, py, seg_out, out[0], out[1], s_vertex, seg_len, centre, seg_dir, edges, neighbours, row_base, row_count,
        row_length, on_out, missed,
    )  # fmt: skip
    for i in range(px.shape[0]):
        err: float = _wrap_angle(yaw[i] - out[2, i])
        out[3, i] = err
        # v . t_hat (thesis eq. 8): the body-frame velocity rotated by the heading error.
        out[4, i] = vx[i] * math.cos(err) - vy[i] * math.sin(err)
        out[5, i] = math.sqrt(vx[i] * vx[i] + vy[i] * vy[i])
        length = row_length[seg_out[i]]  # the car's loop (the hint kept it on it)
        ds = (out[0, i] - prev_s[i] + 0.5 * length) % length - 0.5 * length
        out[6, i] = prev_distance[i] + ds


@numba.njit(cache=True, parallel=True)
def follow_parallel(
    px: np.ndarray,
    py: np.ndarray,
    yaw: np.ndarray,
    vx: np.ndarray,
    vy: np.ndarray,
    hint: np.ndarray,
    prev_s: np.ndarray,
    prev_distance: np.ndarray,
    table: np.ndarray,
    half: int,
    inside: np.ndarray,
    s_vertex: np.ndarray,
    seg_len: np.ndarray,
    heading: np.ndarray,
    row_base: np.ndarray,
    row_count: np.ndarray,
    row_length: np.ndarray,
    centre: np.ndarray,
    seg_dir: np.ndarray,
    edges: np.ndarray,
    neighbours: int,
    out: np.ndarray,
    seg_out: np.ndarray,
    on_out: np.ndarray,
    missed: np.ndarray,
    chunks: int,
) -> None:  # pragma: no cover - compiled
    """:func:`follow` with the cars split into ``chunks`` contiguous chunks, one per thread (same per-car
    arithmetic)."""
    n = px.shape[0]
    size = (n + chunks - 1) // chunks
    for c in numba.prange(chunks):
        lo = c * size
        hi = min(lo + size, n)
        if lo < hi:
            follow(
                px[lo:hi], py[lo:hi], yaw[lo:hi], vx[lo:hi], vy[lo:hi], hint[lo:hi], prev_s[lo:hi],
                prev_distance[lo:hi], table, half, inside, s_vertex, seg_len, heading, row_base, row_count,
                row_length, centre, seg_dir, edges, neighbours, out[:, lo:hi], seg_out[lo:hi], on_out[lo:hi],
                missed[lo:hi],
            )  # fmt: skip


@numba.njit(cache=True)
def frame(
    s_in: np.ndarray,
    s_vertex: np.ndarray,
    seg_len: np.ndarray,
    centre: np.ndarray,
    seg_dir: np.ndarray,
    heading: np.ndarray,
    w_left: np.ndarray,
    w_right: np.ndarray,
    length: float,
    points: np.ndarray,
    heading_out: np.ndarray,
    left_out: np.ndarray,
    right_out: np.ndarray,
    seg_out: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """:meth:`Track.frame_at` in one loop: the segment holding each arc length (modulo the length; the last vertex
    at or before it, as ``searchsorted(side="right") - 1``), the point on it, its heading and the interpolated
    widths."""
    n_seg = centre.shape[0]
    for i in range(s_in.shape[0]):
        s = s_in[i] % length
        lo, hi = 0, s_vertex.shape[0]  # first vertex with s_vertex > s
        while lo < hi:
            mid = (lo + hi) // 2
            if s_vertex[mid] <= s:
                lo = mid + 1
            else:
                hi = mid
        j = min(max(lo - 1, 0), n_seg - 1)
        t = (s - s_vertex[j]) / seg_len[j]
        k = (j + 1) % n_seg
        points[i, 0] = centre[j, 0] + t * (seg_dir[j, 0] * seg_len[j])
        points[i, 1] = centre[j, 1] + t * (seg_dir[j, 1] * seg_len[j])
        heading_out[i] = heading[j]
        left_out[i] = w_left[j] + t * (w_left[k] - w_left[j])
        right_out[i] = w_right[j] + t * (w_right[k] - w_right[j])
        seg_out[i] = j


@numba.njit(cache=True)
def frame_members(
    s_in: np.ndarray,
    member: np.ndarray,
    vertex_base: np.ndarray,
    base: np.ndarray,
    count: np.ndarray,
    lengths: np.ndarray,
    s_vertex: np.ndarray,
    seg_len: np.ndarray,
    centre: np.ndarray,
    seg_dir: np.ndarray,
    heading: np.ndarray,
    w_left: np.ndarray,
    w_right: np.ndarray,
    points: np.ndarray,
    heading_out: np.ndarray,
    left_out: np.ndarray,
    right_out: np.ndarray,
    seg_out: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """:func:`frame` of each point on its own loop of an atlas (``member``: ``(n,)`` its loop), as :func:`frame` on
    that loop alone computes it; ``seg_out`` holds the atlas's rows.

    Args:
        vertex_base: ``(T,)`` where each loop's ``count + 1`` vertex arc lengths start in ``s_vertex``.
        base, count, lengths: ``(T,)`` each loop's first row, number of rows and length.
        s_vertex: every loop's vertex arc lengths (its closing length included), one loop after the other.
        seg_len, centre, seg_dir, heading, w_left, w_right: the atlas's rows.
    """
    for i in range(s_in.shape[0]):
        m = member[i]
        length, first, rows, v0 = lengths[m], base[m], count[m], vertex_base[m]
        s = s_in[i] % length
        lo, hi = 0, rows + 1  # first vertex of the loop with s_vertex > s
        while lo < hi:
            mid = (lo + hi) // 2
            if s_vertex[v0 + mid] <= s:
                lo = mid + 1
            else:
                hi = mid
        j = min(max(lo - 1, 0), rows - 1)
        t = (s - s_vertex[v0 + j]) / seg_len[first + j]
        r, k = first + j, first + (j + 1) % rows
        points[i, 0] = centre[r, 0] + t * (seg_dir[r, 0] * seg_len[r])
        points[i, 1] = centre[r, 1] + t * (seg_dir[r, 1] * seg_len[r])
        heading_out[i] = heading[r]
        left_out[i] = w_left[r] + t * (w_left[k] - w_left[r])
        right_out[i] = w_right[r] + t * (w_right[k] - w_right[r])
        seg_out[i] = r


@numba.njit(cache=True)
def follow_rows(
    rows: np.ndarray,
    px: np.ndarray,
    py: np.ndarray,
    yaw: np.ndarray,
    vx: np.ndarray,
    vy: np.ndarray,
    damage: np.ndarray,
    hint: np.ndarray,
    table: np.ndarray,
    half: int,
    inside: np.ndarray,
    s_vertex: np.ndarray,
    seg_len: np.ndarray,
    heading: np.ndarray,
    row_base: np.ndarray,
    row_count: np.ndarray,
    row_length: np.ndarray,
    centre: np.ndarray,
    seg_dir: np.ndarray,
    edges: np.ndarray,
    neighbours: int,
    snap_f: tuple[np.ndarray, ...],
    seg_out: np.ndarray,
    on_out: np.ndarray,
    missed: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """:func:`follow` for the cars ``rows`` of the full arrays, written to rows ``rows`` of a snapshot's arrays, at
    the start of an episode (distance 0).

    Args:
        rows: (k,) the cars.
        px, py, yaw, vx, vy, damage: (n,) the whole batch's state.
        hint: (k,) the cars' start segments.
        snap_f: the snapshot's (n,) x, y, yaw, speed, centreline speed, s, d, heading error, distance, damage.
        seg_out, on_out: the snapshot's (n,) segment and on-road arrays.
        missed: (k,) set where the on-road test fell back (see :func:`contains`).
    """
    k = rows.shape[0]
    gx, gy, gyaw, gvx, gvy = np.empty(k), np.empty(k), np.empty(k), np.empty(k), np.empty(k)
    for r in range(k):
        i = rows[r]
        gx[r], gy[r], gyaw[r], gvx[r], gvy[r] = px[i], py[i], yaw[i], vx[i], vy[i]
    zeros = np.zeros(k)
    out = np.empty((7, k))
    seg = np.empty(k, dtype=np.int64)
    on = np.empty(k, dtype=np.bool_)
    follow(
        gx, gy, gyaw, gvx, gvy, hint, zeros, zeros, table, half, inside, s_vertex, seg_len, heading, row_base,
        row_count, row_length, centre, seg_dir, edges, neighbours, out, seg, on, missed,
    )  # fmt: skip
    x_o, y_o, yaw_o, speed_o, cls_o, s_o, d_o, err_o, dist_o, damage_o = snap_f
    for r in range(k):
        i = rows[r]
        x_o[i], y_o[i], yaw_o[i], damage_o[i] = gx[r], gy[r], gyaw[r], damage[i]
        s_o[i], d_o[i], err_o[i], cls_o[i], speed_o[i] = out[0, r], out[1, r], out[3, r], out[4, r], out[5, r]
        dist_o[i] = 0.0
        seg_out[i] = seg[r]
        on_out[i] = on[r]
