"""Track files that loaded and trained although they make no road: every point repeated, a road wider than its
bend's radius (the inside edge folds over itself, inside a valid polygon), coordinates of 1e12 m. A TUM file (or a
track built from numbers) is refused with a message naming the file and row; a DeepRacer route, which DeepRacer's
own loader takes, is repaired with a warning saying what changed."""

from __future__ import annotations

import importlib.resources
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from racekit.core.errors import TrackError
from racekit.tracks import Track, deepracer_route, load_track_file
from racekit.tracks.repair import RouteRepairWarning
from racekit.tracks.track import folded_segments

DATA = importlib.resources.files("racekit.tracks").joinpath("data")
TUM_HEADER = "x_m,y_m,w_tr_right_m,w_tr_left_m"


def _norisring() -> np.ndarray:
    return np.loadtxt(Path(str(DATA.joinpath("tumftm", "Norisring.csv"))), delimiter=",", comments="#")


def _reinvent() -> np.ndarray:
    return np.load(Path(str(DATA.joinpath("deepracer", "reinvent_base.npy"))))


def _write_tum(path: Path, rows: np.ndarray) -> Path:
    np.savetxt(path, rows, delimiter=",", header=TUM_HEADER, fmt="%.6f")
    return path


def _circle(radius: float, n: int = 80) -> tuple[np.ndarray, np.ndarray]:
    """A counter-clockwise circle's points and their left (inward) normals."""
    angle = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    points = radius * np.stack([np.cos(angle), np.sin(angle)], axis=1)
    return points, -points / radius


def test_a_road_wider_than_its_bend_is_refused(tmp_path: Path) -> None:
    """A 30 m circle 40 m wide on its inside: the inside edge is a 10 m circle beyond the centre, running the other
    way: the road polygon is valid, the road is not."""
    points, _ = _circle(30.0)
    rows = np.column_stack([points, np.full(80, 5.0), np.full(80, 40.0)])  # right 5 m, left (inside) 40 m
    with pytest.raises(TrackError, match=r"^.*wide\.csv: the left edge runs backwards from row 0 to row 1 .*40 m "
                                         r"wide on that side, more than the bend's radius of about 30 m"):  # fmt: skip
        load_track_file(_write_tum(tmp_path / "wide.csv", rows))
    with pytest.raises(TrackError, match=r"the left edge runs backwards .* \(80 segments of 80\)"):
        Track("wide", points, w_left=40.0, w_right=5.0)
    assert Track("fine", points, w_left=25.0, w_right=5.0).polygon.is_valid  # inside the radius: a road


def test_a_deepracer_route_wider_than_its_bend_is_repaired(tmp_path: Path) -> None:
    points, inward = _circle(3.0)
    rows = np.column_stack([points, points + 4.0 * inward, points - 0.5 * inward])  # inner border 1 m past the centre
    rows = np.vstack([rows, rows[:1]])
    np.save(tmp_path / "wide.npy", rows)
    note = r"wide\.npy: repaired on load: inner border rows 0, 1, .* ran backwards .*wider than the bend's radius"
    with pytest.warns(RouteRepairWarning, match=note):
        track = load_track_file(tmp_path / "wide.npy")
    assert folded_segments(track.centre, track.left_edge).size == 0
    assert track.w_left == pytest.approx(np.full(80, 0.9 * 3.0), rel=0.01)  # rebuilt at 0.9 of the radius
    np.testing.assert_array_equal(track.right_edge, rows[:-1, 4:6])  # the outer border is the file's
    assert track.polygon.is_valid


def test_a_tum_file_with_every_point_twice_is_refused(tmp_path: Path) -> None:
    rows = np.repeat(_norisring(), 2, axis=0)
    with pytest.raises(TrackError, match=r"twice\.csv: row 1 \(line 3\), row 3 \(line 5\), row 5 \(line 7\) and "
                                         r"\d+ more repeat the previous row's point"):  # fmt: skip
        load_track_file(_write_tum(tmp_path / "twice.csv", rows))


def test_a_tum_file_with_the_lap_listed_twice_is_refused(tmp_path: Path) -> None:
    rows = np.vstack([_norisring(), _norisring()])
    with pytest.raises(TrackError, match=r"lap_twice\.csv: "):
        load_track_file(_write_tum(tmp_path / "lap_twice.csv", rows))


@pytest.mark.parametrize("dedupe", [False, True])
def test_a_deepracer_route_with_every_row_twice_warns_and_keeps_the_road(tmp_path: Path, dedupe: bool) -> None:
    raw = _reinvent()
    rows = np.vstack([np.repeat(raw[:-1], 2, axis=0), raw[-1:]])
    np.save(tmp_path / "twice.npy", rows)
    kept = "dropped, as DeepRacer's simulator does" if dedupe else "the road uses each point once"
    with pytest.warns(RouteRepairWarning, match=rf"twice\.npy: repaired on load: 118 of 237 rows repeat .*{kept}"):
        track = load_track_file(tmp_path / "twice.npy", dedupe=dedupe)
    good = deepracer_route("reinvent_base")
    assert track.length == pytest.approx(good.length, rel=1e-12)
    np.testing.assert_array_equal(track.centre, good.centre)
    assert len(track.waypoints_raw) == (119 if dedupe else 237)


def test_the_shipped_route_with_one_repeat_loads_without_a_warning() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error", RouteRepairWarning)
        assert len(deepracer_route("reInvent2019_track").centre) == 153  # rows 38 and 39 are one point


@pytest.mark.parametrize("offset", [1e12, 2e7])
def test_coordinates_beyond_10000_km_are_refused(tmp_path: Path, offset: float) -> None:
    rows = _norisring()
    rows[:, 0:2] += offset
    with pytest.raises(TrackError, match=r"far\.csv: centre has a value of .* m at row 0: more than 1e\+07 m"):
        load_track_file(_write_tum(tmp_path / "far.csv", rows))
    route = _reinvent()
    route[:, [0, 2, 4]] += offset
    np.save(tmp_path / "far.npy", route)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RouteRepairWarning)  # refused before any repair is tried
        with pytest.raises(TrackError, match=r"far\.npy: row 0 has a coordinate of .* m, more than 1e\+07 m"):
            load_track_file(tmp_path / "far.npy")


def test_coordinates_in_utm_range_load(tmp_path: Path) -> None:
    """A circuit in UTM metres (northings ~5e6) is a place, not a mistake."""
    rows = _norisring()
    rows[:, 0:2] += [650_000.0, 5_480_000.0]
    track = load_track_file(_write_tum(tmp_path / "utm.csv", rows))
    assert track.length == pytest.approx(load_track_file(_write_tum(tmp_path / "local.csv", _norisring())).length)
