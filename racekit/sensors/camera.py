"""A batched front camera: a pinhole image of the flat track, rendered from each car's pose.

Each pixel's ray leaves the camera (mounted ``forward_m`` ahead of the car's reference point, ``height_m`` above
the ground, pitched ``pitch_rad`` down) and meets the ground plane; the ground point is coloured by a top-down
texture of the track built once (road, white border lines, the dashed centre line, grass around it), and rays that
point above the horizon see the sky. Objects are vertical boxes (a convex footprint of 4 corners and a height) that
a ray can hit before the ground. ``supersample`` x ``supersample`` rays per pixel are averaged, as DeepRacer's
simulator renders 640 x 480 and resizes to 160 x 120. Cars and pixels run in one compiled loop.

The pinhole model: with focal length ``f = (width / 2) / tan(hfov / 2)`` pixels, the pixel at column ``u`` and row
``v`` (centres at ``+0.5``) looks along ``(1, -(u - width / 2) / f, -(v - height / 2) / f)`` in the camera's
(forward, left, up) frame; the camera frame is the car's pitched down by ``pitch_rad``. The horizon is at row
``height / 2 - f tan(pitch)``, ground at distance ``d`` ahead of the camera at row
``height / 2 + f tan(atan(height_m / d) - pitch)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from racekit.tracks import Track

# Texture classes (the palette's rows).
GRASS, ROAD, BORDER, CENTRE = 0, 1, 2, 3

#: RGB of grass, road, border and centre line: the colours AWS's track guide names (off-track green PMS 3395C,
#: track black PMS 432C, border white CMYK 0-0-2-9, centre-line orange PMS 137C), as sRGB.
DEEPRACER_PALETTE = np.array([[0, 195, 137], [51, 63, 72], [232, 232, 227], [255, 163, 0]], dtype=np.float64)
SKY_RGB = (185.0, 215.0, 240.0)
OBJECT_RGB = (235.0, 110.0, 30.0)

# The luminance weights of DeepRacer's grayscale filter (rl_coach's ObservationRGBToYFilter).
LUMA = (0.2989, 0.5870, 0.1140)

# Above this many rays per call the cars are rendered on all cores.
PARALLEL_FROM_RAYS = 200_000

# A texture holds at most this many cells (16 MB); larger tracks get coarser cells.
MAX_TEXTURE_CELLS = 16_000_000


@dataclass(frozen=True)
class CameraModel:
    """Where the camera sits and what it sees.

    Args:
        width, height: image size, pixels.
        hfov_rad: horizontal field of view, rad.
        pitch_rad: downward tilt of the optical axis, rad.
        height_m: height of the camera above the ground, m.
        forward_m: distance of the camera ahead of the car's reference point, m.
        supersample: rays per pixel along each axis (averaged).
    """

    width: int
    height: int
    hfov_rad: float
    pitch_rad: float
    height_m: float
    forward_m: float = 0.0
    supersample: int = 1

    @property
    def focal_px(self) -> float:
        """Focal length in pixels."""
        return 0.5 * self.width / math.tan(0.5 * self.hfov_rad)

    def horizon_row(self) -> float:
        """Image row (continuous, 0 at the top edge) of the horizon."""
        return 0.5 * self.height - self.focal_px * math.tan(self.pitch_rad)

    def ground_row(self, distance_m: float) -> float:
        """Image row (continuous) where the ground ``distance_m`` ahead of the camera appears."""
        return 0.5 * self.height + self.focal_px * math.tan(math.atan2(self.height_m, distance_m) - self.pitch_rad)

    def project(self, forward: float, left: float, up: float) -> tuple[float, float]:
        """(column, row), continuous, of a point at ``forward, left, up`` metres from the camera in the car's
        level frame."""
        c, s = math.cos(self.pitch_rad), math.sin(self.pitch_rad)
        x = c * forward - s * up  # along the optical axis
        z = s * forward + c * up  # the camera's up
        f = self.focal_px
        return 0.5 * self.width - f * left / x, 0.5 * self.height - f * z / x

    def rays(self) -> np.ndarray:
        """``(height * width * supersample**2, 3)`` unit ray directions in the car's level (forward, left, up)
        frame, pixel by pixel in row-major order, each pixel's sub-rays together."""
        k = self.supersample
        sub = (np.arange(k) + 0.5) / k
        rows = (np.arange(self.height)[:, None] + sub[None, :]).reshape(-1)
        cols = (np.arange(self.width)[:, None] + sub[None, :]).reshape(-1)
        f = self.focal_px
        up = -(rows - 0.5 * self.height) / f  # (H * k,)
        left = -(cols - 0.5 * self.width) / f  # (W * k,)
        # (H, k, W, k) -> pixel-major: (H, W, k, k).
        up_g = np.broadcast_to(up.reshape(self.height, k)[:, None, :, None], (self.height, self.width, k, k))
        left_g = np.broadcast_to(left.reshape(self.width, k)[None, :, None, :], (self.height, self.width, k, k))
        c, s = math.cos(self.pitch_rad), math.sin(self.pitch_rad)
        # Camera (1, left, up) rotated into the car's level frame: axis (c, 0, -s), up (s, 0, c).
        fwd = c + s * up_g
        vert = -s + c * up_g
        dirs = np.stack([fwd, left_g, vert], axis=-1).reshape(-1, 3)
        return np.ascontiguousarray(dirs / np.linalg.norm(dirs, axis=1, keepdims=True))


