"""The front camera: pixels where the pinhole formula puts them, borders and objects where the geometry does."""

from __future__ import annotations

import math

import numpy as np
import pytest

from racekit.sensors.camera import (
    BORDER,
    DEEPRACER_PALETTE,
    GRASS,
    OBJECT_RGB,
    ROAD,
    SKY_RGB,
    Camera,
    CameraModel,
    TrackTexture,
)
from racekit.tracks.generator import oval_track

# DeepRacer's camera (docs/camera.md), one ray per pixel so that every pixel is one exact colour.
DEEPRACER = CameraModel(160, 120, 1.13, math.radians(15.0), 0.126, 0.145, 1)
WIDTH_M, RADIUS_M, BORDER_M = 1.07, 3.0, 0.05


@pytest.fixture(scope="module")
def oval() -> TrackTexture:
    """A DeepRacer-wide oval with 10 m straights; the lower straight runs along +x at y = -3 m."""
    return TrackTexture(oval_track(straight=10.0, radius=RADIUS_M, width=WIDTH_M, spacing=0.1), border_m=BORDER_M)


def _rgb(camera: Camera, x: float, y: float, yaw: float, **objects: np.ndarray) -> np.ndarray:
    """One car's image as (H, W, 3)."""
    img = camera.render(np.array([x]), np.array([y]), np.array([yaw]), **objects)
    return img[0].transpose(1, 2, 0).astype(int)


def _colour(code: int) -> np.ndarray:
    return np.round(DEEPRACER_PALETTE[code]).astype(int)


def test_the_pinhole_numbers() -> None:
    """f = 80 / tan(0.565) = 126.20 px; the horizon 33.8 px above the centre at 15 degrees down; the ground 1 m
    ahead at the row the angle atan(0.126 / 1) - 15 degrees below the axis gives."""
    m = DEEPRACER
    assert m.focal_px == pytest.approx(126.20, abs=0.01)
    assert m.horizon_row() == pytest.approx(60.0 - 126.196 * math.tan(math.radians(15.0)), abs=0.01)
    assert m.horizon_row() == pytest.approx(26.19, abs=0.01)
    assert m.ground_row(1.0) == pytest.approx(60.0 + 126.196 * math.tan(math.atan(0.126) - math.radians(15.0)), 1e-3)
    assert m.ground_row(1.0) == pytest.approx(42.67, abs=0.01)
    # Each pixel's ray meets the ground where the row formula says: the centre column's rays below the horizon.
    dirs = m.rays().reshape(120, 160, 3)
    for row in (30, 42, 60, 119):
        ray = dirs[row, 80]
        distance = -m.height_m * ray[0] / ray[2]
        assert m.ground_row(distance) == pytest.approx(row + 0.5, abs=1e-9)
    # The column of a ground point: project() and the ray through that column agree.
    u, v = m.project(2.0, 0.3, -m.height_m)
    ray = dirs[int(v), int(u)]
    t = -m.height_m / ray[2]
    assert (t * ray[0], t * ray[1]) == pytest.approx((2.0, 0.3), abs=0.02)


def test_sky_above_the_horizon_row_ground_below(oval: TrackTexture) -> None:
    img = _rgb(Camera(DEEPRACER, oval, 3), 0.0, -RADIUS_M, 0.0)
    sky = np.all(img == np.round(SKY_RGB).astype(int), axis=2)
    # Rows whose centres lie above row 26.19 (0-25) are sky in every column, rows from 26 on in none.
    assert sky[:26].all()
    assert not sky[26:].any()


def test_a_border_line_ahead_spans_the_rows_of_its_distances(oval: TrackTexture) -> None:
    """Looking across the straight (yaw +90 degrees from its centre line): the left white line, 0.485-0.535 m from
    the car's centre, fills the centre column between the rows of those distances from the camera."""
    img = _rgb(Camera(DEEPRACER, oval, 3), 0.0, -RADIUS_M, math.pi / 2)
    m = DEEPRACER
    far = m.ground_row(WIDTH_M / 2 - m.forward_m)  # the line's outer edge
    near = m.ground_row(WIDTH_M / 2 - BORDER_M - m.forward_m)
    assert (far, near) == pytest.approx((66.40, 71.78), abs=0.01)  # 60 + f tan(atan(0.126 / d) - 15 deg)
    column = img[:, 80]
    rows = np.arange(120) + 0.5
    inside = (rows > far + 0.5) & (rows < near - 0.5)
    assert inside.sum() == 4
    assert (column[inside] == _colour(BORDER)).all()
    assert (column[(rows > near + 0.5) & (rows < 119)] == _colour(ROAD)).all()  # the road between car and line
    assert (column[(rows < far - 0.5) & (rows > far - 5)] == _colour(GRASS)).all()  # grass beyond it


