"""The hook through which the lap-time wing hands training its plan (``random_start.from_plan``).

As :mod:`racekit.run.limit_hook`: the run layer sits below the lap-time wing and never imports it. The wing
registers its provider when imported; the first lookup with nothing registered imports :data:`BUILTIN_PLAN` by
name.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable

from racekit.core.spec import ExperimentSpec
from racekit.envs.start_plan import StartPlan
from racekit.tracks import Track

PlanProvider = Callable[[ExperimentSpec, Track], StartPlan | None]

BUILTIN_PLAN = "racekit.laptime.limit"

_providers: list[PlanProvider] = []


def register_plan(provider: PlanProvider) -> None:
    """Make ``provider`` answer :func:`start_plan_for` (the lap-time wing registers its own on import)."""
    if provider not in _providers:
        _providers.append(provider)


def start_plan_for(spec: ExperimentSpec, track: Track) -> StartPlan | None:
    """The plan of ``spec``'s car on ``track`` (None: the backend has none, or it could not be computed)."""
    if not _providers:
        importlib.import_module(BUILTIN_PLAN)
    return _providers[-1](spec, track) if _providers else None
