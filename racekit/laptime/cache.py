"""The limit cache: one JSON file per track geometry, vehicle, grid step and solver version.

Location: ``$RACEKIT_CACHE/limits/`` if set, else ``$XDG_CACHE_HOME/racekit/limits/`` (``~/.cache/racekit/limits/``).
Files are written atomically, so a killed solve never leaves a half-written entry, and a solve holds its entry's
lock (:func:`locked`), so two processes that need the same limit at once (two runs of a sweep side by side, two test
workers) solve it once: the second waits and reads the first's entry. Other lap-time results use the
same store in a sibling folder (``folder``): the envelopes identified in a backend's runs
(:mod:`racekit.laptime.identify`) in ``envelope/``. A limit the cache lacks is looked up among those shipped with
racekit (:mod:`racekit.laptime.shipped`) before it is solved.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from racekit.laptime import shipped
from racekit.laptime.entry import LimitEntry, as_entry
from racekit.run.checkpoints import atomic_write_text
from racekit.tracks import Track
from racekit.vehicles.params import VehicleParams

# Bump when a change to the method changes the numbers: old entries are then ignored.
SOLVER_VERSION = "3"
# The QSS level's own version (``T_qss``, stored in the entry as ``qss_version``; absent: "1"). Bumping it does not
# drop the entries: a hit with another QSS version has its cheap level computed again and is rewritten in place,
# so the solvers' numbers (hours of IPOPT on the full-size circuits) are kept. 2: the cornering drag.
QSS_VERSION = "2"
# The governed cars' own version (in their keys): 2, simple2d's governor caps the speed over ground, not the forward
# speed, and T_ref's problem with it.
GOVERNOR_VERSION = "2"


# The limits' folder under the cache root.
LIMITS = "limits"


def cache_dir(folder: str = LIMITS) -> Path:
    """The folder the limits (or, with ``folder``, another kind of result) are cached in.

    Args:
        folder: the sub-folder of the cache root.
    """
    root = os.environ.get("RACEKIT_CACHE")
    if root:
        return Path(root).expanduser() / folder
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg).expanduser() if xdg else Path.home() / ".cache") / "racekit" / folder


def track_hash(track: Track) -> str:
    """Hash of the geometry the solvers see (centre line and widths), so a renamed file hits and an edited one
    misses."""
    h = hashlib.sha256()
    for arr in (track.centre, track.w_left, track.w_right):
        h.update(np.ascontiguousarray(arr, dtype=np.float64).tobytes())
    return h.hexdigest()[:16]


def vehicle_hash(vehicle: VehicleParams) -> str:
    """Hash of every vehicle parameter (descriptions included: cheap, and never wrong), less the names of the car
    in other simulators (:meth:`~racekit.vehicles.params.VehicleParams.physics_dump`), which the solvers never read."""
    return hashlib.sha256(vehicle.physics_dump().encode()).hexdigest()[:16]


def array_hash(*arrays: np.ndarray) -> str:
    """A short digest of some float arrays (an identified envelope's tables)."""
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    return h.hexdigest()[:12]


def cache_key(track: Track, vehicle: VehicleParams, ds: float, margin_m: float) -> str:
    """The entry name for one solve."""
    hashes = f"{track_hash(track)}_{vehicle_hash(vehicle)}"
    # A governed car's entries from before the governor capped the speed over ground (GOVERNOR_VERSION) are not
    # read: its optimum could crab past the cap; the other cars' are unchanged.
    version = f"{SOLVER_VERSION}g{GOVERNOR_VERSION}" if vehicle.max_speed_mps is not None else SOLVER_VERSION
    return f"{track.name}_{vehicle.name}_{hashes}_ds{ds:.4g}_m{margin_m:.3g}_v{version}"


def file_stem(key: str) -> str:
    """The entry's file name without ``.json``: ``key`` with characters other than letters, digits and ``-_.`` as
    ``-``."""
    return "".join(c if c.isalnum() or c in "-_." else "-" for c in key)


def _path(key: str, folder: str) -> Path:
    return cache_dir(folder) / f"{file_stem(key)}.json"


def load_json(key: str, folder: str) -> dict[str, Any] | None:
    """A cached JSON object from ``folder``, or None (missing or unreadable).

    Args:
        key: its name (characters other than letters, digits, ``-_.`` become ``-`` in the file name).
        folder: the sub-folder of the cache root.
    """
    try:
        return dict(json.loads(_path(key, folder).read_text()))
    except (OSError, ValueError):
        return None


def store_json(key: str, data: dict[str, Any], folder: str, indent: int | None = None) -> Path:
    """Write a JSON object to ``folder`` atomically; return its path.

    Args:
        key: its name.
        data: the object.
        folder: the sub-folder of the cache root.
        indent: JSON indentation (None: one line).
    """
    path = _path(key, folder)
    atomic_write_text(path, json.dumps(data, indent=indent))
    return path


@contextmanager
def locked(key: str, folder: str = LIMITS) -> Iterator[None]:
    """Hold the entry's lock (an exclusive ``flock`` on ``<entry>.lock`` beside it) for the block: wrap the look-up,
    the solve and the store in it, so that a second process asking for the same entry waits for the first's solve
    and then finds it cached, instead of solving it again beside it (seconds to hours of IPOPT, on cores they
    share). The lock goes with the process: a killed solve leaves no stale lock behind.

    Args:
        key: the entry's name.
        folder: the sub-folder of the cache root.
    """
    path = _path(key, folder).with_suffix(".lock")
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def load(key: str) -> LimitEntry | None:
    """The cached limit entry, else the one shipped with racekit (:mod:`racekit.laptime.shipped`), or None."""
    data = load_json(key, LIMITS)
    if data is None:
        data = shipped.load(file_stem(key))
    return as_entry(data) if data is not None else None


def store(key: str, entry: LimitEntry) -> Path:
    """Write a limit entry atomically; return its path. An entry read from racekit's shipped files and changed here
    (its cheap level redone) is the user's own from then on: it loses ``stats.shipped``."""
    data = dict(entry)
    stats = data.get("stats")
    if isinstance(stats, dict) and "shipped" in stats:
        data["stats"] = {k: v for k, v in stats.items() if k != "shipped"}
    return store_json(key, data, LIMITS)
