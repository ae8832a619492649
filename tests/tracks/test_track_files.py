"""Track files: the shipped DeepRacer and TUM data, and every kind of bad file."""

from __future__ import annotations

import importlib.resources
from pathlib import Path

import numpy as np
import pytest

from racekit.core.errors import TrackError
from racekit.tracks import (
    DEEPRACER_ROUTES,
    TUM_CIRCUITS,
    deepracer_route,
    load_track_file,
    tum_circuit,
)
from racekit.tracks.loaders import DEEPRACER_LICENSE, TUM_LICENSE
from racekit.tracks.repair import RouteRepairWarning

DATA = importlib.resources.files("racekit.tracks").joinpath("data")


def _shipped_path(folder: str, name: str) -> Path:
    return Path(str(DATA.joinpath(folder, name)))


def test_shipped_files_match_the_name_lists() -> None:
    deepracer = sorted(p.name for p in DATA.joinpath("deepracer").iterdir() if p.name.endswith(".npy"))
    tum = sorted(p.name for p in DATA.joinpath("tumftm").iterdir() if p.name.endswith(".csv"))
    assert deepracer == sorted(f"{r}.npy" for r in DEEPRACER_ROUTES)
    assert tum == sorted(f"{c}.csv" for c in TUM_CIRCUITS)
    assert len(TUM_CIRCUITS) == 20
    for folder, files in (
        ("deepracer", ("LICENSE", "SOURCE.md")),
        ("tumftm", ("LICENSE", "COPYING.GPL-3", "SOURCE.md", "README.upstream.md")),
    ):
        for name in files:
            assert DATA.joinpath(folder, name).is_file(), f"{folder}/{name}"
    assert DATA.joinpath("README.md").is_file()


def test_reinvent_base_matches_deepracer() -> None:
    track = deepracer_route("reinvent_base")
    # DeepRacer's track_length for this route is the centre polyline length, 17.70916 m.
    assert track.length == pytest.approx(17.70916, abs=5e-4)
    assert np.mean(track.w_left + track.w_right) == pytest.approx(0.76, abs=0.005)
    assert track.waypoints_raw.shape == (119, 2)  # closing point kept: reward functions index these
    np.testing.assert_array_equal(track.waypoints_raw[0], track.waypoints_raw[-1])
    assert len(track.centre) == 118
    assert track.license == DEEPRACER_LICENSE
    assert track.source.endswith("deepracer/reinvent_base.npy")
    # Counter-clockwise loop: left is the inner border (column 2:4 of the file).
    raw = np.load(_shipped_path("deepracer", "reinvent_base.npy"))
    np.testing.assert_array_equal(track.left_edge, raw[:-1, 2:4])
    np.testing.assert_array_equal(track.right_edge, raw[:-1, 4:6])
    assert np.all(track.curvature_at(track.s[:-1]) == track.curvature)


def test_all_deepracer_routes_load() -> None:
    expected = {
        "reinvent_base": (17.709, 119, 0.762),
        "reinvent_base_2020": (17.67, 71, 0.60),
        "reInvent2019_track": (23.118, 155, 1.067),
        "2022_reinvent_champ_ccw": (33.275, 113, 0.950),
        "2024_reinvent_champ_ccw": (25.107, 86, 0.762),
        "2022_summit_speedway": (25.173, 127, 1.067),
    }
    assert len(DEEPRACER_ROUTES) == 6 + 117  # the classic six and the rest of the simulator's library
    for route, (length, rows, width) in expected.items():
        track = deepracer_route(route)
        assert track.length == pytest.approx(length, abs=0.01), route
        assert len(track.waypoints_raw) == rows
        assert np.mean(track.w_left + track.w_right) == pytest.approx(width, abs=0.015), route
        assert track.polygon.is_valid
        np.testing.assert_array_equal(track.waypoints_raw[track.raw_index], track.centre)


def test_deepracer_duplicate_rows_are_dropped_for_geometry() -> None:
    track = deepracer_route("reInvent2019_track")  # rows 38 and 39 are identical
    assert len(track.waypoints_raw) == 155
    assert len(track.centre) == 153  # minus the duplicate and the closing row
    assert 39 not in track.raw_index and 38 in track.raw_index
    assert np.all(track.seg_len > 0)


def test_old_reinvent_glitch_is_dropped() -> None:
    # reinvent_base_2020 rows 44-45 step back 2 mm and go on (a cusp); the geometry drops one of them.
    track = deepracer_route("reinvent_base_2020")
    assert len(track.waypoints_raw) == 71
    assert list(np.setdiff1d(np.arange(70), track.raw_index)) == [45]
    assert track.polygon.is_valid


