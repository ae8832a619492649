"""Track geometry: projection against shapely, hinted projection, on-road test, look-ups, reversal, validation."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from racekit.core.errors import TrackError
from racekit.tracks import Track, deepracer_route, figure_eight, generated_track, oval_track, tum_circuit


def _near_track_points(track: Track, n: int, spread: float, seed: int) -> np.ndarray:
    """Random points scattered around random centre points, ``spread`` times the mean road width."""
    rng = np.random.default_rng(seed)
    width = float(np.mean(track.w_left + track.w_right))
    base = track.centre[rng.integers(0, len(track.centre), n)]
    return np.asarray(base + rng.normal(0.0, spread * width, (n, 2)))


def _circular_diff(a: np.ndarray, b: np.ndarray, length: float) -> np.ndarray:
    return np.asarray(np.abs((a - b + length / 2) % length - length / 2))


@pytest.fixture(scope="module")
def real_tracks() -> list[Track]:
    return [
        deepracer_route("reinvent_base"),
        deepracer_route("reInvent2019_track"),
        tum_circuit("Spielberg"),
        tum_circuit("Budapest"),
        generated_track(4),
    ]


def test_project_matches_shapely(real_tracks: list[Track]) -> None:
    for track in real_tracks:
        xy = _near_track_points(track, 500, 0.7, seed=1)
        proj = track.project(xy)
        line = shapely.LineString(np.vstack([track.centre, track.centre[:1]]))
        points = shapely.points(xy)
        s_ref = shapely.line_locate_point(line, points)
        dist_ref = shapely.distance(line, points)
        assert np.all((proj.s >= 0.0) & (proj.s < track.length))
        assert np.max(_circular_diff(proj.s, s_ref, track.length)) <= 1e-6 * track.length, track.name
        np.testing.assert_allclose(np.abs(proj.d), dist_ref, rtol=1e-9, atol=1e-9)
        # Sign: left of the driving direction is positive.
        foot = track.point_at(proj.s)
        seg_dir = track.seg_dir[proj.index]
        cross = seg_dir[:, 0] * (xy[:, 1] - foot[:, 1]) - seg_dir[:, 1] * (xy[:, 0] - foot[:, 0])
        clear = np.abs(proj.d) > 1e-6
        assert np.all(np.sign(cross[clear]) == np.sign(proj.d[clear]))
        np.testing.assert_allclose(proj.heading, track.heading[proj.index])


def test_hinted_projection_equals_global_near_the_hint(real_tracks: list[Track]) -> None:
    for track in real_tracks:
        xy = _near_track_points(track, 300, 0.4, seed=2)
        glob = track.project(xy)
        # Hints a few segments off, as after a step: the window must still find the same nearest point.
        hint = (glob.index + np.random.default_rng(3).integers(-2, 3, len(xy))) % len(track.centre)
        hinted = track.project(xy, hint=hint)
        np.testing.assert_array_equal(hinted.index, glob.index)
        np.testing.assert_allclose(hinted.s, glob.s, atol=1e-9)
        np.testing.assert_allclose(hinted.d, glob.d, atol=1e-12)


def test_hinted_projection_only_searches_the_window() -> None:
    track = oval_track()
    # A point on the far straight, hinted at the start: the window (5% = 39 m) cannot reach the far straight, so the
    # answer is the nearest point inside the window, not the true nearest point.
    xy = np.array([[0.0, 60.0]])
    glob = track.project(xy)
    hinted = track.project(xy, hint=np.array([0]))
    assert abs(glob.d[0]) < 1e-9
    assert _circular_diff(hinted.s, np.array([0.0]), track.length)[0] <= 0.05 * track.length + 2 * track.seg_len.max()
    assert abs(hinted.d[0]) > 50.0


def test_figure_eight_hint_keeps_s_continuous_through_crossing() -> None:
    track = figure_eight()
    s_path = np.linspace(0.0, track.length, 2000, endpoint=False)
    heading = track.heading_at(s_path)
    normal = np.stack([-np.sin(heading), np.cos(heading)], axis=1)
    xy = track.point_at(s_path) + 1.5 * normal  # drive 1.5 m left of the centre line, through both crossings
    step = track.length / 2000

    glob = track.project(xy)
    jumps = _circular_diff(glob.s[1:], glob.s[:-1], track.length)
    assert np.sum(jumps > 0.25 * track.length) >= 2  # the global search jumps to the other branch at the crossing

    hint = glob.index[:1]  # the start (tip of a lobe) is unambiguous
    s_hinted = np.empty(len(xy))
    for i in range(len(xy)):
        proj = track.project(xy[i : i + 1], hint=hint)
        hint = proj.index
        s_hinted[i] = proj.s[0]
        assert abs(proj.d[0] - 1.5) < 0.05
    ds = (np.diff(s_hinted) + track.length / 2) % track.length - track.length / 2
    assert np.all(ds > 0.0)
    assert np.all(ds < 2.0 * step)
    # On-road test with the hinted projection: all these points are on the road.
    assert track.contains(xy[:1], track.project(xy[:1], hint=glob.index[:1])).all()


def test_figure_eight_without_flag_is_rejected_with_location() -> None:
    fig = figure_eight()
    with pytest.raises(TrackError, match=r"crosses itself near \(0\.000, 0\.000\).*allow_self_crossing"):
        Track("eight", fig.centre, fig.w_left, fig.w_right)


def test_contains_agrees_with_polygon(real_tracks: list[Track]) -> None:
    for track in [*real_tracks, oval_track(), deepracer_route("reinvent_base_2020")]:
        for road in (track, track.reversed()):
            xy = _near_track_points(road, 3000, 0.8, seed=4)
            away = shapely.distance(road.polygon.boundary, shapely.points(xy)) > 1e-6
            inside = road.contains(xy)
            ref = shapely.contains_xy(road.polygon, xy[:, 0], xy[:, 1])
            assert 0.2 < inside.mean() < 0.8  # the sample really has both cases
            np.testing.assert_array_equal(inside[away], ref[away], err_msg=road.name)
            # The same answer from a given (hinted) projection.
            proj = road.project(xy, hint=road.project(xy).index)
            np.testing.assert_array_equal(road.contains(xy, proj), inside)


def test_contains_matches_widths_on_a_straight() -> None:
    track = oval_track(straight=200.0, radius=60.0, width=12.0)
    # The lower straight runs along +x at y = -60; left (inside the oval) is +y.
    x = np.array([0.0, 0.0, 0.0, 0.0, 0.0])
    y = -60.0 + np.array([5.99, 6.01, -5.99, -6.01, 0.0])
    np.testing.assert_array_equal(track.contains(np.stack([x, y], axis=1)), [True, False, True, False, True])


def test_oval_geometry() -> None:
    radius, straight = 60.0, 200.0
    track = oval_track(straight=straight, radius=radius, width=12.0, spacing=2.0)
    assert track.length == pytest.approx(2 * straight + 2 * math.pi * radius, rel=1e-3)
    on_arc = np.abs(track.centre[:, 0]) > straight / 2 + 5.0  # vertices well inside the semicircles
    assert on_arc.sum() > 100
    np.testing.assert_allclose(track.curvature[on_arc], 1.0 / radius, rtol=0.01)
    on_straight = np.abs(track.centre[:, 0]) < straight / 2 - 5.0
    np.testing.assert_allclose(track.curvature[on_straight], 0.0, atol=1e-9)
    apex = straight + math.pi * radius / 2  # middle of the first semicircle
    np.testing.assert_allclose(track.curvature_at(np.array([apex])), 1.0 / radius, rtol=0.01)
    assert track.polygon.area == pytest.approx(12.0 * track.length, rel=1e-3)
    assert len(track.polygon.interiors) == 1
    assert not track.has_elevation and np.all(track.z == 0.0) and np.all(track.grade == 0.0)


def test_lookups_along_s() -> None:
    track = tum_circuit("Spielberg")
    s = np.random.default_rng(5).uniform(-track.length, 2 * track.length, 200)
    pts = track.point_at(s)
    proj = track.project(pts)
    np.testing.assert_allclose(proj.s, np.mod(s, track.length), atol=1e-6)
    np.testing.assert_allclose(proj.d, 0.0, atol=1e-9)
    np.testing.assert_allclose(track.heading_at(s), track.heading[proj.index])
    # At the vertices the look-ups return the vertex values exactly.
    s_vertex = track.s[:-1]
    w_left, w_right = track.widths_at(s_vertex)
    np.testing.assert_allclose(w_left, track.w_left)
    np.testing.assert_allclose(w_right, track.w_right)
    np.testing.assert_allclose(track.curvature_at(s_vertex), track.curvature)
    np.testing.assert_allclose(track.point_at(s_vertex), track.centre, atol=1e-9)
    # Half way along segment 10 the widths are the mean of its two vertices.
    mid = np.array([(track.s[10] + track.s[11]) / 2])
    assert track.widths_at(mid)[0][0] == pytest.approx((track.w_left[10] + track.w_left[11]) / 2)
    # Widths from the file: TUM lists the right width first.
    assert track.w_right[0] == pytest.approx(6.167) and track.w_left[0] == pytest.approx(5.970)


def test_elevation_and_grade() -> None:
    track = generated_track(3, length=1000.0, elevation_amplitude=8.0)
    assert track.has_elevation
    assert np.max(np.abs(track.z)) == pytest.approx(8.0)
    assert track.z[0] == 0.0
    dz = np.roll(track.z, -1) - track.z
    np.testing.assert_allclose(track.grade, np.arctan(dz / track.seg_len))
    assert np.max(np.abs(track.grade)) > 0.005
    mid = (track.s[:-1] + track.s[1:]) / 2
    np.testing.assert_allclose(track.grade_at(mid), track.grade)
    np.testing.assert_allclose(track.elevation_at(track.s[:-1]), track.z)
    np.testing.assert_allclose(track.elevation_at(mid), (track.z + np.roll(track.z, -1)) / 2)


def test_reversed() -> None:
    tracks = (tum_circuit("Spielberg"), deepracer_route("reinvent_base"), generated_track(2, elevation_amplitude=3.0))
    for track in tracks:
        rev = track.reversed()
        assert rev.length == pytest.approx(track.length, rel=1e-12)
        np.testing.assert_array_equal(rev.centre[0], track.centre[0])  # same start line
        # Vertex i of the reversed track is vertex N - i of the original (mod N): widths and edges swap.
        n = len(track.centre)
        order = (-np.arange(n)) % n
        np.testing.assert_allclose(rev.w_left, track.w_right[order])
        np.testing.assert_allclose(rev.w_right, track.w_left[order])
        np.testing.assert_allclose(rev.left_edge, track.right_edge[order])
        np.testing.assert_allclose(rev.curvature, -track.curvature[order], atol=1e-12)
        np.testing.assert_allclose(rev.z, track.z[order])
        s = np.array([0.25, 0.5, 0.8]) * track.length
        np.testing.assert_allclose(rev.widths_at(track.length - s)[0], track.widths_at(s)[1])
        np.testing.assert_allclose(rev.widths_at(track.length - s)[1], track.widths_at(s)[0])
        assert rev.polygon.symmetric_difference(track.polygon).area < 1e-9 * track.polygon.area
        np.testing.assert_allclose(rev.waypoints_raw[rev.raw_index], rev.centre)
        back = rev.reversed()
        assert back.name == track.name
        np.testing.assert_allclose(back.centre, track.centre)
        np.testing.assert_allclose(back.w_left, track.w_left)


def test_narrowed_keeps_the_centre_line_and_scales_each_width() -> None:
    for track in (deepracer_route("AWS_track"), tum_circuit("Spielberg")):
        narrow = track.narrowed(0.7)
        np.testing.assert_array_equal(narrow.centre, track.centre)
        np.testing.assert_allclose(narrow.w_left, 0.7 * track.w_left, rtol=1e-9)
        np.testing.assert_allclose(narrow.w_right, 0.7 * track.w_right, rtol=1e-9)
        assert narrow.length == pytest.approx(track.length, rel=1e-12)
        assert narrow.name == f"{track.name}_w0.7"
        assert narrow.polygon.area == pytest.approx(0.7 * track.polygon.area, rel=0.01)
        np.testing.assert_array_equal(narrow.raw_index, track.raw_index)  # DeepRacer's waypoint indices hold
        assert track.narrowed(1.0) is track
    oval = oval_track()  # 6 m each side; the narrowed road 4.2 m
    xy = np.array([[0.0, -60.0 + 5.0], [0.0, -60.0 - 5.0], [0.0, -60.0 + 4.0]])
    np.testing.assert_array_equal(oval.contains(xy), [True, True, True])
    np.testing.assert_array_equal(oval.narrowed(0.7).contains(xy), [False, False, True])
    route = deepracer_route("AWS_track")
    raw = np.concatenate([route.waypoints_raw, route.waypoints_raw], axis=1)
    np.testing.assert_allclose(route.narrowed(0.5).borders_raw - raw, 0.5 * (route.borders_raw - raw))
    with pytest.raises(TrackError, match="width_scale must be in"):
        route.narrowed(1.5)


def test_narrowed_in_waves_dips_to_the_scale_and_back() -> None:
    oval = oval_track()  # 777 m: 8 waves of ~97 m
    wavy = oval.narrowed(0.6, wave_m=100.0)
    assert wavy.name == "oval_w0.6_100m"
    np.testing.assert_array_equal(wavy.centre, oval.centre)
    share = wavy.w_left / oval.w_left
    waves = round(oval.length / 100.0)
    expected = 1.0 - 0.4 * 0.5 * (1.0 - np.cos(2.0 * np.pi * waves * oval.s[:-1] / oval.length))
    np.testing.assert_allclose(share, expected, atol=1e-9)
    np.testing.assert_allclose(wavy.w_right / oval.w_right, expected, atol=1e-9)
    assert share.max() == pytest.approx(1.0, abs=1e-3) and share.min() == pytest.approx(0.6, abs=1e-3)
    # Full width at the start line, narrowest half a wave on.
    assert share[0] == pytest.approx(1.0) and wavy.widths_at(np.array([oval.length / waves / 2]))[0][0] == (
        pytest.approx(0.6 * 6.0, rel=1e-3)
    )
    route = deepracer_route("AWS_track")
    wavy_route = route.narrowed(0.5, wave_m=10.0)
    raw = np.concatenate([route.waypoints_raw, route.waypoints_raw], axis=1)
    inner = (wavy_route.borders_raw - raw)[:, :2], (route.borders_raw - raw)[:, :2]
    kept = np.linalg.norm(inner[0], axis=1) / np.linalg.norm(inner[1], axis=1)
    assert kept.min() == pytest.approx(0.5, abs=0.02) and kept.max() == pytest.approx(1.0, abs=0.02)
    with pytest.raises(TrackError, match="width_wave_m must be positive"):
        route.narrowed(0.5, wave_m=0.0)


def test_edge_segments_layout() -> None:
    track = deepracer_route("reinvent_base")
    n = len(track.centre)
    assert track.edge_segments.shape == (2 * n, 4)
    np.testing.assert_array_equal(track.edge_segments[:n, :2], track.left_edge)
    np.testing.assert_array_equal(track.edge_segments[:n, 2:], np.roll(track.left_edge, -1, axis=0))
    np.testing.assert_array_equal(track.edge_segments[n:, :2], track.right_edge)
    # Left is the inner border on this counter-clockwise track: it encloses less area.
    assert shapely.Polygon(track.left_edge).area < shapely.Polygon(track.right_edge).area


def _square(n_side: int = 10, size: float = 40.0) -> np.ndarray:
    """A counter-clockwise square loop with rounded-off corners avoided by sampling each side evenly."""
    t = np.linspace(0.0, 1.0, n_side, endpoint=False)
    sides = [
        np.stack([t * size, np.zeros_like(t)], 1),
        np.stack([np.full_like(t, size), t * size], 1),
        np.stack([size - t * size, np.full_like(t, size)], 1),
        np.stack([np.zeros_like(t), size - t * size], 1),
    ]
    return np.concatenate(sides)


def test_constructor_validation() -> None:
    centre = _square()
    n = len(centre)
    Track("ok", centre, 2.0, 2.0)  # a valid track for reference
    bad = centre.copy()
    bad[7, 1] = np.nan
    with pytest.raises(TrackError, match=r"NaN.*point 7"):
        Track("nan", bad, 2.0, 2.0)
    with pytest.raises(TrackError, match="at least 4"):
        Track("short", centre[:3], 2.0, 2.0)
    with pytest.raises(TrackError, match="at least 4 distinct"):
        Track("dups", np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]), 0.1, 0.1)
    widths = np.full(n, 2.0)
    widths[12] = 0.0
    with pytest.raises(TrackError, match=r"w_left .*> 0.*point 12"):
        Track("zero width", centre, widths, 2.0)
    widths[12] = -1.0
    with pytest.raises(TrackError, match=r"w_right .*> 0.*point 12"):
        Track("negative width", centre, 2.0, widths)
    with pytest.raises(TrackError, match=r"edges cross near \("):
        Track("too wide", centre, 25.0, 2.0)  # the inner edge folds over itself
    with pytest.raises(TrackError, match="give either w_left or left_edge"):
        Track("no width", centre, None, 2.0)


def test_duplicates_and_closing_point_are_dropped_but_kept_raw() -> None:
    centre = _square()
    raw = np.concatenate([centre[:5], centre[4:5], centre[5:], centre[:1]])  # a duplicate and a closing point
    track = Track("dups", raw, 2.0, 2.0)
    assert len(track.centre) == len(centre)
    np.testing.assert_array_equal(track.centre, centre)
    np.testing.assert_array_equal(track.waypoints_raw, raw)
    np.testing.assert_array_equal(track.raw_index[:6], [0, 1, 2, 3, 4, 6])
    assert track.length == pytest.approx(160.0)
    assert track.s[0] == 0.0 and track.s[-1] == track.length and len(track.s) == len(centre) + 1


def test_arrays_are_read_only() -> None:
    track = oval_track()
    with pytest.raises(ValueError):
        track.centre[0, 0] = 1.0
