"""racekit's controls to BeamNG's inputs, and BeamNG's sensor readings to racekit's :class:`CarState`.

Pure functions of plain dicts (what beamngpy's ``State``, ``Electrics`` and ``Damage`` sensors hold after a poll),
so they are tested without a simulator.

- Steering: racekit commands a road-wheel angle (rad, left positive); BeamNG takes the steering input in
  [-1, 1], full lock at +-1, right positive. The input is the command over the car's lock, sign flipped.
- Throttle and brake: 0-1 pedal positions, as they are. BeamNG's own actuators (its pedal filters, its steering
  rack) then act: racekit's actuator lags are not applied on top.
- State: pose from ``pos`` and ``dir`` (the heading is the forward vector's angle, the pitch its elevation),
  velocities from ``vel`` projected on the heading, the yaw rate from the heading change between two polls over
  the simulated time between them (the State sensor has no angular velocity); rpm, gear, throttle, brake,
  steering and wheel speed from the electrics; damage is the Damage sensor's overall ``damage`` value.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from racekit.tracks.angles import wrap_angle
from racekit.vehicles.params import VehicleParams

# BeamNG's steering input is right positive, racekit's road-wheel angle left positive.
STEERING_SIGN = -1.0


@dataclass(frozen=True)
class Inputs:
    """What one ``Vehicle.control`` call sends: ``steering`` in [-1, 1] (right positive), ``throttle`` and
    ``brake`` in [0, 1]."""

    steering: float
    throttle: float
    brake: float


def inputs(throttle: float, brake: float, steer: float, vehicle: VehicleParams) -> Inputs:
    """BeamNG's inputs for one car's racekit controls.

    Args:
        throttle: pedal command, 0-1 (clipped).
        brake: pedal command, 0-1 (clipped).
        steer: road-wheel angle command, rad, left positive (clipped at the car's lock).
        vehicle: the car (its ``steering.max_angle_deg`` is full lock).
    """
    lock = vehicle.max_steer_rad
    return Inputs(
        steering=STEERING_SIGN * min(max(steer / lock, -1.0), 1.0),
        throttle=min(max(throttle, 0.0), 1.0),
        brake=min(max(brake, 0.0), 1.0),
    )


@dataclass(frozen=True)
class Reading:
    """One car's state as racekit names it, from one poll (the fields of :class:`~racekit.backends.base.CarState`
    and the simulation time, s)."""

    x: float
    y: float
    z: float
    yaw: float
    pitch: float
    vx: float
    vy: float
    yaw_rate: float
    steer: float
    throttle: float
    brake: float
    gear: int
    rpm: float
    wheel_speed: float
    damage: float
    time: float


def _number(values: Mapping[str, Any], key: str, default: float = 0.0) -> float:
    value = values.get(key)
    if isinstance(value, bool) or not isinstance(value, int | float):
        return default
    return float(value)


def gear(electrics: Mapping[str, Any], gears: int) -> int:
    """The forward gear engaged, 1 = first, from the electrics.

    ``gear_index`` is the gearbox's own index (an int in every gearbox mode); ``gear`` may be a letter in an
    automatic's ``P R N D`` positions. Neutral, park and reverse read as first gear: racekit's observations
    normalise forward gears.

    Args:
        electrics: the Electrics sensor's values.
        gears: the car's number of forward gears.
    """
    for key in ("gear_index", "gear_a", "gear_m", "gear"):
        value = electrics.get(key)
        if isinstance(value, int | float) and not isinstance(value, bool):
            return min(max(int(value), 1), gears)
    return 1


def reading(
    state: Mapping[str, Any],
    electrics: Mapping[str, Any],
    damage: Mapping[str, Any],
    vehicle: VehicleParams,
    origin: tuple[float, float, float],
    z_shift: float,
    previous: Reading | None = None,
) -> Reading:
    """One car's :class:`Reading` from its sensors.

    Args:
        state: the State sensor (``time``, ``pos``, ``dir``, ``up``, ``vel``, ``rotation``).
        electrics: the Electrics sensor's values (``rpm``, ``gear_index``, ``throttle``, ``brake``,
            ``steering_input``, ``wheelspeed``, ...).
        damage: the Damage sensor (``damage``, ``deform_group_damage``, ``part_damage``, ...).
        vehicle: the car (its lock and gears).
        origin: the track frame's origin in the level, m.
        z_shift: the road's lift above the track's elevation, m.
        previous: the last reading of the same car, for the yaw rate (None: 0).
    """
    pos, fwd, vel = (np.asarray(state[k], dtype=np.float64) for k in ("pos", "dir", "vel"))
    yaw = math.atan2(fwd[1], fwd[0])
    pitch = math.asin(min(max(fwd[2] / max(float(np.linalg.norm(fwd)), 1e-12), -1.0), 1.0))
    c, s = math.cos(yaw), math.sin(yaw)
    time = _number(state, "time")
    yaw_rate = 0.0
    if previous is not None and time > previous.time:
        yaw_rate = float(wrap_angle(yaw - previous.yaw)) / (time - previous.time)
    return Reading(
        x=float(pos[0] - origin[0]),
        y=float(pos[1] - origin[1]),
        z=float(pos[2] - origin[2] - z_shift),
        yaw=yaw,
        pitch=pitch,
        vx=float(c * vel[0] + s * vel[1]),
        vy=float(-s * vel[0] + c * vel[1]),
        yaw_rate=yaw_rate,
        steer=STEERING_SIGN * _number(electrics, "steering_input") * vehicle.max_steer_rad,
        throttle=_number(electrics, "throttle"),
        brake=_number(electrics, "brake"),
        gear=gear(electrics, len(vehicle.gearbox.ratios)),
        rpm=_number(electrics, "rpm"),
        wheel_speed=_number(electrics, "wheelspeed"),
        damage=_number(damage, "damage"),
        time=time,
    )
