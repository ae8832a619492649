"""The hook through which the lap-time wing hands the env its baseline controller (``action=residual``).

As :mod:`racekit.envs.start_plan`: the classical baseline (the LQR tracker on the limit's plan) lives in the lap-time
wing, above the env; the wing registers its provider when imported, and the first lookup with nothing registered
imports :data:`BUILTIN_BASELINE` by name. :class:`~racekit.envs.core.RaceCore` asks where its action map
``needs_baseline``.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

from racekit.components.actions import BaselineController

#: ``(core) -> controller``: the core (a :class:`~racekit.envs.core.RaceCore`, typed loosely: the provider reads its
#: spec, track and live state) is built but not yet reset.
BaselineProvider = Callable[[Any], BaselineController]

BUILTIN_BASELINE = "racekit.laptime.drivers.residual"

_providers: list[BaselineProvider] = []


def register_baseline(provider: BaselineProvider) -> None:
    """Make ``provider`` answer :func:`baseline_controller_for` (the lap-time wing registers its own on import)."""
    if provider not in _providers:
        _providers.append(provider)


def baseline_controller_for(core: Any) -> BaselineController:
    """A baseline controller for every car of ``core`` (its spec's car on its track)."""
    if not _providers:
        importlib.import_module(BUILTIN_BASELINE)
    return _providers[-1](core)
