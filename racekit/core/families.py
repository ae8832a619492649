"""The family table: which config group is built from which registry, and in what shape.

This is the one place that says it. Validation (:mod:`racekit.core.spec`), ``racekit list``
(:mod:`racekit.core.catalog`) and the plugin loader read it; a new family is a new row here, its registry, and its
default in ``conf/train.yaml`` (``tests/core/test_families.py`` checks that the two agree).

The core sits below the layers that define the registries, so a row names its registry by ``"module:attribute"``
and :func:`registry` imports that module on first use, the way gymnasium's ``entry_point`` strings name an env.
Importing it is also what registers the family's built-in components.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any, Literal

from racekit.core.registry import Registry

Shape = Literal["one", "named", "model"]


@dataclass(frozen=True)
class Family:
    """One config group and what it is built from.

    Args:
        group: the config group, which is also the top-level key of the composed config (``reward``).
        kind: what one entry is called in messages and ``racekit list`` (``reward term``).
        source: ``"module:attribute"`` of the family's :class:`~racekit.core.registry.Registry` (or, for shape
            ``model``, of the pydantic model the section is validated against).
        shape: ``one``: a single component ``{type: name, ...}``; ``named``: a mapping of named components
            (``reward: {speed: {type: ...}, steer: {type: ...}}``); ``model``: plain values of one model.
    """

    group: str
    kind: str
    source: str
    shape: Shape

    @property
    def mapped(self) -> bool:
        return self.shape == "named"


FAMILIES: tuple[Family, ...] = (
    Family("backend", "backend", "racekit.backends:BACKENDS", "one"),
    Family("track", "track", "racekit.tracks.builders:TRACKS", "one"),
    Family("vehicle", "vehicle", "racekit.vehicles.params:VehicleParams", "model"),
    Family("observation", "observation component", "racekit.components.observations:OBSERVATIONS", "named"),
    Family("action", "action space", "racekit.components.actions:ACTIONS", "one"),
    Family("reward", "reward term", "racekit.components.rewards:REWARDS", "named"),
    Family("termination", "termination", "racekit.components.terminations:TERMINATIONS", "named"),
    Family("algo", "algorithm", "racekit.components.algos:ALGOS", "one"),
)

# Every config group ``racekit list`` shows, in the order a reader meets them: the families, then the groups of
# plain settings (curriculum, demo, objects, track_set) and of presets (experiment).
GROUPS: tuple[str, ...] = (
    *(f.group for f in FAMILIES[:-1]),
    "curriculum",
    "demo",
    "objects",
    "track_set",
    FAMILIES[-1].group,
    "experiment",
)

_BY_GROUP = {f.group: f for f in FAMILIES}


def family(group: str) -> Family:
    """The row of ``group``; KeyError if it is not a family."""
    return _BY_GROUP[group]


def resolve(group: str) -> Any:
    """The object a family's row names (its registry, or the model of a ``model`` section)."""
    module, _, attribute = family(group).source.partition(":")
    return getattr(importlib.import_module(module), attribute)


def registry(group: str) -> Registry[Any]:
    """The registry of the family ``group`` (``one`` or ``named``), with its built-ins registered."""
    found = resolve(group)
    if not isinstance(found, Registry) or found.family != family(group).kind:
        raise TypeError(f"family table: {family(group).source} is not the '{family(group).kind}' registry")
    return found


def registries() -> dict[str, Registry[Any]]:
    """Every family's registry by group, which registers all of racekit's built-in components."""
    return {f.group: registry(f.group) for f in FAMILIES if f.shape != "model"}
