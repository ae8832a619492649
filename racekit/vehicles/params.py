"""Vehicle parameters: one validated object that every backend and the lap-time solver read.

A vehicle is a YAML file in ``conf/vehicle/``; this module is its schema. Units are SI unless a field name says
otherwise (``_deg``, ``_kw``, ``_rpm``). The same object drives the built-in 2D model, the pybullet URDF and the
optimal-control problem, so "the same car" means the same numbers everywhere.
"""

from __future__ import annotations

import itertools
from typing import Literal

from pydantic import Field, model_validator

from racekit.core.registry import Params

# Standard gravity, m/s^2: the one constant every model of the car (both backends, the lap-time solvers) uses.
GRAVITY = 9.81
# Keys that name the car in an external simulator and do not change racekit's own models of it (the 2D model, the
# pybullet URDF, the lap-time solver): left out of the caches' keys, so adding one does not recompute a limit.
SIMULATOR_KEYS = ("beamng_model", "beamng_config")


class Tyres(Params):
    """Simplified Magic Formula lateral tyre, the same on both axles.

    ``F_y = mu * F_z * sin(C * atan(B * alpha - E * (B * alpha - atan(B * alpha))))``.

    Args:
        mu: peak friction coefficient (dry asphalt ~1.0-1.1 for road tyres, ~1.5 with race slicks).
        stiffness_b: stiffness factor B, 1/rad.
        shape_c: shape factor C (~1.3-1.9).
        curvature_e: curvature factor E (<= 1).
    """

    mu: float = Field(1.0, gt=0.05, le=3.0)
    stiffness_b: float = Field(10.0, gt=0.0)
    shape_c: float = Field(1.9, gt=0.0, le=3.0)
    curvature_e: float = Field(0.97, le=1.0)


class Engine(Params):
    """Engine with a normalised torque curve, capped by power.

    Args:
        max_power_kw: peak power, kW.
        max_torque_nm: peak torque, N m.
        idle_rpm: idle speed, rpm.
        redline_rpm: maximum engine speed, rpm.
        torque_curve: ``[[rpm, fraction_of_max_torque], ...]`` in increasing rpm, linearly interpolated.
    """

    max_power_kw: float = Field(gt=0.0)
    max_torque_nm: float = Field(gt=0.0)
    idle_rpm: float = Field(800.0, gt=0.0)
    redline_rpm: float = Field(6500.0, gt=0.0)
    torque_curve: list[tuple[float, float]] = Field(
        default_factory=lambda: [(800.0, 0.6), (2000.0, 0.95), (4000.0, 1.0), (6500.0, 0.8)]
    )

    @model_validator(mode="after")
    def _check(self) -> Engine:
        if self.redline_rpm <= self.idle_rpm:
            raise ValueError("redline_rpm must be above idle_rpm")
        rpms = [p[0] for p in self.torque_curve]
        if len(rpms) < 2 or any(b <= a for a, b in itertools.pairwise(rpms)):
            raise ValueError("torque_curve needs at least 2 points with increasing rpm")
        if any(not 0.0 <= p[1] <= 1.0 for p in self.torque_curve):
            raise ValueError("torque_curve fractions must be in [0, 1]")
        return self


class Gearbox(Params):
    """Automatic gearbox.

    Args:
        ratios: forward gear ratios, first gear first.
        final_drive: final drive ratio.
        efficiency: driveline efficiency, 0-1.
        shift_up_rpm: shift up above this engine speed, rpm.
        shift_down_rpm: shift down below this engine speed, rpm.
    """

    ratios: list[float] = Field(min_length=1)
    final_drive: float = Field(gt=0.0)
    efficiency: float = Field(0.9, gt=0.0, le=1.0)
    shift_up_rpm: float = Field(gt=0.0)
    shift_down_rpm: float = Field(gt=0.0)

    @model_validator(mode="after")
    def _check(self) -> Gearbox:
        if any(r <= 0 for r in self.ratios):
            raise ValueError("gear ratios must be > 0")
        if self.shift_down_rpm >= self.shift_up_rpm:
            raise ValueError("shift_down_rpm must be below shift_up_rpm")
        return self


class Brakes(Params):
    """Brakes.

    Args:
        max_force_n: total braking force at full pedal, N (at the tyres).
        front_share: fraction of it on the front axle, 0-1.
    """

    max_force_n: float = Field(gt=0.0)
    front_share: float = Field(0.6, ge=0.0, le=1.0)


class Steering(Params):
    """Steering actuator: the road wheel angle follows the command through a rate limit and a first-order lag.

    Args:
        max_angle_deg: road-wheel angle at full lock, degrees.
        max_rate_deg_s: fastest road-wheel angle change, degrees per second.
        time_constant_s: first-order lag of the actuator, s.
    """

    max_angle_deg: float = Field(gt=0.0, le=60.0)
    max_rate_deg_s: float = Field(gt=0.0)
    time_constant_s: float = Field(0.05, ge=0.0)


