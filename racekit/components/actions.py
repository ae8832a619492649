"""Action maps.

An action map owns the gymnasium action space of one car and turns a batch of actions into backend
:class:`~racekit.backends.base.Controls`. It may keep per-car state (the thesis integrates a steering rate).
"""

from __future__ import annotations

from typing import Protocol

import numba
import numpy as np
from gymnasium import spaces
from pydantic import Field

from racekit.backends.base import CarState, Controls
from racekit.components.context import World
from racekit.core.registry import Params, Registry
from racekit.vehicles.params import GRAVITY


class ActionMap:
    """Base class: subclasses set :attr:`space` and implement :meth:`controls`.

    Args:
        world: track, car and step length.
        n: number of cars.
    """

    space: spaces.Space
    #: Columns this action map appends to every observation (``action=residual``: the baseline's command).
    obs_size: int = 0
    #: Whether the env must hand this map a baseline controller (:meth:`set_baseline`) before it steps.
    needs_baseline: bool = False
    #: The backend's live car state, set by the env once the backend exists (:meth:`bind`), for action spaces
    #: that close a loop on the car (a speed command turned into throttle and brake). None until bound.
    state: CarState | None = None

    def __init__(self, world: World, n: int) -> None:
        self.world = world
        self.n = n

    def bind(self, state: CarState) -> None:
        """Give the action space read access to the cars' state (the env calls this once, after building)."""
        self.state = state

    def reset(self, index: np.ndarray) -> None:
        """Forget per-car state for cars ``index`` (a new episode)."""

    def settle(self, index: np.ndarray, steering: np.ndarray) -> None:
        """Cars ``index`` start their episodes with the wheels at ``steering`` (share of full lock; a settled plan
        start): a map that remembers its last steering starts from there, not from straight ahead."""

    def set_baseline(self, controller: BaselineController) -> None:
        """The controller whose command this map corrects (the env calls this where :attr:`needs_baseline`)."""
        raise NotImplementedError(f"{type(self).__name__} takes no baseline controller")

    def observation(self, rows: np.ndarray) -> np.ndarray:
        """The ``(N, obs_size)`` columns appended to the batch's observations, cars ``rows`` measured afresh (the
        others as last measured); the env calls it wherever it observes, after the cars have moved or been placed."""
        return np.zeros((self.n, 0), dtype=np.float32)

    def controls(self, actions: np.ndarray) -> tuple[Controls, np.ndarray]:
        """Map ``(N, ...)`` actions to controls; also return the steering rate as a fraction of its maximum."""
        raise NotImplementedError


ACTIONS: Registry[ActionMap] = Registry("action space")


class BaselineController(Protocol):
    """A classical controller of the whole batch, in the ``direct`` action's box (the lap-time wing's LQR baseline
    is one; the env gets it through :mod:`racekit.envs.baseline_hook`)."""

    def reset(self, index: np.ndarray) -> None:
        """Cars ``index`` start new episodes (where they stand now or after the next placement)."""

    def command(self, index: np.ndarray) -> np.ndarray:
        """``(len(index), 2)`` commands (pedal axis, steering share of full lock) in [-1, 1] for cars ``index`` as
        they stand now; called once per car and action step, so a stateful controller advances with each call."""
        ...


def _unit(a: np.ndarray) -> np.ndarray:
    """Clip to [-1, 1] (np.minimum/np.maximum: np.clip costs several times more per call on small arrays)."""
    return np.minimum(np.maximum(a, -1.0), 1.0)


