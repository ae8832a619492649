"""Track file loaders: AWS DeepRacer route ``.npy`` files and TUM racetrack-database ``.csv`` files.

Every problem with a file (missing, unreadable, wrong shape, NaN, too few points, a width <= 0, crossing borders) is a
:class:`~racekit.core.errors.TrackError` whose message starts with the file name and, where it applies, names the row.
The shipped files are read through :mod:`importlib.resources`, so they load from an installed wheel as well as from
a checkout.
"""

from __future__ import annotations

import importlib.resources
import warnings
from pathlib import Path
from typing import Literal

import numpy as np

from racekit.core.errors import TrackError
from racekit.tracks.repair import RouteRepairWarning, close_open_route, drop_repeated_rows, repair_route
from racekit.tracks.track import MAX_COORDINATE_M, Track, signed_area

TrackFormat = Literal["auto", "deepracer", "tum"]

#: The six routes shipped first (each has its own ``track=`` option named after the event).
CLASSIC_ROUTES: tuple[str, ...] = (
    "reinvent_base",
    "reinvent_base_2020",
    "reInvent2019_track",
    "2022_reinvent_champ_ccw",
    "2024_reinvent_champ_ccw",
    "2022_summit_speedway",
)


def _shipped_routes() -> tuple[str, ...]:
    """Every route file in ``racekit/tracks/data/deepracer`` (file stem = route name): the classic six first."""
    folder = importlib.resources.files("racekit.tracks").joinpath("data", "deepracer")
    stems = sorted(p.name[: -len(".npy")] for p in folder.iterdir() if p.name.endswith(".npy"))
    return CLASSIC_ROUTES + tuple(s for s in stems if s not in CLASSIC_ROUTES)


#: Route files shipped in ``racekit/tracks/data/deepracer`` (file stem = DeepRacer's WORLD_NAME = route name).
DEEPRACER_ROUTES: tuple[str, ...] = _shipped_routes()
#: Circuits shipped in ``racekit/tracks/data/tumftm`` (file stem = circuit name).
TUM_CIRCUITS: tuple[str, ...] = (
    "Austin",
    "BrandsHatch",
    "Budapest",
    "Catalunya",
    "Hockenheim",
    "IMS",
    "Melbourne",
    "MexicoCity",
    "Montreal",
    "MoscowRaceway",
    "Norisring",
    "Nuerburgring",
    "Oschersleben",
    "SaoPaulo",
    "Sepang",
    "Shanghai",
    "Sochi",
    "Spielberg",
    "YasMarina",
    "Zandvoort",
)
DEEPRACER_LICENSE = "Apache-2.0 (AWS DeepRacer simapp)"
TUM_LICENSE = "LGPL-3.0 (TUM racetrack-database)"

_TUM_COLUMNS = ("x_m", "y_m", "w_tr_right_m", "w_tr_left_m")


def _fail(path: Path | str, message: str) -> TrackError:
    return TrackError(f"{path}: {message}")


def _first_bad_row(arr: np.ndarray) -> int | None:
    bad = ~np.isfinite(arr).all(axis=1)
    return int(np.argmax(bad)) if bad.any() else None


def _repeated_rows(points: np.ndarray) -> np.ndarray:
    """Rows whose point is the previous row's (to DeepRacer's tolerance)."""
    return np.flatnonzero(np.linalg.norm(np.diff(points, axis=0), axis=1) <= 1e-9) + 1


def _build(path: Path | str, **kwargs: object) -> Track:
    """Construct the track; a TrackError from the geometry checks gets the file name in front."""
    try:
        return Track(**kwargs)  # type: ignore[arg-type]
    except TrackError as exc:
        # Track names vertices "point i"; for a file that is the row.
        raise _fail(path, str(exc).replace(" point ", " row ")) from None


