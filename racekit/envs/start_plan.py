"""Where training episodes may start when they start on the physical limit's plan (``random_start.from_plan``).

The plan is the lap-time wing's: the ``T_ref`` racing line with its speeds. The env sits below that wing and never
imports it: the wing registers its provider here when imported (:func:`register_plan`), and the first lookup with
nothing registered imports :data:`BUILTIN_PLAN` by name. An env asks for its plan at its first from-plan start
(:func:`start_plan_for`), so ``gymnasium.make`` users get the same starts as ``racekit train``; a caller with a plan
of its own hands it over first (:meth:`racekit.envs.core.RaceCore.set_start_plan`).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from racekit.tracks import Track

if TYPE_CHECKING:
    from racekit.core.spec import ExperimentSpec


@dataclass(frozen=True)
class StartPlan:
    """Poses and speeds along a lap, one per plan point, and where the plan is a dynamic solution the rest of the
    car's motion there (``random_start.settled`` starts a car in it).

    Args:
        x, y: ``(K,)`` positions, m.
        yaw: ``(K,)`` body headings, rad.
        speed: ``(K,)`` speeds over ground, m/s.
        segment: ``(K,)`` the track's centre-line segment of each point (the projection's hint at a reset).
        vy: ``(K,)`` lateral velocities in the body frame, m/s (None: not known).
        yaw_rate: ``(K,)`` yaw rates, rad/s (None: not known).
        steer: ``(K,)`` road-wheel angles, rad (None: not known).
        edge_left, edge_right: ``(K,)`` each point's distance to the road's left and right edge, m: how far a start
            may be shifted sideways and stay on the road (None: not known; starts are then shifted unclipped).
    """

    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    speed: np.ndarray
    segment: np.ndarray
    vy: np.ndarray | None = None
    yaw_rate: np.ndarray | None = None
    steer: np.ndarray | None = None
    edge_left: np.ndarray | None = None
    edge_right: np.ndarray | None = None

    @classmethod
    def from_line(
        cls,
        track: Track,
        x: np.ndarray,
        y: np.ndarray,
        speed: np.ndarray,
        yaw: np.ndarray | None = None,
        motion: dict[str, np.ndarray] | None = None,
    ) -> StartPlan:
        """A plan from a closed line's points and speeds; ``yaw`` defaults to the line's own direction.

        Args:
            track: the track the line lies on.
            x, y, speed: ``(K,)`` the line.
            yaw: ``(K,)`` headings, rad; None: the direction from each point's neighbours.
            motion: ``vy``, ``yaw_rate`` and ``steer`` at each point (``(K,)`` each), where the line is a
                dynamic solution; None: only poses and speeds.
        """
        x, y, speed = (np.asarray(a, dtype=np.float64) for a in (x, y, speed))
        if yaw is None:
            # Central differences on the closed line.
            yaw = np.arctan2(np.roll(y, -1) - np.roll(y, 1), np.roll(x, -1) - np.roll(x, 1))
        where = track.project(np.stack([x, y], axis=1))
        _, _, w_left, w_right, _ = track.frame_at(where.s)
        # The road on either side of each point (d is the offset from the centre line, left positive).
        extra: dict[str, np.ndarray] = {"edge_left": w_left - where.d, "edge_right": w_right + where.d}
        if motion is not None:
            moving = {k: np.asarray(motion[k], dtype=np.float64) for k in ("vy", "yaw_rate", "steer")}
            if any(v.shape != x.shape for v in moving.values()):
                shapes = [v.shape for v in moving.values()]
                raise ValueError(f"the plan's motion has {shapes} points, its line {x.shape}")
            extra.update(moving)
        yaw = np.asarray(yaw, dtype=np.float64)
        return cls(x, y, yaw, np.maximum(speed, 0.0), np.asarray(where.index), **extra)

    @property
    def has_motion(self) -> bool:
        """The plan knows each point's lateral velocity, yaw rate and steering (a settled start can use it)."""
        return self.vy is not None and self.yaw_rate is not None and self.steer is not None

    def __len__(self) -> int:
        return int(self.x.shape[0])


PlanProvider = Callable[["ExperimentSpec", Track], StartPlan | None]

BUILTIN_PLAN = "racekit.laptime.limit"

_providers: list[PlanProvider] = []


def register_plan(provider: PlanProvider) -> None:
    """Make ``provider`` answer :func:`start_plan_for` (the lap-time wing registers its own on import)."""
    if provider not in _providers:
        _providers.append(provider)


def start_plan_for(spec: ExperimentSpec, track: Track) -> StartPlan | None:
    """The plan of ``spec``'s car on ``track`` (None: the backend has none, or it could not be computed).

    Args:
        spec: the experiment (its vehicle and backend).
        track: the track its cars drive.
    """
    if not _providers:
        importlib.import_module(BUILTIN_PLAN)
    return _providers[-1](spec, track) if _providers else None
