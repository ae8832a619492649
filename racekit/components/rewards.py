"""Reward terms.

Every term has a ``weight`` and a ``when``: ``no_failure`` (the default) counts it on steps where no failure
(off road, wrong way, damage) or timeout ended the episode; ``failure`` only on steps where a failure did;
``always`` on every step. This is how the thesis's reward reads (section 3.2, appendix A.1): on a crash the step's
reward is the penalty plus the crash term, otherwise speed reward plus steering penalty. The base penalties
themselves (-200) belong to the terminations (``termination.<name>.penalty``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Literal

import numpy as np
from pydantic import Field

from racekit.components import fused as fz
from racekit.components.context import StepContext, World
from racekit.core.registry import Params, Registry


class TermParams(Params):
    """Parameters every reward term has.

    Args:
        weight: multiplies the term.
        when: ``no_failure``, ``failure`` or ``always`` (see the module docstring).
    """

    weight: float = 1.0
    when: Literal["no_failure", "failure", "always"] = "no_failure"


class RewardTerm:
    """A weighted, masked batched reward function.

    Args:
        params: the term's parameters (weight, when).
        fn: context -> ``(N,)`` unweighted reward.
        fused: what ``fn`` computes, for the env's compiled step (:mod:`racekit.components.fused`); None (a plugin's
            term): the env calls the term.
    """

    def __init__(
        self, params: TermParams, fn: Callable[[StepContext], np.ndarray], fused: fz.FusedTerm | None = None
    ) -> None:
        self.weight = params.weight
        self.when = params.when
        self.fn = fn
        self.fused = fused

    def __call__(self, ctx: StepContext) -> np.ndarray:
        """The weighted term, zero where ``when`` says it does not apply."""
        ended = ctx.ended_any()
        if self.when == "failure" and not ended:
            return np.zeros(ctx.steps.shape[0])
        value = self.fn(ctx)
        if self.weight != 1.0:
            value = value * self.weight
        if self.when == "always" or not ended:
            return value
        assert ctx.failed is not None and ctx.truncated is not None
        mask = ctx.failed if self.when == "failure" else ~(ctx.failed | ctx.truncated)
        return np.where(mask, value, 0.0)


REWARDS: Registry[RewardTerm] = Registry("reward term")


class SpeedSquaredParams(TermParams):
    """Thesis eq. 9.

    Args:
        alpha: scale of ``v_c^2``, per (m/s)^2.
    """

    alpha: float = Field(0.05, ge=0.0)


def speed_reward(ctx: StepContext, alpha: float) -> np.ndarray:
    """``r_speed = sign(v_c) * alpha * v_c^2`` (thesis eq. 9)."""
    v_c = ctx.after.centreline_speed
    return np.sign(v_c) * alpha * v_c**2


@REWARDS.register("speed_squared", SpeedSquaredParams)
def speed_squared(params: SpeedSquaredParams, world: World) -> RewardTerm:
    """Thesis eq. 9: +alpha v_c^2 forwards, -alpha v_c^2 backwards (v_c: speed along the centre line)."""
    fused = fz.FusedTerm(fz.RewardOp.SPEED_SQUARED, (params.alpha,))
    return RewardTerm(params, lambda ctx: speed_reward(ctx, params.alpha), fused)


class SteeringRateParams(TermParams):
    """Thesis eq. 10.

    Args:
        alpha: the speed term's scale, to compute ``|r_speed|``. The shipped reward options set it to the speed
            term's with the interpolation ``alpha: ${..speed.alpha}``, so ``reward.speed.alpha=`` moves both.
        beta: scale of the penalty.
        absolute: use ``|s_dot|``. The thesis's code multiplies by the *signed* rate, which rewards steering
            right as much as it punishes steering left; eq. 10's intent is a penalty, so racekit defaults to the
            absolute value. ``false`` reproduces the code exactly.
    """

    alpha: float = Field(0.05, ge=0.0)
    beta: float = Field(0.5, ge=0.0)
    absolute: bool = True


@REWARDS.register("steering_rate", SteeringRateParams)
def steering_rate(params: SteeringRateParams, world: World) -> RewardTerm:
    """Thesis eq. 10: -|r_speed| * beta * s_dot / s_dot_max, never larger than the speed reward."""

    def fn(ctx: StepContext) -> np.ndarray:
        rate = np.abs(ctx.steer_rate) if params.absolute else ctx.steer_rate
        return -np.abs(speed_reward(ctx, params.alpha)) * params.beta * rate

    args = (params.alpha, params.beta, 1.0 if params.absolute else 0.0)
    return RewardTerm(params, fn, fz.FusedTerm(fz.RewardOp.STEERING_RATE, args))


class SteeringChangeParams(TermParams):
    """A price on changing the steering between actions, per metre driven.

    Args:
        per_metre: penalty per metre of centre line gained for a change of the whole lock-to-lock range in one
            action; the term is ``-per_metre * rate^2 * metres`` with ``rate`` the change as a share of that range
            (``action=direct``: half the change of the steering action).
    """

    per_metre: float = Field(0.2, ge=0.0)


@REWARDS.register("steering_change", SteeringChangeParams)
def steering_change(params: SteeringChangeParams, world: World) -> RewardTerm:
    """-per_metre x rate^2 x metres gained: a policy that saws at the wheel between actions (a limit cycle at half
    the action rate, which scrubs speed through the tyres on every straight) pays for each swing, a tracking
    correction almost nothing. Priced per metre, not per step or by v^2: a lap's price then depends on how it
    steers, not on how fast it drives (``steering_rate``, thesis eq. 10, makes slower driving cheaper), and a car
    that stands still or ends its episode early saves nothing (a price per step would teach it to stop)."""

    def fn(ctx: StepContext) -> np.ndarray:
        gained = np.maximum(ctx.after.distance - ctx.before.distance, 0.0)
        return -params.per_metre * (ctx.steer_rate * ctx.steer_rate) * gained

    return RewardTerm(params, fn, fz.FusedTerm(fz.RewardOp.STEERING_CHANGE, (params.per_metre,)))


class CrashParams(TermParams):
    """Thesis eq. 11, as coded: ``scale * (-|theta| / (pi/2)) * gamma * v^2``.

    Args:
        gamma: speed scaling, per (m/s)^2.
        scale: the code's factor 5.
    """

    when: Literal["no_failure", "failure", "always"] = "failure"
    gamma: float = Field(0.05, ge=0.0)
    scale: float = Field(5.0, ge=0.0)


@REWARDS.register("crash", CrashParams)
def crash(params: CrashParams, world: World) -> RewardTerm:
    """Thesis eq. 11: a crash costs more the faster and the more head-on (|theta| relative to pi/2)."""

    def fn(ctx: StepContext) -> np.ndarray:
        a = ctx.after
        return params.scale * (-np.abs(a.heading_error) / (math.pi / 2.0)) * params.gamma * a.speed**2

    return RewardTerm(params, fn, fz.FusedTerm(fz.RewardOp.CRASH, (params.gamma, params.scale)))


class ProgressParams(TermParams):
    """Reward per metre of centre line gained.

    Args:
        per_metre: reward per metre.
    """

    per_metre: float = 1.0


@REWARDS.register("progress", ProgressParams)
def progress(params: ProgressParams, world: World) -> RewardTerm:
    """Arc length gained along the centre line this step, times per_metre."""
    fused = fz.FusedTerm(fz.RewardOp.PROGRESS, (params.per_metre,))
    return RewardTerm(params, lambda ctx: (ctx.after.distance - ctx.before.distance) * params.per_metre, fused)


class ConstantParams(TermParams):
    """A constant each step.

    Args:
        value: reward per step (negative: a time penalty).
    """

    value: float = 0.0


@REWARDS.register("constant", ConstantParams)
def constant(params: ConstantParams, world: World) -> RewardTerm:
    """A constant per step (e.g. a time penalty)."""
    fused = fz.FusedTerm(fz.RewardOp.CONSTANT, (params.value,))
    return RewardTerm(params, lambda ctx: np.full(ctx.after.x.shape[0], params.value), fused)


class CentreOffsetParams(TermParams):
    """Penalty for distance from the centre line.

    Args:
        per_metre: penalty per metre of |d| (positive numbers penalise).
    """

    per_metre: float = Field(0.1, ge=0.0)


@REWARDS.register("centre_offset", CentreOffsetParams)
def centre_offset(params: CentreOffsetParams, world: World) -> RewardTerm:
    """-per_metre * |lateral offset from the centre line|."""
    fused = fz.FusedTerm(fz.RewardOp.CENTRE_OFFSET, (params.per_metre,))
    return RewardTerm(params, lambda ctx: -params.per_metre * np.abs(ctx.after.d), fused)


class LapFinishParams(TermParams):
    """A reward for finishing the episode's distance, larger the shorter it took.

    Args:
        per_mps: reward per m/s of the episode's average speed along the centre line (its target distance over its
            elapsed time), paid once, on the step that completes it.
    """

    per_mps: float = Field(1.0, ge=0.0)


@REWARDS.register("lap_finish", LapFinishParams)
def lap_finish(params: LapFinishParams, world: World) -> RewardTerm:
    """On the step that completes the lap (or the stage's share of it): per_mps x target distance / elapsed time.

    With a progress reward and a time cost this makes the return rank completed laps by lap time even where the
    discount would blur the time cost of the last seconds."""

    def fn(ctx: StepContext) -> np.ndarray:
        succeeded = ctx.succeeded if ctx.succeeded is not None else np.zeros(ctx.steps.shape[0], dtype=bool)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(succeeded, params.per_mps * (ctx.target_distance / ctx.elapsed), 0.0)

    return RewardTerm(params, fn, fz.FusedTerm(fz.RewardOp.LAP_FINISH, (params.per_mps,)))


class OffTrackEnergyParams(TermParams):
    """A penalty for leaving the road, scaled by the car's kinetic energy.

    Args:
        per_jkg: penalty per J/kg of kinetic energy (``v^2 / 2``) on each step the car is off the road.
    """

    when: Literal["no_failure", "failure", "always"] = "always"
    per_jkg: float = Field(0.01, ge=0.0)


@REWARDS.register("off_track_energy", OffTrackEnergyParams)
def off_track_energy(params: OffTrackEnergyParams, world: World) -> RewardTerm:
    """-per_jkg x v^2 / 2 on steps off the road: leaving it fast costs more than leaving it slowly (the Gran
    Turismo agents' wall penalty). Beside ``off_road`` (which ends the episode) it scales that end by the speed;
    without it, it is the price of every step off the road."""

    def fn(ctx: StepContext) -> np.ndarray:
        a = ctx.after
        return np.where(a.on_road, 0.0, -params.per_jkg * (0.5 * (a.speed * a.speed)))

    return RewardTerm(params, fn, fz.FusedTerm(fz.RewardOp.OFF_TRACK_ENERGY, (params.per_jkg,)))
