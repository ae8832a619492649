"""Terminations.

Each termination is a batched condition on the step context with a kind: ``failure`` (the episode ends badly:
off road, wrong way, damage), ``success`` (the lap fraction was driven) or ``truncation`` (out of time; gymnasium's
``truncated``). When several fire on one step, the first in config order names the reason and only its penalty
is added, as in the thesis's code.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

import numpy as np
from pydantic import Field

from racekit.components import fused as fz
from racekit.components.context import StepContext, World
from racekit.core.registry import Params, Registry

Kind = Literal["failure", "success", "truncation"]


class Termination:
    """A named episode-end condition.

    Args:
        kind: failure, success or truncation.
        penalty: reward added on the step it fires.
        fn: context -> ``(N,)`` bool.
        fused: what ``fn`` computes, for the env's compiled step (:mod:`racekit.components.fused`); None (a plugin's
            termination): the env calls ``fn``.

    The env calls ``fn`` directly on its hot path: put a component's behaviour in ``fn``, not in a subclass's
    ``__call__``.
    """

    def __init__(
        self, kind: Kind, penalty: float, fn: Callable[[StepContext], np.ndarray], fused: fz.FusedTerm | None = None
    ) -> None:
        self.kind = kind
        self.penalty = penalty
        self.fn = fn
        self.fused = fused

    def __call__(self, ctx: StepContext) -> np.ndarray:
        """``(N,)`` bool: where this termination fires."""
        return self.fn(ctx)


TERMINATIONS: Registry[Termination] = Registry("termination")


class PenaltyParams(Params):
    """Args:
    penalty: reward added on the step this fires (thesis: -200)."""

    penalty: float = -200.0


@TERMINATIONS.register("off_road", PenaltyParams)
def off_road(params: PenaltyParams, world: World) -> Termination:
    """Failure: the car's reference point left the road polygon (thesis eq. 13)."""
    return Termination(
        "failure", params.penalty, lambda ctx: ~ctx.after.on_road, fz.FusedTerm(fz.TerminationOp.OFF_ROAD)
    )


@TERMINATIONS.register("collision", PenaltyParams)
def collision(params: PenaltyParams, world: World) -> Termination:
    """Failure: the car's footprint touched an obstacle or a bot car during the step (the ``objects`` section).
    Never fires without objects. The env then steps the generic (uncompiled) path."""
    objects = world.objects
    if objects is None:
        return Termination("failure", params.penalty, lambda ctx: np.zeros(ctx.steps.shape[0], dtype=bool))
    return Termination(
        "failure",
        params.penalty,
        lambda ctx: (objects.contact if ctx.cars is None else objects.contact[ctx.cars]) >= 0,
    )


class WrongWayParams(PenaltyParams):
    """Args:
    speed_mps: ends when the speed along the centre line is below this (thesis: -5 m/s)."""

    speed_mps: float = Field(-5.0, lt=0.0)


@TERMINATIONS.register("wrong_way", WrongWayParams)
def wrong_way(params: WrongWayParams, world: World) -> Termination:
    """Failure: driving backwards along the centre line faster than speed_mps (thesis eq. 14)."""
    fused = fz.FusedTerm(fz.TerminationOp.WRONG_WAY, (params.speed_mps,))
    return Termination("failure", params.penalty, lambda ctx: ctx.after.centreline_speed < params.speed_mps, fused)


class DamageParams(PenaltyParams):
    """Args:
    max_damage: ends when accumulated damage exceeds this, J (thesis: 1000)."""

    max_damage: float = Field(1000.0, gt=0.0)


@TERMINATIONS.register("damage", DamageParams)
def damage(params: DamageParams, world: World) -> Termination:
    """Failure: accumulated impact damage over max_damage (thesis eq. 12; needs barriers in the backend)."""
    fused = fz.FusedTerm(fz.TerminationOp.DAMAGE, (params.max_damage,))
    return Termination("failure", params.penalty, lambda ctx: ctx.after.damage > params.max_damage, fused)


class TimeoutParams(PenaltyParams):
    """The time limit is ``base_s + per_lap_s * lap fraction`` (thesis: 30 s + 5 min x fraction).

    Args:
        base_s: seconds every episode gets.
        per_lap_s: seconds per full lap of target distance.
    """

    base_s: float = Field(30.0, ge=0.0)
    per_lap_s: float = Field(300.0, ge=0.0)


@TERMINATIONS.register("timeout", TimeoutParams)
def timeout(params: TimeoutParams, world: World) -> Termination:
    """Truncation: out of time (thesis eq. 15). Each car's lap is its own track's (``ctx.lap_length``, a track
    set's cars drive tracks of their own)."""
    length = world.track.length

    def fn(ctx: StepContext) -> np.ndarray:
        lap = ctx.lap_length if ctx.lap_length is not None else length
        limit = params.base_s + params.per_lap_s * ctx.target_distance / lap
        return ctx.elapsed >= limit - 1e-9

    fused = fz.FusedTerm(fz.TerminationOp.TIMEOUT, (params.base_s, params.per_lap_s, length))
    return Termination("truncation", params.penalty, fn, fused)


class StalledParams(PenaltyParams):
    """A car that stops making progress ends its episode instead of idling until the time limit.

    Args:
        speed_mps: below this speed along the centre line the car counts as stalled, m/s.
        after_s: ends after this long stalled without a break, s.
    """

    speed_mps: float = Field(1.0, ge=0.0)
    after_s: float = Field(3.0, gt=0.0)


@TERMINATIONS.register("stalled", StalledParams)
def stalled(params: StalledParams, world: World) -> Termination:
    """Failure: slower than speed_mps along the centre line for after_s in a row (no idling to the time limit)."""
    need = max(1, round(params.after_s / world.dt))
    state: dict[str, np.ndarray] = {}

    def fn(ctx: StepContext) -> np.ndarray:
        count = state.get("count")
        if count is None or count.shape != ctx.steps.shape:
            count = state["count"] = np.zeros(ctx.steps.shape, dtype=np.int64)
        slow = ctx.after.centreline_speed < params.speed_mps
        count += 1
        count *= slow
        fresh = ctx.steps <= 1
        if np.count_nonzero(fresh):  # a new episode starts the count afresh
            count[fresh] = slow[fresh]
        return count >= need

    # The compiled step keeps the counter in the same dict (the env's plan puts its own row there).
    return Termination(
        "failure", params.penalty, fn, fz.FusedTerm(fz.TerminationOp.STALLED, (params.speed_mps, need), state)
    )


class LapParams(Params):
    """Args:
    penalty: reward added when the target distance is reached (usually 0 or a bonus)."""

    penalty: float = 0.0


@TERMINATIONS.register("lap_fraction", LapParams)
def lap_fraction(params: LapParams, world: World) -> Termination:
    """Success: the episode's lap fraction (the curriculum's) was driven."""
    fused = fz.FusedTerm(fz.TerminationOp.LAP_FRACTION)
    return Termination("success", params.penalty, lambda ctx: ctx.after.distance >= ctx.target_distance, fused)
