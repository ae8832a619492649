"""DeepRacer's reset rules as terminations, judged on the pose before the step's action (as the simulator does).

``termination=deepracer``: off track (all four wheel centres off the road), crashed, immobilized (15 run steps in a
row each moving the model point at most 0.3 mm), reversed (15 run steps in a row of falling progress), lap
complete (progress reaches 100) and DeepRacer's 100,000-step cap. None adds a penalty: in DeepRacer the reward
function's own value is the terminal step's reward.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

from racekit.api import TERMINATIONS, Params, StepContext, Termination, World
from racekit_deepracer.params import Session


class RuleParams(Params):
    """Args:
    penalty: reward added on the step this fires (DeepRacer: none)."""

    penalty: float = 0.0


class CountParams(RuleParams):
    """Args:
    steps: run steps in a row that end the episode (DeepRacer: 15, the camera rate)."""

    steps: int = Field(15, ge=1)


class ImmobilizedParams(CountParams):
    """Args:
    distance_m: a step that moves the model point at most this far counts as immobile (DeepRacer: 0.0003 m)."""

    distance_m: float = Field(0.0003, ge=0.0)


@TERMINATIONS.register("deepracer_off_track", RuleParams)
def off_track(params: RuleParams, world: World) -> Termination:
    """Failure: all four wheel centres are off the road (DeepRacer's off_track), on the pre-action pose."""
    session = Session.of(world)
    return Termination("failure", params.penalty, lambda ctx: session.params(ctx).is_offtrack)


@TERMINATIONS.register("deepracer_crashed", RuleParams)
def crashed(params: RuleParams, world: World) -> Termination:
    """Failure: DeepRacer's crash: a corner of the car's rectangle inside an obstacle's, or a bot car's that the car
    is behind (the ``objects`` section); or barrier damage (``backend.barriers``)."""
    session = Session.of(world)
    return Termination("failure", params.penalty, lambda ctx: session.params(ctx).is_crashed)


@TERMINATIONS.register("deepracer_immobilized", ImmobilizedParams)
def immobilized(params: ImmobilizedParams, world: World) -> Termination:
    """Failure: the model point moved <= distance_m on each of `steps` run steps in a row (DeepRacer: 15)."""
    session = Session.of(world)

    def fn(ctx: StepContext) -> np.ndarray:
        session.params(ctx)
        return session.immobile >= params.steps

    return Termination("failure", params.penalty, fn)


@TERMINATIONS.register("deepracer_reversed", CountParams)
def reversed_(params: CountParams, world: World) -> Termination:
    """Failure: progress fell on each of `steps` run steps in a row (DeepRacer: 15)."""
    session = Session.of(world)

    def fn(ctx: StepContext) -> np.ndarray:
        session.params(ctx)
        return session.backwards >= params.steps

    return Termination("failure", params.penalty, fn)


@TERMINATIONS.register("deepracer_lap_complete", RuleParams)
def lap_complete(params: RuleParams, world: World) -> Termination:
    """Success: progress reached 100 (DeepRacer's lap_complete)."""
    session = Session.of(world)
    return Termination("success", params.penalty, lambda ctx: session.params(ctx).progress >= 100.0)