def _pedals(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One axis (already in [-1, 1]) for both pedals: positive = throttle, negative = brake."""
    return np.maximum(a, 0.0), np.maximum(-a, 0.0)


class SteerRateParams(Params):
    """The thesis's action space.

    Args:
        steer_rate_per_step: change of the normalised steering value (-1..1) for a full-scale action, per step
            (the thesis: 0.2).
    """

    steer_rate_per_step: float = Field(0.2, gt=0.0, le=2.0)


class ThrottleSteerRate(ActionMap):
    """Box(2) in [-1, 1]: throttle (negative = brake) and steering *rate*, integrated into a steering value."""

    def __init__(self, params: SteerRateParams, world: World, n: int) -> None:
        super().__init__(world, n)
        self.rate = params.steer_rate_per_step
        self.space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.steering = np.zeros(n)
        self._max_steer = world.vehicle.max_steer_rad

    def reset(self, index: np.ndarray) -> None:
        self.steering[index] = 0.0

    def settle(self, index: np.ndarray, steering: np.ndarray) -> None:
        self.steering[index] = steering

    def controls(self, actions: np.ndarray) -> tuple[Controls, np.ndarray]:
        a = np.asarray(actions, dtype=np.float64).reshape(self.n, 2)
        # One compiled call (rows: throttle, brake, steer, rate, steering); numpy's dozen small operations cost
        # more than the rest of a one-car step's action handling.
        out = np.empty((5, self.n))
        _steer_rate_controls(a, self.steering, self.rate, self._max_steer, out)
        self.steering = out[4]
        return Controls(throttle=out[0], brake=out[1], steer=out[2], packed=out[:3]), out[3]


@numba.njit(cache=True, inline="always")
def _np_max(a: float, b: float) -> float:
    """``np.maximum`` of two floats (NaN propagates from ``a``)."""
    return a if (a >= b or a != a) else b


@numba.njit(cache=True, inline="always")
def _np_min(a: float, b: float) -> float:
    """``np.minimum`` of two floats (NaN propagates from ``a``)."""
    return a if (a <= b or a != a) else b


@numba.njit(cache=True)
def _steer_rate_controls(
    a: np.ndarray, steering: np.ndarray, rate: float, max_steer: float, out: np.ndarray
) -> None:  # pragma: no cover - compiled
    """:meth:`ThrottleSteerRate.controls`, element by element in numpy's operations: ``out`` rows are throttle,
    brake, road-wheel angle command, applied steering rate, the new steering value."""
    for i in range(a.shape[0]):
        pedal = _np_min(_np_max(a[i, 0], -1.0), 1.0)
        out[0, i] = _np_max(pedal, 0.0)
        out[1, i] = _np_max(-pedal, 0.0)
        previous = steering[i]
        value = _np_min(_np_max(previous + _np_min(_np_max(a[i, 1], -1.0), 1.0) * rate, -1.0), 1.0)
        out[4, i] = value
        # The rate actually applied (saturated at full lock), as the thesis's s_dot / s_dot_max.
        out[3, i] = (value - previous) / rate
        out[2, i] = value * max_steer


@ACTIONS.register("throttle_steer_rate", SteerRateParams)
def throttle_steer_rate(params: SteerRateParams, world: World, n: int) -> ActionMap:
    """Thesis: Box(2) throttle/brake and steering rate (x0.2 per step), steering integrated."""
    return ThrottleSteerRate(params, world, n)


class ThrottleSteer(ActionMap):
    """Box(2) in [-1, 1]: throttle (negative = brake) and steering angle as a fraction of full lock."""

    def __init__(self, params: Params, world: World, n: int) -> None:
        super().__init__(world, n)
        self.space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.previous = np.zeros(n)

    def reset(self, index: np.ndarray) -> None:
        self.previous[index] = 0.0

    def settle(self, index: np.ndarray, steering: np.ndarray) -> None:
        self.previous[index] = steering

    def controls(self, actions: np.ndarray) -> tuple[Controls, np.ndarray]:
        a = _unit(np.asarray(actions, dtype=np.float64).reshape(self.n, 2))
        throttle, brake = _pedals(a[:, 0])
        rate = (a[:, 1] - self.previous) / 2.0
        self.previous = a[:, 1].copy()
        return Controls(throttle=throttle, brake=brake, steer=a[:, 1] * self.world.vehicle.max_steer_rad), rate


@ACTIONS.register("throttle_steer")
def throttle_steer(params: Params, world: World, n: int) -> ActionMap:
    """Box(2) throttle/brake and steering angle (fraction of full lock)."""
    return ThrottleSteer(params, world, n)


class GripParams(Params):
    """The grip action space.

    Args:
        grip_share: the lateral action's full scale as a share of the tyres' grip (``mu * g``); above 1 the
            policy can ask for more than the tyres give (and slide).
        min_speed_mps: below this speed the lateral action maps to the steering lock (the grip limit of a
            near-standing car is the lock).
    """

    grip_share: float = Field(1.0, gt=0.0, le=2.0)
    min_speed_mps: float = Field(1.0, gt=0.0)


class ThrottleGrip(ActionMap):
    """Box(2) in [-1, 1]: throttle (negative = brake) and lateral acceleration as a share of the grip.

    The lateral action ``a`` asks for the path curvature ``a * k_max(v)``, ``k_max(v) = min(tan(lock) / L,
    grip_share * mu * g / v^2)``, and steers the kinematic angle ``atan(L * curvature)`` for it. Full scale is
    then the car's cornering limit at every speed: exploring at 40 m/s no longer means full lock, and the policy's
    output reads as "how much of the grip", which is what a racing driver modulates.
    """

    def __init__(self, params: GripParams, world: World, n: int) -> None:
        super().__init__(world, n)
        self.space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        vehicle = world.vehicle
        self.wheelbase = vehicle.wheelbase_m
        self.max_steer = vehicle.max_steer_rad
        self.lock_curvature = float(np.tan(self.max_steer) / self.wheelbase)
        self.grip = params.grip_share * vehicle.tyres.mu * GRAVITY
        self.min_speed = params.min_speed_mps
        self.previous = np.zeros(n)

    def reset(self, index: np.ndarray) -> None:
        self.previous[index] = 0.0

    def settle(self, index: np.ndarray, steering: np.ndarray) -> None:
        self.previous[index] = steering

    def controls(self, actions: np.ndarray) -> tuple[Controls, np.ndarray]:
        assert self.state is not None, "bind() the action space to the backend's state first"
        a = _unit(np.asarray(actions, dtype=np.float64).reshape(self.n, 2))
        throttle, brake = _pedals(a[:, 0])
        speed = np.maximum(np.abs(self.state.vx), self.min_speed)
        k_max = np.minimum(self.lock_curvature, self.grip / (speed * speed))
        steer = np.minimum(np.maximum(np.arctan(self.wheelbase * a[:, 1] * k_max), -self.max_steer), self.max_steer)
        fraction = steer / self.max_steer
        rate = (fraction - self.previous) / 2.0
        self.previous = fraction
        return Controls(throttle=throttle, brake=brake, steer=steer), rate


@ACTIONS.register("throttle_grip", GripParams)
def throttle_grip(params: GripParams, world: World, n: int) -> ActionMap:
    """Box(2) throttle/brake and lateral acceleration as a share of the tyres' grip at the current speed."""
    return ThrottleGrip(params, world, n)


class ResidualParams(Params):
    """The residual action space: the policy corrects the classical baseline's command.

    Args:
        scale_throttle: the pedal axis's correction for a full-scale action, share of the axis's half range (the
            box is [-1, 1]: 0.3 moves the pedal by up to 0.3 either way).
        scale_steer: the steering correction for a full-scale action, share of full lock.
        observe_baseline: append the baseline's command (pedal, steering) to the observation, so the policy knows
            what it corrects.
    """

    scale_throttle: float = Field(0.3, ge=0.0, le=2.0)
    scale_steer: float = Field(0.1, ge=0.0, le=2.0)
    observe_baseline: bool = True


class ThrottleSteerResidual(ActionMap):
    """Box(2) in [-1, 1]: a correction ``scale * a`` added to the baseline controller's command (pedal axis and
    steering angle as ``action=direct`` expresses them), the sum clipped to the box.

    The baseline's command for the next step is measured wherever the env observes (after a step, after a
    placement), so the observation can carry it and the step applies exactly what the policy saw. A zero action
    drives the baseline itself.
    """

    needs_baseline = True

    def __init__(self, params: ResidualParams, world: World, n: int) -> None:
        super().__init__(world, n)
        self.space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.scale = np.array([params.scale_throttle, params.scale_steer])
        self.obs_size = 2 if params.observe_baseline else 0
        self.previous = np.zeros(n)
        #: The baseline's current command per car, as the float32 action the baseline driver hands ``direct``.
        self.command = np.zeros((n, 2))
        self.baseline: BaselineController | None = None

    def set_baseline(self, controller: BaselineController) -> None:
        self.baseline = controller

    def reset(self, index: np.ndarray) -> None:
        self.previous[index] = 0.0
        if self.baseline is not None:
            self.baseline.reset(np.asarray(index))

    def settle(self, index: np.ndarray, steering: np.ndarray) -> None:
        self.previous[index] = steering

    def refresh(self, rows: np.ndarray) -> None:
        """Measure the baseline's command for cars ``rows`` as they stand now."""
        assert self.baseline is not None, "action=residual: the env hands the map its baseline (set_baseline)"
        # Through float32, as the baseline's own action reaches action=direct: a zero correction then drives
        # exactly the baseline's lap.
        self.command[rows] = np.asarray(self.baseline.command(rows), dtype=np.float32)

    def observation(self, rows: np.ndarray) -> np.ndarray:
        self.refresh(rows)
        return self.command[:, : self.obs_size].astype(np.float32)

    def controls(self, actions: np.ndarray) -> tuple[Controls, np.ndarray]:
        a = _unit(np.asarray(actions, dtype=np.float64).reshape(self.n, 2))
        cmd = _unit(self.command + a * self.scale)
        throttle, brake = _pedals(cmd[:, 0])
        rate = (cmd[:, 1] - self.previous) / 2.0
        self.previous = cmd[:, 1].copy()
        return Controls(throttle=throttle, brake=brake, steer=cmd[:, 1] * self.world.vehicle.max_steer_rad), rate


@ACTIONS.register("throttle_steer_residual", ResidualParams)
def throttle_steer_residual(params: ResidualParams, world: World, n: int) -> ActionMap:
    """Box(2) correction of the LQR baseline's throttle/brake and steering angle (scale x action, clipped)."""
    return ThrottleSteerResidual(params, world, n)