class TrackTexture:
    """The track seen from above as a grid of class codes (:data:`GRASS`, :data:`ROAD`, :data:`BORDER`,
    :data:`CENTRE`).

    Args:
        track: the road.
        cell_m: cell side, m; default 1 cm, coarser where the track would need more than
            :data:`MAX_TEXTURE_CELLS` cells.
        border_m: width of the white border lines, painted inside each edge, m.
        centre_m: width of the centre line, m (0: none).
        dash_m, gap_m: the centre line's dashes and the gaps between them, m along the centre line (gap 0: solid).
        margin_m: grass around the road's bounding box, m.
    """

    def __init__(
        self,
        track: Track,
        cell_m: float | None = None,
        border_m: float = 0.05,
        centre_m: float = 0.05,
        dash_m: float = 0.15,
        gap_m: float = 0.15,
        margin_m: float = 1.0,
    ) -> None:
        edges = np.concatenate([track.left_edge, track.right_edge])
        lo = edges.min(axis=0) - margin_m
        hi = edges.max(axis=0) + margin_m
        area = float(np.prod(hi - lo))
        cell = cell_m if cell_m is not None else max(0.01, math.sqrt(area / MAX_TEXTURE_CELLS))
        nx, ny = (int(v) for v in np.ceil((hi - lo) / cell))
        self.origin = lo
        self.cell_m = float(cell)
        self.codes = np.zeros((nx, ny), dtype=np.uint8)
        reach = float(max(track.w_left.max(), track.w_right.max())) + 2.0 * cell
        _paint(
            np.ascontiguousarray(track.centre, dtype=np.float64),
            np.ascontiguousarray(track.w_left, dtype=np.float64),
            np.ascontiguousarray(track.w_right, dtype=np.float64),
            np.ascontiguousarray(track.s, dtype=np.float64),
            float(lo[0]),
            float(lo[1]),
            self.cell_m,
            reach,
            float(border_m),
            0.5 * float(centre_m),
            float(dash_m),
            float(gap_m),
            self.codes,
        )

    def code_at(self, x: float, y: float) -> int:
        """The class code under the ground point ``(x, y)`` (grass outside the texture)."""
        ix = math.floor((x - self.origin[0]) / self.cell_m)
        iy = math.floor((y - self.origin[1]) / self.cell_m)
        if 0 <= ix < self.codes.shape[0] and 0 <= iy < self.codes.shape[1]:
            return int(self.codes[ix, iy])
        return GRASS