def test_tum_circuits_load() -> None:
    for circuit in TUM_CIRCUITS:
        track = tum_circuit(circuit)
        raw = np.loadtxt(_shipped_path("tumftm", f"{circuit}.csv"), delimiter=",", comments="#")
        assert len(track.centre) == len(raw)
        np.testing.assert_array_equal(track.w_right, raw[:, 2])
        np.testing.assert_array_equal(track.w_left, raw[:, 3])
        seg = np.diff(raw[:, :2], axis=0, append=raw[:1, :2])
        assert track.length == pytest.approx(np.hypot(seg[:, 0], seg[:, 1]).sum())
        assert track.license == TUM_LICENSE
        assert track.polygon.is_valid
    assert tum_circuit("spielberg").length == pytest.approx(4315.4, abs=0.1)
    with pytest.raises(TrackError, match=r"unknown TUM circuit 'Monza'.*Spielberg"):
        tum_circuit("Monza")
    with pytest.raises(TrackError, match=r"unknown DeepRacer route.*reinvent_base"):
        deepracer_route("nope")


def test_load_track_file_auto_and_explicit(tmp_path: Path) -> None:
    npy = tmp_path / "route.NPY"
    npy.write_bytes(_shipped_path("deepracer", "reinvent_base.npy").read_bytes())
    csv = tmp_path / "track.txt"
    csv.write_text(_shipped_path("tumftm", "Norisring.csv").read_text())
    a = load_track_file(npy)
    assert a.name == "route" and a.length == pytest.approx(17.709, abs=1e-3) and a.license is None
    b = load_track_file(csv, format="tum", name="nori")
    assert b.name == "nori" and b.length == pytest.approx(2295.75, abs=0.01)
    with pytest.raises(TrackError, match=r"track\.txt.*extension"):
        load_track_file(csv)


def test_tum_columns_are_read_by_header_name(tmp_path: Path) -> None:
    raw = np.loadtxt(_shipped_path("tumftm", "Norisring.csv"), delimiter=",", comments="#")
    path = tmp_path / "swapped.csv"
    np.savetxt(path, raw[:, [0, 1, 3, 2]], delimiter=",", header="x_m,y_m,w_tr_left_m,w_tr_right_m")
    track = load_track_file(path)
    np.testing.assert_allclose(track.w_right, raw[:, 2])
    np.testing.assert_allclose(track.w_left, raw[:, 3])


# ---------------------------------------------------------------------- bad files


def _tum_rows() -> np.ndarray:
    return np.loadtxt(_shipped_path("tumftm", "Norisring.csv"), delimiter=",", comments="#")


def _write_tum(path: Path, rows: np.ndarray) -> Path:
    np.savetxt(path, rows, delimiter=",", header="x_m,y_m,w_tr_right_m,w_tr_left_m", fmt="%.6f")
    return path


def _deepracer_rows() -> np.ndarray:
    return np.load(_shipped_path("deepracer", "reinvent_base.npy"))


def test_missing_file(tmp_path: Path) -> None:
    for name in ("nothere.npy", "nothere.csv"):
        with pytest.raises(TrackError, match=f"{name}: file not found"):
            load_track_file(tmp_path / name)


def test_unreadable_files(tmp_path: Path) -> None:
    garbage = tmp_path / "garbage.npy"
    garbage.write_bytes(b"\x00\x01 not numpy")
    with pytest.raises(TrackError, match=r"garbage\.npy: cannot read"):
        load_track_file(garbage)
    empty = tmp_path / "empty.npy"
    empty.write_bytes(b"")
    with pytest.raises(TrackError, match=r"empty\.npy: cannot read"):
        load_track_file(empty)
    text = tmp_path / "text.csv"
    text.write_text("# x_m,y_m,w_tr_right_m,w_tr_left_m\n1.0,2.0,abc,4.0\n")
    with pytest.raises(TrackError, match=r"text\.csv: cannot read"):
        load_track_file(text)
    header_only = tmp_path / "header_only.csv"
    header_only.write_text("# x_m,y_m,w_tr_right_m,w_tr_left_m\n")
    with pytest.raises(TrackError, match=r"header_only\.csv: no data rows"):
        load_track_file(header_only)


def test_nan(tmp_path: Path) -> None:
    rows = _tum_rows()
    rows[17, 1] = np.nan
    with pytest.raises(TrackError, match=r"nan\.csv: NaN.*row 17 \(line 19\)"):
        load_track_file(_write_tum(tmp_path / "nan.csv", rows))
    dr = _deepracer_rows()
    dr[33, 4] = np.nan
    np.save(tmp_path / "nan.npy", dr)
    with pytest.raises(TrackError, match=r"nan\.npy: NaN.*row 33"):
        load_track_file(tmp_path / "nan.npy")


def test_too_few_points(tmp_path: Path) -> None:
    with pytest.raises(TrackError, match=r"three\.csv: .*at least 4"):
        load_track_file(_write_tum(tmp_path / "three.csv", _tum_rows()[:3]))
    np.save(tmp_path / "three.npy", _deepracer_rows()[:3])
    with pytest.raises(TrackError, match=r"three\.npy: .*at least 4"):
        load_track_file(tmp_path / "three.npy")


