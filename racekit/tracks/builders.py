"""Registry entries for tracks: what a config's ``track: {type: ..., ...}`` section can build.

Each entry's parameters are a pydantic model, so the config validator knows every key and range. Every model has
``reverse`` (drive the track the other way, via :meth:`Track.reversed`), ``width_scale`` and ``width_wave_m`` (the same
centre line on a narrower road, evenly or in waves, via :meth:`Track.narrowed`: a track set's ``width_scales`` trains on
narrowed copies of its members).
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import Field, field_validator

from racekit.core.errors import TrackError
from racekit.core.registry import Params, Registry
from racekit.tracks.generator import generated_track, oval_track
from racekit.tracks.loaders import DEEPRACER_ROUTES, TUM_CIRCUITS, deepracer_route, load_track_file, tum_circuit
from racekit.tracks.track import Track

TRACKS: Registry[Track] = Registry[Track]("track")


class TrackParams(Params):
    """What every track type takes besides its own parameters.

    Args:
        reverse: drive it the other way.
        width_scale: the share of the road's width kept on each side of the centre line, in (0, 1] (1: the road as
            it is).
        width_wave_m: None: ``width_scale`` everywhere. Else the share varies along the lap between 1 and
            ``width_scale``, in waves about this long, m (:meth:`Track.narrowed`).
    """

    reverse: bool = False
    width_scale: float = Field(1.0, gt=0.0, le=1.0, description="share of the road width kept, (0, 1]")
    width_wave_m: float | None = Field(None, gt=0.0, description="narrow in waves this long, m (None: evenly)")


def _finish(track: Track, params: TrackParams) -> Track:
    """``track`` narrowed by ``params.width_scale`` (in waves of ``params.width_wave_m``), then driven the other way
    where ``params.reverse``."""
    track = track.narrowed(params.width_scale, params.width_wave_m)
    return track.reversed() if params.reverse else track


def _pick(value: object, choices: tuple[str, ...], what: str) -> object:
    """Accept a shipped name in any letter case; anything else is an error that lists the choices."""
    if not isinstance(value, str):
        return value
    folded = {choice.lower(): choice for choice in choices}
    if value.lower() not in folded:
        raise ValueError(f"unknown {what} '{value}'; choose one of: {', '.join(choices)}")
    return folded[value.lower()]


class OvalParams(TrackParams):
    """Parameters of the ``oval`` track.

    Args:
        straight: length of each of the two straights, m.
        radius: radius of the two semicircles (centre line), m; must exceed half the width.
        width: road width, m.
        spacing: distance between centre points, m.
        reverse: drive it clockwise instead.
    """

    straight: float = Field(200.0, ge=0.0, description="length of each straight, m")
    radius: float = Field(60.0, gt=0.0, description="radius of the semicircles, m")
    width: float = Field(12.0, gt=0.0, description="road width, m")
    spacing: float = Field(2.0, gt=0.0, description="distance between centre points, m")


class GeneratedParams(TrackParams):
    """Parameters of the ``generated`` track (see :func:`~racekit.tracks.generator.generated_track`).

    Args:
        seed: random seed; the same seed gives the same track.
        length: approximate centre-line length, m.
        width: road width, m.
        n_points: number of centre points.
        elevation_amplitude: peak elevation above/below the start, m; 0 for flat.
        harmonics: number of Fourier harmonics of the shape.
        roughness: size of the shape's perturbation relative to a circle.
        min_radius_factor: tightest radius of curvature, in half-widths.
        elevation_harmonics: highest harmonic (number of hills at most) of the elevation profile.
        reverse: drive it clockwise instead.
    """

    seed: int = Field(0, ge=0, description="random seed")
    length: float = Field(1000.0, gt=0.0, description="approximate centre-line length, m")
    width: float = Field(12.0, gt=0.0, description="road width, m")
    n_points: int = Field(500, ge=16, description="number of centre points")
    elevation_amplitude: float = Field(0.0, ge=0.0, description="peak elevation, m")
    harmonics: int = Field(6, ge=1, le=32, description="Fourier harmonics of the shape")
    roughness: float = Field(0.35, ge=0.0, le=0.8, description="perturbation relative to a circle")
    min_radius_factor: float = Field(3.0, ge=1.0, description="tightest radius, in half-widths")
    elevation_harmonics: int = Field(3, ge=1, le=16, description="highest harmonic of the elevation")


class DeepRacerParams(TrackParams):
    """Parameters of the ``deepracer`` track.

    Args:
        route: one of the shipped AWS DeepRacer routes (:data:`~racekit.tracks.loaders.DEEPRACER_ROUTES`: the file
            stem, DeepRacer's WORLD_NAME), any letter case.
        reverse: drive it the other way.
        dedupe: waypoint indexing: ``true`` drops repeated consecutive waypoints as today's DeepRacer simulator
            does when it loads a route; ``false`` keeps every row of the file, as the 2018-2020 console did (reward
            functions of that era that hard-code waypoint indices were written against it). The road is the same.
    """

    route: str = Field(
        "reinvent_base", description=f"shipped DeepRacer route ({len(DEEPRACER_ROUTES)}): its file stem, WORLD_NAME"
    )
    dedupe: bool = Field(True, description="drop repeated waypoints as today's simulator (false: the 2018-20 console)")

    @field_validator("route", mode="before")
    @classmethod
    def _known_route(cls, value: object) -> object:
        return _pick(value, DEEPRACER_ROUTES, "DeepRacer route")


class TumParams(TrackParams):
    """Parameters of the ``tum`` track.

    Args:
        circuit: one of the shipped TUM racetrack-database circuits (:data:`~racekit.tracks.loaders.TUM_CIRCUITS`),
            any letter case.
        reverse: drive it the other way.
    """

    circuit: str = Field("Spielberg", description="shipped TUM circuit: " + ", ".join(TUM_CIRCUITS))

    @field_validator("circuit", mode="before")
    @classmethod
    def _known_circuit(cls, value: object) -> object:
        return _pick(value, TUM_CIRCUITS, "TUM circuit")


class FileParams(TrackParams):
    """Parameters of the ``file`` track.

    Args:
        path: the track file (DeepRacer ``.npy`` or TUM ``.csv``).
        format: ``auto`` (by extension), ``deepracer`` or ``tum``.
        name: track name; defaults to the file stem.
        reverse: drive it the other way.
        dedupe: for a DeepRacer route, drop repeated consecutive waypoints as today's simulator does (``false``:
            keep them, as the 2018-2020 console did); see :class:`DeepRacerParams`.
    """

    path: str = Field(description="track file: DeepRacer route .npy or TUM .csv")
    format: Literal["auto", "deepracer", "tum"] = "auto"
    name: str | None = None
    dedupe: bool = Field(True, description="DeepRacer .npy: drop repeated waypoints as today's simulator")


@TRACKS.register("oval", OvalParams)
def build_oval(params: OvalParams) -> Track:
    """Oval: two straights and two semicircles (defaults 200 m straights, 60 m radius, 12 m wide)."""
    track = oval_track(straight=params.straight, radius=params.radius, width=params.width, spacing=params.spacing)
    return _finish(track, params)


@TRACKS.register("generated", GeneratedParams)
def build_generated(params: GeneratedParams) -> Track:
    """Seeded random smooth closed track, optionally with hills."""
    track = generated_track(
        seed=params.seed,
        length=params.length,
        width=params.width,
        n_points=params.n_points,
        elevation_amplitude=params.elevation_amplitude,
        harmonics=params.harmonics,
        roughness=params.roughness,
        min_radius_factor=params.min_radius_factor,
        elevation_harmonics=params.elevation_harmonics,
    )
    return _finish(track, params)


@TRACKS.register("deepracer", DeepRacerParams)
def build_deepracer(params: DeepRacerParams) -> Track:
    """AWS DeepRacer track from the shipped route files (Apache-2.0)."""
    return _finish(deepracer_route(params.route, dedupe=params.dedupe), params)


@TRACKS.register("tum", TumParams)
def build_tum(params: TumParams) -> Track:
    """Real circuit from the shipped TUM racetrack-database (LGPL-3.0)."""
    return _finish(tum_circuit(params.circuit), params)


@TRACKS.register("file", FileParams)
def build_file(params: FileParams) -> Track:
    """Track from your own file: DeepRacer route .npy or TUM-format .csv."""
    path = Path(params.path).expanduser()
    if not path.is_file():
        # Name the config key: the user fixes the config, not the loader.
        raise TrackError(f"track.path: file not found: {params.path} (resolved to {path.resolve()})")
    track = load_track_file(path, format=params.format, name=params.name, dedupe=params.dedupe)
    return _finish(track, params)
