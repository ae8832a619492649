"""The built-in observation components, reward terms and terminations of a step, in one compiled call.

With one car, an env step spends most of its time in numpy's per-call overhead, not in arithmetic: a dozen
components, each a few small array operations. Every built-in component therefore also describes what its ``fn``
computes (its ``fused`` attribute: a :class:`FusedColumn` per observation column, a :class:`FusedLidar`, or a
:class:`FusedTerm`), and when every component of a spec has such a description, :class:`FusedPlan` computes the
observation, the termination that ends each episode and the reward of every car in one numba call.

The kernel performs the same floating-point operations in the same order as the components' ``fn`` (values in
float64, rounded to float32 where the generic path's observation array rounds them, LiDAR distances in float32),
so both paths give identical arrays (``tests/components/test_fused.py`` compares them on the shipped specs). A spec with
any component that has no description (a plugin's, a LiDAR with noise, a second LiDAR) runs the generic path.

Every op code and its numpy twin, the component's ``fn`` that the kernel's branch of the same name repeats (each
branch names its twin too; module names are those under :mod:`racekit.components`):

====================================  ==========================================================================
op code                               numpy twin
====================================  ==========================================================================
``Source.HEADING_ERROR``              ``observations.heading_error``
``Source.PITCH``                      ``observations.elevation_angle``
``Source.SPEED``                      ``observations.speed``
``Source.CENTRELINE_SPEED``           ``observations.centreline_speed``
``Source.RPM`` ... ``WHEEL_SPEED``    ``observations.electrics`` (one per field; ``STEER``: ``steering``)
``Source.LIDAR``                      ``observations.lidar`` (noiseless), via ``sensors.lidar.cast_car``
``Source.OFFSET`` ... ``YAW_RATE``    ``observations.track_ahead`` (the car's columns)
``Source.AHEAD``                      ``observations.track_ahead`` (the points ahead), via ``ahead_values``
``Source.OFFSET`` ... ``YAW_RATE``    ``observations.track_ahead`` (the car's columns)
``Source.AHEAD``                      ``observations.track_ahead`` (the points ahead), via ``_ahead_value``
``RewardOp.SPEED_SQUARED``            ``rewards.speed_squared`` (``rewards.speed_reward``)
``RewardOp.STEERING_RATE``            ``rewards.steering_rate``
``RewardOp.CRASH``                    ``rewards.crash``
``RewardOp.PROGRESS``                 ``rewards.progress``
``RewardOp.CONSTANT``                 ``rewards.constant``
``RewardOp.CENTRE_OFFSET``            ``rewards.centre_offset``
``RewardOp.LAP_FINISH``               ``rewards.lap_finish``
``RewardOp.OFF_TRACK_ENERGY``         ``rewards.off_track_energy``
``RewardOp.STEERING_CHANGE``          ``rewards.steering_change``
``TerminationOp.OFF_ROAD``            ``terminations.off_road``
``TerminationOp.WRONG_WAY``           ``terminations.wrong_way``
``TerminationOp.DAMAGE``              ``terminations.damage``
``TerminationOp.TIMEOUT``             ``terminations.timeout``
``TerminationOp.STALLED``             ``terminations.stalled``
``TerminationOp.LAP_FRACTION``        ``terminations.lap_fraction``
``When``, ``Kind``                    ``rewards.RewardTerm.__call__`` (``when``); the termination loop of
                                      ``racekit.envs.core.RaceCore.step`` (first that fires, its penalty, kinds)
====================================  ==========================================================================

Names for numba: the op codes are :class:`~enum.IntEnum` members, which a kernel compares with the table's int64
entries as with their int constants. Numba cannot index a tuple with an IntEnum member, though, so the rows of the
tuples the kernels receive (``CAR_*``, ``ELECTRIC_*``, ``LIDAR_*``, ``TABLE_*``) and of the tables' arrays
(``OPS_*``, ``BOUND_*``, ``PARAM_WEIGHT``) are plain module ints, frozen into the kernels at compile time.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import IntEnum
from typing import Any, TypeVar

import numba
import numpy as np

from racekit.sensors.lidar import PARALLEL_FROM_RAYS, GridSet, LidarGrid, cast_car

_T = TypeVar("_T")


class Source(IntEnum):
    """What an observation column reads (:attr:`FusedColumn.source`; the op table's row ``OPS_SOURCE``)."""

    HEADING_ERROR = 0  # the snapshot's heading_error, rad
    PITCH = 1  # the backend state's pitch, rad
    SPEED = 2  # the snapshot's speed, m/s
    CENTRELINE_SPEED = 3  # the snapshot's centreline_speed, m/s
    RPM = 4  # the backend state's electrics, from here to WHEEL_SPEED
    GEAR = 5
    THROTTLE = 6
    BRAKE = 7
    STEER = 8
    WHEEL_SPEED = 9
    LIDAR = 10  # one ray of the plan's FusedLidar (FusedPlan.build expands the LiDAR block into these)
    OFFSET = 11  # the snapshot's d, the lateral offset from the centre line, m
    VX = 12  # the backend state's body-frame velocities and yaw rate, from here to YAW_RATE
    VY = 13
    YAW_RATE = 14
    AHEAD = 15  # one value of the plan's FusedAhead at one point ahead (an AheadColumn)


class RewardOp(IntEnum):
    """A reward term's op (:attr:`FusedTerm.op`; the op table's row ``OPS_REWARD``)."""

    SPEED_SQUARED = 0  # args: alpha
    STEERING_RATE = 1  # args: alpha, beta, absolute (1.0 or 0.0)
    CRASH = 2  # args: gamma, scale
    PROGRESS = 3  # args: per_metre
    CONSTANT = 4  # args: value
    CENTRE_OFFSET = 5  # args: per_metre
    LAP_FINISH = 6  # args: per_mps
    OFF_TRACK_ENERGY = 7  # args: per_jkg
    STEERING_CHANGE = 8  # args: per_metre


class TerminationOp(IntEnum):
    """A termination's op (:attr:`FusedTerm.op`; the op table's row ``OPS_TERMINATION``)."""

    OFF_ROAD = 0  # args: none
    WRONG_WAY = 1  # args: speed_mps
    DAMAGE = 2  # args: max_damage
    TIMEOUT = 3  # args: base_s, per_lap_s, the track's length
    STALLED = 4  # args: speed_mps, the number of slow steps that ends the episode
    LAP_FRACTION = 5  # args: none


class When(IntEnum):
    """A reward term's ``when`` (the op table's row ``OPS_WHEN``): the config's value, upper-cased."""

    NO_FAILURE = 0
    FAILURE = 1
    ALWAYS = 2


class Kind(IntEnum):
    """A termination's ``kind`` (the op table's row ``OPS_KIND``; ``RaceCore`` codes its kinds the same way): the
    config's value, upper-cased."""

    FAILURE = 0
    SUCCESS = 1
    TRUNCATION = 2


# ``FusedPlan.step``'s ``code`` of a car that no termination ended.
NO_TERMINATION = -1
# The op table's unused entries (its rows have different lengths).
_PADDING = -1


def _in_row_order(rows: Mapping[int, _T]) -> tuple[_T, ...]:
    """The values of ``rows`` (row -> value) as a tuple in row order; the rows must be 0 ... len - 1."""
    if sorted(rows) != list(range(len(rows))):
        raise ValueError(f"rows {sorted(rows)} are not 0 ... {len(rows) - 1}")
    return tuple(rows[row] for row in range(len(rows)))


# Rows of ``cars``, the per-car ``(N,)`` arrays of the snapshot the kernels judge and observe (after the step; in
# ``observe``, after a reset).
CAR_HEADING_ERROR = 0
CAR_SPEED = 1
CAR_CENTRELINE_SPEED = 2
CAR_DISTANCE = 3
CAR_OFFSET = 4  # d, the lateral offset from the centre line
CAR_ON_ROAD = 5
CAR_DAMAGE = 6
CAR_X = 7
CAR_Y = 8
CAR_YAW = 9
CAR_S = 10  # the arc position on the centre line
CAR_INDEX = 11  # the centre-line segment (its row of a track set's atlas names the car's track: TABLE_ROW_MEMBER)
# ... and the snapshot's attribute each row holds, in row order.
_CAR_FIELDS = _in_row_order({
    CAR_HEADING_ERROR: "heading_error", CAR_SPEED: "speed", CAR_CENTRELINE_SPEED: "centreline_speed",
    CAR_DISTANCE: "distance", CAR_OFFSET: "d", CAR_ON_ROAD: "on_road", CAR_DAMAGE: "damage", CAR_X: "x", CAR_Y: "y",
    CAR_YAW: "yaw", CAR_S: "s", CAR_INDEX: "index",
})  # fmt: skip


def _pack_cars(snap: Any) -> tuple[np.ndarray, ...]:
    """``cars``: the attributes ``_CAR_FIELDS`` names, in row order (``tests/components/test_fused.py`` checks the
    two agree). Written out rather than an ``attrgetter(*_CAR_FIELDS)``: Python's own attribute loads are
    specialised, and the getters measured 0.25 us a step more (with the electrics')."""
    s = snap
    return (
        s.heading_error, s.speed, s.centreline_speed, s.distance, s.d, s.on_road, s.damage, s.x, s.y, s.yaw, s.s,
        s.index,
    )  # fmt: skip


# Rows of ``electrics``, the per-car ``(N,)`` arrays of the backend's car state the observation reads ...
ELECTRIC_PITCH = 0
ELECTRIC_RPM = 1
ELECTRIC_GEAR = 2
ELECTRIC_THROTTLE = 3
ELECTRIC_BRAKE = 4
ELECTRIC_STEER = 5
ELECTRIC_WHEEL_SPEED = 6
ELECTRIC_VX = 7
ELECTRIC_VY = 8
ELECTRIC_YAW_RATE = 9
# ... and the state's attribute each row holds, in row order.
_ELECTRIC_FIELDS = _in_row_order({
    ELECTRIC_PITCH: "pitch", ELECTRIC_RPM: "rpm", ELECTRIC_GEAR: "gear", ELECTRIC_THROTTLE: "throttle",
    ELECTRIC_BRAKE: "brake", ELECTRIC_STEER: "steer", ELECTRIC_WHEEL_SPEED: "wheel_speed", ELECTRIC_VX: "vx",
    ELECTRIC_VY: "vy", ELECTRIC_YAW_RATE: "yaw_rate",
})  # fmt: skip


def _pack_electrics(state: Any) -> tuple[np.ndarray, ...]:
    """``electrics``: the attributes ``_ELECTRIC_FIELDS`` names, in row order (as :func:`_pack_cars`)."""
    s = state
    return s.pitch, s.rpm, s.gear, s.throttle, s.brake, s.steer, s.wheel_speed, s.vx, s.vy, s.yaw_rate


# Rows of ``lidar``, the LiDAR's grids and rays (:func:`~racekit.sensors.lidar.cast_car`'s arguments): one grid per
# track of a set (:class:`~racekit.sensors.lidar.GridSet`), the (T,) arrays indexed by the car's track.
LIDAR_SEGMENTS = 0  # (M, 4) edge segments
LIDAR_CELL_START = 1  # the grids' CSR lists; track k's starts are CELL_START[GRID_START_LO : GRID_START_HI] of its row
LIDAR_CELL_ITEMS = 2
LIDAR_GRIDS = 3  # (T, 7) float64 per track, columns GRID_*
LIDAR_COS = 4  # (R,) cos and sin of the ray angles relative to the heading (R = 0: no LiDAR)
LIDAR_SIN = 5
LIDAR_RANGE = 6  # m
# Columns of LIDAR_GRIDS (one array, not seven: every array a kernel's tuple holds is copied at each call).
GRID_ORIGIN_X = 0  # m
GRID_ORIGIN_Y = 1
GRID_CELL_SIZE = 2  # m
GRID_NX = 3  # cells along x (a whole number)
GRID_NY = 4
GRID_START_LO = 5  # the track's rows of LIDAR_CELL_START (whole numbers)
GRID_START_HI = 6

# Rows of ``ahead``, the track-ahead block's table and reach (:class:`FusedAhead`); per track of a set, the
# (T,) arrays (one entry for one track).
AHEAD_TABLE = 0  # (M, C) float64 values every SAMPLES_STEP metres of centre line, a column per channel (CHANNEL_*)
AHEAD_SAMPLES = 1  # (T, 4) float64 per track, columns SAMPLES_*
AHEAD_HORIZON_M = 2  # the reach: max(min_m, horizon_m + horizon_s * speed), m
AHEAD_HORIZON_S = 3
AHEAD_MIN_M = 4
AHEAD_FRACTIONS = 5  # (P,) the points' shares of the reach
# Columns of AHEAD_SAMPLES.
SAMPLES_STEP = 0  # m
SAMPLES_LENGTH = 1  # the track's length, m
SAMPLES_BASE = 2  # the track's first row in AHEAD_TABLE (a whole number)
SAMPLES_ROWS = 3  # its number of rows

# Channels of the track-ahead table.
CHANNEL_CURVATURE = 0  # signed curvature of the centre line, 1/m
CHANNEL_W_LEFT = 1  # road width left of the centre line, m
CHANNEL_W_RIGHT = 2
CHANNEL_ELEVATION = 3  # elevation, m (read relative to the car's: the value ahead minus the value at the car)

# Rows of ``tables``, the plan's op and parameter tables (see FusedPlan.__init__).
TABLE_OPS = 0  # (_N_OPS_ROWS, max(D, T, K)) int64 op codes, rows OPS_*
TABLE_PARAMS = 1  # (D + T + K, 4) float64 parameters, a row per column, reward term and termination
TABLE_BOUNDS = 2  # (2, D) float32 observation bounds, rows BOUND_*
TABLE_COUNTS = 3  # (K, N) int64 per-car counters, a row per termination (``stalled``'s)
TABLE_N_COLUMNS = 4  # D, the number of observation columns
TABLE_N_REWARDS = 5  # T, the number of reward terms
TABLE_N_TERMINATIONS = 6  # K, the number of terminations
TABLE_ROW_MEMBER = 7  # (R,) int64 the track (of a set) of each centre-line segment; empty: every car on track 0
TABLE_LAP_LENGTH = 8  # (T,) float64 each track's length, m (``timeout``); empty: the termination's own argument
TABLE_SCALES = 9  # (T, D) float64 each observation column's scale on each track

# Rows of the op table: per observation column its Source; per reward term its RewardOp and When; per termination
# its TerminationOp and Kind. Few arrays, not one per row: each array argument costs the call ~0.1 us to unbox.
OPS_SOURCE = 0
OPS_REWARD = 1
OPS_WHEN = 2
OPS_TERMINATION = 3
OPS_KIND = 4
_N_OPS_ROWS = 5

# Columns of the parameter table: 0 ... MAX_ARGS - 1 hold the op's args (FusedColumn: divisor, scale; a LiDAR
# column: its ray; FusedTerm.args in order), PARAM_WEIGHT a reward term's weight or a termination's penalty.
MAX_ARGS = 3
PARAM_WEIGHT = 3

# Rows of the bounds table.
BOUND_LOW = 0
BOUND_HIGH = 1


@dataclass(frozen=True)
class FusedColumn:
    """One observation column, ``(source / divisor) * scale`` in float64, as the component's ``fn`` computes it.

    Args:
        source: which per-car quantity.
        divisor: divides the raw value first (1.0: none).
        scale: multiplies the result.
        per_track: the scale on each track of a set, where it depends on the track (None: ``scale`` on every one).
    """

    source: Source
    divisor: float = 1.0
    scale: float = 1.0
    per_track: tuple[float, ...] | None = None


@dataclass(frozen=True, eq=False)
class FusedLidar:
    """A noiseless LiDAR block: ``float32(distance) * float32(scale)`` per ray, as :func:`~racekit.sensors.lidar
    .cast_rays` and the component compute it.

    Args:
        grid: the track's bucketed edges (a track set's: each track's).
        angles: ``(R,)`` ray angles relative to the heading, rad.
        range_m: maximum range, m.
        scale: multiplies the distances.
        per_track: the scale on each track of a set (None: ``scale`` on every one).
    """

    grid: GridSet
    angles: np.ndarray
    range_m: float
    scale: float
    per_track: tuple[float, ...] | None = None


@dataclass(frozen=True, eq=False)
class FusedAhead:
    """The centre line ahead of a car, sampled at points spread over a reach that grows with speed.

    Point ``p`` lies ``reach * fractions[p]`` metres ahead along the centre line, where ``reach = max(min_m,
    horizon_m + horizon_s * speed)``; a value there is the linear interpolation of ``table``'s channel between its
    samples (every ``step`` metres, periodic), as :func:`ahead_values` computes it. A track set's tables lie one
    after the other in ``table``: track ``k``'s ``rows[k]`` samples from row ``base[k]``, every ``step[k]`` metres.

    Args:
        table: ``(M, C)`` channel values (``CHANNEL_*``) every ``step`` metres from the start line.
        step: ``(T,)`` m, per track.
        length: ``(T,)`` the track's length, m (``rows * step``).
        horizon_m, horizon_s, min_m: the reach.
        fractions: ``(P,)`` the points' shares of the reach.
        base, rows: ``(T,)`` int64, each track's first row in ``table`` and its number of rows.
    """

    table: np.ndarray
    step: np.ndarray
    length: np.ndarray
    horizon_m: float
    horizon_s: float
    min_m: float
    fractions: np.ndarray
    base: np.ndarray
    rows: np.ndarray


@dataclass(frozen=True, eq=False)
class AheadColumn:
    """One observation column of a :class:`FusedAhead`: ``float32(value * scale)`` of ``channel`` at ``point``.

    Args:
        ahead: the block.
        point: index into ``ahead.fractions``.
        channel: ``CHANNEL_*``.
        scale: multiplies the value.
        per_track: the scale on each track of a set (None: ``scale`` on every one).
    """

    ahead: FusedAhead
    point: int
    channel: int
    scale: float
    per_track: tuple[float, ...] | None = None


def ahead_values(
    ahead: FusedAhead, s: np.ndarray, speed: np.ndarray, point: int, channel: int, track: np.ndarray | None = None
) -> np.ndarray:
    """``(N,)`` the value of ``channel`` at ``point`` ahead of cars at arc positions ``s`` driving at ``speed``:
    the numpy twin of :func:`_ahead_value`, the same operations in the same order.

    Args:
        track: ``(N,)`` int64 each car's track of a set (None: the first, the only one of a one-track run).
    """
    k = np.zeros(np.shape(s), dtype=np.int64) if track is None else track
    length = ahead.length[k]
    reach = np.maximum(ahead.min_m, ahead.horizon_m + ahead.horizon_s * speed)
    value = _interpolate(ahead, (s + reach * ahead.fractions[point]) % length, channel, k)
    if channel == CHANNEL_ELEVATION:
        value = value - _interpolate(ahead, s % length, channel, k)
    return value


def _interpolate(ahead: FusedAhead, arc: np.ndarray, channel: int, track: np.ndarray) -> np.ndarray:
    u = arc / ahead.step[track]
    floor = np.floor(u)
    m, base = ahead.rows[track], ahead.base[track]
    i0 = floor.astype(np.int64) % m
    i1 = (i0 + 1) % m
    column = ahead.table[:, channel]
    return column[base + i0] + (u - floor) * (column[base + i1] - column[base + i0])


@dataclass(frozen=True, eq=False)
class FusedTerm:
    """A reward term's or termination's op and parameters.

    Args:
        op: the op code.
        args: its parameters, in the order the kernel reads them (at most ``MAX_ARGS``; see each op's comment).
        state: per-car state the op keeps between steps, shared with the component's ``fn`` (``stalled``: its
            counter, under ``"count"``).
    """

    op: RewardOp | TerminationOp
    args: tuple[float, ...] = ()
    state: dict[str, Any] | None = field(default=None, compare=False)


class FusedPlan:
    """The compiled form of one env's observation components, reward terms and terminations.

    Build it with :meth:`build`, which returns None unless every component has a ``fused`` description.

    Args:
        columns: per observation column, a FusedColumn, an AheadColumn or (FusedLidar, ray index).
        low, high: ``(D,)`` observation bounds.
        rewards: (op, when, weight, args) per reward term.
        terminations: (op, kind, penalty, args, state) per termination.
        lidar: the spec's one LiDAR, or None.
        n: number of cars.
        row_member: ``(R,)`` int64 the track of a set each centre-line segment belongs to (a car's track is its
            segment's), None: one track.
        lap_lengths: ``(T,)`` each track's length, m, None: one track (``timeout`` reads its own argument).
    """

    def __init__(
        self,
        columns: list[FusedColumn | AheadColumn | tuple[FusedLidar, int]],
        low: np.ndarray,
        high: np.ndarray,
        rewards: list[tuple[RewardOp, When, float, tuple[float, ...]]],
        terminations: list[tuple[TerminationOp, Kind, float, tuple[float, ...], dict[str, Any] | None]],
        lidar: FusedLidar | None,
        n: int,
        row_member: np.ndarray | None = None,
        lap_lengths: np.ndarray | None = None,
    ) -> None:
        d, n_rewards, k = len(columns), len(rewards), len(terminations)
        n_tracks = 1 if lap_lengths is None else len(lap_lengths)
        # Op codes, a row per OPS_*; parameters, a row per observation column, then per reward term, then per
        # termination (columns: see PARAM_WEIGHT); each column's scale on each track.
        self.ops = np.full((_N_OPS_ROWS, max(d, n_rewards, k, 1)), _PADDING, dtype=np.int64)
        self.params = np.zeros((d + n_rewards + k, MAX_ARGS + 1))
        self.scales = np.zeros((n_tracks, d))

        def per_track(scale: float, given: tuple[float, ...] | None) -> tuple[float, ...]:
            if given is None:
                return (scale,) * n_tracks
            if len(given) != n_tracks:
                raise ValueError(f"a column has {len(given)} scales per track for {n_tracks} tracks")
            return given

        for c, col in enumerate(columns):
            if isinstance(col, FusedColumn):
                self.ops[OPS_SOURCE, c] = col.source
                self.params[c, :2] = col.divisor, col.scale
                self.scales[:, c] = per_track(col.scale, col.per_track)
            elif isinstance(col, AheadColumn):
                self.ops[OPS_SOURCE, c] = Source.AHEAD
                self.params[c, :3] = col.point, col.channel, col.scale
                self.scales[:, c] = per_track(col.scale, col.per_track)
            else:
                self.ops[OPS_SOURCE, c] = Source.LIDAR
                self.params[c, 0] = col[1]
                # The distances are float32 and so is their scale (the component multiplies in float32).
                self.scales[:, c] = np.asarray(per_track(col[0].scale, col[0].per_track), dtype=np.float32)
        for t, (reward_op, when, weight, args) in enumerate(rewards):
            self.ops[OPS_REWARD, t], self.ops[OPS_WHEN, t] = reward_op, when
            self.params[d + t, : len(args)] = _args(args)
            self.params[d + t, PARAM_WEIGHT] = weight
        # One counter row per termination (used by `stalled` only), shared with the component's fn.
        self.counts = np.zeros((k, n), dtype=np.int64)
        for j, (termination_op, kind, penalty, args, state) in enumerate(terminations):
            self.ops[OPS_TERMINATION, j], self.ops[OPS_KIND, j] = termination_op, kind
            self.params[d + n_rewards + j, : len(args)] = _args(args)
            self.params[d + n_rewards + j, PARAM_WEIGHT] = penalty
            if state is not None:
                state["count"] = self.counts[j]
        self.bounds = np.ascontiguousarray(
            np.stack(_in_row_order({BOUND_LOW: low, BOUND_HIGH: high})), dtype=np.float32
        )
        if lidar is None:
            grid = GridSet([LidarGrid(np.array([[0.0, 0.0, 1.0, 0.0]]))] * n_tracks)
            angles, range_m = np.zeros(0), 0.0
        else:
            grid, angles, range_m = lidar.grid, lidar.angles, float(lidar.range_m)
        self.grid = grid
        self.scratch = np.empty((n, angles.shape[0]), dtype=np.float32)
        self.parallel = n * max(angles.shape[0], 1) >= PARALLEL_FROM_RAYS
        self._lidar = _in_row_order({
            LIDAR_SEGMENTS: grid.segments, LIDAR_CELL_START: grid.cell_start, LIDAR_CELL_ITEMS: grid.cell_items,
            LIDAR_GRIDS: np.ascontiguousarray(np.stack(_in_row_order({
                GRID_ORIGIN_X: grid.origin_x, GRID_ORIGIN_Y: grid.origin_y, GRID_CELL_SIZE: grid.cell_size,
                GRID_NX: grid.nx, GRID_NY: grid.ny, GRID_START_LO: grid.start_base[:-1],
                GRID_START_HI: grid.start_base[1:],
            }), axis=1).astype(np.float64)),
            LIDAR_COS: np.ascontiguousarray(np.cos(angles)), LIDAR_SIN: np.ascontiguousarray(np.sin(angles)),
            LIDAR_RANGE: range_m,
        })  # fmt: skip
        aheads = {id(col.ahead): col.ahead for col in columns if isinstance(col, AheadColumn)}
        if len(aheads) > 1:
            raise ValueError("a fused plan reads at most one track-ahead block")
        ahead = next(iter(aheads.values()), None)
        if ahead is None:
            one, zero = np.ones(n_tracks), np.zeros(n_tracks, dtype=np.int64)
            ahead = FusedAhead(np.zeros((1, 4)), one, one, 0.0, 0.0, 0.0, np.zeros(1), zero, zero + 1)
        self._ahead = _in_row_order({
            AHEAD_TABLE: np.ascontiguousarray(ahead.table, dtype=np.float64),
            AHEAD_SAMPLES: np.ascontiguousarray(np.stack(_in_row_order({
                SAMPLES_STEP: ahead.step, SAMPLES_LENGTH: ahead.length, SAMPLES_BASE: ahead.base,
                SAMPLES_ROWS: ahead.rows,
            }), axis=1).astype(np.float64)),
            AHEAD_HORIZON_M: float(ahead.horizon_m),
            AHEAD_HORIZON_S: float(ahead.horizon_s), AHEAD_MIN_M: float(ahead.min_m),
            AHEAD_FRACTIONS: np.ascontiguousarray(ahead.fractions, dtype=np.float64),
        })  # fmt: skip
        no_rows = np.zeros(0, dtype=np.int64)
        self._tables = _in_row_order({
            TABLE_OPS: self.ops, TABLE_PARAMS: self.params, TABLE_BOUNDS: self.bounds, TABLE_COUNTS: self.counts,
            TABLE_N_COLUMNS: d, TABLE_N_REWARDS: n_rewards, TABLE_N_TERMINATIONS: k,
            TABLE_ROW_MEMBER: no_rows if row_member is None else np.ascontiguousarray(row_member, dtype=np.int64),
            TABLE_LAP_LENGTH: np.zeros(0) if lap_lengths is None else np.ascontiguousarray(lap_lengths, np.float64),
            TABLE_SCALES: self.scales,
        })  # fmt: skip
        self._all = np.arange(n, dtype=np.int64)
        #: ``(N,)`` int64 the order the step evaluates the cars in (a track set's env sorts them by track, so each
        #: track's tables stay in the cache while its cars are evaluated); every car once. Default: 0 ... N - 1.
        self.order = self._all
        self._zeros, self._no_steps = np.zeros(n), np.zeros(n, dtype=np.int64)

    @classmethod
    def build(
        cls,
        observers: list[Any],
        rewards: list[Any],
        terminations: list[Any],
        n: int,
        row_member: np.ndarray | None = None,
        lap_lengths: np.ndarray | None = None,
    ) -> FusedPlan | None:
        """The plan for these components (the env's, in config order), or None if any has no ``fused``
        description or the observation has more than one LiDAR (``row_member``, ``lap_lengths``: a track set's,
        as in the constructor)."""
        columns: list[FusedColumn | AheadColumn | tuple[FusedLidar, int]] = []
        lidar: FusedLidar | None = None
        aheads: set[int] = set()
        for observer in observers:
            fused = getattr(observer, "fused", None)
            if isinstance(fused, FusedLidar):
                if lidar is not None:
                    return None
                lidar = fused
                columns += [(fused, j) for j in range(fused.angles.shape[0])]
            elif isinstance(fused, tuple) and len(fused) == observer.size:
                aheads |= {id(col.ahead) for col in fused if isinstance(col, AheadColumn)}
                if len(aheads) > 1:
                    return None
                columns += list(fused)
            else:
                return None
        reward_rows: list[tuple[RewardOp, When, float, tuple[float, ...]]] = []
        for term in rewards:
            fused = getattr(term, "fused", None)
            if not isinstance(fused, FusedTerm) or not isinstance(fused.op, RewardOp):
                return None
            reward_rows.append((fused.op, When[term.when.upper()], float(term.weight), fused.args))
        termination_rows: list[tuple[TerminationOp, Kind, float, tuple[float, ...], dict[str, Any] | None]] = []
        for _, term in terminations:
            fused = getattr(term, "fused", None)
            if not isinstance(fused, FusedTerm) or not isinstance(fused.op, TerminationOp):
                return None
            termination_rows.append((fused.op, Kind[term.kind.upper()], float(term.penalty), fused.args, fused.state))
        low = np.concatenate([o.low for o in observers])
        high = np.concatenate([o.high for o in observers])
        return cls(columns, low, high, reward_rows, termination_rows, lidar, n, row_member, lap_lengths)

    def step(
        self,
        before: Any,
        after: Any,
        state: Any,
        steer_rate: np.ndarray,
        elapsed: np.ndarray,
        target: np.ndarray,
        steps: np.ndarray,
        obs: np.ndarray,
        reward: np.ndarray,
        code: np.ndarray,
    ) -> int:
        """Fill ``obs`` (N, D), ``reward`` (N,) and ``code`` (N,), the index of the termination that ended each
        episode (``NO_TERMINATION``: none), for one step of all cars; return how many episodes ended.

        Args:
            before, after: the snapshots before and after the step.
            state: the backend's car state.
            steer_rate, elapsed, target, steps: as in :class:`~racekit.components.context.StepContext`.
            obs, reward, code: the outputs.
        """
        cars, electrics, distance_before = _pack_cars(after), _pack_electrics(state), before.distance
        lidar, ahead, tables, scratch, order = self._lidar, self._ahead, self._tables, self.scratch, self.order
        if self.parallel:
            return int(_step_parallel(
                order, cars, electrics, distance_before, steer_rate, elapsed, target, steps, lidar, ahead, tables,
                scratch, obs, reward, code,
            ))  # fmt: skip
        return int(_evaluate(
            order, True, cars, electrics, distance_before, steer_rate, elapsed, target, steps, lidar, ahead,
            tables, scratch, obs, reward, code,
        ))  # fmt: skip

    def observe(self, rows: np.ndarray, snap: Any, state: Any, obs: np.ndarray) -> None:
        """Fill ``obs[rows]`` with the observations of cars ``rows`` (after a reset), from ``snap`` and ``state``."""
        zeros, no_steps = self._zeros, self._no_steps
        # The step's kernel, observing only: the judging inputs are placeholders of the same types (one compiled
        # function for both, not two: compiling costs seconds on a cold cache).
        _evaluate(
            np.ascontiguousarray(rows, dtype=np.int64), False, _pack_cars(snap), _pack_electrics(state), snap.distance,
            zeros, zeros, zeros, no_steps, self._lidar, self._ahead, self._tables, self.scratch, obs, zeros, no_steps,
        )  # fmt: skip


def _args(args: tuple[float, ...]) -> tuple[float, ...]:
    """``args``, checked to fit the parameter table."""
    if len(args) > MAX_ARGS:
        raise ValueError(f"a fused op takes at most {MAX_ARGS} args, got {len(args)}: {args}")
    return args


@numba.njit(cache=True)
def _observe_car(
    i: int,
    cars: tuple[np.ndarray, ...],
    electrics: tuple[np.ndarray, ...],
    lidar: tuple[Any, ...],
    ahead: tuple[Any, ...],
    tables: tuple[Any, ...],
    scratch: np.ndarray,
    obs: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Observation row ``i``: each column's value as its component computes it, clipped to the bounds.

    Args:
        i: the car.
        cars: the snapshot's ``(N,)`` arrays, rows ``CAR_*``.
        electrics: the backend state's ``(N,)`` arrays, rows ``ELECTRIC_*``.
        lidar: the LiDAR's grid and rays, rows ``LIDAR_*``.
        ahead: the track-ahead table and reach, rows ``AHEAD_*``.
        tables: the plan's tables, rows ``TABLE_*``.
        scratch: ``(N, R)`` float32 LiDAR distances.
        obs: ``(N, D)`` float32 output.
    """
    ops, params, bounds, scales = tables[TABLE_OPS], tables[TABLE_PARAMS], tables[TABLE_BOUNDS], tables[TABLE_SCALES]
    m = _track_of(i, cars, tables)
    cos_a = lidar[LIDAR_COS]
    if cos_a.shape[0] > 0:
        # The car's own track's grid (the tracks of a set overlap in the plane); one track's: the whole list.
        grids = lidar[LIDAR_GRIDS]
        starts = lidar[LIDAR_CELL_START]
        if grids.shape[0] > 1:
            starts = starts[int(grids[m, GRID_START_LO]) : int(grids[m, GRID_START_HI])]
        cast_car(
            i, lidar[LIDAR_SEGMENTS], starts, lidar[LIDAR_CELL_ITEMS], grids[m, GRID_ORIGIN_X],
            grids[m, GRID_ORIGIN_Y], grids[m, GRID_CELL_SIZE], int(grids[m, GRID_NX]), int(grids[m, GRID_NY]),
            cars[CAR_X], cars[CAR_Y], cars[CAR_YAW], cos_a, lidar[LIDAR_SIN], lidar[LIDAR_RANGE], scratch,
        )  # fmt: skip
    for c in range(tables[TABLE_N_COLUMNS]):
        src = ops[OPS_SOURCE, c]
        if src == Source.LIDAR:  # observations.lidar
            # float32 x float32, as the component's numpy
            value = scratch[i, int(params[c, 0])] * np.float32(scales[m, c])
        elif src == Source.AHEAD:  # observations.track_ahead (fused.ahead_values)
            point, channel = int(params[c, 0]), int(params[c, 1])
            raw = _ahead_value(ahead, cars[CAR_S][i], cars[CAR_SPEED][i], point, channel, m)
            value = np.float32(raw * scales[m, c])
        else:
            if src == Source.HEADING_ERROR:  # observations.heading_error
                raw = cars[CAR_HEADING_ERROR][i]
            elif src == Source.PITCH:  # observations.elevation_angle
                raw = electrics[ELECTRIC_PITCH][i]
            elif src == Source.SPEED:  # observations.speed
                raw = cars[CAR_SPEED][i]
            elif src == Source.CENTRELINE_SPEED:  # observations.centreline_speed
                raw = cars[CAR_CENTRELINE_SPEED][i]
            elif src == Source.RPM:  # observations.electrics, from here to WHEEL_SPEED
                raw = electrics[ELECTRIC_RPM][i]
            elif src == Source.GEAR:
                raw = float(electrics[ELECTRIC_GEAR][i])
            elif src == Source.THROTTLE:
                raw = electrics[ELECTRIC_THROTTLE][i]
            elif src == Source.BRAKE:
                raw = electrics[ELECTRIC_BRAKE][i]
            elif src == Source.STEER:  # the field `steering`: divided by the maximum steering angle
                raw = electrics[ELECTRIC_STEER][i]
            elif src == Source.WHEEL_SPEED:
                raw = electrics[ELECTRIC_WHEEL_SPEED][i]
            elif src == Source.OFFSET:  # observations.track_ahead, the car's columns from here to YAW_RATE
                raw = cars[CAR_OFFSET][i]
            elif src == Source.VX:
                raw = electrics[ELECTRIC_VX][i]
            elif src == Source.VY:
                raw = electrics[ELECTRIC_VY][i]
            else:  # Source.YAW_RATE
                raw = electrics[ELECTRIC_YAW_RATE][i]
            divisor, scale = params[c, 0], scales[m, c]
            value = np.float32((raw / divisor) * scale)
        # np.maximum then np.minimum, NaN kept (both comparisons are false for NaN).
        if value < bounds[BOUND_LOW, c]:
            value = bounds[BOUND_LOW, c]
        if value > bounds[BOUND_HIGH, c]:
            value = bounds[BOUND_HIGH, c]
        obs[i, c] = value


@numba.njit(cache=True, inline="always")
def _track_of(i: int, cars: tuple[np.ndarray, ...], tables: tuple[Any, ...]) -> int:  # pragma: no cover
    """Car ``i``'s track of a set: its segment's (TABLE_ROW_MEMBER); 0 for a one-track plan."""
    row_member = tables[TABLE_ROW_MEMBER]
    return row_member[cars[CAR_INDEX][i]] if row_member.shape[0] > 0 else 0


@numba.njit(cache=True)
def _ahead_interpolate(
    table: np.ndarray, base: int, m: int, step: float, arc: float, channel: int
) -> float:  # pragma: no cover - compiled
    """``fused._interpolate`` of one car: ``table``'s ``channel`` at ``arc``, periodic over its ``m`` rows from
    row ``base``."""
    u = arc / step
    floor = math.floor(u)
    i0 = int(floor) % m
    i1 = (i0 + 1) % m
    return table[base + i0, channel] + (u - floor) * (table[base + i1, channel] - table[base + i0, channel])


@numba.njit(cache=True)
def _ahead_value(
    ahead: tuple[Any, ...], s: float, speed: float, point: int, channel: int, k: int
) -> float:  # pragma: no cover - compiled
    """:func:`ahead_values` of one car, on track ``k``."""
    reach = ahead[AHEAD_HORIZON_M] + ahead[AHEAD_HORIZON_S] * speed
    if reach < ahead[AHEAD_MIN_M]:  # np.maximum(min_m, reach); a NaN reach stays NaN
        reach = ahead[AHEAD_MIN_M]
    samples, table = ahead[AHEAD_SAMPLES], ahead[AHEAD_TABLE]
    length, step = samples[k, SAMPLES_LENGTH], samples[k, SAMPLES_STEP]
    base, m = int(samples[k, SAMPLES_BASE]), int(samples[k, SAMPLES_ROWS])
    value = _ahead_interpolate(table, base, m, step, (s + reach * ahead[AHEAD_FRACTIONS][point]) % length, channel)
    if channel == CHANNEL_ELEVATION:
        value = value - _ahead_interpolate(table, base, m, step, s % length, channel)
    return value


@numba.njit(cache=True, inline="always")
def _signed_square(alpha: float, v: float) -> float:
    """``np.sign(v) * alpha * v**2`` (thesis eq. 9), in numpy's order of operations."""
    if v > 0.0:
        sign = 1.0
    elif v < 0.0:
        sign = -1.0
    elif v == 0.0:
        sign = 0.0
    else:
        sign = v  # NaN
    return sign * alpha * (v * v)


@numba.njit(cache=True)
def _judge_car(
    i: int,
    cars: tuple[np.ndarray, ...],
    distance_before: np.ndarray,
    steer_rate: np.ndarray,
    elapsed: np.ndarray,
    target: np.ndarray,
    steps: np.ndarray,
    tables: tuple[Any, ...],
    reward: np.ndarray,
    code: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Terminations (all evaluated, in config order; the first that fires counts) and the reward of car ``i``.

    Args:
        i: the car.
        cars: the snapshot's ``(N,)`` arrays after the step, rows ``CAR_*``.
        distance_before: ``(N,)`` the snapshot's distance before the step, m.
        steer_rate, elapsed, target, steps: ``(N,)``, as in :class:`~racekit.components.context.StepContext`.
        tables: the plan's tables, rows ``TABLE_*``.
        reward: ``(N,)`` output.
        code: ``(N,)`` output: the index of the termination that ended the episode, or ``NO_TERMINATION``.
    """
    heading_error, speed, centreline_speed = cars[CAR_HEADING_ERROR], cars[CAR_SPEED], cars[CAR_CENTRELINE_SPEED]
    distance, offset, on_road, damage = cars[CAR_DISTANCE], cars[CAR_OFFSET], cars[CAR_ON_ROAD], cars[CAR_DAMAGE]
    ops, params, counts = tables[TABLE_OPS], tables[TABLE_PARAMS], tables[TABLE_COUNTS]
    r0 = tables[TABLE_N_COLUMNS]  # the reward terms' parameter rows start here, the terminations' at t0
    n_rewards = tables[TABLE_N_REWARDS]
    t0 = r0 + n_rewards
    first = NO_TERMINATION
    for k in range(tables[TABLE_N_TERMINATIONS]):
        op = ops[OPS_TERMINATION, k]
        p = t0 + k
        if op == TerminationOp.OFF_ROAD:  # terminations.off_road
            fired = not on_road[i]
        elif op == TerminationOp.WRONG_WAY:  # terminations.wrong_way
            speed_mps = params[p, 0]
            fired = centreline_speed[i] < speed_mps
        elif op == TerminationOp.DAMAGE:  # terminations.damage
            max_damage = params[p, 0]
            fired = damage[i] > max_damage
        elif op == TerminationOp.TIMEOUT:  # terminations.timeout: base_s + per_lap_s * target / length
            base_s, per_lap_s, length = params[p, 0], params[p, 1], params[p, 2]
            lap_lengths = tables[TABLE_LAP_LENGTH]
            if lap_lengths.shape[0] > 0:  # a track set: the car's track's length
                length = lap_lengths[_track_of(i, cars, tables)]
            limit = base_s + per_lap_s * target[i] / length
            fired = elapsed[i] >= limit - 1e-9
        elif op == TerminationOp.STALLED:  # terminations.stalled: consecutive slow steps, afresh in a new episode
            speed_mps, need = params[p, 0], params[p, 1]
            slow = 1 if centreline_speed[i] < speed_mps else 0
            count = (counts[k, i] + 1) * slow
            if steps[i] <= 1:
                count = slow
            counts[k, i] = count
            fired = count >= need
        else:  # TerminationOp.LAP_FRACTION: terminations.lap_fraction
            fired = distance[i] >= target[i]
        if fired and first < 0:
            first = k
    code[i] = first
    kind = ops[OPS_KIND, first] if first >= 0 else NO_TERMINATION
    failed = kind == Kind.FAILURE
    stopped = failed or kind == Kind.TRUNCATION  # the episode did not run on
    total = params[t0 + first, PARAM_WEIGHT] if first >= 0 else 0.0  # the termination's penalty
    for t in range(n_rewards):
        when = ops[OPS_WHEN, t]
        op = ops[OPS_REWARD, t]
        p = r0 + t
        if op == RewardOp.SPEED_SQUARED:  # rewards.speed_squared (rewards.speed_reward)
            alpha = params[p, 0]
            value = _signed_square(alpha, centreline_speed[i])
        elif op == RewardOp.STEERING_RATE:  # rewards.steering_rate
            alpha, beta, absolute = params[p, 0], params[p, 1], params[p, 2]
            rate = abs(steer_rate[i]) if absolute != 0.0 else steer_rate[i]
            value = -abs(_signed_square(alpha, centreline_speed[i])) * beta * rate
        elif op == RewardOp.CRASH:  # rewards.crash: scale * (-|theta| / (pi / 2)) * gamma * v^2
            gamma, scale = params[p, 0], params[p, 1]
            value = scale * (-abs(heading_error[i]) / (math.pi / 2.0)) * gamma * (speed[i] * speed[i])
        elif op == RewardOp.PROGRESS:  # rewards.progress
            per_metre = params[p, 0]
            value = (distance[i] - distance_before[i]) * per_metre
        elif op == RewardOp.CONSTANT:  # rewards.constant
            value = params[p, 0]
        elif op == RewardOp.CENTRE_OFFSET:  # rewards.centre_offset
            per_metre = params[p, 0]
            value = -per_metre * abs(offset[i])
        elif op == RewardOp.LAP_FINISH:  # rewards.lap_finish: the episode's average speed, on success
            per_mps = params[p, 0]
            value = per_mps * (target[i] / elapsed[i]) if kind == Kind.SUCCESS else 0.0
        elif op == RewardOp.STEERING_CHANGE:  # rewards.steering_change
            gained = max(distance[i] - distance_before[i], 0.0)
            value = -params[p, 0] * (steer_rate[i] * steer_rate[i]) * gained
        else:  # RewardOp.OFF_TRACK_ENERGY: rewards.off_track_energy
            per_jkg = params[p, 0]
            value = -per_jkg * (0.5 * (speed[i] * speed[i])) if not on_road[i] else 0.0
        # The weight and `when`, as rewards.RewardTerm.__call__ applies them.
        weight = params[p, PARAM_WEIGHT]
        if weight != 1.0:
            value = value * weight
        on = (not stopped) if when == When.NO_FAILURE else (failed if when == When.FAILURE else True)
        total += value if on else 0.0
    reward[i] = total


@numba.njit(cache=True)
def _evaluate(
    rows: np.ndarray,
    judge: bool,
    cars: tuple[np.ndarray, ...],
    electrics: tuple[np.ndarray, ...],
    distance_before: np.ndarray,
    steer_rate: np.ndarray,
    elapsed: np.ndarray,
    target: np.ndarray,
    steps: np.ndarray,
    lidar: tuple[Any, ...],
    ahead: tuple[Any, ...],
    tables: tuple[Any, ...],
    scratch: np.ndarray,
    obs: np.ndarray,
    reward: np.ndarray,
    code: np.ndarray,
) -> int:  # pragma: no cover - compiled
    """Judge (when ``judge``) and observe cars ``rows``; return the number of episodes that ended.

    Args:
        rows: the cars.
        judge: evaluate terminations and reward (False: observe only, the judging inputs are placeholders).
        cars, electrics, lidar, ahead, tables, scratch, obs: as in :func:`_observe_car`.
        distance_before, steer_rate, elapsed, target, steps, reward, code: as in :func:`_judge_car`.
    """
    ended = 0
    for r in range(rows.shape[0]):
        i = rows[r]
        if judge:
            _judge_car(i, cars, distance_before, steer_rate, elapsed, target, steps, tables, reward, code)
            if code[i] >= 0:
                ended += 1
        _observe_car(i, cars, electrics, lidar, ahead, tables, scratch, obs)
    return ended


@numba.njit(cache=True, parallel=True)
def _step_parallel(
    order: np.ndarray,
    cars: tuple[np.ndarray, ...],
    electrics: tuple[np.ndarray, ...],
    distance_before: np.ndarray,
    steer_rate: np.ndarray,
    elapsed: np.ndarray,
    target: np.ndarray,
    steps: np.ndarray,
    lidar: tuple[Any, ...],
    ahead: tuple[Any, ...],
    tables: tuple[Any, ...],
    scratch: np.ndarray,
    obs: np.ndarray,
    reward: np.ndarray,
    code: np.ndarray,
) -> int:  # pragma: no cover - compiled
    """:func:`_evaluate` of every car (``order``: each once), judged, with the cars spread over the cores."""
    n = cars[CAR_X].shape[0]
    for r in numba.prange(n):
        i = order[r]
        _judge_car(i, cars, distance_before, steer_rate, elapsed, target, steps, tables, reward, code)
        _observe_car(i, cars, electrics, lidar, ahead, tables, scratch, obs)
    ended = 0
    for i in range(n):
        if code[i] >= 0:
            ended += 1
    return ended
