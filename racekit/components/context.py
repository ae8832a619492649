"""The world and the step context: the one thing observation components, reward terms and terminations see.

Each step the env builds one context for the whole batch. Terms read arrays from it; nothing reaches into the
backend, so every backend gets the same observations, rewards and terminations, and a DeepRacer ``params`` dict
is just another view of the same context.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from racekit.backends.base import CarState
from racekit.objects import ObjectWorld
from racekit.tracks import Track
from racekit.tracks.angles import wrap_angle
from racekit.tracks.atlas import TrackAtlas
from racekit.tracks.track import WindowArg
from racekit.vehicles.params import VehicleParams


@dataclass(frozen=True)
class World:
    """Build-time facts handed to every component factory.

    Args:
        track: the track driven.
        vehicle: the car.
        dt: seconds per env step (1 / action rate).
        shared: scratch space of the components built for one env (its observers, action space, reward terms and
            terminations all get the same World). A plugin keeps state there that several of its components read,
            e.g. per-car quantities computed once per step for a reward term and two terminations. The env also
            records its current stage under ``"stage"`` (see :meth:`~racekit.envs.core.RaceCore.set_stage`), and
            the LiDAR components share the track's bucketed edges under ``"lidar_grid"``.
        objects: the obstacles and bot cars of every car's world (the ``objects`` section), None without any.
            Components read its arrays at step time: after the step in ``ctx.after``'s instant
            (:attr:`~racekit.objects.ObjectWorld.packed`), before it in ``ctx.before``'s
            (:attr:`~racekit.objects.ObjectWorld.before`).
        atlas: every track the batch drives, side by side in one plane (a track set's; the env's one track is an
            atlas of one); None: ``track`` alone (:attr:`tracks` makes one). A car's track is its segment's:
            ``atlas.row_member[ctx.after.index]``. ``track`` is the atlas's first.
    """

    track: Track
    vehicle: VehicleParams
    dt: float
    shared: dict[str, Any] = field(default_factory=dict, compare=False, hash=False, repr=False)
    objects: ObjectWorld | None = field(default=None, compare=False, hash=False, repr=False)
    atlas: TrackAtlas | None = field(default=None, compare=False, hash=False, repr=False)

    @property
    def tracks(self) -> TrackAtlas:
        """The atlas of the tracks driven: :attr:`atlas`, or one of :attr:`track` alone (made once)."""
        if self.atlas is not None:
            return self.atlas
        alone = self.shared.get("atlas")
        if alone is None:
            alone = self.shared["atlas"] = TrackAtlas([self.track])
        return alone  # type: ignore[no-any-return]


@dataclass
class Snapshot:
    """Where N cars are relative to the track at one instant. Every field is ``(N,)``.

    Args:
        x, y, yaw: pose, m and rad.
        speed: magnitude of the velocity, m/s.
        centreline_speed: velocity projected on the centre-line tangent (thesis eq. 8), m/s.
        s: arc position on the centre line, m.
        d: lateral offset, left positive, m.
        index: centre-line segment index (a hint for the next projection).
        heading_error: car heading minus centre-line heading, wrapped to [-pi, pi) (the thesis's theta).
        on_road: the car's reference point is on the road surface.
        distance: arc length driven since the episode started, m (negative when driven backwards).
        damage: accumulated damage, J.
    """

    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    speed: np.ndarray
    centreline_speed: np.ndarray
    s: np.ndarray
    d: np.ndarray
    index: np.ndarray
    heading_error: np.ndarray
    on_road: np.ndarray
    distance: np.ndarray
    damage: np.ndarray

    def take(self, idx: np.ndarray) -> Snapshot:
        return Snapshot(**{k: v[idx] for k, v in self.__dict__.items()})

    def put(self, idx: np.ndarray, other: Snapshot) -> None:
        for k, v in self.__dict__.items():
            v[idx] = getattr(other, k)


def snapshot(
    track: Track | TrackAtlas,
    state: CarState,
    hint: np.ndarray | None,
    previous: Snapshot | None = None,
    window_m: WindowArg = None,
) -> Snapshot:
    """Project the cars onto the track and measure them.

    Args:
        track: the track (or a track set's atlas: each car measured on its own track).
        state: the cars.
        hint: the previous segment indices (keeps the projection right where a centre line crosses itself), or
            None for a global search (after a reset).
        previous: the snapshot one step earlier, to accumulate ``distance``; None at the start of an episode.
        window_m: half-width of the hinted projection's search, m of arc length (see :meth:`Track.project`).
    """
    if hint is not None and previous is not None:
        rows, index, on_road = track.follow_arrays(
            state.x, state.y, state.yaw, state.vx, state.vy, hint, previous.s, previous.distance, window_m
        )
        return Snapshot(
            x=state.x.copy(), y=state.y.copy(), yaw=state.yaw.copy(), speed=rows[5], centreline_speed=rows[4],
            s=rows[0], d=rows[1], index=index, heading_error=rows[3], on_road=on_road, distance=rows[6],
            damage=state.damage.copy(),
        )  # fmt: skip
    if hint is None:
        proj = track.project(np.stack([state.x, state.y], axis=1))
    else:
        proj = track.project_xy(state.x, state.y, hint, window_m)
    heading_error = wrap_angle(state.yaw - proj.heading)
    if previous is None:
        distance = np.zeros(state.x.shape[0])
    else:
        length = track.row_length[proj.index]
        ds = proj.s - previous.s
        ds = (ds + 0.5 * length) % length - 0.5 * length
        distance = previous.distance + ds
    return Snapshot(
        x=state.x.copy(),
        y=state.y.copy(),
        yaw=state.yaw.copy(),
        speed=np.hypot(state.vx, state.vy),
        # v . t_hat (thesis eq. 8), with the body-frame velocity rotated by the heading error.
        centreline_speed=state.vx * np.cos(heading_error) - state.vy * np.sin(heading_error),
        s=proj.s,
        d=proj.d,
        index=proj.index,
        heading_error=heading_error,
        on_road=track.contains_xy(state.x, state.y, proj),
        distance=distance,
        damage=state.damage.copy(),
    )


def restart(
    snap: Snapshot, track: Track | TrackAtlas, state: CarState, idx: np.ndarray, hint: np.ndarray, window_m: WindowArg
) -> None:
    """Measure cars ``idx`` afresh in ``snap``, in place, at the start of new episodes (distance 0).

    Args:
        snap: the batch's snapshot.
        track: the track.
        state: the cars, already placed.
        idx: ``(k,)`` the cars starting.
        hint: ``(k,)`` their start segments (a local search, right on a figure-of-eight).
        window_m: half-width of the hinted search, m.
    """
    # One compiled call, as a step measures the cars, reading and writing the whole batch's arrays at idx.
    track.follow_rows(
        idx,
        (state.x, state.y, state.yaw, state.vx, state.vy, state.damage),
        hint,
        window_m,
        (
            snap.x, snap.y, snap.yaw, snap.speed, snap.centreline_speed, snap.s, snap.d, snap.heading_error,
            snap.distance, snap.damage, snap.index, snap.on_road,
        ),
    )  # fmt: skip


@dataclass
class StepContext:
    """Everything about one step of N cars.

    Args:
        track: the track.
        state: the backend's car state after the step (electrics, actuators).
        before: the snapshot before the action took effect.
        after: the snapshot after.
        action: ``(N, ...)`` the policy's actions as given.
        steer_rate: ``(N,)`` steering rate as a fraction of its maximum, -1..1 (0 for action spaces without one).
        dt: seconds per step.
        steps: ``(N,)`` steps taken in this episode, this one included.
        elapsed: ``(N,)`` seconds since the episode started.
        target_distance: ``(N,)`` arc length that completes the episode (lap fraction x track length), m.
        lap_length: ``(N,)`` the length of each car's track, m (a track set's cars drive tracks of their own);
            None: ``track.length`` for every car.
        track_index: ``(N,)`` int64 each car's track of a set (``world.atlas.members[k]``; 0 for one track); None:
            0 for every car.
        terminated_by: name of each termination that fired this step -> ``(N,)`` bool; filled before rewards.
        failed: ``(N,)`` bool, a failure termination fired (off road, wrong way, damage).
        truncated: ``(N,)`` bool, a truncation (timeout) fired.
        succeeded: ``(N,)`` bool, a success (the lap's distance) ended the episode.
        any_ended: some car failed or ran out of time this step (lets terms skip their masks on the common step); None:
            derive it from ``failed`` and ``truncated``.
        rng: the env's random generator (sensor noise); seeded by ``reset(seed=...)``.
        cars: which of the batch's cars this context holds, in order (a reset observes the new episodes' cars
            only); None: all of them. Components that keep per-car arrays of their own (the objects') index them
            with it.
    """

    track: Track
    state: CarState
    before: Snapshot
    after: Snapshot
    action: np.ndarray
    steer_rate: np.ndarray
    dt: float
    steps: np.ndarray
    elapsed: np.ndarray
    target_distance: np.ndarray
    terminated_by: dict[str, np.ndarray] = field(default_factory=dict)
    failed: np.ndarray | None = None
    truncated: np.ndarray | None = None
    succeeded: np.ndarray | None = None
    any_ended: bool | None = None

    def ended_any(self) -> bool:
        """Whether any car failed or ran out of time this step."""
        if self.any_ended is None:
            assert self.failed is not None and self.truncated is not None
            self.any_ended = bool(self.failed.any() or self.truncated.any())
        return self.any_ended

    rng: np.random.Generator = field(default_factory=np.random.default_rng)
    cars: np.ndarray | None = None
    lap_length: np.ndarray | None = None
    track_index: np.ndarray | None = None
