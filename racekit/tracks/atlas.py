"""A track set's tracks side by side in one plane, as one set of arrays: :class:`TrackAtlas`.

A batch whose cars drive different tracks steps them all in one call, as a batch on one track: each track is moved
to a region of the plane of its own, so far from the others that no LiDAR ray or wall test of a car on one track can
reach another, and the tracks' segment arrays are concatenated. The projection kernels (:class:`~racekit.tracks
.track.Loops`) read, for each segment, where its own loop's rows start, how many there are and the loop's length,
so a car's hinted search, its wraps and its arc length stay on the loop it drives. The first track stays where it
is; an atlas of one track holds that track's own arrays (the same values), which is how a one-track run steps.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from racekit.tracks.track import Loops, Projection, Track, WindowArg, _Window

#: The gap between two tracks of an atlas beyond the farthest sensor reach, m (a car that leaves its road by less
#: than this still sees nothing of the next track).
MARGIN_M = 200.0
# The global search builds an (n, R) table; bigger batches are cut into pieces of about this many elements.
_GLOBAL_CHUNK = 1 << 20


class TrackAtlas(Loops):
    """Tracks laid out along +x, ``reach_m + MARGIN_M`` apart (bounding box to bounding box), as one geometry.

    Args:
        tracks: the tracks, in the set's order (member ``k`` is row block ``k``).
        reach_m: the farthest any sensor sees, m (the LiDARs' longest range; 0 without one).

    Attributes:
        tracks: the tracks as given.
        members: each track moved to its place (``tracks[0]`` itself first).
        offsets: ``(T, 2)`` how far each was moved, m.
        base, count: ``(T,)`` int64, each member's first row and number of rows in the concatenated arrays.
        lengths: ``(T,)`` each member's lap length, m.
        row_member: ``(R,)`` int64, the member of each row.
        edge_segments: ``(2R, 4)`` every member's edge segments (its left edge's, then its right edge's), placed.
        w_left, w_right: ``(R,)`` the road's widths at each row's vertex, m.
        has_elevation: some member has elevation.
    """

    def __init__(self, tracks: Sequence[Track], reach_m: float = 0.0) -> None:
        if not tracks:
            raise ValueError("an atlas needs at least one track")
        self.tracks = tuple(tracks)
        gap = float(reach_m) + MARGIN_M
        members, offsets, right = [], [], 0.0
        for k, track in enumerate(self.tracks):
            lo, hi = track.edge_segments[:, 0].min(), track.edge_segments[:, 0].max()
            dx = 0.0 if k == 0 else float(right + gap - lo)
            members.append(track.translated(dx, 0.0))
            offsets.append((dx, 0.0))
            right = float(hi + dx)
        self.members = tuple(members)
        self.offsets = np.array(offsets)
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
        self.edge_segments = np.concatenate([m.edge_segments for m in members])
        self.has_elevation = any(m.has_elevation for m in members)
        self._windows: dict[tuple[float | None, ...], _Window] = {}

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
        key = window_m if isinstance(window_m, tuple) else (window_m,) * self.size
        cached = self._windows.get(key)
        if cached is not None:
            return cached
        wins = [m._window(w) for m, w in zip(self.members, key, strict=True)]
        half = max(w.half for w in wins)
        inside = np.zeros((self.centre.shape[0], 2 * half + 1), dtype=np.bool_)
        for k, win in enumerate(wins):
            rows = slice(int(self.base[k]), int(self.base[k] + self.count[k]))
            inside[rows, half - win.half : half + win.half + 1] = win.inside
        table = _Window(half=half, inside=np.ascontiguousarray(inside))
        self._windows[key] = table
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

    def project(self, xy: np.ndarray, hint: np.ndarray | None = None, window_m: WindowArg = None) -> Projection:
        """:meth:`Track.project` over every member: without a hint, the nearest segment of any member (a car is
        nearest its own track: the tracks lie far apart); with one, the hinted search within the hint's member."""
        pts = np.asarray(xy, dtype=np.float64)
        if hint is not None:
            return self.project_xy(pts[:, 0], pts[:, 1], np.asarray(hint), window_m)
        n = len(pts)
        seg, t, ex, ey = np.empty(n, dtype=np.intp), np.empty(n), np.empty(n), np.empty(n)
        step = max(1, _GLOBAL_CHUNK // len(self.centre))
        tables = self._table[:, None, :]
        for lo in range(0, n, step):
            chunk = pts[lo : lo + step]
            k, tk, exk, eyk = Track._nearest(chunk[:, 0:1], chunk[:, 1:2], tables)
            seg[lo : lo + step], t[lo : lo + step], ex[lo : lo + step], ey[lo : lo + step] = k, tk, exk, eyk
        s = self._s_start[seg] + t * self.seg_len[seg]
        length = self._row_length[seg]
        s = np.where(s >= length, s - length, s)
        seg_dir = self.seg_dir[seg]
        cross = seg_dir[:, 0] * ey - seg_dir[:, 1] * ex
        d = np.copysign(np.hypot(ex, ey), cross)
        return Projection(s=s, d=d, index=seg, heading=self.heading[seg])

    def contains(self, xy: np.ndarray, projection: Projection | None = None) -> np.ndarray:
        """:meth:`Track.contains` over every member."""
        pts = np.asarray(xy, dtype=np.float64)
        proj = self.project(pts) if projection is None else projection
        return self.contains_xy(pts[:, 0], pts[:, 1], proj)
