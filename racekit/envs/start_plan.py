"""Where training episodes may start when they start on the physical limit's plan (``random_start.from_plan``).

The plan is the lap-time wing's: the ``T_ref`` racing line with its speeds. The env sits below that wing and never
computes it; the runner hands it over (:meth:`racekit.envs.core.RaceCore.set_start_plan`), as does any user who
builds an env and has a plan of their own.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from racekit.tracks import Track


@dataclass(frozen=True)
class StartPlan:
    """Poses and speeds along a lap, one per plan point.

    Args:
        x, y: ``(K,)`` positions, m.
        yaw: ``(K,)`` headings, rad.
        speed: ``(K,)`` speeds, m/s.
        segment: ``(K,)`` the track's centre-line segment of each point (the projection's hint at a reset).
    """

    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    speed: np.ndarray
    segment: np.ndarray

    @classmethod
    def from_line(
        cls, track: Track, x: np.ndarray, y: np.ndarray, speed: np.ndarray, yaw: np.ndarray | None = None
    ) -> StartPlan:
        """A plan from a closed line's points and speeds; ``yaw`` defaults to the line's own direction.

        Args:
            track: the track the line lies on.
            x, y, speed: ``(K,)`` the line.
            yaw: ``(K,)`` headings, rad; None: the direction from each point's neighbours.
        """
        x, y, speed = (np.asarray(a, dtype=np.float64) for a in (x, y, speed))
        if yaw is None:
            # Central differences on the closed line.
            yaw = np.arctan2(np.roll(y, -1) - np.roll(y, 1), np.roll(x, -1) - np.roll(x, 1))
        segment = track.project(np.stack([x, y], axis=1)).index
        return cls(x, y, np.asarray(yaw, dtype=np.float64), np.maximum(speed, 0.0), np.asarray(segment))

    def __len__(self) -> int:
        return int(self.x.shape[0])
