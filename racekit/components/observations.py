"""Observation components.

Each component maps a :class:`~racekit.envs.context.StepContext` to an ``(N, size)`` float32 array with fixed
bounds. ``normalize: true`` (the default) scales values to about [-1, 1], which SAC and PPO learn from much
faster; ``normalize: false`` gives the raw SI values the thesis fed its agent.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, Literal

import numpy as np
from pydantic import Field, model_validator

from racekit.components import fused as fz
from racekit.components.context import StepContext, World
from racekit.core.errors import ConfigError
from racekit.core.registry import Params, Registry
from racekit.sensors.camera import Camera, CameraModel, TrackTexture
from racekit.sensors.lidar import GridSet, LidarGrid, cast_objects, cast_rays
from racekit.tracks import Track
from racekit.tracks.atlas import TrackAtlas


class ObservationComponent:
    """A named block of the observation vector.

    Args:
        low, high: ``(size,)`` bounds of the block.
        fn: context -> ``(N, size)`` values (``(N,)`` for a block of size 1).
        fused: what ``fn`` computes, for the env's compiled step (:mod:`racekit.components.fused`): one
            :class:`~racekit.components.fused.FusedColumn` per column, or a
            :class:`~racekit.components.fused.FusedLidar`. None (a plugin's component): the env calls ``fn``.

    The env calls ``fn`` directly on its hot path: put a component's behaviour in ``fn``, not in a subclass's
    ``__call__``.
    """

    def __init__(
        self,
        low: np.ndarray,
        high: np.ndarray,
        fn: Callable[[StepContext], np.ndarray],
        fused: tuple[fz.FusedColumn | fz.AheadColumn, ...] | fz.FusedLidar | None = None,
    ) -> None:
        self.low = np.asarray(low, dtype=np.float32)
        self.high = np.asarray(high, dtype=np.float32)
        self.fn = fn
        self.fused = fused

    @property
    def size(self) -> int:
        return int(self.low.shape[0])

    def __call__(self, ctx: StepContext) -> np.ndarray:
        """``(N, size)`` values; the env clips the whole observation to its bounds once."""
        values = self.fn(ctx)
        return values if values.ndim == 2 else values[:, None]


OBSERVATIONS: Registry[ObservationComponent] = Registry("observation component")


class Scaled(Params):
    """Common parameter: scale to about [-1, 1]."""

    normalize: bool = True


def _scalar(
    low: float, high: float, fn: Callable[[StepContext], np.ndarray], source: fz.Source, scale: float
) -> ObservationComponent:
    """A one-column component whose ``fn`` is ``source * scale``."""
    return ObservationComponent(np.array([low]), np.array([high]), fn, (fz.FusedColumn(source, 1.0, scale),))


@OBSERVATIONS.register("heading_error", Scaled)
def heading_error(params: Scaled, world: World) -> ObservationComponent:
    """Angle between the car's heading and the centre line, rad (thesis theta; left positive)."""
    k = 1.0 / math.pi if params.normalize else 1.0
    return _scalar(-math.pi * k, math.pi * k, lambda ctx: ctx.after.heading_error * k, fz.Source.HEADING_ERROR, k)


@OBSERVATIONS.register("elevation_angle", Scaled)
def elevation_angle(params: Scaled, world: World) -> ObservationComponent:
    """Pitch of the road under the car, rad (nose up positive; 0 on flat tracks)."""
    k = 1.0 / math.pi if params.normalize else 1.0
    return _scalar(-math.pi * k, math.pi * k, lambda ctx: ctx.state.pitch * k, fz.Source.PITCH, k)


class SpeedParams(Scaled):
    """Speed scaling.

    Args:
        scale_mps: speed that maps to 1.0 when normalising, m/s (default: the car's gearing top speed).
    """

    scale_mps: float | None = Field(None, gt=0.0)


def _speed_scale(params: SpeedParams, world: World) -> float:
    if not params.normalize:
        return 1.0
    if params.scale_mps is not None:
        return 1.0 / params.scale_mps
    return 1.0 / world.vehicle.gearing_top_speed_mps


@OBSERVATIONS.register("speed", SpeedParams)
def speed(params: SpeedParams, world: World) -> ObservationComponent:
    """Magnitude of the car's velocity, m/s."""
    k = _speed_scale(params, world)
    return _scalar(0.0, 4.0 if params.normalize else np.inf, lambda ctx: ctx.after.speed * k, fz.Source.SPEED, k)


@OBSERVATIONS.register("centreline_speed", SpeedParams)
def centreline_speed(params: SpeedParams, world: World) -> ObservationComponent:
    """Velocity along the centre-line tangent, m/s (thesis eq. 8; negative when driving the wrong way)."""
    k = _speed_scale(params, world)
    bound = 4.0 if params.normalize else np.inf
    return _scalar(-bound, bound, lambda ctx: ctx.after.centreline_speed * k, fz.Source.CENTRELINE_SPEED, k)


Electric = Literal["rpm", "gear", "throttle", "brake", "steering", "wheel_speed"]
ELECTRICS: tuple[Electric, ...] = ("rpm", "gear", "throttle", "brake", "steering", "wheel_speed")


class ElectricsParams(Scaled):
    """Which electrics to include, in this order.

    Args:
        fields: any of rpm, gear, throttle, brake, steering, wheel_speed.
    """

    fields: list[Electric] = Field(default_factory=lambda: list(ELECTRICS))

    @model_validator(mode="after")
    def _nonempty(self) -> ElectricsParams:
        if not self.fields:
            raise ValueError("fields must name at least one of " + ", ".join(ELECTRICS))
        return self


@OBSERVATIONS.register("electrics", ElectricsParams)
def electrics(params: ElectricsParams, world: World) -> ObservationComponent:
    """Engine and driver-input readings: RPM, gear, throttle, brake, steering, wheel speed."""
    v = world.vehicle
    n_gears = len(v.gearbox.ratios)
    v_scale = _speed_scale(SpeedParams(normalize=params.normalize), world)
    max_steer = v.max_steer_rad
    table: dict[str, tuple[float, float, float, Callable[[StepContext], np.ndarray]]] = {
        # name: (low, high, scale, raw value)
        "rpm": (0.0, v.engine.redline_rpm, 1.0 / v.engine.redline_rpm, lambda c: c.state.rpm),
        "gear": (0.0, float(n_gears), 1.0 / n_gears, lambda c: c.state.gear),
        "throttle": (0.0, 1.0, 1.0, lambda c: c.state.throttle),
        "brake": (0.0, 1.0, 1.0, lambda c: c.state.brake),
        "steering": (-1.0, 1.0, 1.0, lambda c: c.state.steer / max_steer),
        "wheel_speed": (0.0, np.inf, v_scale, lambda c: c.state.wheel_speed),
    }
    # name: (the compiled step's source, its divisor)
    sources = {
        "rpm": (fz.Source.RPM, 1.0), "gear": (fz.Source.GEAR, 1.0), "throttle": (fz.Source.THROTTLE, 1.0),
        "brake": (fz.Source.BRAKE, 1.0), "steering": (fz.Source.STEER, max_steer),
        "wheel_speed": (fz.Source.WHEEL_SPEED, 1.0),
    }  # fmt: skip
    chosen = [table[name] for name in params.fields]
    scales = np.array([c[2] if params.normalize else 1.0 for c in chosen])
    fused = tuple(
        fz.FusedColumn(sources[name][0], sources[name][1], float(scale))
        for name, scale in zip(params.fields, scales, strict=True)
    )
    low = np.array([c[0] for c in chosen]) * scales
    high = np.array([c[1] for c in chosen]) * scales
    if params.normalize:
        # Normalised wheel speed is bounded like the speed component: 4x the top speed is never reached.
        high = np.where(np.isfinite(high), high, 4.0)

    def fn(ctx: StepContext) -> np.ndarray:
        out = np.empty((ctx.steps.shape[0], len(chosen)))
        for j, c in enumerate(chosen):
            out[:, j] = c[3](ctx)
        out *= scales
        return out

    return ObservationComponent(low, high, fn, fused)


class LidarParams(Scaled):
    """A planar LiDAR centred on the car, cast against the track edges.

    Args:
        rays: number of rays, spread evenly over the field of view (both ends included).
        fov_deg: field of view, degrees, centred on the heading (the thesis: 270 = -135..+135).
        range_m: maximum range, m; nothing hit reads as this.
        noise_std_m: standard deviation of Gaussian range noise, m.
        scale_m: with ``normalize``, the distance that reads 1.0, m. Default (None): four road widths, so the
            rays that matter (to the edges beside and ahead) read 0.1-1 whatever the track's scale; dividing by a
            500 m range would squeeze them into 0.01.
        source: ``geometry``: rays cast against the track's edges (and the objects) from the car's pose, on every
            backend; ``backend``: the backend's own LiDAR sensor (``backend=beamng``: BeamNG's ``Lidar``, which
            sees whatever the level holds; docs/beamng.md), binned into the same rays.
    """

    rays: int = Field(31, ge=1, le=4096)
    fov_deg: float = Field(270.0, gt=0.0, le=360.0)
    range_m: float = Field(500.0, gt=0.0)
    noise_std_m: float = Field(0.0, ge=0.0)
    scale_m: float | None = Field(None, gt=0.0)
    source: Literal["geometry", "backend"] = "geometry"


def _mean_width(track_: Track) -> float:
    """The track's mean road width, m (the default length scale of the LiDAR and track-ahead blocks)."""
    return float(np.mean(track_.w_left + track_.w_right))


def _track_index(ctx: StepContext, atlas: TrackAtlas) -> np.ndarray:
    """``(N,)`` each car's track of the set (its segment's)."""
    return ctx.track_index if ctx.track_index is not None else atlas.row_member[ctx.after.index]


@OBSERVATIONS.register("lidar", LidarParams)
def lidar(params: LidarParams, world: World) -> ObservationComponent:
    """Distances to the track edges, and to the objects where there are any, along evenly spread rays, m.

    With a track set each car casts against its own track's edges and its distances are normalised by its own
    track's width, as a run on that track alone casts and normalises them; the upper bound is the largest of the
    tracks'."""
    atlas = world.tracks
    # One grid per track and env, whatever its number of LiDARs (the fused step casts against a single set).
    grids = world.shared.get("lidar_grids")
    if grids is None:
        grids = world.shared["lidar_grids"] = GridSet([LidarGrid(m.edge_segments) for m in atlas.members])
        world.shared["lidar_grid"] = grids.grids[0]  # the first track's, as before sets
    half = math.radians(params.fov_deg) / 2.0
    # A full circle would cast its first and last ray in the same direction.
    if params.fov_deg >= 360.0:
        angles = np.linspace(-half, half, params.rays, endpoint=False)
    else:
        angles = np.linspace(-half, half, params.rays) if params.rays > 1 else np.zeros(1)
    ks = tuple(1.0 / (params.scale_m or 4.0 * _mean_width(m)) if params.normalize else 1.0 for m in atlas.tracks)
    k = ks[0]
    # Per car on a set: float32 like the distances, as `dist * k` rounds a Python float.
    per_car = np.array(ks, dtype=np.float32)[:, None] if len(ks) > 1 else None

    objects = world.objects
    sensor = _backend_lidar(params, world, angles) if params.source == "backend" else None

    def fn(ctx: StepContext) -> np.ndarray:
        a = ctx.after
        if sensor is not None:  # the backend's sensor sees whatever stands in its world
            dist = sensor(ctx.cars)
        elif per_car is None:
            dist = cast_rays(grids.grids[0], a.x, a.y, a.yaw, angles, params.range_m)
        else:  # each car against its own track's grid
            dist = grids.cast(_track_index(ctx, atlas), a.x, a.y, a.yaw, angles, params.range_m)
        if objects is not None and sensor is None:  # each car sees its own world's objects after the step
            rows = objects.packed if ctx.cars is None else objects.packed[ctx.cars]
            cast_objects(a.x, a.y, a.yaw, angles, rows, params.range_m, dist)
        if params.noise_std_m > 0.0:
            dist = np.clip(dist + ctx.rng.normal(0.0, params.noise_std_m, dist.shape), 0.0, params.range_m)
        return dist * k if per_car is None else dist * per_car[_track_index(ctx, atlas)]

    # Noise is drawn from the env's numpy generator, which a compiled kernel cannot share: noisy LiDARs run fn.
    by_track = ks if per_car is not None else None
    compiled = params.noise_std_m == 0.0 and sensor is None
    fused = fz.FusedLidar(grids, angles, params.range_m, k, by_track) if compiled else None
    return ObservationComponent(np.zeros(params.rays), np.full(params.rays, params.range_m * max(ks)), fn, fused)


def _backend_lidar(params: LidarParams, world: World, angles: np.ndarray) -> Callable[[Any], np.ndarray]:
    """The backend's own LiDAR for ``observation.lidar.source=backend``, or a :class:`ConfigError` naming the key."""
    backend = world.shared.get("backend")
    own = getattr(backend, "own_lidar", None)
    if own is None:
        kind = type(backend).__name__ if backend is not None else "this env's"
        raise ConfigError(
            f"observation.lidar.source=backend: the {kind} backend has no LiDAR sensor of its own (backend=beamng "
            "has: BeamNG's Lidar); use observation.lidar.source=geometry"
        )
    return own(params.fov_deg, params.range_m, angles, 1.0 / world.dt)  # type: ignore[no-any-return]


class TrackAheadParams(Scaled):
    """The road ahead along the centre line, and where the car sits on it.

    Args:
        points: points ahead, spread evenly over the reach (the last one at the reach).
        horizon_m: the reach's fixed part, m.
        horizon_s: the reach's part that grows with speed, s (seconds of driving at the current speed); the reach
            is ``max(min_m, horizon_m + horizon_s * speed)``.
        min_m: the shortest reach, m (a standing car still sees the first bend).
        widths: include the road's left and right widths at each point.
        elevation: include the elevation at each point relative to the car's (``auto``: where the track has
            elevation).
        smooth_m: the centre line's curvature is averaged over this arc length first, m (measured centre lines
            carry kinks); None: twice the track's median vertex spacing.
        scale_m: with ``normalize``, lengths are divided by this and curvature multiplied by it, m; None: four
            mean road widths, as the LiDAR (curvature then reads 0.8 in the oval's 60 m bends, widths 0.25).
    """

    points: int = Field(10, ge=1, le=256)
    horizon_m: float = Field(0.0, ge=0.0)
    horizon_s: float = Field(3.0, ge=0.0)
    min_m: float = Field(20.0, gt=0.0)
    widths: bool = True
    elevation: bool | Literal["auto"] = "auto"
    smooth_m: float | None = Field(None, ge=0.0)
    scale_m: float | None = Field(None, gt=0.0)


# Observation bounds of the track-ahead block's values after scaling (never reached on a drivable road).
_AHEAD_BOUND = 16.0


def _ahead_table(track_: Track, step: float, smooth_m: float) -> np.ndarray:
    """``(M, 4)`` curvature, widths and elevation every ``step`` metres of ``track_``'s centre line."""
    arc = np.arange(round(track_.length / step)) * step
    curvature = track_.curvature_at(arc)
    if smooth_m > 0.0:
        # A periodic moving average over smooth_m (an odd number of samples).
        half = max(round(0.5 * smooth_m / step), 0)
        if half > 0:
            kernel = np.ones(2 * half + 1) / (2 * half + 1)
            padded = np.concatenate([curvature[-half:], curvature, curvature[:half]])
            curvature = np.convolve(padded, kernel, mode="valid")
    w_left, w_right = track_.widths_at(arc)
    return np.stack([curvature, w_left, w_right, track_.elevation_at(arc)], axis=1)


@OBSERVATIONS.register("track_ahead", TrackAheadParams)
def track_ahead(params: TrackAheadParams, world: World) -> ObservationComponent:
    """The centre line's curvature and the road's widths at points ahead, the car's lateral offset and heading
    relative to the centre line, its body-frame velocities and yaw rate (elevation ahead where the track has it).

    Columns: offset, heading error, vx, vy, yaw rate, then per point its curvature (and left width, right width,
    elevation difference). Normalised: lengths / ``scale_m``, curvature x ``scale_m``, heading / pi, velocities /
    the car's top speed, yaw rate x ``scale_m`` / top speed (a car at its top speed on a curve of curvature k
    reads like that curvature).
    """
    atlas, vehicle = world.tracks, world.vehicle
    members = atlas.tracks
    # Per track of a set: its own length scale, table and sample step, as a run on that track alone has them.
    scales_m = [params.scale_m or 4.0 * _mean_width(m) for m in members]
    tables, steps = [], []
    for member in members:
        spacing = float(np.median(member.seg_len))
        smooth_m = params.smooth_m if params.smooth_m is not None else 2.0 * spacing
        # Sampled finer than the vertices so that the interpolation adds nothing of its own.
        step = member.length / max(math.ceil(member.length / min(spacing, 1.0)), 8)
        tables.append(_ahead_table(member, step, smooth_m))
        steps.append(step)
    rows = np.array([len(table) for table in tables], dtype=np.int64)
    ahead = fz.FusedAhead(
        table=np.concatenate(tables),
        step=np.array(steps),
        length=np.array([m.length for m in members]),
        horizon_m=params.horizon_m,
        horizon_s=params.horizon_s,
        min_m=params.min_m,
        fractions=np.arange(1, params.points + 1) / params.points,
        base=np.concatenate([[0], np.cumsum(rows)[:-1]]).astype(np.int64),
        rows=rows,
    )
    # The columns are the same on every track: elevation where any track of the set has it ("auto").
    with_elevation = atlas.has_elevation if params.elevation == "auto" else params.elevation
    channels = [fz.CHANNEL_CURVATURE]
    if params.widths:
        channels += [fz.CHANNEL_W_LEFT, fz.CHANNEL_W_RIGHT]
    if with_elevation:
        channels.append(fz.CHANNEL_ELEVATION)
    top = vehicle.gearing_top_speed_mps
    norm = params.normalize

    def channel_scales(scale_m: float) -> dict[int, float]:
        length_k = 1.0 / scale_m if norm else 1.0
        return {
            fz.CHANNEL_CURVATURE: scale_m if norm else 1.0,
            fz.CHANNEL_W_LEFT: length_k,
            fz.CHANNEL_W_RIGHT: length_k,
            fz.CHANNEL_ELEVATION: length_k,
        }

    def car_scales(scale_m: float) -> list[float]:
        """The car's columns' scales: offset, heading error, vx, vy, yaw rate."""
        v_k = 1.0 / top if norm else 1.0
        return [
            1.0 / scale_m if norm else 1.0,
            1.0 / math.pi if norm else 1.0,
            v_k,
            v_k,
            scale_m / top if norm else 1.0,
        ]

    by_track = [car_scales(m) for m in scales_m]  # [track][column]
    channel_by_track = [channel_scales(m) for m in scales_m]
    several = len(members) > 1
    # The car's columns: (source, divisor, low, high) before the points' columns.
    car_columns = [
        (fz.Source.OFFSET, 1.0, -_AHEAD_BOUND, _AHEAD_BOUND),
        (fz.Source.HEADING_ERROR, 1.0, -math.pi, math.pi),
        (fz.Source.VX, 1.0, -4.0, 4.0),
        (fz.Source.VY, 1.0, -4.0, 4.0),
        (fz.Source.YAW_RATE, 1.0, -_AHEAD_BOUND, _AHEAD_BOUND),
    ]
    fused: list[fz.FusedColumn | fz.AheadColumn] = [
        fz.FusedColumn(src, div, by_track[0][j], tuple(s[j] for s in by_track) if several else None)
        for j, (src, div, _, _) in enumerate(car_columns)
    ]
    low = [lo if norm else -np.inf for *_, lo, _ in car_columns]
    high = [hi if norm else np.inf for *_, _, hi in car_columns]
    if norm:  # heading error normalised reads -1..1
        low[1], high[1] = -1.0, 1.0
    for point in range(params.points):
        for channel in channels:
            per_track = tuple(c[channel] for c in channel_by_track) if several else None
            fused.append(fz.AheadColumn(ahead, point, channel, channel_by_track[0][channel], per_track))
            bound = _AHEAD_BOUND if norm else np.inf
            low.append(0.0 if channel in (fz.CHANNEL_W_LEFT, fz.CHANNEL_W_RIGHT) else -bound)
            high.append(bound)
    # (T, columns) scales: row k multiplies the columns of the cars on track k.
    scale_table = np.array([[col.scale if col.per_track is None else col.per_track[k] for col in fused]
                            for k in range(len(members))])  # fmt: skip

    def fn(ctx: StepContext) -> np.ndarray:
        a, st = ctx.after, ctx.state
        track = _track_index(ctx, atlas) if several else None
        raw = (a.d, a.heading_error, st.vx, st.vy, st.yaw_rate)
        out = np.empty((a.s.shape[0], len(fused)))
        for j, (value, (_, div, _, _)) in enumerate(zip(raw, car_columns, strict=True)):
            out[:, j] = (value / div) * (scale_table[0, j] if track is None else scale_table[track, j])
        j = len(car_columns)
        for point in range(params.points):
            for channel in channels:
                values = fz.ahead_values(ahead, a.s, a.speed, point, channel, track)
                out[:, j] = values * (scale_table[0, j] if track is None else scale_table[track, j])
                j += 1
        return out

    return ObservationComponent(np.array(low), np.array(high), fn, tuple(fused))


class ImageObservation(ObservationComponent):
    """An image block: the whole observation when present (a ``uint8`` ``Box`` of shape
    ``(channels * stack, height, width)``, the layout SB3's ``CnnPolicy`` takes without transposing).

    Args:
        shape: ``(channels, height, width)`` of one frame.
        stack: frames stacked along the channels, newest last (the env keeps them per car).
        fn: context -> ``(N, channels, height, width)`` uint8 frames.
    """

    def __init__(self, shape: tuple[int, int, int], stack: int, fn: Callable[[StepContext], np.ndarray]) -> None:
        super().__init__(np.zeros(0), np.zeros(0), fn, None)
        self.shape = shape
        self.stack = stack


class CameraParams(Params):
    """A front camera rendered from the track's geometry (:mod:`racekit.sensors.camera`). The defaults are AWS
    DeepRacer's (``docs/camera.md``): 160 x 120, grayscale, one frame, 1.13 rad horizontal field of view, 15
    degrees down, 0.126 m above the ground and 0.145 m ahead of the car's centre.

    Args:
        width, height: image size, pixels.
        channels: 1 (grayscale, DeepRacer's luminance) or 3 (RGB).
        stack: consecutive frames stacked along the channels (1-4), newest last.
        fov_deg: horizontal field of view, degrees.
        pitch_deg: downward tilt of the camera, degrees.
        height_m: camera height above the ground, m.
        forward_m: camera position ahead of the car's reference point, m.
        supersample: rays per pixel along each axis, averaged (DeepRacer renders 640 x 480 and downsizes).
        border_m: width of the white border lines inside each edge, m.
        centre_m: width of the centre line, m (0: none).
        dash_m, gap_m: the centre line's dashes and gaps, m (gap 0: a solid line).
        texture_cell_m: cell of the track's top-down texture, m (None: 1 cm, coarser on tracks over ~16 M cells).
    """

    width: int = Field(160, ge=8, le=1024)
    height: int = Field(120, ge=8, le=1024)
    channels: Literal[1, 3] = 1
    stack: int = Field(1, ge=1, le=4)
    fov_deg: float = Field(math.degrees(1.13), gt=0.0, lt=180.0)
    pitch_deg: float = Field(15.0, gt=-90.0, lt=90.0)
    height_m: float = Field(0.126, gt=0.0)
    forward_m: float = 0.145
    supersample: int = Field(2, ge=1, le=4)
    border_m: float = Field(0.05, ge=0.0)
    centre_m: float = Field(0.05, ge=0.0)
    dash_m: float = Field(0.15, gt=0.0)
    gap_m: float = Field(0.15, ge=0.0)
    texture_cell_m: float | None = Field(None, gt=0.0)


@OBSERVATIONS.register("camera", CameraParams)
def camera(params: CameraParams, world: World) -> ObservationComponent:
    """A front camera's image of the road, borders, centre line and objects ahead (uint8, channel first)."""
    # One texture per env and paint (the cars of a batch share it).
    key = f"camera_texture {params.texture_cell_m} {params.border_m} {params.centre_m} {params.dash_m} {params.gap_m}"
    texture = world.shared.get(key)
    if texture is None:
        texture = world.shared[key] = TrackTexture(
            world.track, params.texture_cell_m, params.border_m, params.centre_m, params.dash_m, params.gap_m
        )
    model = CameraModel(
        params.width, params.height, math.radians(params.fov_deg), math.radians(params.pitch_deg), params.height_m,
        params.forward_m, params.supersample,
    )  # fmt: skip
    cam = Camera(model, texture, params.channels)

    def fn(ctx: StepContext) -> np.ndarray:
        a = ctx.after
        objects = world.objects
        if objects is None:
            return cam.render(a.x, a.y, a.yaw)
        # The obstacles and bot cars where the step left them, as their models look (not their collision boxes).
        boxes = objects.footprints(visual=True)
        if ctx.cars is not None:
            boxes = boxes[ctx.cars]
        heights = np.broadcast_to(objects.visual_size[:, 2], boxes.shape[:2])
        return cam.render(a.x, a.y, a.yaw, np.ascontiguousarray(boxes), np.ascontiguousarray(heights))

    return ImageObservation(cam.shape, params.stack, fn)
