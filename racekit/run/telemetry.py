"""Telemetry beside the limit: speed and time against distance for a lap and for the limit's plan, the time lost
against the plan along the lap (``delta_t(s) = t_agent(s) - t_plan(s)``, the delta-time trace of motorsport data
tools), and the plan's corners with the time lost in each.

Pure numpy on arrays: the lap's rows (time, distance driven, speed) and the plan
(:class:`racekit.run.limit_hook.LimitPlan`); :mod:`racekit.run.evaluation` feeds it and writes what it returns.

A corner is a local minimum of the plan's flying-lap speed that the plan brakes for (its speed drops into it by at
least :data:`MIN_DROP_SHARE` of the lap's speed range), from the braking point (the plan's speed maximum before it)
to where the plan has regained :data:`EXIT_SHARE` of its speed up to the next maximum; one that runs across the
start line ends (or starts) there, on its apex's side, since an evaluation's lap starts from rest. Corners are
named ``T1``, ``T2``, ... by order of their apexes along the lap from the start line. The time a lap loses in a
corner is the growth of its delta-time trace across it; what it loses between corners (the straights, the launch)
is in the trace, not in any corner.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from racekit.run.limit_hook import LimitPlan

#: A speed minimum is a corner where the plan's speed falls into it by this share of the lap's speed range.
MIN_DROP_SHARE = 0.1
#: A corner ends where the plan has regained this share of the speed between its apex and the next maximum.
EXIT_SHARE = 0.5
#: Grid points per lap where there is no plan to take the grid from.
POINTS_WITHOUT_PLAN = 500


@dataclass(frozen=True)
class Corner:
    """One corner of the plan.

    Args:
        name: ``T1``, ``T2``, ... by order along the lap.
        s_start: the braking point, m along the centre line from the start line.
        s_end: the exit, m (``> s_start``).
        apex: the plan's slowest point in it, m.
        v_apex: the plan's flying speed there, m/s.
        digits: decimals of the metres in its label (1 on a lap under 100 m: a DeepRacer track's corners are a few
            metres long).
    """

    name: str
    s_start: float
    s_end: float
    apex: float
    v_apex: float
    digits: int = 0

    def label(self) -> str:
        """``T3 (s=412-480 m)``."""
        return f"{self.name} (s={self.s_start:.{self.digits}f}-{self.s_end:.{self.digits}f} m)"


@dataclass(frozen=True)
class LapTrace:
    """A lap's telemetry on a grid of distance from the start line, over the distance it drove.

    Args:
        s: (M,) distance along the centre line, m: ``0`` to ``distance_m``.
        t: (M,) the lap's time when it first reached ``s``, s.
        v: (M,) its speed there, m/s.
        t_plan: (M,) the plan's time at ``s``, s (None: no plan).
        v_plan: (M,) the plan's speed at ``s``, m/s (None: no plan).
        distance_m: how far the lap got, m (the track's length for a completed lap).
        completed: it drove the whole lap.
    """

    s: np.ndarray
    t: np.ndarray
    v: np.ndarray
    t_plan: np.ndarray | None
    v_plan: np.ndarray | None
    distance_m: float
    completed: bool

    @property
    def delta(self) -> np.ndarray | None:
        """(M,) ``t - t_plan``: the time lost against the plan up to ``s``, s (None: no plan)."""
        return None if self.t_plan is None else self.t - self.t_plan

    def delta_at(self, s: float) -> float:
        """The time lost against the plan up to ``s`` (clipped to the distance driven), s."""
        delta = self.delta
        if delta is None:
            raise ValueError("no plan: no time lost against it")
        return float(np.interp(min(max(s, 0.0), self.distance_m), self.s, delta))


def grid(length: float, plan: LimitPlan | None) -> np.ndarray:
    """The lap's grid, ``0`` to ``length`` inclusive: the plan's step (the solve's grid), else
    :data:`POINTS_WITHOUT_PLAN` points.

    Args:
        length: the track's length, m.
        plan: the limit's plan.
    """
    points = len(plan.s) - 1 if plan is not None else POINTS_WITHOUT_PLAN
    return np.linspace(0.0, length, max(points, 2) + 1)


def lap_trace(
    t: np.ndarray, distance: np.ndarray, v: np.ndarray, length: float, plan: LimitPlan | None, completed: bool
) -> LapTrace:
    """A lap's :class:`LapTrace` from its rows.

    Args:
        t: (K,) time of each row (an env step), s, from 0 at the start line.
        distance: (K,) distance driven by then, m (the env's ``completion`` times the track's length).
        v: (K,) speed, m/s.
        length: the track's length, m.
        plan: the limit's plan (None: the lap's trace only).
        completed: the lap reached the finish (the last row is past it).
    """
    t, distance, v = (np.asarray(a, dtype=np.float64) for a in (t, distance, v))
    distance_m = length if completed else float(min(max(float(np.max(distance)), 0.0), length))
    full = grid(length, plan)
    s = np.append(full[full < distance_m], distance_m)
    t_at, v_at = _first_reach(s, t, distance, v)
    t_plan = v_plan = None
    if plan is not None:
        t_plan = np.interp(s, plan.s, plan.t)
        v_plan = np.interp(s, plan.s, plan.v)
    return LapTrace(
        s=s, t=t_at, v=v_at, t_plan=t_plan, v_plan=v_plan, distance_m=distance_m, completed=completed
    )  # fmt: skip


def _first_reach(s: np.ndarray, t: np.ndarray, distance: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The time and speed at which the lap, linear between its rows, first reached each distance ``s`` (at most its
    furthest): where a car rolls back, a distance counts when it passes it the first time, not again."""
    if len(t) < 2:
        return np.full(len(s), t[0] if len(t) else 0.0), np.full(len(s), v[0] if len(v) else 0.0)
    # The furthest distance by the end of each step: the first step whose end reaches s crosses it.
    furthest = np.maximum.accumulate(distance)[1:]
    i = np.minimum(np.searchsorted(furthest, s, side="left"), len(t) - 2)
    # Within that step the car starts short of s (its furthest before is) and ends at s or beyond.
    gained = np.maximum(distance[i + 1] - distance[i], 1e-12)
    frac = np.clip((s - distance[i]) / gained, 0.0, 1.0)
    t_at = t[i] + frac * (t[i + 1] - t[i])
    v_at = v[i] + frac * (v[i + 1] - v[i])
    start = s <= distance[0]
    return np.where(start, t[0], t_at), np.where(start, v[0], v_at)


def find_corners(s: np.ndarray, v: np.ndarray) -> list[Corner]:
    """The corners of a flying lap's speed profile (see the module's docstring).

    Args:
        s: (N,) distance along the lap, m, increasing from 0; the last point closes the loop (``v[-1] = v[0]``).
        v: (N,) flying-lap speed, m/s.
    """
    s, v = np.asarray(s, dtype=np.float64), np.asarray(v, dtype=np.float64)
    n = len(v) - 1
    length = float(s[-1])
    if n < 3 or np.ptp(v) <= 0.0:
        return []
    # Rotated to start at the fastest point: every corner then lies inside the array, braking point to exit.
    top = int(np.argmax(v[:n]))
    w = np.append(np.roll(v[:n], -top), v[top])
    minima = [i for i in range(1, n) if w[i] < w[i - 1] and w[i] <= w[i + 1]]
    drop = MIN_DROP_SHARE * float(np.ptp(v))
    apexes = [i for i in minima if _prominence(w, i) >= drop]
    corners: list[tuple[float, float, float, float]] = []
    for k, apex in enumerate(apexes):
        before = apexes[k - 1] if k > 0 else 0
        after = apexes[k + 1] if k + 1 < len(apexes) else n
        # The braking point: the last of the plan's fastest points before the apex (a governed car's plateau).
        seg = w[before : apex + 1]
        brake = before + len(seg) - 1 - int(np.argmax(seg[::-1]))
        peak = apex + int(np.argmax(w[apex : after + 1]))
        level = w[apex] + EXIT_SHARE * (w[peak] - w[apex])
        exit_ = apex + int(np.argmax(w[apex : peak + 1] >= level))
        start, end, at = (float(s[(i + top) % n]) for i in (brake, exit_, apex))
        if end < start:  # across the start line: a lap from rest launches there, so it keeps the apex's side
            start, end = (start, length) if at >= start else (0.0, end)
        corners.append((start, end, at, float(w[apex])))
    corners.sort(key=lambda c: c[2])
    digits = 1 if length < 100.0 else 0
    return [Corner(f"T{i + 1}", a, b, c, vmin, digits) for i, (a, b, c, vmin) in enumerate(corners)]


def _prominence(w: np.ndarray, i: int) -> float:
    """How far ``w`` rises on both sides of the minimum ``i`` before it falls below ``w[i]`` again (the lower side)."""
    left = w[: i + 1][::-1]
    below = np.flatnonzero(left < w[i])
    left_peak = float(np.max(left[: below[0]] if below.size else left))
    right = w[i:]
    below = np.flatnonzero(right < w[i])
    right_peak = float(np.max(right[: below[0]] if below.size else right))
    return min(left_peak, right_peak) - float(w[i])


def corner_loss(trace: LapTrace, corner: Corner) -> float | None:
    """The time ``trace`` lost against the plan across ``corner`` (up to where it stopped), s; None where it did not
    reach the corner or there is no plan."""
    if trace.delta is None or corner.s_start >= trace.distance_m:
        return None
    return trace.delta_at(corner.s_end) - trace.delta_at(corner.s_start)


def worst(losses: list[tuple[Corner, float]], count: int = 3) -> list[tuple[Corner, float]]:
    """The ``count`` corners that lost the most time (those that lost any), most first."""
    lost = [(c, loss) for c, loss in losses if loss > 0.0]
    return sorted(lost, key=lambda cl: -cl[1])[:count]


#: A steering reversal counts where the road wheels turn back by at least this angle, degrees. Driver studies count
#: reversals of the steering wheel with a gap of a few degrees; a gap of one degree at the road wheels is a
#: steering-wheel swing of ~15 degrees on a road car, well above a tracking correction.
REVERSAL_GAP_DEG = 1.0


@dataclass(frozen=True)
class SteeringTrace:
    """How a lap steered: the road-wheel angle's reversals and its mean rate.

    Args:
        reversals: turning points of the road-wheel angle with a swing of at least :data:`REVERSAL_GAP_DEG`.
        reversals_per_s: ``reversals`` over the lap's duration, 1/s. A policy that saws at the wheel between two
            actions (a limit cycle at half the action rate, which scrubs speed through the tyres) reads the action
            rate itself, a turning point at every action; a smooth driver a fraction of one.
        mean_rate_deg_s: the road-wheel angle's total travel over the lap's duration, deg/s.
    """

    reversals: int
    reversals_per_s: float
    mean_rate_deg_s: float


def steering_trace(t: np.ndarray, steer_deg: np.ndarray, gap_deg: float = REVERSAL_GAP_DEG) -> SteeringTrace:
    """A lap's :class:`SteeringTrace` from its rows.

    Args:
        t: (K,) time of each row, s.
        steer_deg: (K,) road-wheel angle after each step, degrees.
        gap_deg: the swing that makes a turning point a reversal, degrees.
    """
    t, steer_deg = np.asarray(t, dtype=np.float64), np.asarray(steer_deg, dtype=np.float64)
    duration = float(t[-1] - t[0]) if len(t) > 1 else 0.0
    # The last turning point and the direction the wheel has turned since: a turn back of gap_deg is a reversal.
    extreme, direction, reversals = (float(steer_deg[0]) if len(steer_deg) else 0.0), 0, 0
    for angle in steer_deg[1:]:
        if direction == 0:
            if abs(angle - extreme) >= gap_deg:
                direction, extreme = (1 if angle > extreme else -1), float(angle)
        elif (angle - extreme) * direction > 0.0:
            extreme = float(angle)
        elif (extreme - angle) * direction >= gap_deg:
            direction, extreme, reversals = -direction, float(angle), reversals + 1
    travel = float(np.sum(np.abs(np.diff(steer_deg))))
    return SteeringTrace(
        reversals=reversals,
        reversals_per_s=reversals / duration if duration > 0.0 else 0.0,
        mean_rate_deg_s=travel / duration if duration > 0.0 else 0.0,
    )
