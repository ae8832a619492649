"""What a plugin author imports: the one face of racekit for code that extends it.

A plugin registers components on the family registries and reads the world and the step context; it never needs
racekit's internal modules, which may move between releases while these names stay::

    from racekit.api import REWARDS, RewardTerm, StepContext, TermParams, World

    class HeadingParams(TermParams):
        scale: float = 1.0

    @REWARDS.register("heading_cos", HeadingParams)
    def heading_cos(params: HeadingParams, world: World) -> RewardTerm:
        "Rewards pointing along the centre line."
        return RewardTerm(params, lambda ctx: params.scale * np.cos(ctx.after.heading_error))

Both first-party plugins (``plugins/racekit-smooth``, ``plugins/racekit-deepracer``) import only from here.
"""

from __future__ import annotations

from collections.abc import Sequence

from racekit.backends import BACKENDS
from racekit.backends.base import Backend, CarState, Controls
from racekit.components.actions import ACTIONS, ActionMap
from racekit.components.algos import ALGOS, AlgoEntry
from racekit.components.context import StepContext, World
from racekit.components.observations import OBSERVATIONS, ObservationComponent
from racekit.components.rewards import REWARDS, RewardTerm, TermParams
from racekit.components.terminations import TERMINATIONS, Termination
from racekit.core.config import load_spec
from racekit.core.errors import CheckpointError, ConfigError, PluginError, RacekitError, TrackError
from racekit.core.registry import NoParams, Params, Registry
from racekit.core.spec import ExperimentSpec, validate_config
from racekit.core.trust import check_code
from racekit.envs.core import build_track
from racekit.objects import ObjectWorld
from racekit.run.rundir import RunDir
from racekit.run.summary import EvalSummary, read_summary
from racekit.tracks import TRACKS, Track
from racekit.tracks.track import signed_area
from racekit.vehicles.params import GRAVITY, VehicleParams


def racekit_main(argv: Sequence[str]) -> int:
    """Run the ``racekit`` command line with ``argv``; returns its exit code (a plugin command may end in it)."""
    # Imported on call: the command line loads the plugins, which import this face, so a top-level import would tie
    # every plugin's import to the whole command line.
    from racekit.tools.cli import main

    return main(list(argv))


__all__ = [
    "ACTIONS",
    "ALGOS",
    "BACKENDS",
    "GRAVITY",
    "OBSERVATIONS",
    "REWARDS",
    "TERMINATIONS",
    "TRACKS",
    "ActionMap",
    "AlgoEntry",
    "Backend",
    "CarState",
    "CheckpointError",
    "ConfigError",
    "Controls",
    "EvalSummary",
    "ExperimentSpec",
    "NoParams",
    "ObjectWorld",
    "ObservationComponent",
    "Params",
    "PluginError",
    "RacekitError",
    "Registry",
    "RewardTerm",
    "RunDir",
    "StepContext",
    "TermParams",
    "Termination",
    "Track",
    "TrackError",
    "VehicleParams",
    "World",
    "build_track",
    "check_code",
    "load_spec",
    "racekit_main",
    "read_summary",
    "signed_area",
    "validate_config",
]