def load_deepracer(
    path: Path | str, name: str | None = None, license: str | None = None, dedupe: bool = False
) -> Track:
    """Load an AWS DeepRacer route ``.npy`` file.

    The file is a float64 array (N, 6): ``[center_x, center_y, inner_x, inner_y, outer_x, outer_y]`` in metres; it
    is a closed loop when row 0 is repeated as row N-1. Inner/outer are the geometric borders; they become left/right
    from the centre line's orientation (counter-clockwise: left = inner). The borders are used as the edges as they
    are, except where DeepRacer's loader accepts a file that makes no valid road (an open route, swapped, pinched or
    crossing borders): those rows are repaired (:mod:`racekit.tracks.repair`) with a :class:`RouteRepairWarning`
    naming the file and the change. The rows (closing row included) are kept in ``waypoints_raw`` and
    ``borders_raw`` so DeepRacer waypoint indices stay valid.

    Args:
        path: the ``.npy`` file.
        name: track name; defaults to the file stem.
        license: licence string to record on the track (``None`` for a user's file).
        dedupe: drop consecutive rows with a repeated centre point, as today's DeepRacer simulator does when it
            loads a route (``True``), or keep every row as the 2018-2020 console did (``False``). Only the
            waypoint list and its indices change: the road is the same.
    """
    path = Path(path)
    if not path.is_file():
        raise _fail(path, "file not found")
    try:
        data = np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError) as exc:  # what numpy raises for a file that is not an .npy array
        raise _fail(path, f"cannot read as a .npy array ({type(exc).__name__}: {exc})") from None
    if data.ndim != 2 or data.shape[1] != 6:
        raise _fail(
            path,
            f"expected an (N, 6) array [center_x, center_y, inner_x, inner_y, outer_x, outer_y], got {data.shape}",
        )
    if not np.issubdtype(data.dtype, np.number):
        raise _fail(path, f"expected a numeric array, got dtype {data.dtype}")
    data = data.astype(np.float64)
    row = _first_bad_row(data)
    if row is not None:
        raise _fail(path, f"NaN or infinite value in row {row}")
    far = np.flatnonzero(np.abs(data).max(axis=1) > MAX_COORDINATE_M)
    if far.size:  # before any repair: one made at 1e12 m would only measure float rounding
        raise _fail(
            path,
            f"row {int(far[0])} has a coordinate of {float(np.abs(data[far[0]]).max()):.3g} m, more than "
            f"{MAX_COORDINATE_M:g} m (10,000 km) from the origin; give metres relative to the track",
        )
    notes: list[str] = []
    repeats = _repeated_rows(data[:, 0:2])
    if repeats.size and 2 * repeats.size >= len(data) - 1:
        # A few repeated points are DeepRacer's own habit; half the file repeating is a file written twice over.
        kept = "dropped, as DeepRacer's simulator does" if dedupe else "the road uses each point once"
        notes.append(f"{repeats.size} of {len(data)} rows repeat the previous row's centre point: {kept}")
    if dedupe:
        data, _ = drop_repeated_rows(data)
    if len(data) < 4:
        raise _fail(path, f"a track needs at least 4 points, got {len(data)} rows")
    if not np.all(data[0] == data[-1]):
        data, note = close_open_route(data)
        notes.append(note)
    data, repairs = repair_route(data)
    notes += repairs
    if notes:
        warnings.warn(f"{path.name}: repaired on load: " + "; ".join(notes), RouteRepairWarning, stacklevel=2)
    centre, inner, outer = data[:, 0:2], data[:, 2:4], data[:, 4:6]
    ccw = signed_area(centre[:-1]) > 0.0
    left, right = (inner, outer) if ccw else (outer, inner)
    return _build(
        path,
        name=name or path.stem,
        centre=centre,
        w_left=None,
        w_right=None,
        left_edge=left,
        right_edge=right,
        waypoints_raw=centre.copy(),
        borders_raw=data[:, 2:6].copy(),
        source=str(path),
        license=license,
    )


def _tum_header(lines: list[str]) -> list[str] | None:
    """Column names from the last comment line before the data, or None if there is no such header."""
    names = None
    for line in lines:
        stripped = line.strip()
        if not stripped:
            continue
        if not stripped.startswith("#"):
            break
        names = [part.strip() for part in stripped.lstrip("#").split(",")]
    return names


