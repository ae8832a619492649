"""Repairs of DeepRacer route files that DeepRacer's loader accepts but a racekit road cannot be built from.

DeepRacer builds its road from a route's rows as they are (``track_data.py``: it checks the shape and that the values
are finite, nothing else), so a file whose borders are swapped, cross the centre line, pinch to nothing or cross
each other still loads there. racekit needs a valid road polygon (the on-road test, the LiDAR and the limit solver
read it), so :func:`repair_route` mends such rows and says what it changed; the loader turns that into a
:class:`RouteRepairWarning` naming the file. Each repair keeps every row the file has (waypoint indices stay valid)
and moves as little as it can.

:func:`drop_repeated_rows` is DeepRacer's own ``_sanitize_waypoints`` (today's simulator): consecutive rows with the
same centre point are dropped, the closing row is kept.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from racekit.tracks.track import folded_segments, geometry_rows, menger_curvature, signed_area, vertex_normals

# DeepRacer's tolerance for a repeated centre point (track_data.py _sanitize_waypoints), m.
_REPEAT_EPS = 1e-9
# An edge point closer to the centre line than this share of the route's median half-width is a pinch.
_PINCH_SHARE = 0.05
# A rebuilt edge point keeps at most this share of the local bend radius on the inside of the bend.
_RADIUS_SHARE = 0.9
# Crossing repairs: rows each side of the crossing rebuilt per attempt, and attempts before giving up.
_CROSS_HALF_WINDOW = 2
_CROSS_ATTEMPTS = 12


class RouteRepairWarning(UserWarning):
    """A DeepRacer route file was repaired on load (the message names the file and what was changed)."""


def drop_repeated_rows(data: np.ndarray) -> tuple[np.ndarray, list[int]]:
    """DeepRacer's ``_sanitize_waypoints``: drop each row whose centre point repeats the previous row's.

    On a loop (first row equal to the last) the closing row is kept, as the simulator keeps it.

    Args:
        data: (K, 6) route rows.

    Returns:
        The kept rows and the indices of the dropped ones.
    """
    loop = len(data) > 2 and bool(np.all(data[0] == data[-1]))
    core = data[:-1] if loop else data
    keep = np.ones(len(core), dtype=bool)
    keep[1:] = np.linalg.norm(np.diff(core[:, 0:2], axis=0), axis=1) > _REPEAT_EPS
    kept = np.vstack([core[keep], data[-1:]]) if loop else core[keep]
    return kept, [int(i) for i in np.flatnonzero(~keep)]


def _rows(indices: list[int] | np.ndarray) -> str:
    """'rows 3, 4, 9' (at most eight named)."""
    items = [int(i) for i in indices]
    shown = ", ".join(str(i) for i in items[:8]) + (f" and {len(items) - 8} more" if len(items) > 8 else "")
    return f"row{'s' if len(items) > 1 else ''} {shown}"


def close_open_route(data: np.ndarray) -> tuple[np.ndarray, str]:
    """Close an open route (first row not equal to the last) into a loop that starts with the file's rows.

    DeepRacer drives an open route as a line whose lap ends at the last row; racekit's roads are loops. The loop is
    the route, a U-turn to the left at its end, the route driven back beside it, and a U-turn back to the start:
    the U-turns' centre radius is the road's width at that end, so the two legs are two widths apart. The file's rows
    come first, unchanged, so their waypoint indices stay valid; the borders of the added rows are the end rows'
    half-widths either side of the new centre line. A lap is the whole loop.

    Args:
        data: (K, 6) open route rows, DeepRacer's inner border on the left (as DeepRacer takes it for a line).

    Returns:
        The (M, 6) closed rows and a note of what was added.
    """
    centre = data[:, 0:2]
    keep_list = [0]
    for row in range(1, len(centre)):  # repeated points make no segment
        if np.linalg.norm(centre[row] - centre[keep_list[-1]]) > _REPEAT_EPS:
            keep_list.append(row)
    keep = np.asarray(keep_list)
    line = centre[keep]
    seg = np.diff(line, axis=0)
    step = float(np.median(np.linalg.norm(seg, axis=1)))
    tangents = seg / np.linalg.norm(seg, axis=1, keepdims=True)
    # Left normals at the line's vertices (end vertices: their one segment's).
    t_vert = np.vstack([tangents[:1], tangents[:-1] + tangents[1:], tangents[-1:]])
    t_vert /= np.linalg.norm(t_vert, axis=1, keepdims=True)
    n_vert = np.stack([-t_vert[:, 1], t_vert[:, 0]], axis=1)
    half_left = np.linalg.norm(data[keep, 2:4] - line, axis=1)
    half_right = np.linalg.norm(data[keep, 4:6] - line, axis=1)

    def u_turn(start: np.ndarray, t: np.ndarray, n: np.ndarray, radius: float) -> np.ndarray:
        """Points strictly inside a left U-turn from ``start`` heading ``t``, ending 2 radius to the left."""
        count = max(4, math.ceil(math.pi * radius / step))
        phi = np.linspace(0.0, math.pi, count + 1)[1:-1, None]
        return start + radius * n * (1.0 - np.cos(phi)) + radius * t * np.sin(phi)

    r_end = float(half_left[-1] + half_right[-1])
    r_start = float(half_left[0] + half_right[0])
    turn_end = u_turn(line[-1], t_vert[-1], n_vert[-1], r_end)
    back = (line + 2.0 * r_end * n_vert)[::-1]
    # The return leg is 2 r_end from the route; the U-turn at the start closes the gap at 2 r_start too when the
    # widths differ, so it runs from the return leg's first point back to the start.
    turn_start = u_turn(back[-1], -t_vert[0], -n_vert[0], 0.5 * float(np.linalg.norm(back[-1] - line[0])))
    added = np.vstack([turn_end, back, turn_start])
    loop = np.vstack([centre, added])
    normals = vertex_normals(np.vstack([line, added]))[len(line) :]
    left_w = np.concatenate(
        [np.full(len(turn_end), half_left[-1]), half_left[::-1], np.full(len(turn_start), r_start / 2)]
    )
    right_w = np.concatenate(
        [np.full(len(turn_end), half_right[-1]), half_right[::-1], np.full(len(turn_start), r_start / 2)]
    )
    rows = np.hstack([added, added + normals * left_w[:, None], added - normals * right_w[:, None]])
    closed = np.vstack([data, rows, data[:1]])
    note = (
        f"an open route (its first and last rows differ): racekit drives loops, so it was closed with a return leg "
        f"(rows {len(data)}-{len(loop)} added: a U-turn of radius {r_end:.2f} m at the end, the route back "
        f"{2 * r_end:.2f} m to its left, a U-turn to the start); a lap is the whole loop, "
        f"{_loop_length(closed):.2f} m, where DeepRacer's lap ends at the last row"
    )
    return closed, note


def _loop_length(rows: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(rows[:, 0:2], axis=0), axis=1)))


def _geometry_normals(centre: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(rows, normals, curvature)``: the rows the Track keeps, and each file row's left normal and curvature (a
    dropped row takes the kept row before it)."""
    rows = geometry_rows(centre)
    owner = np.clip(np.searchsorted(rows, np.arange(len(centre)), side="right") - 1, 0, len(rows) - 1)
    normals = vertex_normals(centre[rows])
    kappa = menger_curvature(centre[rows])
    return rows, normals[owner], kappa[owner]


