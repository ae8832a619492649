"""A track set's tracks as one set of arrays: :class:`TrackAtlas`.

A batch whose cars drive different tracks steps them all in one call, as a batch on one track: the tracks' segment
arrays are concatenated, and the projection kernels (:class:`~racekit.tracks.track.Loops`) read, for each segment,
where its own loop's rows start, how many there are and the loop's length, so a car's hinted search, its on-road
test, its wraps and its arc length stay on the loop it drives. Every track keeps its own coordinates (they overlap
in the plane): a car is measured exactly as on its track alone, and what would see another track (the LiDAR) casts
against its own track's grid (:class:`~racekit.sensors.lidar.GridSet`). An atlas of one track holds that track's
own arrays (the same values): that is how a one-track run steps.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from racekit.tracks import _kernels
from racekit.tracks.track import Loops, Projection, Track, WindowArg, _Window

# The global search builds an (n, R) table; bigger batches are cut into pieces of about this many elements.
_GLOBAL_CHUNK = 1 << 20


class TrackAtlas(Loops):
    """Tracks as one geometry: their segment rows one after the other, each row knowing its own track.

    Args:
        tracks: the tracks, in the set's order (member ``k`` is row block ``k``).

    Attributes:
        tracks, members: the tracks as given (the same; ``members`` names them as the atlas's).
        base, count: ``(T,)`` int64, each member's first row and number of rows in the concatenated arrays.
        lengths: ``(T,)`` each member's lap length, m.
        row_member: ``(R,)`` int64, the member of each row.
        w_left, w_right: ``(R,)`` the road's widths at each row's vertex, m.
        has_elevation: some member has elevation.
    """

    def __init__(self, tracks: Sequence[Track]) -> None:
        if not tracks:
            raise ValueError("an atlas needs at least one track")
        self.tracks = tuple(tracks)
        members = self.tracks
        self.members = members
        counts = np.array([len(m.centre) for m in members], dtype=np.int64)
        self.count = counts
        self.base = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
        self.lengths = np.array([m.length for m in members])
        self.row_member = np.repeat(np.arange(len(members), dtype=np.int64), counts)
        self._row_base = self.base[self.row_member]
        self._row_count = counts[self.row_member]
        self._row_length = self.lengths[self.row_member]
        self.centre = np.concatenate([m.centre for m in members])
        self.seg_len = np.concatenate([m.seg_len for m in members])
        self.seg_dir = np.concatenate([m.seg_dir for m in members])
        self.heading = np.concatenate([m.heading for m in members])
        self.w_left = np.concatenate([m.w_left for m in members])
        self.w_right = np.concatenate([m.w_right for m in members])
        self._s_start = np.concatenate([m.s[:-1] for m in members])
        self._table = np.ascontiguousarray(np.concatenate([m._table for m in members], axis=1))
        self._edge_table = np.ascontiguousarray(np.concatenate([m._edge_table for m in members], axis=2))
        self.has_elevation = any(m.has_elevation for m in members)
        # Each member's vertex arc lengths with its closing length (count + 1 each), for frame_at's search.
        self._s_vertices = np.concatenate([m.s for m in members])
        self._vertex_base = (self.base + np.arange(len(members))).astype(np.int64)
        self._windows: dict[WindowArg, _Window] = {}

    @property
    def size(self) -> int:
        """The number of tracks."""
        return len(self.members)

    def _window(self, window_m: WindowArg) -> _Window:
        """The members' search windows in one table: the widest member's half-width, each member's own offsets
        where they fall inside it (the rest marked outside), so every member is searched exactly as alone.

        Args:
            window_m: one half-width for every member, or one per member, m (None: 5 % of each lap).
        """
        cached = self._windows.get(window_m)  # the hot path: the env's own window, every step
        if cached is not None:
            return cached
        key = window_m if isinstance(window_m, tuple) else (window_m,) * self.size
        if self.size == 1:  # one track: its own table
            table = self._windows[window_m] = self.members[0]._window(key[0])
            return table
        wins = [m._window(w) for m, w in zip(self.members, key, strict=True)]
        half = max(w.half for w in wins)
        inside = np.zeros((self.centre.shape[0], 2 * half + 1), dtype=np.bool_)
        for k, win in enumerate(wins):
            rows = slice(int(self.base[k]), int(self.base[k] + self.count[k]))
            inside[rows, half - win.half : half + win.half + 1] = win.inside
        table = _Window(half=half, inside=np.ascontiguousarray(inside))
        self._windows[window_m] = table
        return table

    def _width_fallback(
        self, s: np.ndarray, d: np.ndarray, on_road: np.ndarray, missed: np.ndarray, seg: np.ndarray
    ) -> None:
        """:meth:`Track._width_fallback` with each missed point judged on its own member's widths."""
        if not np.count_nonzero(missed):
            return
        where = np.flatnonzero(missed)
        owner = self.row_member[np.asarray(seg)[where]]
        for k in np.unique(owner):
            rows = where[owner == k]
            w_left, w_right = self.members[int(k)].widths_at(s[rows])
            on_road[rows] = np.abs(d[rows]) <= np.where(d[rows] >= 0.0, w_left, w_right)

    def project(
        self,
        xy: np.ndarray,
        hint: np.ndarray | None = None,
        window_m: WindowArg = None,
        members: np.ndarray | None = None,
    ) -> Projection:
        """:meth:`Track.project` over the atlas: with a hint, the hinted search within the hint's member; without
        one, the nearest segment of each point's member (``members``, ``(n,)``; None: of any member, right for an
        atlas of one only, since the tracks overlap in the plane)."""
        pts = np.asarray(xy, dtype=np.float64)
        if hint is not None:
            return self.project_xy(pts[:, 0], pts[:, 1], np.asarray(hint), window_m)
        n = len(pts)
        seg, t, ex, ey = np.empty(n, dtype=np.intp), np.empty(n), np.empty(n), np.empty(n)
        owners = np.zeros(n, dtype=np.int64) if members is None else np.asarray(members, dtype=np.int64)
        groups: list[tuple[np.ndarray | slice, slice]] = [(slice(None), slice(None))] if members is None else []
        for k in range(self.size if members is not None else 0):
            on = np.flatnonzero(owners == k)
            if on.size:
                groups.append((on, slice(int(self.base[k]), int(self.base[k] + self.count[k]))))
        for rows, block in groups:
            sub, tables = pts[rows], self._table[:, None, block]
            first = 0 if block.start is None else block.start
            step = max(1, _GLOBAL_CHUNK // tables.shape[2])
            got = [Track._nearest(sub[lo : lo + step, 0:1], sub[lo : lo + step, 1:2], tables)
                   for lo in range(0, len(sub), step)]  # fmt: skip
            if got:
                k_, t_, ex_, ey_ = (np.concatenate(parts) for parts in zip(*got, strict=True))
                seg[rows], t[rows], ex[rows], ey[rows] = k_ + first, t_, ex_, ey_
        s = self._s_start[seg] + t * self.seg_len[seg]
        length = self._row_length[seg]
        s = np.where(s >= length, s - length, s)
        seg_dir = self.seg_dir[seg]
        cross = seg_dir[:, 0] * ey - seg_dir[:, 1] * ex
        d = np.copysign(np.hypot(ex, ey), cross)
        return Projection(s=s, d=d, index=seg, heading=self.heading[seg])

    def frame_at(
        self, s: np.ndarray, members: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`Track.frame_at` of each arc length on its own member (``members``: ``(n,)``), in one compiled call;
        the segments are the atlas's rows."""
        arc = np.ascontiguousarray(s, dtype=np.float64).reshape(-1)
        n = arc.shape[0]
        points, heading, w_left, w_right = np.empty((n, 2)), np.empty(n), np.empty(n), np.empty(n)
        seg = np.empty(n, dtype=np.int64)
        _kernels.frame_members(
            arc, np.ascontiguousarray(members, dtype=np.int64), self._vertex_base, self.base, self.count,
            self.lengths, self._s_vertices, self.seg_len, self.centre, self.seg_dir, self.heading, self.w_left,
            self.w_right, points, heading, w_left, w_right, seg,
        )  # fmt: skip
        return points, heading, w_left, w_right, seg

    def contains(self, xy: np.ndarray, projection: Projection | None = None) -> np.ndarray:
        """:meth:`Track.contains` over every member."""
        pts = np.asarray(xy, dtype=np.float64)
        proj = self.project(pts) if projection is None else projection
        return self.contains_xy(pts[:, 0], pts[:, 1], proj)
