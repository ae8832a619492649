"""The baseline controller of ``action=residual``: the classical baseline driving every car of a batch.

Each car gets its own copy of the drivers ``racekit evaluate controller=baseline`` uses (the LQR trackers and the
launch follower share their gains and lines; only the position along the plan is per car). A car that starts at
rest (the evaluation's start line, ``random_start.standing_share``) is driven as the evaluation drives it: the
launch, the standing plan's tracker, half way round the flying plan's. A car that starts moving (a plan start of
``curriculum=racing``, anywhere on the lap) is driven by the flying plan's tracker, which finds its reference point
by a global nearest-chord search at the episode's first step and follows it by arc length from there.

The controllers are scalar, called car by car (about 0.35 ms each on the 2-core machine, see docs/residual.md);
they run once per action step, when the env observes.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np

from racekit.core.errors import ConfigError
from racekit.envs.baseline_hook import register_baseline
from racekit.laptime import cache
from racekit.laptime.drivers.lqr import LaunchThenTrack
from racekit.laptime.drivers.replay import replay_plan, standing_driver_at
from racekit.laptime.limit import solve_limit

# Below this speed a new episode's car counts as standing: the launch drives it, not the flying tracker.
STANDING_SPEED_MPS = 0.5

# The standing drivers built in this process, by limit entry and action rate: the LQR gains take a few seconds to
# compute, and a run builds an env for every selection lap.
_TEMPLATES: dict[tuple[str, float], LaunchThenTrack] = {}


class _CarState:
    """Car ``i`` of a batch's live state as the scalar drivers read it (each field a length-1 view, index 0)."""

    __slots__ = ("_i", "_state")

    def __init__(self, state: Any, i: int) -> None:
        self._state, self._i = state, i

    def __getattr__(self, name: str) -> np.ndarray:
        # Looked up on every read: the backend may replace its arrays between steps.
        return getattr(self._state, name)[self._i : self._i + 1]  # type: ignore[no-any-return]


class _CarBackend:
    __slots__ = ("state",)

    def __init__(self, state: _CarState) -> None:
        self.state = state


class _CarCore:
    """What the scalar drivers read of ``env.core``, for car ``i`` of a batch's core."""

    def __init__(self, core: Any, i: int) -> None:
        self._core, self._i = core, i
        self.spec, self.world, self.track, self.action_map = core.spec, core.world, core.track, core.action_map
        self.backend = _CarBackend(_CarState(core.backend.state, i))

    @property
    def steps(self) -> np.ndarray:
        return self._core.steps[self._i : self._i + 1]  # type: ignore[no-any-return]


class _CarEnv:
    """An env as the scalar drivers see it: only its ``core``."""

    def __init__(self, core: Any, i: int) -> None:
        self.core = _CarCore(core, i)


def _for_car(template: LaunchThenTrack, env: _CarEnv) -> LaunchThenTrack:
    """A copy of ``template`` driving ``env``'s car (the gains, plans and lines shared, the positions its own)."""
    driver = copy.copy(template)
    driver.follower = copy.copy(template.follower)
    driver.tracker = copy.copy(template.tracker)
    driver.then = copy.copy(template.then) if template.then is not None else None
    for part in (driver.follower, driver.tracker, driver.then):
        if part is not None:
            part.env = env  # type: ignore[assignment]
            part.reset()
    return driver


class BatchBaseline:
    """The classical baseline for every car of a core (:class:`~racekit.components.actions.BaselineController`).

    Args:
        core: the env's :class:`~racekit.envs.core.RaceCore` (built, not yet reset).
        template: the standing driver of car 0 (:func:`~racekit.laptime.drivers.replay.standing_driver_at`).
    """

    def __init__(self, core: Any, template: LaunchThenTrack) -> None:
        self.core = core
        self.standing = [_for_car(template, _CarEnv(core, i)) for i in range(core.n)]
        # The flying plan's tracker (the standing driver's second half, or its only tracker without a standing plan).
        self.flying = [d.then if d.then is not None else d.tracker for d in self.standing]
        self.fresh = np.ones(core.n, dtype=bool)
        self.moving = np.zeros(core.n, dtype=bool)  # the episode started moving: the flying tracker drives

    def reset(self, index: np.ndarray) -> None:
        self.fresh[index] = True

    def command(self, index: np.ndarray) -> np.ndarray:
        out = np.empty((len(index), 2))
        st = self.core.backend.state
        for j, i in enumerate(np.asarray(index).tolist()):
            if self.fresh[i]:
                self.fresh[i] = False
                self.moving[i] = abs(float(st.vx[i])) >= STANDING_SPEED_MPS
                self.standing[i].reset()  # its trackers too; the flying one is among them
            driver: Any = self.flying[i] if self.moving[i] else self.standing[i]
            out[j] = driver(None)
        return out


def baseline_for_core(core: Any) -> BatchBaseline:
    """The baseline controller of ``core``'s cars: the replay plan of its car on its track (solved once and kept in
    the limit's cache), the standing plan from the start line."""
    spec = core.spec
    if spec.backend.type != "simple2d":
        raise ConfigError(f"action=residual: the baseline's plan is simple2d's model (got backend={spec.backend.type})")
    track, vehicle = core.track, spec.vehicle
    entry = solve_limit(track, vehicle, check_mesh=False)
    kept = (entry.get("replay_plan"), entry.get("standing_plan"))
    plan, stats = replay_plan(track, vehicle, entry)
    if plan is None:
        raise ConfigError(f"action=residual: no replay plan for {vehicle.name} on {track.name} ({stats})")
    key = (entry["key"], spec.env.action_hz)
    template = _TEMPLATES.get(key)
    if template is None:
        # The standing plan starts where the env puts a car at rest at the start line.
        points, heading, *_ = track.frame_at(np.zeros(1))
        x, y, yaw = float(points[0, 0]), float(points[0, 1]), float(heading[0])
        template = _TEMPLATES[key] = standing_driver_at(_CarEnv(core, 0), entry, plan, x, y, yaw)
        if (entry.get("replay_plan"), entry.get("standing_plan")) != kept:
            cache.store(entry["key"], entry)  # solved here: kept for the next env
    return BatchBaseline(core, template)


register_baseline(baseline_for_core)