def _lateral(centre: np.ndarray, edge: np.ndarray, normals: np.ndarray, sign: float) -> np.ndarray:
    return np.asarray(sign * np.sum((edge - centre) * normals, axis=1))


def _rebuild(
    centre: np.ndarray, normals: np.ndarray, kappa: np.ndarray, width: np.ndarray, sign: float, rows: np.ndarray
) -> np.ndarray:
    """Edge points at ``rows``: the centre point plus ``width`` along the normal, capped on the inside of a bend."""
    w = width[rows].copy()
    inside = sign * kappa[rows] > 0.0  # the bend turns towards this side
    cap = _RADIUS_SHARE / np.maximum(np.abs(kappa[rows]), 1e-12)
    w = np.where(inside, np.minimum(w, cap), w)
    return np.asarray(centre[rows] + sign * normals[rows] * w[:, None])


def _fill(width: np.ndarray, good: np.ndarray) -> np.ndarray:
    """Widths at the bad rows interpolated (around the loop) from the good rows either side."""
    idx = np.arange(len(width))
    return np.asarray(np.interp(idx, idx[good], width[good], period=len(width)))


def repair_route(data: np.ndarray) -> tuple[np.ndarray, list[str]]:
    """Mend a closed route's borders so that they make a valid road around its centre line.

    In turn: inner and outer columns swapped for the whole file (the inner border outside the loop) are swapped
    back; border points on the wrong side of the centre line or on it (a pinch) are moved out to the width of the
    rows either side; where the borders still cross (themselves or each other), the border points around the
    crossing are rebuilt from the centre line at their own widths, kept inside the bend radius; last, a border that
    runs backwards against the centre line (a road wider than the bend's radius on its inside folds over itself
    inside a valid polygon) is rebuilt the same way there. Rows that need no
    repair are left exactly as they are.

    Args:
        data: (K, 6) closed route rows (first row equal to the last).

    Returns:
        The repaired rows (the same shape) and one note per kind of change (empty: nothing was changed).
    """
    data = data.copy()
    notes: list[str] = []
    centre = data[:, 0:2]
    ccw = signed_area(centre[:-1]) > 0.0
    rows, normals, kappa = _geometry_normals(centre[:-1])
    # Columns of the border on the left of the driving direction, and on the right.
    left_col, right_col = (slice(2, 4), slice(4, 6)) if ccw else (slice(4, 6), slice(2, 4))
    body = data[:-1]
    lat_left = _lateral(body[:, 0:2], body[:, left_col], normals, 1.0)
    lat_right = _lateral(body[:, 0:2], body[:, right_col], normals, -1.0)
    if np.median(lat_left) < 0.0 and np.median(lat_right) < 0.0:
        body[:, 2:6] = body[:, [4, 5, 2, 3]]
        lat_left, lat_right = -lat_right, -lat_left
        notes.append("the inner and outer border columns were swapped (the inner border ran outside the loop): swapped")
    for col, lateral, sign, side in ((left_col, lat_left, 1.0, "left"), (right_col, lat_right, -1.0, "right")):
        floor = _PINCH_SHARE * float(np.median(np.abs(lateral)))
        bad = lateral <= floor
        if bad.any() and not bad.all():
            width = _fill(np.abs(lateral), ~bad)
            fix = np.flatnonzero(bad)
            body[fix, col] = _rebuild(body[:, 0:2], normals, kappa, width, sign, fix)
            name = "inner" if (col == slice(2, 4)) else "outer"
            notes.append(
                f"{name} border ({side} of the centre line) {_rows(fix)}: on the centre line or across it; moved out "
                "to the width of the rows either side"
            )
    crossing = _mend_crossings(body, normals, kappa, left_col, right_col, rows)
    if crossing:
        notes.append(crossing)
    # Last: a fold inside a valid polygon is what the crossing repair cannot see.
    folds = _mend_folds(body, normals, kappa, left_col, right_col, rows)
    if folds:
        notes.append(folds)
    data[:-1] = body
    data[-1] = data[0]
    return data, notes