def test_width_not_positive(tmp_path: Path) -> None:
    rows = _tum_rows()
    rows[40, 3] = 0.0
    with pytest.raises(TrackError, match=r"zero\.csv: w_tr_left_m must be > 0.*row 40"):
        load_track_file(_write_tum(tmp_path / "zero.csv", rows))
    rows = _tum_rows()
    rows[41, 2] = -2.0
    with pytest.raises(TrackError, match=r"negative\.csv: w_tr_right_m must be > 0.*row 41"):
        load_track_file(_write_tum(tmp_path / "negative.csv", rows))
    # DeepRacer's loader takes a pinched route as it is: racekit repairs the row and says so.
    dr = _deepracer_rows()
    dr[50, 2:4] = dr[50, 0:2]  # inner border on the centre line: zero width
    np.save(tmp_path / "zero.npy", dr)
    with pytest.warns(RouteRepairWarning, match=r"zero\.npy: repaired on load: inner border .*row 50: on the centre"):
        track = load_track_file(tmp_path / "zero.npy")
    row = int(np.flatnonzero(track.raw_index == 50)[0])
    assert track.w_left[row] == pytest.approx(0.5 * (track.w_left[row - 1] + track.w_left[row + 1]), rel=0.02)
    assert track.polygon.is_valid


def test_crossing_borders(tmp_path: Path) -> None:
    rows = _tum_rows()
    rows[100, 3] = 400.0  # a left edge spike that cuts across the circuit
    with pytest.raises(TrackError, match=r"spike\.csv: the track edges cross near \("):
        load_track_file(_write_tum(tmp_path / "spike.csv", rows))


def test_deepracer_routes_that_deepracer_accepts_are_repaired_not_refused(tmp_path: Path) -> None:
    good = deepracer_route("reinvent_base")
    dr = _deepracer_rows()
    dr[[60, 61], 2:4] = dr[[61, 60], 2:4]  # two inner border points swapped: the border crosses itself
    np.save(tmp_path / "twisted.npy", dr)
    with pytest.warns(RouteRepairWarning, match=r"twisted\.npy: .*borders crossed; inner border rows 58, .*61"):
        twisted = load_track_file(tmp_path / "twisted.npy")
    assert twisted.polygon.is_valid
    # Only the inner border near the crossing moved, by less than the road is wide; the outer one is the file's.
    np.testing.assert_array_equal(twisted.right_edge, good.right_edge)
    moved = np.flatnonzero(np.any(twisted.left_edge != good.left_edge, axis=1))
    assert set(twisted.raw_index[moved]) <= set(range(58, 63))
    assert np.max(np.linalg.norm(twisted.left_edge - good.left_edge, axis=1)) < 0.76
    dr = _deepracer_rows()
    dr[:, 2:6] = dr[:, [4, 5, 2, 3]]  # inner and outer swapped: the borders are on the wrong sides
    np.save(tmp_path / "swapped.npy", dr)
    with pytest.warns(RouteRepairWarning, match=r"swapped\.npy: .*border columns were swapped"):
        swapped = load_track_file(tmp_path / "swapped.npy")
    np.testing.assert_array_equal(swapped.left_edge, good.left_edge)
    np.testing.assert_array_equal(swapped.borders_raw, dr[:, [4, 5, 2, 3]])
    # An open route (DeepRacer drives it as a line): closed into a loop that starts with the file's rows.
    with pytest.warns(RouteRepairWarning, match=r"Straight_track\.npy: .*an open route .*rows 22-58 added"):
        straight = deepracer_route("Straight_track")
    raw = np.load(_shipped_path("deepracer", "Straight_track.npy"))
    np.testing.assert_array_equal(straight.waypoints_raw[:22], raw[:, 0:2])
    np.testing.assert_array_equal(straight.borders_raw[:22], raw[:, 2:6])
    # Two 5.71 m legs 1.22 m apart joined by two U-turns of radius 0.61 m: 2 x 5.707 + 2 x pi x 0.61 (chords).
    assert straight.length == pytest.approx(2 * 5.707 + 2 * np.pi * 0.6096, rel=0.005)
    assert straight.polygon.is_valid and straight.w_left.min() > 0.3 and straight.w_right.min() > 0.3


def test_wrong_columns(tmp_path: Path) -> None:
    np.savetxt(tmp_path / "three_cols.csv", _tum_rows()[:, :3], delimiter=",")
    with pytest.raises(TrackError, match=r"three_cols\.csv: expected 4 columns"):
        load_track_file(tmp_path / "three_cols.csv")
    np.savetxt(tmp_path / "names.csv", _tum_rows(), delimiter=",", header="x,y,left,right")
    with pytest.raises(TrackError, match=r"names\.csv: expected the columns x_m,y_m,w_tr_right_m,w_tr_left_m"):
        load_track_file(tmp_path / "names.csv")
    np.save(tmp_path / "four_cols.npy", _deepracer_rows()[:, :4])
    with pytest.raises(TrackError, match=r"four_cols\.npy: expected an \(N, 6\) array.*\(119, 4\)"):
        load_track_file(tmp_path / "four_cols.npy")
    np.save(tmp_path / "flat.npy", _deepracer_rows().ravel())
    with pytest.raises(TrackError, match=r"flat\.npy: expected an \(N, 6\) array"):
        load_track_file(tmp_path / "flat.npy")