@numba.njit(cache=True)
def _paint(
    centre: np.ndarray,
    w_left: np.ndarray,
    w_right: np.ndarray,
    s_knots: np.ndarray,
    x0: float,
    y0: float,
    cell: float,
    reach: float,
    border: float,
    centre_half: float,
    dash: float,
    gap: float,
    codes: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Class of every cell from its nearest centre-line segment: the signed offset there against the widths
    interpolated along the segment, and the arc length for the dashes."""
    nx, ny = codes.shape
    best = np.full((nx, ny), np.inf)
    n = centre.shape[0]
    for k in range(n):
        k1 = (k + 1) % n
        ax, ay = centre[k, 0], centre[k, 1]
        ex, ey = centre[k1, 0] - ax, centre[k1, 1] - ay
        length2 = ex * ex + ey * ey
        if length2 == 0.0:
            continue
        length = math.sqrt(length2)
        i_lo = max(math.floor((min(ax, ax + ex) - reach - x0) / cell), 0)
        i_hi = min(math.floor((max(ax, ax + ex) + reach - x0) / cell), nx - 1)
        j_lo = max(math.floor((min(ay, ay + ey) - reach - y0) / cell), 0)
        j_hi = min(math.floor((max(ay, ay + ey) + reach - y0) / cell), ny - 1)
        for i in range(i_lo, i_hi + 1):
            px = x0 + (i + 0.5) * cell - ax
            for j in range(j_lo, j_hi + 1):
                py = y0 + (j + 0.5) * cell - ay
                t = (px * ex + py * ey) / length2
                t = min(max(t, 0.0), 1.0)
                qx, qy = px - t * ex, py - t * ey
                dist2 = qx * qx + qy * qy
                if dist2 >= best[i, j] or dist2 > reach * reach:
                    continue
                best[i, j] = dist2
                d = math.sqrt(dist2)
                if ex * py - ey * px < 0.0:
                    d = -d  # right of the centre line
                wl = w_left[k] + t * (w_left[k1] - w_left[k])
                wr = w_right[k] + t * (w_right[k1] - w_right[k])
                code = 0
                if -wr <= d <= wl:
                    code = 1
                    if d >= wl - border or d <= -wr + border:
                        code = 2
                    elif abs(d) <= centre_half:
                        s = s_knots[k] + t * length
                        if gap <= 0.0 or (s % (dash + gap)) < dash:
                            code = 3
                codes[i, j] = code


@numba.njit(cache=True, inline="always")
def _box_hit(
    ox: float,
    oy: float,
    oz: float,
    wx: float,
    wy: float,
    wz: float,
    corners: np.ndarray,
    top: float,
    t_max: float,
) -> tuple[float, int]:  # pragma: no cover - compiled
    """Entry distance of the ray into the vertical prism over ``corners`` (4, 2) up to ``top`` and the face it enters
    (0-3: the side after corner k, 4: the top), or ``(inf, -1)`` where it misses or enters beyond ``t_max``."""
    area = 0.0
    for k in range(4):
        k1 = (k + 1) % 4
        area += corners[k, 0] * corners[k1, 1] - corners[k1, 0] * corners[k, 1]
    sign = 1.0 if area > 0.0 else -1.0
    t_lo, t_hi, face = 0.0, t_max, -1
    for k in range(4):
        k1 = (k + 1) % 4
        ex, ey = corners[k1, 0] - corners[k, 0], corners[k1, 1] - corners[k, 1]
        num = sign * (ex * (oy - corners[k, 1]) - ey * (ox - corners[k, 0]))
        den = sign * (ex * wy - ey * wx)
        if den == 0.0:
            if num < 0.0:
                return np.inf, -1
        elif den > 0.0:
            t = -num / den
            if t > t_lo:
                t_lo, face = t, k
        else:
            t = -num / den
            if t < t_hi:
                t_hi = t
    if wz != 0.0:
        ta, tb = (top - oz) / wz, -oz / wz
        if ta > tb:
            ta, tb = tb, ta
        if ta > t_lo:
            t_lo, face = ta, 4
        t_hi = min(t_hi, tb)
    elif oz < 0.0 or oz > top:
        return np.inf, -1
    if face < 0 or t_lo >= t_hi:
        return np.inf, -1  # no entry (the camera inside the box) or a miss
    return t_lo, face


@numba.njit(cache=True)
def render_car(
    i: int,
    codes: np.ndarray,
    tx0: float,
    ty0: float,
    cell: float,
    palette: np.ndarray,
    sky: np.ndarray,
    dirs: np.ndarray,
    samples: int,
    forward: float,
    height: float,
    xs: np.ndarray,
    ys: np.ndarray,
    yaws: np.ndarray,
    boxes: np.ndarray,
    tops: np.ndarray,
    counts: np.ndarray,
    object_rgb: np.ndarray,
    gray: bool,
    out: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Render car ``i``'s image into ``out[i]`` ``(C, H, W)`` uint8 (C 1: DeepRacer's luminance, 3: RGB)."""
    nx, ny = codes.shape
    c, s = math.cos(yaws[i]), math.sin(yaws[i])
    ox = xs[i] + forward * c
    oy = ys[i] + forward * s
    n_rows, n_cols = out.shape[2], out.shape[3]
    shade = (0.8, 0.65, 0.8, 0.65, 1.0)
    inv = 1.0 / samples
    p = 0
    for r in range(n_rows):
        for col in range(n_cols):
            acc_r = 0.0
            acc_g = 0.0
            acc_b = 0.0
            for _ in range(samples):
                fx, fy, fz = dirs[p, 0], dirs[p, 1], dirs[p, 2]
                p += 1
                wx = c * fx - s * fy
                wy = s * fx + c * fy
                t_ground = -height / fz if fz < 0.0 else np.inf
                t_obj, face = np.inf, -1
                for m in range(counts[i]):
                    t, f = _box_hit(ox, oy, height, wx, wy, fz, boxes[i, m], tops[i, m], min(t_ground, t_obj))
                    if t < t_obj:
                        t_obj, face = t, f
                if face >= 0:
                    k = shade[face]
                    acc_r += k * object_rgb[0]
                    acc_g += k * object_rgb[1]
                    acc_b += k * object_rgb[2]
                elif t_ground < np.inf:
                    ix = math.floor((ox + t_ground * wx - tx0) / cell)
                    iy = math.floor((oy + t_ground * wy - ty0) / cell)
                    code = codes[ix, iy] if (0 <= ix < nx and 0 <= iy < ny) else 0
                    acc_r += palette[code, 0]
                    acc_g += palette[code, 1]
                    acc_b += palette[code, 2]
                else:
                    acc_r += sky[0]
                    acc_g += sky[1]
                    acc_b += sky[2]
            acc_r *= inv
            acc_g *= inv
            acc_b *= inv
            if gray:
                out[i, 0, r, col] = np.uint8(min(0.2989 * acc_r + 0.5870 * acc_g + 0.1140 * acc_b + 0.5, 255.0))
            else:
                out[i, 0, r, col] = np.uint8(min(acc_r + 0.5, 255.0))
                out[i, 1, r, col] = np.uint8(min(acc_g + 0.5, 255.0))
                out[i, 2, r, col] = np.uint8(min(acc_b + 0.5, 255.0))


@numba.njit(cache=True)
def _render(
    codes: np.ndarray,
    tx0: float,
    ty0: float,
    cell: float,
    palette: np.ndarray,
    sky: np.ndarray,
    dirs: np.ndarray,
    samples: int,
    forward: float,
    height: float,
    xs: np.ndarray,
    ys: np.ndarray,
    yaws: np.ndarray,
    boxes: np.ndarray,
    tops: np.ndarray,
    counts: np.ndarray,
    object_rgb: np.ndarray,
    gray: bool,
    out: np.ndarray,
) -> None:  # pragma: no cover - compiled
    for i in range(xs.shape[0]):
        render_car(
            i, codes, tx0, ty0, cell, palette, sky, dirs, samples, forward, height, xs, ys, yaws, boxes, tops,
            counts, object_rgb, gray, out,
        )  # fmt: skip


@numba.njit(cache=True, parallel=True)
def _render_parallel(
    codes: np.ndarray,
    tx0: float,
    ty0: float,
    cell: float,
    palette: np.ndarray,
    sky: np.ndarray,
    dirs: np.ndarray,
    samples: int,
    forward: float,
    height: float,
    xs: np.ndarray,
    ys: np.ndarray,
    yaws: np.ndarray,
    boxes: np.ndarray,
    tops: np.ndarray,
    counts: np.ndarray,
    object_rgb: np.ndarray,
    gray: bool,
    out: np.ndarray,
) -> None:  # pragma: no cover - compiled
    for i in numba.prange(xs.shape[0]):
        render_car(
            i, codes, tx0, ty0, cell, palette, sky, dirs, samples, forward, height, xs, ys, yaws, boxes, tops,
            counts, object_rgb, gray, out,
        )  # fmt: skip


class Camera:
    """A camera model bound to a track's texture: renders a batch of cars in one call.

    Args:
        model: the camera's geometry.
        texture: the track seen from above.
        channels: 1 (DeepRacer's grayscale) or 3 (RGB).
        palette: ``(4, 3)`` RGB of grass, road, border and centre line (default :data:`DEEPRACER_PALETTE`).
        sky_rgb, object_rgb: RGB of the sky and of objects' faces (the top; sides darker).
    """

    def __init__(
        self,
        model: CameraModel,
        texture: TrackTexture,
        channels: int = 1,
        palette: np.ndarray | None = None,
        sky_rgb: tuple[float, float, float] = SKY_RGB,
        object_rgb: tuple[float, float, float] = OBJECT_RGB,
    ) -> None:
        if channels not in (1, 3):
            raise ValueError(f"channels must be 1 or 3, got {channels}")
        self.model = model
        self.texture = texture
        self.channels = channels
        self.palette = np.ascontiguousarray(DEEPRACER_PALETTE if palette is None else palette, dtype=np.float64)
        self.sky = np.array(sky_rgb, dtype=np.float64)
        self.object_rgb = np.array(object_rgb, dtype=np.float64)
        self.dirs = model.rays()
        self._no_boxes: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}

    @property
    def shape(self) -> tuple[int, int, int]:
        """``(channels, height, width)`` of one image."""
        return (self.channels, self.model.height, self.model.width)

    def render(
        self,
        x: np.ndarray,
        y: np.ndarray,
        yaw: np.ndarray,
        boxes: np.ndarray | None = None,
        box_heights: np.ndarray | None = None,
        box_counts: np.ndarray | None = None,
        out: np.ndarray | None = None,
    ) -> np.ndarray:
        """The cars' images.

        Args:
            x, y, yaw: ``(N,)`` car poses (m, rad).
            boxes: ``(N, M, 4, 2)`` footprint corners of the objects each car can see (world metres, in order
                around the footprint, either way round); None: no objects.
            box_heights: ``(N, M)`` their heights, m.
            box_counts: ``(N,)`` how many of the M each car has (the rest is padding); default all M.
            out: ``(N, C, H, W)`` uint8 to fill; default a new array.

        Returns:
            ``(N, C, H, W)`` uint8 images, channel first (SB3's CnnPolicy's layout).
        """
        n = x.shape[0]
        if out is None:
            out = np.empty((n, *self.shape), dtype=np.uint8)
        if boxes is None:
            cached = self._no_boxes.get(n)
            if cached is None:
                cached = self._no_boxes[n] = (
                    np.zeros((n, 1, 4, 2)), np.zeros((n, 1)), np.zeros(n, dtype=np.int64)
                )  # fmt: skip
            boxes, box_heights, box_counts = cached
        else:
            boxes = np.ascontiguousarray(boxes, dtype=np.float64)
            if box_heights is None:
                raise ValueError("box_heights is required with boxes")
            box_heights = np.ascontiguousarray(box_heights, dtype=np.float64)
            if box_counts is None:
                box_counts = np.full(n, boxes.shape[1], dtype=np.int64)
            box_counts = np.ascontiguousarray(box_counts, dtype=np.int64)
        m = self.model
        samples = m.supersample * m.supersample
        kernel = _render_parallel if n * self.dirs.shape[0] >= PARALLEL_FROM_RAYS and n > 1 else _render
        kernel(
            self.texture.codes,
            float(self.texture.origin[0]),
            float(self.texture.origin[1]),
            self.texture.cell_m,
            self.palette,
            self.sky,
            self.dirs,
            samples,
            float(m.forward_m),
            float(m.height_m),
            np.ascontiguousarray(x, dtype=np.float64),
            np.ascontiguousarray(y, dtype=np.float64),
            np.ascontiguousarray(yaw, dtype=np.float64),
            boxes,
            box_heights,
            box_counts,
            self.object_rgb,
            self.channels == 1,
            out,
        )
        return out
