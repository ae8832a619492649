"""Tracks: the :class:`Track` geometry and projection, file loaders, generators, and the ``TRACKS`` registry.

Shipped data: AWS DeepRacer routes (Apache-2.0) and TUM racetrack-database circuits (LGPL-3.0), unmodified, in
``racekit/tracks/data/`` with their licences and sources.
"""

from racekit.tracks.builders import TRACKS
from racekit.tracks.generator import figure_eight, generated_track, oval_track
from racekit.tracks.loaders import (
    DEEPRACER_ROUTES,
    TUM_CIRCUITS,
    deepracer_route,
    load_deepracer,
    load_track_file,
    load_tum,
    tum_circuit,
)
from racekit.tracks.track import Projection, Track

__all__ = [
    "DEEPRACER_ROUTES",
    "TRACKS",
    "TUM_CIRCUITS",
    "Projection",
    "Track",
    "deepracer_route",
    "figure_eight",
    "generated_track",
    "load_deepracer",
    "load_track_file",
    "load_tum",
    "oval_track",
    "tum_circuit",
]