@pytest.mark.parametrize("offset_m", [0.0, 0.1])
def test_border_lines_on_a_straight_at_the_predicted_columns(oval: TrackTexture, offset_m: float) -> None:
    """Driving along the straight ``offset_m`` left of its centre line: in image row 40 (ground 1.157 m ahead of the
    camera) the left and right white lines lie between the columns of their edges' lateral offsets."""
    m = DEEPRACER
    img = _rgb(Camera(m, oval, 3), 0.0, -RADIUS_M + offset_m, 0.0)
    row = 40
    # The level-frame forward distance of the ground seen in that row (all of its columns): invert ground_row.
    angle = math.atan((row + 0.5 - 60.0) / m.focal_px) + m.pitch_rad
    ahead = m.height_m / math.tan(angle)
    assert ahead == pytest.approx(1.157, abs=0.001)
    half = WIDTH_M / 2
    for lo, hi in ((half - BORDER_M, half), (-half, -half + BORDER_M)):  # left line, right line
        u_a = m.project(ahead, lo - offset_m, -m.height_m)[0]
        u_b = m.project(ahead, hi - offset_m, -m.height_m)[0]
        u_lo, u_hi = min(u_a, u_b), max(u_a, u_b)
        cols = np.arange(160) + 0.5
        inside = (cols > u_lo + 0.5) & (cols < u_hi - 0.5)
        assert inside.sum() == 4
        assert (img[row, inside] == _colour(BORDER)).all()
        # Just beyond either side of the line: not white.
        for u in (u_lo - 1.0, u_hi + 1.0):
            if 0 <= u < 160:
                assert (img[row, int(u)] != _colour(BORDER)).any()
    if offset_m > 0.0:
        # 0.1 m left of the centre line, the left line's outer edge moves 11 columns towards the image centre.
        assert m.project(ahead, half - offset_m, -m.height_m)[0] == pytest.approx(32.27, abs=0.01)


def test_an_obstacle_ahead_fills_its_predicted_region(oval: TrackTexture) -> None:
    """A 0.2 m cube 1 m ahead of the car: its front face fills the pixels between the projections of its corners,
    in the object's colour; the pixels around it show the road and the sky."""
    m = DEEPRACER
    x0, size, top = 1.0, 0.2, 0.2
    # Footprint corners (x forward along the straight, y left), clockwise: either order is accepted.
    corners = np.array([[x0, -RADIUS_M - 0.1], [x0, -RADIUS_M + 0.1], [x0 + size, -RADIUS_M + 0.1],
                        [x0 + size, -RADIUS_M - 0.1]])  # fmt: skip
    objects = {"boxes": corners[None, None], "box_heights": np.array([[top]])}
    img = _rgb(Camera(m, oval, 3), 0.0, -RADIUS_M, 0.0, **objects)
    face = x0 - m.forward_m  # the front face's distance from the camera
    # The face's corners in the image (its sides lean: a pitched camera sees the top edge nearer).
    (ul_top, v_top), (ur_top, _) = m.project(face, 0.1, top - m.height_m), m.project(face, -0.1, top - m.height_m)
    (ul_bot, v_bottom), (ur_bot, _) = m.project(face, 0.1, -m.height_m), m.project(face, -0.1, -m.height_m)
    assert (v_top, v_bottom) == pytest.approx((14.20, 45.36), abs=0.01)
    assert (ul_top, ul_bot, ur_bot) == pytest.approx((64.36, 65.30, 94.70), abs=0.01)
    colours = {tuple(np.round(np.array(OBJECT_RGB) * k).astype(int)) for k in (0.8, 0.65, 1.0)}
    rows, cols = np.arange(120) + 0.5, np.arange(160) + 0.5
    inner_rows = (rows > v_top + 0.5) & (rows < v_bottom - 0.5)
    inner_cols = (cols > max(ul_top, ul_bot) + 0.5) & (cols < min(ur_top, ur_bot) - 0.5)
    patch = img[np.ix_(inner_rows, inner_cols)].reshape(-1, 3)
    assert patch.shape[0] == 30 * 28
    # One colour, a side face's shade (the top is above the camera, 0.2 m > 0.126 m: not seen).
    shades = {tuple(p) for p in patch}
    assert len(shades) == 1
    assert shades < {tuple(np.round(np.array(OBJECT_RGB) * k).astype(int)) for k in (0.8, 0.65)}
    # Outside the box's outline: no object colour anywhere else in the image.
    outline = np.zeros((120, 160), dtype=bool)
    outline[int(v_top) - 1 : int(v_bottom) + 2, int(min(ul_top, ul_bot)) - 1 : int(max(ur_top, ur_bot)) + 2] = True
    assert not ({tuple(p) for p in img[~outline]} & colours)
    # Without the box those pixels are sky above the horizon and road below it.
    bare = _rgb(Camera(m, oval, 3), 0.0, -RADIUS_M, 0.0)
    assert (bare[20, 80] == np.round(SKY_RGB).astype(int)).all()
    assert (bare[44, 70] == _colour(ROAD)).all()


def test_grayscale_is_deepracer_s_luminance_and_objects_beyond_the_ground_are_hidden(oval: TrackTexture) -> None:
    """Channels 1: 0.2989 R + 0.5870 G + 0.1140 B of the RGB image (rl_coach's filter), within rounding; a box
    behind the car is not seen; boxes past ``box_counts`` are padding."""
    x, y = np.array([0.0, 0.0]), np.array([-RADIUS_M, -RADIUS_M])
    yaw = np.zeros(2)
    rgb = Camera(DEEPRACER, oval, 3).render(x, y, yaw).astype(float)
    gray = Camera(DEEPRACER, oval, 1).render(x, y, yaw)
    assert gray.shape == (2, 1, 120, 160)
    expected = 0.2989 * rgb[:, 0] + 0.5870 * rgb[:, 1] + 0.1140 * rgb[:, 2]
    assert np.abs(gray[:, 0] - expected).max() <= 0.51
    behind = np.array([[-1.0, -3.1], [-0.8, -3.1], [-0.8, -2.9], [-1.0, -2.9]])
    ahead = behind + np.array([2.0, 0.0])
    boxes = np.stack([np.stack([behind, ahead])] * 2)
    seen = Camera(DEEPRACER, oval, 1).render(x, y, yaw, boxes, np.full((2, 2), 0.2), np.array([1, 2]))
    assert (seen[0] == gray[0]).all()  # car 0: only the box behind it counts
    assert (seen[1] != gray[1]).sum() > 100  # car 1: the box ahead too
