"""The ``objects`` section: static obstacles and bot cars on the track, as AWS DeepRacer's simulator configures them.

Each key is one of the simulator's world parameters (its environment variable in brackets; DeepRacer for Cloud
sets them from ``DR_OA_*`` and ``DR_H2B_*``), with the simulator's default. Validated before anything is built;
:mod:`racekit.objects` builds the objects from it (docs/deepracer.md, "Objects").
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

#: Obstacle models of the simulator (``OBSTACLE_TYPE_LIST``): all three collide as the same 0.5 x 0.4 m rectangle.
OBSTACLE_TYPES = ("box_obstacle", "deepracer_box_obstacle", "amazon_box_obstacle")


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class ObstacleSettings(_Section):
    """Static obstacles (DeepRacer's object-avoidance race).

    Args:
        count: number of obstacles (``NUMBER_OF_OBSTACLES``; ignored when ``positions`` are given).
        type: the obstacle model (``OBSTACLE_TYPE``): what a camera sees; all collide alike.
        bot_car: the obstacles are parked bot cars, 0.1961 x 0.3235 m, instead of boxes (``IS_OBSTACLE_BOT_CAR``).
        min_gap_pct: per cent of the track length (``MIN_DISTANCE_BETWEEN_OBSTACLES``; the simulator divides it
            by 100 and multiplies by the length, although DeepRacer for Cloud's docs call it metres): the first
            obstacle's distance from the start line, and the least gap a random placement keeps between two.
        randomize: new random positions and lanes every episode (``RANDOMIZE_OBSTACLE_LOCATIONS``); off: evenly
            spaced, alternately in the inner and the outer lane, the inner first.
        positions: fixed positions (``OBJECT_POSITIONS``), each ``[progress, lane]``: progress a fraction of the
            lap from the start line, 0-1, lane 1 the inner lane, -1 the outer. Given, they replace ``count`` and
            ``randomize``.
    """

    count: int = Field(0, ge=0, le=64)
    type: Literal["box_obstacle", "deepracer_box_obstacle", "amazon_box_obstacle"] = "box_obstacle"
    bot_car: bool = False
    min_gap_pct: float = Field(2.0, ge=0.0, lt=100.0)
    randomize: bool = False
    positions: tuple[tuple[float, int], ...] = ()

    @field_validator("positions")
    @classmethod
    def _positions(cls, value: tuple[tuple[float, int], ...]) -> tuple[tuple[float, int], ...]:
        for i, (progress, lane) in enumerate(value):
            if not 0.0 <= progress <= 1.0:
                raise ValueError(f"positions[{i}]: progress {progress:g} is not a fraction of the lap in [0, 1]")
            if lane not in (1, -1):
                raise ValueError(f"positions[{i}]: lane {lane} is neither 1 (inner) nor -1 (outer)")
        return value

    @property
    def number(self) -> int:
        """How many obstacles there are (the fixed positions, else ``count``)."""
        return len(self.positions) if self.positions else self.count


class BotSettings(_Section):
    """Bot cars that drive along a lane at a constant speed (DeepRacer's head-to-bot race).

    Args:
        count: number of bot cars (``NUMBER_OF_BOT_CARS``).
        speed_mps: their speed along the centre line, m/s (``BOT_CAR_SPEED``).
        min_distance_m: the first bot's distance from the start line, and the least gap a random placement keeps
            between two, m (``MIN_DISTANCE_BETWEEN_BOT_CARS``).
        randomize: new random positions and lanes every episode (``RANDOMIZE_BOT_CAR_LOCATIONS``); off: evenly
            spaced from ``min_distance_m`` to 1 m before the start line, alternately in the inner and outer lane.
        lane_change: the bots change lanes (``IS_LANE_CHANGE``).
        lower_lane_change_s: least time in a lane before a change, s (``LOWER_LANE_CHANGE_TIME``).
        upper_lane_change_s: most time in a lane before a change, s (``UPPER_LANE_CHANGE_TIME``); each wait is
            drawn uniformly between the two.
        lane_change_distance_m: centre-line distance a lane change takes, m (``LANE_CHANGE_DISTANCE``).
        penalty_s: a bot that the agent hits from ahead stops for this long, s (``PENALTY_SECONDS``; DeepRacer for
            Cloud's ``DR_H2B_BOT_CAR_PENALTY``).
    """

    count: int = Field(0, ge=0, le=32)
    speed_mps: float = Field(0.2, gt=0.0, le=10.0)
    min_distance_m: float = Field(2.0, ge=0.0)
    randomize: bool = False
    lane_change: bool = False
    lower_lane_change_s: float = Field(3.0, ge=0.0)
    upper_lane_change_s: float = Field(5.0, ge=0.0)
    lane_change_distance_m: float = Field(1.0, gt=0.0)
    penalty_s: float = Field(2.0, ge=0.0)

    @model_validator(mode="after")
    def _times(self) -> BotSettings:
        if self.upper_lane_change_s < self.lower_lane_change_s:
            raise ValueError(
                f"upper_lane_change_s ({self.upper_lane_change_s:g}) is below lower_lane_change_s "
                f"({self.lower_lane_change_s:g})"
            )
        return self


class ObjectsSettings(_Section):
    """Objects on the track, per car: each car of a batch has its own, as each DeepRacer worker has its own world.

    Args:
        obstacles: static obstacles.
        bots: moving bot cars.
        start_clear_m: a training start (``curriculum.random_start``) with an object less than this far along the
            centre line starts in the other lane, as DeepRacer's do (``CLOSEST_OBJ_GAP``, 1 m).
    """

    obstacles: ObstacleSettings = ObstacleSettings()
    bots: BotSettings = BotSettings()
    start_clear_m: float = Field(1.0, ge=0.0)

    @property
    def enabled(self) -> bool:
        """Whether there is any object."""
        return self.obstacles.number + self.bots.count > 0
