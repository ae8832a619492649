"""DeepRacer action spaces: a steering angle and a speed, continuous (ranges) or discrete (a list of pairs).

The DeepRacer car is velocity-controlled: the simulator sends the speed, clipped to [0.1, 4.0] m/s, to the wheels'
velocity controllers and the steering, clipped to +-30 degrees, to the hinges. racekit's cars take throttle and
brake, so a proportional speed controller (with a feed-forward for rolling resistance) turns the commanded speed
into pedals each action step; the car's own actuator lags and torque limit shape the response (``vehicle=deepracer``:
0 to ~1 m/s in ~0.35 s, as the DeepRacer console trace shows).

Each episode's first action is DeepRacer's "prepare" step: the car is sent speed 0 whatever the policy chose.
The commanded values (before clipping) are what ``params['speed']`` and ``params['steering_angle']`` report.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from pydantic import Field, model_validator

from racekit.api import ACTIONS, GRAVITY, ActionMap, Controls, Params, World
from racekit_deepracer.modelfiles import write_model_files
from racekit_deepracer.params import Commanded, Session
from racekit_deepracer.simtrace import run_dir

#: What the simulator clips the commands to before sending them (rollout_agent_ctrl.py).
SPEED_CLIP = (0.1, 4.0)
STEER_CLIP_DEG = 30.0


class SpeedControl(Params):
    """The speed controller that stands in for DeepRacer's wheel velocity controllers.

    Args:
        gain_per_mps: pedal travel per m/s of speed error (full throttle at 1 / gain below the target).
    """

    gain_per_mps: float = Field(1.5, gt=0.0)


class DeepRacerActionMap(ActionMap):
    """Shared part: commanded (steering, speed) -> pedals and road-wheel angle, prepare step, commanded record."""

    def __init__(self, world: World, n: int, control: SpeedControl) -> None:
        super().__init__(world, n)
        self.session = Session.of(world)
        self.gain = control.gain_per_mps
        self.prepare = np.ones(n, dtype=bool)
        v = world.vehicle
        # Throttle that holds a speed against rolling resistance, as a share of the drive's full force.
        drive_force = v.engine.max_torque_nm * v.gearbox.ratios[0] * v.gearbox.final_drive * v.gearbox.efficiency
        drive_force /= v.wheel_radius_m
        self.hold = min(1.0, v.rolling_resistance * v.mass_kg * GRAVITY / max(drive_force, 1e-9))

    def reset(self, index: np.ndarray) -> None:
        self.prepare[index] = True

    def decode(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[str]]:
        """``(N, ...)`` actions -> commanded steering (deg), speed (m/s) and sim-trace labels."""
        raise NotImplementedError

    def controls(self, actions: np.ndarray) -> tuple[Controls, np.ndarray]:
        steer_deg, speed, label = self.decode(actions)
        self.session.commanded = Commanded(speed=speed, steering_angle=steer_deg, label=label)
        target = np.clip(speed, *SPEED_CLIP)
        target = np.where(self.prepare, 0.0, target)
        self.prepare[:] = False
        assert self.state is not None, "the env binds the car state before stepping"
        error = target - self.state.vx
        throttle = np.clip(self.hold + self.gain * error, 0.0, 1.0)
        throttle = np.where(target <= 0.0, 0.0, throttle)
        brake = np.clip(-self.gain * error, 0.0, 1.0)
        steer = np.radians(np.clip(steer_deg, -STEER_CLIP_DEG, STEER_CLIP_DEG))
        steer = np.clip(steer, -self.world.vehicle.max_steer_rad, self.world.vehicle.max_steer_rad)
        # Steering rate as a share of full lock per step, for reward terms that read it.
        previous = getattr(self, "_previous_steer", np.zeros(self.n))
        self._previous_steer = steer
        rate = (steer - previous) / (2.0 * max(self.world.vehicle.max_steer_rad, 1e-9))
        return Controls(throttle=throttle, brake=brake, steer=steer), rate


class ContinuousParams(Params):
    """DeepRacer's continuous action space.

    Args:
        steering_low, steering_high: steering range, degrees (left positive); DeepRacer allows -30..0 and 0..30.
        speed_low, speed_high: speed range, m/s; DeepRacer allows 0.5-4.0.
        control: the speed controller.
    """

    steering_low: float = Field(-30.0, ge=-30.0, le=0.0)
    steering_high: float = Field(30.0, ge=0.0, le=30.0)
    speed_low: float = Field(0.5, ge=0.1, le=4.0)
    speed_high: float = Field(1.0, ge=0.1, le=4.0)
    control: SpeedControl = SpeedControl()

    @model_validator(mode="after")
    def _ranges(self) -> ContinuousParams:
        if not (self.steering_low < self.steering_high and self.speed_low < self.speed_high):
            raise ValueError("each range needs low < high")
        return self


class ContinuousActions(DeepRacerActionMap):
    """Box(2) in [-1, 1]: [steering, speed], clipped and scaled linearly to the ranges (as DeepRacer's PPO head)."""

    def __init__(self, params: ContinuousParams, world: World, n: int) -> None:
        super().__init__(world, n, params.control)
        self.space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.low = np.array([params.steering_low, params.speed_low])
        self.high = np.array([params.steering_high, params.speed_high])

    def decode(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[str]]:
        a = np.clip(np.asarray(actions, dtype=np.float64).reshape(self.n, 2), -1.0, 1.0)
        value = self.low + (a + 1.0) * 0.5 * (self.high - self.low)
        steer, speed = value[:, 0], value[:, 1]
        return steer, speed, [f"[{s:.1f} {v:.1f}]" for s, v in zip(steer, speed, strict=True)]


class DiscreteAction(Params):
    """One action of a discrete space.

    Args:
        steering_angle: degrees, left positive.
        speed: m/s.
    """

    steering_angle: float = Field(ge=-30.0, le=30.0)
    speed: float = Field(ge=0.1, le=4.0)


class DiscreteParams(Params):
    """DeepRacer's discrete action space (2-30 actions in DeepRacer).

    Args:
        actions: the (steering_angle, speed) pairs, indexed in order.
        control: the speed controller.
    """

    actions: list[DiscreteAction] = Field(min_length=2, max_length=30)
    control: SpeedControl = SpeedControl()


class DiscreteActions(DeepRacerActionMap):
    """Discrete(K): index into the list of (steering, speed) pairs."""

    def __init__(self, params: DiscreteParams, world: World, n: int) -> None:
        super().__init__(world, n, params.control)
        self.space = spaces.Discrete(len(params.actions))
        self.table = np.array([[a.steering_angle, a.speed] for a in params.actions])

    def decode(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[str]]:
        index = np.clip(np.asarray(actions, dtype=np.int64).reshape(self.n), 0, len(self.table) - 1)
        value = self.table[index]
        return value[:, 0], value[:, 1], [str(int(i)) for i in index]


def _write_model_files() -> None:
    """Under ``racekit train``, the run's DeepRacer model files (a run with these actions but another reward has no
    sim trace, yet its model folder describes it)."""
    run = run_dir()
    if run is not None:
        write_model_files(run)


@ACTIONS.register("deepracer_continuous", ContinuousParams)
def deepracer_continuous(params: ContinuousParams, world: World, n: int) -> ActionMap:
    """DeepRacer continuous: Box(2) [steering, speed] scaled to the steering and speed ranges."""
    _write_model_files()
    return ContinuousActions(params, world, n)


@ACTIONS.register("deepracer_discrete", DiscreteParams)
def deepracer_discrete(params: DiscreteParams, world: World, n: int) -> ActionMap:
    """DeepRacer discrete: Discrete(K) over a list of (steering_angle, speed) pairs."""
    _write_model_files()
    return DiscreteActions(params, world, n)