def _mend_folds(
    body: np.ndarray,
    normals: np.ndarray,
    kappa: np.ndarray,
    left_col: slice,
    right_col: slice,
    rows: np.ndarray,
) -> str | None:
    """Rebuild the border points of each segment where a border runs backwards against the centre line (a border
    farther out than the bend's centre, on the inside of the bend), inside the bend radius; a note, or None."""
    moved: dict[str, set[int]] = {}
    for col, sign in ((left_col, 1.0), (right_col, -1.0)):
        for _ in range(_CROSS_ATTEMPTS):
            folds = folded_segments(body[rows, 0:2], body[rows, col])
            if not folds.size:
                break
            fix = np.unique(np.concatenate([rows[folds], rows[(folds + 1) % len(rows)]]))
            lateral = np.abs(_lateral(body[:, 0:2], body[:, col], normals, sign))
            body[fix, col] = _rebuild(body[:, 0:2], normals, kappa, lateral, sign, fix)
            moved.setdefault("inner" if col == slice(2, 4) else "outer", set()).update(int(r) for r in fix)
    if not moved:
        return None
    where = " and ".join(f"{name} border {_rows(sorted(found))}" for name, found in sorted(moved.items()))
    return (
        f"{where} ran backwards against the centre line (the road was wider than the bend's radius there and "
        "folded over itself); rebuilt from the centre line inside the bend radius"
    )


def _road(body: np.ndarray, rows: np.ndarray) -> shapely.Polygon:
    """DeepRacer's road polygon, ``Polygon(outer, [inner])``, over the rows the Track keeps."""
    return shapely.Polygon(body[rows, 4:6], [body[rows, 2:4]])


def _mend_crossings(
    body: np.ndarray,
    normals: np.ndarray,
    kappa: np.ndarray,
    left_col: slice,
    right_col: slice,
    rows: np.ndarray,
) -> str | None:
    """Rebuild border points around each place the road polygon is invalid; a note of the rows moved, or None."""
    moved: dict[str, set[int]] = {}
    for _ in range(_CROSS_ATTEMPTS):
        road = _road(body, rows)
        if road.is_valid:
            break
        spot = np.asarray(_location(shapely.is_valid_reason(road)))
        if not np.isfinite(spot).all():
            break
        sides = ((left_col, 1.0), (right_col, -1.0))
        gaps = [float(np.min(np.linalg.norm(body[rows, col] - spot, axis=1))) for col, _ in sides]
        for (col, sign), gap in zip(sides, gaps, strict=True):
            if gap > 1.5 * min(gaps) + 1e-9:  # the crossing is the other border's
                continue
            edge = body[rows, col]
            near = int(np.argmin(np.linalg.norm(edge - spot, axis=1)))
            window = rows[np.arange(near - _CROSS_HALF_WINDOW, near + _CROSS_HALF_WINDOW + 1) % len(rows)]
            lateral = np.abs(_lateral(body[:, 0:2], body[:, col], normals, sign))
            body[window, col] = _rebuild(body[:, 0:2], normals, kappa, lateral, sign, window)
            moved.setdefault("inner" if col == slice(2, 4) else "outer", set()).update(int(r) for r in window)
    if not moved:
        return None
    where = " and ".join(f"{name} border {_rows(sorted(found))}" for name, found in sorted(moved.items()))
    return f"the borders crossed; {where} rebuilt from the centre line at their own widths, inside the bend radius"


def _location(reason: str) -> tuple[float, float]:
    """The point in shapely's 'Self-intersection[x y]' (NaN when the reason names none)."""
    try:
        inside = reason.split("[", 1)[1].split("]", 1)[0].split()
        return float(inside[0]), float(inside[1])
    except (IndexError, ValueError):
        return math.nan, math.nan
