"""Which shipped tracks are one layout: the unit a train/test split of tracks must keep on one side.

Many DeepRacer routes come in variants of one road: ``_cw``/``_ccw`` (the same loop driven the other way), the
plain route beside them, ``_mirrored``, and re-releases under another name (``reinvent_carpet``, ``_concrete``,
``_wood`` are ``reinvent2018`` on three floors; ``reinvent2024_champ`` is ``2022_summit_speedway_ccw``). A policy
trained on one variant has seen the test track's bends, so a split that put them on two sides would not test
unseen tracks. Two tracks are one layout here when any of these holds (and layouts are the connected groups):

- their names have one stem once ``_cw``, ``_ccw``, ``_open``, ``_pro`` and ``_mirrored`` are taken off
  (``_open`` and ``_pro`` of one month are different roads, but one venue's: kept together, to be safe);
- they are in one of :data:`FAMILIES` (names that say they are one venue: ``singapore``, ``singapore_f1``, ...);
- their shapes match (:func:`shape_similarity` at least :data:`SAME_SHAPE`, lengths within 10 %): the check that
  finds re-releases whatever their names.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence

import numpy as np

from racekit.tracks.track import Track

#: Suffixes of one layout's variants.
_VARIANT = re.compile(r"_(cw|ccw|open|pro|mirrored)$")

#: Tracks whose names say they are one venue (with :func:`stem`'s variants of each), beside what the shape finds.
FAMILIES: tuple[tuple[str, ...], ...] = (
    ("reinvent2018", "reinvent2018_2020", "reinvent_carpet", "reinvent_concrete", "reinvent_wood", "reinvent2019_wide"),
    ("reinvent2019", "reinvent2019_track"),
    ("2022_summit_speedway", "2022_summit_speedway_mini", "summit_speedway2022", "reinvent2024_champ",
     "2024_reinvent_champ"),
    ("2022_reinvent_champ", "reinvent2022_champ"),
    ("singapore", "singapore_building", "singapore_f1"),
    ("monaco", "monaco_building"),
    ("spain_track", "spain_track_f1"),
)  # fmt: skip

#: :func:`shape_similarity` at or above which two tracks of about one length are one layout.
SAME_SHAPE = 0.95

#: Points of normalised arc length a curvature profile is compared on.
_PROFILE_POINTS = 256


def stem(name: str) -> str:
    """A track option's name without its variant suffixes (``2022_april_pro_ccw`` -> ``2022_april``)."""
    previous = None
    while previous != name:
        previous, name = name, _VARIANT.sub("", name)
    return name


def curvature_profile(track: Track) -> np.ndarray:
    """``|curvature| x length`` (dimensionless, so a scaled copy matches) on :data:`_PROFILE_POINTS` points of
    normalised arc length, smoothed over 11 vertices (a re-sampled copy of a route matches its original)."""
    k = np.asarray(track.curvature, dtype=np.float64)
    pad = min(5, len(k) - 1)
    smooth = np.convolve(np.concatenate([k[-pad:], k, k[:pad]]), np.ones(2 * pad + 1) / (2 * pad + 1), mode="same")
    smooth = smooth[pad : len(smooth) - pad]
    u = np.linspace(0.0, track.length, _PROFILE_POINTS, endpoint=False)
    return np.abs(np.interp(u, track.s[:-1], smooth)) * track.length


def shape_similarity(a: np.ndarray, b: np.ndarray) -> float:
    """The best normalised cross-correlation of two :func:`curvature_profile` s over every start point, either way
    round: 1.0 for one loop started elsewhere, driven the other way or mirrored."""
    best = -1.0
    da = a - a.mean()
    for q in (b, b[::-1]):
        dq = q - q.mean()
        norm = float(np.linalg.norm(da) * np.linalg.norm(dq)) or 1e-12
        cc = np.fft.irfft(np.fft.rfft(da) * np.conj(np.fft.rfft(dq)), n=len(a)) / norm
        best = max(best, float(cc.max()))
    return best


def layouts(tracks: Mapping[str, Track]) -> list[list[str]]:
    """The shipped tracks grouped into layouts (see the module's docstring), each group sorted, groups sorted by
    their first name.

    Args:
        tracks: track option name -> the built track.
    """
    names = sorted(tracks)
    parent = {n: n for n in names}

    def root(n: str) -> str:
        while parent[n] != n:
            parent[n] = parent[parent[n]]
            n = parent[n]
        return n

    def join(a: str, b: str) -> None:
        parent[root(a)] = root(b)

    family_of = {member: i for i, family in enumerate(FAMILIES) for member in family}
    key = {n: (f"family{family_of[stem(n)]}" if stem(n) in family_of else stem(n)) for n in names}
    first: dict[str, str] = {}
    for n in names:
        join(n, first.setdefault(key[n], n))
    profiles = {n: curvature_profile(tracks[n]) for n in names}
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            close = 0.9 <= tracks[a].length / tracks[b].length <= 1.1
            if close and root(a) != root(b) and shape_similarity(profiles[a], profiles[b]) >= SAME_SHAPE:
                join(a, b)
    groups: dict[str, list[str]] = {}
    for n in names:
        groups.setdefault(root(n), []).append(n)
    return sorted((sorted(g) for g in groups.values()), key=lambda g: g[0])


def layout_of(groups: Sequence[Sequence[str]]) -> dict[str, int]:
    """Track name -> the index of its layout in ``groups``."""
    return {name: i for i, group in enumerate(groups) for name in group}