def load_tum(path: Path | str, name: str | None = None, license: str | None = None) -> Track:
    """Load a TUM racetrack-database ``tracks/*.csv`` file.

    Header ``# x_m,y_m,w_tr_right_m,w_tr_left_m`` (right width first), one centre point per row in metres, the loop
    closed implicitly. If the header names the four columns in another order they are read by name; without a
    header the TUM order is assumed.

    Args:
        path: the ``.csv`` file.
        name: track name; defaults to the file stem.
        license: licence string to record on the track (``None`` for a user's file).
    """
    path = Path(path)
    if not path.is_file():
        raise _fail(path, "file not found")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise _fail(path, f"cannot read ({exc})") from None
    lines = text.splitlines()
    header = _tum_header(lines)
    order = list(range(4))
    if header is not None and len(header) > 1:
        if sorted(header) != sorted(_TUM_COLUMNS):
            raise _fail(path, f"expected the columns {','.join(_TUM_COLUMNS)}, the header has {','.join(header)}")
        order = [header.index(col) for col in _TUM_COLUMNS]
    # Line numbers of the data rows, so that messages can point into the file.
    data_lines = [i + 1 for i, line in enumerate(lines) if line.strip() and not line.lstrip().startswith("#")]
    if not data_lines:
        raise _fail(path, "no data rows")
    try:
        data = np.loadtxt(path, delimiter=",", comments="#", ndmin=2)
    except ValueError as exc:
        raise _fail(path, f"cannot read as comma-separated numbers ({exc})") from None
    if data.shape[1] != 4:
        raise _fail(path, f"expected 4 columns {','.join(_TUM_COLUMNS)}, got {data.shape[1]}")
    data = data[:, order]

    def where(row: int) -> str:
        line = f" (line {data_lines[row]})" if row < len(data_lines) else ""
        return f"row {row}{line}"

    row = _first_bad_row(data)
    if row is not None:
        raise _fail(path, f"NaN or infinite value in {where(row)}")
    if len(data) < 4:
        raise _fail(path, f"a track needs at least 4 points, got {len(data)} rows")
    repeats = _repeated_rows(data[:, 0:2])
    if repeats.size:
        # The racetrack database has one row per point; a repeat is an export mistake (or the file written twice).
        shown = ", ".join(where(int(r)) for r in repeats[:3]) + (
            f" and {repeats.size - 3} more" if repeats.size > 3 else ""
        )
        raise _fail(
            path, f"{shown} repeat{'s' if repeats.size == 1 else ''} the previous row's point; give each point once"
        )
    for col, label in ((2, "w_tr_right_m"), (3, "w_tr_left_m")):
        bad = np.flatnonzero(data[:, col] <= 0.0)
        if bad.size:
            raise _fail(path, f"{label} must be > 0, got {data[bad[0], col]:g} in {where(int(bad[0]))}")
    return _build(
        path,
        name=name or path.stem,
        centre=data[:, 0:2],
        w_left=data[:, 3],
        w_right=data[:, 2],
        source=str(path),
        license=license,
    )


def load_track_file(
    path: Path | str, format: TrackFormat = "auto", name: str | None = None, dedupe: bool = False
) -> Track:
    """Load a track file.

    Args:
        path: the file: a DeepRacer route ``.npy`` or a TUM racetrack-database ``.csv``.
        format: ``"deepracer"``, ``"tum"``, or ``"auto"`` to choose by extension (``.npy`` -> deepracer,
            ``.csv`` -> tum).
        name: track name; defaults to the file stem.
        dedupe: for a DeepRacer route, drop repeated consecutive waypoints as today's simulator does
            (:func:`load_deepracer`); a TUM file has none to drop.

    Raises:
        TrackError: naming the file (and row) for any problem.
    """
    path = Path(path).expanduser()
    if format == "auto":
        suffix = path.suffix.lower()
        if suffix == ".npy":
            format = "deepracer"
        elif suffix == ".csv":
            format = "tum"
        else:
            raise _fail(
                path, f"cannot tell the format from the extension '{suffix}'; use .npy (DeepRacer) or .csv (TUM)"
            )
    if format == "deepracer":
        return load_deepracer(path, name=name, dedupe=dedupe)
    if format == "tum":
        return load_tum(path, name=name)
    raise TrackError(f"{path}: unknown track format '{format}'; choose auto, deepracer or tum")


def _shipped(folder: str, filename: str) -> importlib.resources.abc.Traversable:
    return importlib.resources.files("racekit.tracks").joinpath("data", folder, filename)


def _resolve(name: str, choices: tuple[str, ...], what: str) -> str:
    if name in choices:
        return name
    folded = {choice.lower(): choice for choice in choices}
    if name.lower() in folded:
        return folded[name.lower()]
    raise TrackError(f"unknown {what} '{name}'. Shipped: {', '.join(choices)}")


def deepracer_route(route: str, dedupe: bool = False) -> Track:
    """One of the shipped DeepRacer routes (see :data:`DEEPRACER_ROUTES`), with its licence recorded.

    Args:
        route: route name, e.g. ``"reinvent_base"`` (case-insensitive).
        dedupe: drop repeated consecutive waypoints as today's simulator does (see :func:`load_deepracer`).
    """
    route = _resolve(route, DEEPRACER_ROUTES, "DeepRacer route")
    resource = _shipped("deepracer", f"{route}.npy")
    with importlib.resources.as_file(resource) as file:
        track = load_deepracer(file, name=route, license=DEEPRACER_LICENSE, dedupe=dedupe)
    track.source = f"racekit/tracks/data/deepracer/{route}.npy"  # the temporary path of a zipped install means nothing
    return track


def tum_circuit(circuit: str) -> Track:
    """One of the shipped TUM racetrack-database circuits (see :data:`TUM_CIRCUITS`), with its licence recorded.

    Args:
        circuit: circuit name, e.g. ``"Spielberg"`` (case-insensitive).
    """
    circuit = _resolve(circuit, TUM_CIRCUITS, "TUM circuit")
    resource = _shipped("tumftm", f"{circuit}.csv")
    with importlib.resources.as_file(resource) as file:
        track = load_tum(file, name=circuit.lower(), license=TUM_LICENSE)
    track.source = f"racekit/tracks/data/tumftm/{circuit}.csv"
    return track
