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
        ends: ``(K,)`` the episode ended here, by a termination or a time-out (None: only where ``dones``).
    """

    observations: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    next_observations: np.ndarray
    dones: np.ndarray
    laps: tuple[float, ...]
    ends: np.ndarray | None = None

    def returns(self, gamma: float) -> np.ndarray:
        """``(K,)`` each transition's discounted return to the end of its episode (nothing bootstrapped after a
        time-out: a value target a little low there)."""
        ends = self.ends if self.ends is not None else self.dones
        out = np.zeros(len(self), dtype=np.float64)
        following = 0.0
        for k in range(len(self) - 1, -1, -1):
            following = float(self.rewards[k]) + (0.0 if ends[k] else gamma * following)
            out[k] = following
        return out

    def __len__(self) -> int:
        return int(self.observations.shape[0])

    def joined(self, other: Demonstrations) -> Demonstrations:
        """These transitions, then ``other``'s."""
        ends = [d.ends if d.ends is not None else d.dones for d in (self, other)]
        return Demonstrations(
            observations=np.concatenate([self.observations, other.observations]),
            actions=np.concatenate([self.actions, other.actions]),
            rewards=np.concatenate([self.rewards, other.rewards]),
            next_observations=np.concatenate([self.next_observations, other.next_observations]),
            dones=np.concatenate([self.dones, other.dones]),
            laps=self.laps + other.laps,
            ends=np.concatenate(ends),
        )


# The demonstrator's episodes driven by another policy where one is given (DAgger: the agent drives, the
# demonstrator labels each state it meets with its own action; rewards are then those of the driver's actions).
DemoProvider = Callable[[ExperimentSpec, Track, Callable[[np.ndarray], np.ndarray] | None], Demonstrations]

BUILTIN_DEMOS = "racekit.laptime.drivers.demos"

_providers: list[DemoProvider] = []


def register_demos(provider: DemoProvider) -> None:
    """Make ``provider`` answer :func:`demonstrations_for`."""
    if provider not in _providers:
        _providers.append(provider)


def demonstrations_for(
    spec: ExperimentSpec, track: Track, driver: Callable[[np.ndarray], np.ndarray] | None = None
) -> Demonstrations:
    """``spec.demo``'s demonstrations on ``track``.

    Args:
        spec: the experiment (its ``demo`` section says which episodes).
        track: the track.
        driver: a policy (observation -> action) that drives the episodes instead of the demonstrator, which then
            only labels each state with its own action (DAgger, Ross et al. 2011). None: the demonstrator drives.
    """
    if not _providers:
        importlib.import_module(BUILTIN_DEMOS)
    return _providers[-1](spec, track, driver)