class Aero(Params):
    """Aerodynamics.

    Args:
        drag_area_m2: drag coefficient times frontal area, ``C_d A``, m^2.
        lift_area_m2: downforce coefficient times area, ``C_l A``, m^2 (positive = downforce).
        air_density: kg/m^3.
    """

    drag_area_m2: float = Field(ge=0.0)
    lift_area_m2: float = Field(0.0, ge=0.0)
    air_density: float = Field(1.225, gt=0.0)


class VehicleParams(Params):
    """Everything a backend needs to simulate one car.

    Args:
        name: short name, as used in configs.
        description: what the car is.
        based_on: the public specification(s) the numbers were taken from.
        mass_kg: total mass including driver, kg.
        yaw_inertia_kgm2: yaw moment of inertia, kg m^2.
        wheelbase_m: axle to axle, m.
        cg_to_front_m: centre of mass to the front axle, m (to the rear axle is ``wheelbase_m - cg_to_front_m``).
        cg_height_m: centre of mass height, m (for load transfer).
        track_m: left-right wheel spacing, centre to centre, m.
        length_m: body length, m (collision footprint).
        width_m: body width, m.
        wheel_radius_m: loaded tyre radius, m.
        drive: which axle is driven.
        rolling_resistance: rolling resistance coefficient ``c_rr`` (force = c_rr m g).
        tyres: lateral tyre model.
        engine: engine.
        gearbox: gearbox.
        brakes: brakes.
        steering: steering actuator.
        aero: aerodynamics.
        throttle_time_constant_s: first-order lag of the throttle, s.
        brake_time_constant_s: first-order lag of the brake, s.
        max_speed_mps: a governor: the engine cuts drive above this speed, m/s (None: no governor).
        pybullet_urdf: for ``backend=pybullet``, a URDF in ``pybullet_data`` to load instead of generating one from
            these parameters (``racecar/racecar.urdf``: the MIT racecar); the other backends use the parameters,
            which should then be estimated from that URDF.
        beamng_model: for ``backend=beamng``, the BeamNG.tech vehicle model this car's numbers describe
            (``etk800``, ``etkc``, ``legran``, ``bastion``, ``van``, ``us_semi``, ``citybus``); None: no BeamNG model,
            the backend refuses the car. The other backends ignore it.
        beamng_config: for ``backend=beamng``, the model's part configuration (a ``.pc`` path such as
            ``vehicles/etk800/856x_A.pc``); None: the model's default configuration.
    """

    name: str
    description: str = ""
    based_on: str = ""
    mass_kg: float = Field(gt=0.0)
    yaw_inertia_kgm2: float = Field(gt=0.0)
    wheelbase_m: float = Field(gt=0.0)
    cg_to_front_m: float = Field(gt=0.0)
    cg_height_m: float = Field(gt=0.0)
    track_m: float = Field(gt=0.0)
    length_m: float = Field(gt=0.0)
    width_m: float = Field(gt=0.0)
    wheel_radius_m: float = Field(gt=0.0)
    drive: Literal["front", "rear", "all"] = "rear"
    rolling_resistance: float = Field(0.012, ge=0.0, le=0.1)
    tyres: Tyres = Tyres()
    engine: Engine
    gearbox: Gearbox
    brakes: Brakes
    steering: Steering
    aero: Aero
    throttle_time_constant_s: float = Field(0.05, ge=0.0)
    brake_time_constant_s: float = Field(0.05, ge=0.0)
    max_speed_mps: float | None = Field(None, gt=0.0)
    pybullet_urdf: str | None = None
    beamng_model: str | None = None
    beamng_config: str | None = None

    @model_validator(mode="after")
    def _check(self) -> VehicleParams:
        if self.cg_to_front_m >= self.wheelbase_m:
            raise ValueError("cg_to_front_m must be smaller than wheelbase_m")
        if self.engine.redline_rpm < self.gearbox.shift_up_rpm:
            raise ValueError("gearbox.shift_up_rpm must not exceed engine.redline_rpm")
        return self

    def physics_dump(self) -> str:
        """The parameters as JSON, without the keys that only name a car in another simulator (BeamNG's model):
        what a cache of racekit's own models of the car is keyed by."""
        return self.model_dump_json(exclude=set(SIMULATOR_KEYS))

    @property
    def cg_to_rear_m(self) -> float:
        return self.wheelbase_m - self.cg_to_front_m

    @property
    def gearing_top_speed_mps(self) -> float:
        """Speed at the redline in top gear, or the governor if lower, m/s: no car of these params goes faster
        on the flat (drag usually stops it earlier)."""
        import math

        top = self.engine.redline_rpm * 2 * math.pi / 60 * self.wheel_radius_m
        top /= self.gearbox.ratios[-1] * self.gearbox.final_drive
        return min(top, self.max_speed_mps or math.inf)

    @property
    def max_steer_rad(self) -> float:
        import math

        return math.radians(self.steering.max_angle_deg)
