"""The built-in observation components, reward terms and terminations of a step, in one compiled call.

With one car, an env step spends most of its time in numpy's per-call overhead, not in arithmetic: a dozen
components, each a few small array operations. Every built-in component therefore also describes what its ``fn``
computes (its ``fused`` attribute: a :class:`FusedColumn` per observation column, a :class:`FusedLidar`, or a
:class:`FusedTerm`), and when every component of a spec has such a description, :class:`FusedPlan` computes the
observation, the termination that ends each episode and the reward of every car in one numba call.

The kernel performs the same floating-point operations in the same order as the components' ``fn`` (values in
float64, rounded to float32 where the generic path's observation array rounds them, LiDAR distances in float32),
so both paths give identical arrays (``tests/envs/test_fused.py`` compares them on the shipped specs). A spec with
any component that has no description (a plugin's, a LiDAR with noise, a second LiDAR) runs the generic path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numba
import numpy as np

from racekit.sensors.lidar import PARALLEL_FROM_RAYS, LidarGrid, _cast_car

# Observation column sources (FusedColumn.source).
HEADING_ERROR, PITCH, SPEED, CENTRELINE_SPEED, RPM, GEAR, THROTTLE, BRAKE, STEER, WHEEL_SPEED = range(10)
_LIDAR = 10  # a LiDAR column (internal: FusedLidar expands to these)
# Reward term ops (FusedTerm.op of a reward term).
SPEED_SQUARED, STEERING_RATE, CRASH, PROGRESS, CONSTANT, CENTRE_OFFSET = range(6)
# Termination ops (FusedTerm.op of a termination).
OFF_ROAD, WRONG_WAY, DAMAGE, TIMEOUT, STALLED, LAP_FRACTION = range(6)
_WHEN = {"no_failure": 0, "failure": 1, "always": 2}
_KINDS = {"failure": 0, "success": 1, "truncation": 2}


@dataclass(frozen=True)
class FusedColumn:
    """One observation column, ``(source / divisor) * scale`` in float64, as the component's ``fn`` computes it.

    Args:
        source: which per-car quantity (``HEADING_ERROR`` ... ``WHEEL_SPEED``).
        divisor: divides the raw value first (1.0: none).
        scale: multiplies the result.
    """

    source: int
    divisor: float = 1.0
    scale: float = 1.0


@dataclass(frozen=True, eq=False)
class FusedLidar:
    """A noiseless LiDAR block: ``float32(distance) * float32(scale)`` per ray, as :func:`~racekit.sensors.lidar
    .cast_rays` and the component compute it.

    Args:
        grid: the track's bucketed edges.
        angles: ``(R,)`` ray angles relative to the heading, rad.
        range_m: maximum range, m.
        scale: multiplies the distances.
    """

    grid: LidarGrid
    angles: np.ndarray
    range_m: float
    scale: float


@dataclass(frozen=True, eq=False)
class FusedTerm:
    """A reward term's or termination's op and parameters.

    Args:
        op: the op code (``SPEED_SQUARED`` ... for rewards, ``OFF_ROAD`` ... for terminations).
        args: its parameters, in the order the kernel reads them.
        state: per-car state the op keeps between steps, shared with the component's ``fn`` (``stalled``: its
            counter, under ``"count"``).
    """

    op: int
    args: tuple[float, ...] = ()
    state: dict[str, Any] | None = field(default=None, compare=False)


class FusedPlan:
    """The compiled form of one env's observation components, reward terms and terminations.

    Build it with :meth:`build`, which returns None unless every component has a ``fused`` description.

    Args:
        columns: per observation column, a FusedColumn or (FusedLidar, ray index).
        low, high: ``(D,)`` float32 observation bounds.
        rewards: (op, when, weight, args) per reward term.
        terminations: (op, kind, penalty, args, state) per termination.
        lidar: the spec's one LiDAR, or None.
        n: number of cars.
    """

    def __init__(
        self,
        columns: list[FusedColumn | tuple[FusedLidar, int]],
        low: np.ndarray,
        high: np.ndarray,
        rewards: list[tuple[int, int, float, tuple[float, ...]]],
        terminations: list[tuple[int, int, float, tuple[float, ...], dict[str, Any] | None]],
        lidar: FusedLidar | None,
        n: int,
    ) -> None:
        d = len(columns)
        self.obs_src = np.empty(d, dtype=np.int64)
        self.obs_par = np.zeros((d, 2))
        for c, col in enumerate(columns):
            if isinstance(col, FusedColumn):
                self.obs_src[c] = col.source
                self.obs_par[c] = col.divisor, col.scale
            else:
                self.obs_src[c] = _LIDAR
                self.obs_par[c] = col[1], 0.0  # ray index
        self.low = np.ascontiguousarray(low, dtype=np.float32)
        self.high = np.ascontiguousarray(high, dtype=np.float32)
        self.rw_op = np.array([r[0] for r in rewards], dtype=np.int64)
        self.rw_when = np.array([r[1] for r in rewards], dtype=np.int64)
        self.rw_par = np.zeros((len(rewards), 4))
        for t, r in enumerate(rewards):
            self.rw_par[t, 0] = r[2]
            self.rw_par[t, 1 : 1 + len(r[3])] = r[3]
        k = len(terminations)
        self.tm_op = np.array([t[0] for t in terminations], dtype=np.int64)
        self.tm_kind = np.array([t[1] for t in terminations], dtype=np.int64)
        self.tm_penalty = np.array([t[2] for t in terminations], dtype=np.float64)
        self.tm_par = np.zeros((k, 3))
        # One counter row per termination (used by `stalled` only), shared with the component's fn.
        self.counts = np.zeros((k, n), dtype=np.int64)
        for j, row in enumerate(terminations):
            self.tm_par[j, : len(row[3])] = row[3]
            if row[4] is not None:
                row[4]["count"] = self.counts[j]
        if lidar is None:
            grid = LidarGrid(np.array([[0.0, 0.0, 1.0, 0.0]]))
            self._angles, self.range_m, self.lidar_k = np.zeros(0), 0.0, 1.0
        else:
            grid = lidar.grid
            self._angles, self.range_m, self.lidar_k = lidar.angles, float(lidar.range_m), float(lidar.scale)
        self.grid = grid
        self.cos_a, self.sin_a = np.cos(self._angles), np.sin(self._angles)
        self.scratch = np.empty((n, self._angles.shape[0]), dtype=np.float32)
        self.parallel = n * max(self._angles.shape[0], 1) >= PARALLEL_FROM_RAYS
        self._geometry = (
            grid.segments, grid.cell_start, grid.cell_items, float(grid.origin[0]), float(grid.origin[1]),
            grid.cell_size, grid.nx, grid.ny, self.cos_a, self.sin_a, self.range_m, np.float32(self.lidar_k),
        )  # fmt: skip
        self._tables = (
            self.obs_src, self.obs_par, self.low, self.high, self.rw_op, self.rw_when, self.rw_par,
            self.tm_op, self.tm_kind, self.tm_par, self.tm_penalty, self.counts,
        )  # fmt: skip

    @classmethod
    def build(cls, observers: list[Any], rewards: list[Any], terminations: list[Any], n: int) -> FusedPlan | None:
        """The plan for these components (the env's, in config order), or None if any has no ``fused``
        description or the observation has more than one LiDAR."""
        columns: list[FusedColumn | tuple[FusedLidar, int]] = []
        lidar: FusedLidar | None = None
        for observer in observers:
            fused = getattr(observer, "fused", None)
            if isinstance(fused, FusedLidar):
                if lidar is not None:
                    return None
                lidar = fused
                columns += [(fused, j) for j in range(fused.angles.shape[0])]
            elif isinstance(fused, tuple) and len(fused) == observer.size:
                columns += list(fused)
            else:
                return None
        reward_rows = []
        for term in rewards:
            fused = getattr(term, "fused", None)
            if not isinstance(fused, FusedTerm):
                return None
            reward_rows.append((fused.op, _WHEN[term.when], float(term.weight), fused.args))
        termination_rows = []
        for _, term in terminations:
            fused = getattr(term, "fused", None)
            if not isinstance(fused, FusedTerm):
                return None
            termination_rows.append((fused.op, _KINDS[term.kind], float(term.penalty), fused.args, fused.state))
        low = np.concatenate([o.low for o in observers])
        high = np.concatenate([o.high for o in observers])
        return cls(columns, low, high, reward_rows, termination_rows, lidar, n)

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
        episode (-1: none), for one step of all cars; return how many episodes ended.

        Args:
            before, after: the snapshots before and after the step.
            state: the backend's car state.
            steer_rate, elapsed, target, steps: as in :class:`~racekit.context.StepContext`.
            obs, reward, code: the outputs.
        """
        kernel = _step_parallel if self.parallel else _step_serial
        a = after
        cars = (
            a.heading_error, a.speed, a.centreline_speed, a.distance, before.distance, a.d, a.on_road, a.damage,
            a.x, a.y, a.yaw, steer_rate, elapsed, target, steps,
        )  # fmt: skip
        return int(kernel(cars, _electrics(state), self._geometry, self._tables, self.scratch, obs, reward, code))

    def observe(self, rows: np.ndarray, snap: Any, state: Any, obs: np.ndarray) -> None:
        """Fill ``obs[rows]`` with the observations of cars ``rows`` (after a reset), from ``snap`` and ``state``."""
        s = snap
        cars = (s.heading_error, s.speed, s.centreline_speed, s.x, s.y, s.yaw)
        _observe_rows(
            np.ascontiguousarray(rows, dtype=np.int64), cars, _electrics(state), self._geometry, self._tables,
            self.scratch, obs,
        )  # fmt: skip


def _electrics(state: Any) -> tuple[np.ndarray, ...]:
    return state.pitch, state.rpm, state.gear, state.throttle, state.brake, state.steer, state.wheel_speed


@numba.njit(cache=True)
def _observe_car(
    i: int,
    he: np.ndarray,
    spd: np.ndarray,
    cls: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    yaw: np.ndarray,
    electrics: tuple[np.ndarray, ...],
    geometry: tuple[Any, ...],
    tables: tuple[np.ndarray, ...],
    scratch: np.ndarray,
    obs: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Observation row ``i``: each column's value as its component computes it, clipped to the bounds.

    Args:
        i: the car.
        he, spd, cls, x, y, yaw: ``(N,)`` heading error, speed, speed along the centre line, pose.
        electrics: ``(N,)`` pitch, rpm, gear, throttle, brake, steer, wheel speed.
        geometry: the LiDAR grid's arrays and sizes, the ray directions, range and scale.
        tables: the plan's op tables (see :meth:`FusedPlan.__init__`).
        scratch: ``(N, R)`` float32 LiDAR distances.
        obs: ``(N, D)`` float32 output.
    """
    pitch, rpm, gear, throttle, brake, steer, wheel = electrics
    seg, start, items, gx0, gy0, cell, nx, ny, cos_a, sin_a, max_range, lidar_k = geometry
    obs_src, obs_par, low, high = tables[0], tables[1], tables[2], tables[3]
    if cos_a.shape[0] > 0:
        _cast_car(i, seg, start, items, gx0, gy0, cell, nx, ny, x, y, yaw, cos_a, sin_a, max_range, scratch)
    for c in range(obs_src.shape[0]):
        src = obs_src[c]
        if src == 10:
            value = scratch[i, int(obs_par[c, 0])] * lidar_k  # float32 x float32, as the component's numpy
        else:
            if src == 0:
                raw = he[i]
            elif src == 1:
                raw = pitch[i]
            elif src == 2:
                raw = spd[i]
            elif src == 3:
                raw = cls[i]
            elif src == 4:
                raw = rpm[i]
            elif src == 5:
                raw = float(gear[i])
            elif src == 6:
                raw = throttle[i]
            elif src == 7:
                raw = brake[i]
            elif src == 8:
                raw = steer[i]
            else:
                raw = wheel[i]
            value = np.float32((raw / obs_par[c, 0]) * obs_par[c, 1])
        # np.maximum then np.minimum, NaN kept (both comparisons are false for NaN).
        if value < low[c]:
            value = low[c]
        if value > high[c]:
            value = high[c]
        obs[i, c] = value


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
def _judge_car(i: int, cars: tuple[np.ndarray, ...], tables: tuple[np.ndarray, ...], reward: np.ndarray,
               code: np.ndarray) -> None:  # fmt: skip  # pragma: no cover - compiled
    """Terminations (all evaluated, in config order; the first that fires counts) and the reward of car ``i``."""
    he, spd, cls, dist, dist_before, d, on_road, damage = cars[:8]
    steer_rate, elapsed, target, steps = cars[11], cars[12], cars[13], cars[14]
    rw_op, rw_when, rw_par = tables[4], tables[5], tables[6]
    tm_op, tm_kind, tm_par, tm_penalty, counts = tables[7], tables[8], tables[9], tables[10], tables[11]
    first = -1
    for k in range(tm_op.shape[0]):
        op = tm_op[k]
        if op == 0:  # off_road
            fired = not on_road[i]
        elif op == 1:  # wrong_way
            fired = cls[i] < tm_par[k, 0]
        elif op == 2:  # damage
            fired = damage[i] > tm_par[k, 0]
        elif op == 3:  # timeout: base_s + per_lap_s * target / length
            limit = tm_par[k, 0] + tm_par[k, 1] * target[i] / tm_par[k, 2]
            fired = elapsed[i] >= limit - 1e-9
        elif op == 4:  # stalled: consecutive slow steps, counted afresh in a new episode
            slow = 1 if cls[i] < tm_par[k, 0] else 0
            count = (counts[k, i] + 1) * slow
            if steps[i] <= 1:
                count = slow
            counts[k, i] = count
            fired = count >= tm_par[k, 1]
        else:  # lap_fraction
            fired = dist[i] >= target[i]
        if fired and first < 0:
            first = k
    code[i] = first
    kind = tm_kind[first] if first >= 0 else -1
    failed = kind == 0
    stopped = failed or kind == 2  # failure or timeout: the episode did not run on
    total = tm_penalty[first] if first >= 0 else 0.0
    for t in range(rw_op.shape[0]):
        when = rw_when[t]
        op = rw_op[t]
        if op == 0:  # speed_squared
            value = _signed_square(rw_par[t, 1], cls[i])
        elif op == 1:  # steering_rate
            rate = abs(steer_rate[i]) if rw_par[t, 3] != 0.0 else steer_rate[i]
            value = -abs(_signed_square(rw_par[t, 1], cls[i])) * rw_par[t, 2] * rate
        elif op == 2:  # crash: scale * (-|theta| / (pi / 2)) * gamma * v^2
            value = rw_par[t, 2] * (-abs(he[i]) / (math.pi / 2.0)) * rw_par[t, 1] * (spd[i] * spd[i])
        elif op == 3:  # progress
            value = (dist[i] - dist_before[i]) * rw_par[t, 1]
        elif op == 4:  # constant
            value = rw_par[t, 1]
        else:  # centre_offset
            value = -rw_par[t, 1] * abs(d[i])
        if rw_par[t, 0] != 1.0:
            value = value * rw_par[t, 0]
        on = (not stopped) if when == 0 else (failed if when == 1 else True)
        total += value if on else 0.0
    reward[i] = total


@numba.njit(cache=True)
def _step_serial(
    cars: tuple[np.ndarray, ...],
    electrics: tuple[np.ndarray, ...],
    geometry: tuple[Any, ...],
    tables: tuple[np.ndarray, ...],
    scratch: np.ndarray,
    obs: np.ndarray,
    reward: np.ndarray,
    code: np.ndarray,
) -> int:  # pragma: no cover - compiled
    """Judge and observe every car; return the number of episodes that ended."""
    he, spd, cls, x, y, yaw = cars[0], cars[1], cars[2], cars[8], cars[9], cars[10]
    ended = 0
    for i in range(he.shape[0]):
        _judge_car(i, cars, tables, reward, code)
        _observe_car(i, he, spd, cls, x, y, yaw, electrics, geometry, tables, scratch, obs)
        if code[i] >= 0:
            ended += 1
    return ended


@numba.njit(cache=True, parallel=True)
def _step_parallel(
    cars: tuple[np.ndarray, ...],
    electrics: tuple[np.ndarray, ...],
    geometry: tuple[Any, ...],
    tables: tuple[np.ndarray, ...],
    scratch: np.ndarray,
    obs: np.ndarray,
    reward: np.ndarray,
    code: np.ndarray,
) -> int:  # pragma: no cover - compiled
    """:func:`_step_serial` with the cars spread over the cores."""
    he, spd, cls, x, y, yaw = cars[0], cars[1], cars[2], cars[8], cars[9], cars[10]
    for i in numba.prange(he.shape[0]):
        _judge_car(i, cars, tables, reward, code)
        _observe_car(i, he, spd, cls, x, y, yaw, electrics, geometry, tables, scratch, obs)
    ended = 0
    for i in range(he.shape[0]):
        if code[i] >= 0:
            ended += 1
    return ended


@numba.njit(cache=True)
def _observe_rows(
    rows: np.ndarray,
    cars: tuple[np.ndarray, ...],
    electrics: tuple[np.ndarray, ...],
    geometry: tuple[Any, ...],
    tables: tuple[np.ndarray, ...],
    scratch: np.ndarray,
    obs: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Observe cars ``rows`` only."""
    he, spd, cls, x, y, yaw = cars
    for r in range(rows.shape[0]):
        _observe_car(rows[r], he, spd, cls, x, y, yaw, electrics, geometry, tables, scratch, obs)
