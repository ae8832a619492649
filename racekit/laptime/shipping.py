"""Which limits racekit ships (:mod:`racekit.laptime.shipped` reads them): the tracks the shipped presets drive, with
the cars they drive them with, named as today's tracks, cars and solver name them. Apart from the reader, which the
cache imports, because this composes configs and builds tracks."""

from __future__ import annotations

from collections.abc import Iterator

from racekit.core.config import load_spec
from racekit.envs.core import build_track
from racekit.laptime import cache
from racekit.laptime.limit import default_key

# (experiment, track set) whose every member's limit ships: the presets' tracks, with their presets' cars.
SHIPPED_SETS = (
    ("racing_multitrack", "tum_train"),
    ("racing_multitrack", "tum_test"),
    ("racing_deepracer_multitrack", "deepracer_train"),
    ("racing_deepracer_multitrack", "deepracer_test"),
)
# Experiments whose one track's limit ships (the default's oval).
SHIPPED_TRACKS = ("racing_batched",)


def problems() -> Iterator[tuple[str, str, str]]:
    """``(cache file name, track, vehicle)`` of every limit racekit ships, as racekit names them today: a shipped
    file that is none of these is stale (its track, car or solver changed)."""
    specs = [load_spec([f"experiment={experiment}", f"track_set={name}"]) for experiment, name in SHIPPED_SETS]
    specs += [load_spec([f"experiment={experiment}"]) for experiment in SHIPPED_TRACKS]
    for spec in specs:
        for track_name, alone in spec.per_track():
            yield cache.file_stem(default_key(build_track(alone), alone.vehicle)), track_name, alone.vehicle.name
