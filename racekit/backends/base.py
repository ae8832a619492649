"""What every backend provides: N cars stepped at once, their state as arrays with a leading dimension N."""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Protocol

import numpy as np

from racekit.tracks import Track
from racekit.vehicles.params import VehicleParams


@dataclass
class CarState:
    """State of N cars. Every field is an ``(N,)`` array.

    Pose is in the track frame (metres, radians CCW from +x). Velocities are in the body frame.
    """

    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    vx: np.ndarray  # body-frame forward speed, m/s
    vy: np.ndarray  # body-frame lateral speed (left positive), m/s
    yaw_rate: np.ndarray  # rad/s
    steer: np.ndarray  # road-wheel angle, rad (left positive)
    throttle: np.ndarray  # actuator position 0-1 (after its lag)
    brake: np.ndarray  # actuator position 0-1
    gear: np.ndarray  # int, 1 = first gear
    rpm: np.ndarray  # engine speed
    wheel_speed: np.ndarray  # driven wheel circumferential speed, m/s
    damage: np.ndarray  # accumulated impact energy, J (0 without barriers)
    z: np.ndarray  # elevation of the road under the car, m
    pitch: np.ndarray  # road grade under the car, rad (nose up positive)

    @classmethod
    def zeros(cls, n: int) -> CarState:
        state = cls(**{f.name: np.zeros(n) for f in fields(cls)})
        state.gear = np.ones(n, dtype=np.int64)
        return state

    def take(self, index: np.ndarray) -> CarState:
        """The cars ``index``, copied."""
        return CarState(**{name: getattr(self, name)[index] for name in _STATE_FIELDS})

    def copy(self) -> CarState:
        return CarState(**{name: getattr(self, name).copy() for name in _STATE_FIELDS})

    @property
    def speed(self) -> np.ndarray:
        return np.hypot(self.vx, self.vy)

    @property
    def velocity_world(self) -> np.ndarray:
        """(N, 2) velocity in the world frame."""
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        return np.stack([c * self.vx - s * self.vy, s * self.vx + c * self.vy], axis=1)


_STATE_FIELDS = tuple(f.name for f in fields(CarState))  # dataclasses.fields() is slow on the reset path


@dataclass
class Controls:
    """What an action space hands a backend for N cars, each ``(N,)``.

    Args:
        throttle: 0-1 pedal command.
        brake: 0-1 pedal command.
        steer: road-wheel angle command, rad (the actuator limits rate and lags).
        packed: optionally the same three as the rows of one ``(3, N)`` float64 array (``throttle``, ``brake`` and
            ``steer`` are then its rows), which a backend can hand its kernel without copying.
    """

    throttle: np.ndarray
    brake: np.ndarray
    steer: np.ndarray
    packed: np.ndarray | None = None


class Backend(Protocol):
    """A simulator of N cars on one track.

    A backend owns the physics and nothing else: observations, rewards and terminations are computed by the env
    from :attr:`state` and the track, so every backend gets the same ones.
    """

    n: int
    track: Track
    vehicle: VehicleParams
    state: CarState

    def place(self, index: np.ndarray, x: np.ndarray, y: np.ndarray, yaw: np.ndarray, speed: np.ndarray) -> None:
        """Put cars ``index`` at rest-like states at the given poses, moving forward at ``speed``."""

    def advance(self, controls: Controls, duration: float) -> None:
        """Advance all cars by ``duration`` seconds holding ``controls``."""
