"""The hook through which the physical limit registers itself, and what an evaluation asks it for.

The run layer sits below the lap-time wing and never imports it: the physical limit registers itself here
(:mod:`racekit.laptime.limit` calls :func:`register_limit` when it is imported). Where nothing has registered yet,
the first lookup imports the built-in provider named in :data:`BUILTIN_LIMIT`, the way the family table names its
registries, so a plain ``racekit.run`` caller still gets ``t_ref_s``. A plugin may register another provider
(a backend whose limit is computed elsewhere); the last one registered answers.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from racekit.core.spec import ExperimentSpec
from racekit.tracks import Track


@dataclass(frozen=True)
class LimitPlan:
    """The limit's plan as a lap from rest, in the coordinates an evaluation's trajectory has: distance along the
    track's centre line from the start line.

    Args:
        s: (N,) distance along the centre line, m: increasing, ``s[0] = 0``, ``s[-1]`` the track's length.
        v: (N,) the plan's speed from rest, m/s (``v[0] = 0``).
        t: (N,) the plan's time from the start, s: ``t[0] = 0``, ``t[-1]`` the limit's lap from rest
            (:attr:`LimitReference.t_ref_s`).
        v_flying: (N,) the plan's flying-lap speed, m/s: where its corners are (the launch is none).
        source: what the plan is (``t_ref``: ``T_ref``'s solution; ``qss``: the minimum-curvature line's
            quasi-steady speeds, scaled to the limit's lap time where that comes from another solve).
    """

    s: np.ndarray
    v: np.ndarray
    t: np.ndarray
    v_flying: np.ndarray
    source: str


@dataclass(frozen=True)
class LimitReference:
    """The physical limit of the lap as evaluations drive it.

    Args:
        t_ref_s: minimum lap time from rest at the start line, s (None: no limit for this backend).
        t_ref_flying_s: the flying-lap limit, s.
        estimated: the limit comes from an envelope identified in the backend's own runs, not from its exact model.
        plan: the plan that laps in ``t_ref_s`` (speed and time against distance), for the evaluation's telemetry
            (None: no limit, or a provider without one).
    """

    t_ref_s: float | None
    t_ref_flying_s: float | None
    estimated: bool | None
    plan: LimitPlan | None = None


NO_LIMIT = LimitReference(None, None, None)

LimitProvider = Callable[[ExperimentSpec, Track], LimitReference]

BUILTIN_LIMIT = "racekit.laptime.limit"

_providers: list[LimitProvider] = []


def register_limit(provider: LimitProvider) -> None:
    """Make ``provider`` answer :func:`limit_for` (the lap-time wing registers its own on import)."""
    if provider not in _providers:
        _providers.append(provider)


def limit_for(spec: ExperimentSpec, track: Track) -> LimitReference:
    """The limit of ``spec``'s car on ``track`` on its backend, from the last registered provider."""
    if not _providers:
        importlib.import_module(BUILTIN_LIMIT)
    return _providers[-1](spec, track) if _providers else NO_LIMIT
