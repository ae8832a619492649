"""The hook through which the lap-time wing hands training its demonstrations (``demo=baseline``).

As :mod:`racekit.envs.start_plan`: the classical baseline lives in the lap-time wing, above the run layer; the wing
registers its provider when imported, and the first lookup with nothing registered imports :data:`BUILTIN_DEMOS`.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from racekit.core.spec import ExperimentSpec
from racekit.tracks import Track


@dataclass(frozen=True)
class Demonstrations:
    """Transitions driven by a demonstrator in the training spec's own env (its observation, action space and
    rate, reward): what an off-policy learner's replay buffer holds.

    Args:
        observations: ``(K, obs_dim)`` float32.
        actions: ``(K, act_dim)`` float32, in the env's action space.
        rewards: ``(K,)``.
        next_observations: ``(K, obs_dim)`` float32 (the terminal observation where an episode ended).
        dones: ``(K,)`` the episode ended by a termination (not a time-out).
        laps: lap times of the demonstrator's completed episodes, s.
    """

    observations: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    next_observations: np.ndarray
    dones: np.ndarray
    laps: tuple[float, ...]

    def __len__(self) -> int:
        return int(self.observations.shape[0])


DemoProvider = Callable[[ExperimentSpec, Track], Demonstrations]

BUILTIN_DEMOS = "racekit.laptime.drivers.demos"

_providers: list[DemoProvider] = []


def register_demos(provider: DemoProvider) -> None:
    """Make ``provider`` answer :func:`demonstrations_for`."""
    if provider not in _providers:
        _providers.append(provider)


def demonstrations_for(spec: ExperimentSpec, track: Track) -> Demonstrations:
    """``spec.demo``'s demonstrations on ``track``."""
    if not _providers:
        importlib.import_module(BUILTIN_DEMOS)
    return _providers[-1](spec, track)
