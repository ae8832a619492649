"""Vehicle parameters: one validated object that every backend and the lap-time solver read.

A vehicle is a YAML file in ``conf/vehicle/``; this module is its schema. Units are SI unless a field name says
otherwise (``_deg``, ``_kw``, ``_rpm``). The same object drives the built-in 2D model, the pybullet URDF and the
optimal-control problem, so "the same car" means the same numbers everywhere.
"""

from __future__ import annotations

import itertools
import math
from typing import Annotated, Literal

from pydantic import AfterValidator, ConfigDict, Field, model_validator

from racekit.core.registry import Params

# Standard gravity, m/s^2: the one constant every model of the car (both backends, the lap-time solvers) uses.
GRAVITY = 9.81
# Keys that name the car in an external simulator and do not change racekit's own models of it (the 2D model, the
# pybullet URDF, the lap-time solver): left out of the caches' keys, so adding one does not recompute a limit.
SIMULATOR_KEYS = ("beamng_model", "beamng_config")
# Cross-checks of the whole car (VehicleParams._check). Each is far outside every real vehicle, so it only catches a
# typo or a unit mix-up (1e-9 kg, a mass in grams), never a car that exists:
# - power per mass, W/kg: a top-fuel dragster has ~8,000; the library's cars 20-450.
_MAX_POWER_PER_KG = 10_000.0
# - braking force per weight, g: a Formula 1 car peaks at ~6 g; the library's cars 0.5-2.5.
_MAX_BRAKE_G = 10.0
# - radius of gyration about the yaw axis (sqrt(I / m)) per body length: a uniform rod has 0.29; the library's cars
#   0.19-0.34. Outside this band the inertia does not belong to that mass and length.
_GYRATION_PER_LENGTH = (0.05, 1.0)


def _within(low: float, high: float, why: str) -> AfterValidator:
    """Physical bounds of one parameter, ``low <= value <= high``, with the reason in the error message.

    Args:
        low: smallest value accepted.
        high: largest value accepted.
        why: what the bounds span, shown when a value is outside them.
    """

    def check(value: float) -> float:
        if not low <= value <= high:
            raise ValueError(f"must be between {low:g} and {high:g} ({why})")
        return value

    return AfterValidator(check)


class _Physical(Params):
    """Base of the vehicle's models: every number must be finite (an infinite mass or a NaN torque would only
    surface as NaN observations deep in training)."""

    model_config = ConfigDict(allow_inf_nan=False)


class Tyres(_Physical):
    """Simplified Magic Formula lateral tyre, the same on both axles.

    ``F_y = mu * F_z * sin(C * atan(B * alpha - E * (B * alpha - atan(B * alpha))))``.

    Args:
        mu: peak friction coefficient (dry asphalt ~1.0-1.1 for road tyres, ~1.5 with race slicks).
        stiffness_b: stiffness factor B, 1/rad.
        shape_c: shape factor C (~1.3-1.9).
        curvature_e: curvature factor E (<= 1).
    """

    mu: float = Field(1.0, gt=0.05, le=3.0)
    stiffness_b: Annotated[float, Field(gt=0.0), _within(0.0, 100.0, "real tyres have 4-20")] = 10.0
    shape_c: float = Field(1.9, gt=0.0, le=3.0)
    curvature_e: Annotated[float, _within(-10.0, 1.0, "real tyres have -2 to 1")] = 0.97


# Engine speeds, rpm: model-car motors reach ~100,000.
_RPM = _within(0.0, 200_000.0, "model-car motors reach ~100,000 rpm")


class Engine(_Physical):
    """Engine with a normalised torque curve, capped by power.

    Args:
        max_power_kw: peak power, kW.
        max_torque_nm: peak torque, N m.
        idle_rpm: idle speed, rpm.
        redline_rpm: maximum engine speed, rpm.
        torque_curve: ``[[rpm, fraction_of_max_torque], ...]`` in increasing rpm, linearly interpolated.
    """

    max_power_kw: Annotated[float, Field(gt=0.0), _within(0.0, 1e4, "10 MW: more than a top-fuel dragster")]
    max_torque_nm: Annotated[float, Field(gt=0.0), _within(0.0, 1e5, "a mining truck's engine makes ~15,000 N m")]
    idle_rpm: Annotated[float, Field(gt=0.0), _RPM] = 800.0
    redline_rpm: Annotated[float, Field(gt=0.0), _RPM] = 6500.0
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


# A gear or final drive ratio: a truck's crawler gear is ~15, a model car's single reduction ~15.
_RATIO = _within(0.0, 100.0, "a truck's crawler gear is ~15")


class Gearbox(_Physical):
    """Automatic gearbox.

    Args:
        ratios: forward gear ratios, first gear first.
        final_drive: final drive ratio.
        efficiency: driveline efficiency, 0-1.
        shift_up_rpm: shift up above this engine speed, rpm.
        shift_down_rpm: shift down below this engine speed, rpm.
    """

    ratios: list[Annotated[float, _RATIO]] = Field(min_length=1)
    final_drive: Annotated[float, Field(gt=0.0), _RATIO]
    efficiency: float = Field(0.9, gt=0.0, le=1.0)
    shift_up_rpm: Annotated[float, Field(gt=0.0), _RPM]
    shift_down_rpm: Annotated[float, Field(gt=0.0), _RPM]

    @model_validator(mode="after")
    def _check(self) -> Gearbox:
        if any(r <= 0 for r in self.ratios):
            raise ValueError("gear ratios must be > 0")
        if self.shift_down_rpm >= self.shift_up_rpm:
            raise ValueError("shift_down_rpm must be below shift_up_rpm")
        return self


class Brakes(_Physical):
    """Brakes.

    Args:
        max_force_n: total braking force at full pedal, N (at the tyres).
        front_share: fraction of it on the front axle, 0-1.
    """

    max_force_n: Annotated[float, Field(gt=0.0), _within(0.0, 1e7, "a loaded road train brakes with ~1e6 N")]
    front_share: float = Field(0.6, ge=0.0, le=1.0)


# A first-order lag, s: no car's actuator takes 10 s.
_LAG = _within(0.0, 10.0, "no car's actuator lags 10 s")


class Steering(_Physical):
    """Steering actuator: the road wheel angle follows the command through a rate limit and a first-order lag.

    Args:
        max_angle_deg: road-wheel angle at full lock, degrees.
        max_rate_deg_s: fastest road-wheel angle change, degrees per second.
        time_constant_s: first-order lag of the actuator, s.
    """

    max_angle_deg: float = Field(gt=0.0, le=60.0)
    max_rate_deg_s: Annotated[float, Field(gt=0.0), _within(0.0, 1e4, "10,000 deg/s: full lock in a few ms")]
    time_constant_s: Annotated[float, _LAG] = 0.05


# Aerodynamic areas, m^2: a bus's drag area is ~6.
_AREA = _within(0.0, 100.0, "a bus's drag area is ~6 m^2")


class Aero(_Physical):
    """Aerodynamics.

    Args:
        drag_area_m2: drag coefficient times frontal area, ``C_d A``, m^2.
        lift_area_m2: downforce coefficient times area, ``C_l A``, m^2 (positive = downforce).
        air_density: kg/m^3.
    """

    drag_area_m2: Annotated[float, _AREA]
    lift_area_m2: Annotated[float, _AREA] = 0.0
    air_density: Annotated[float, Field(gt=0.0), _within(0.0, 10.0, "sea-level air is 1.225 kg/m^3")] = 1.225


# Body and chassis lengths, m: a 1/64 model car to a 25 m road train.
_LENGTH = _within(0.02, 50.0, "a 1/64 model car to a road train")


class VehicleParams(_Physical):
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
    mass_kg: Annotated[float, _within(0.05, 1e6, "a 50 g model car to a 1,000 t mining truck")]
    yaw_inertia_kgm2: float = Field(gt=0.0)
    wheelbase_m: Annotated[float, _LENGTH]
    cg_to_front_m: float = Field(gt=0.0)
    cg_height_m: Annotated[float, Field(gt=0.0), _within(0.0, 10.0, "no road vehicle's centre of mass is 10 m up")]
    track_m: Annotated[float, _LENGTH]
    length_m: Annotated[float, _LENGTH]
    width_m: Annotated[float, _LENGTH]
    wheel_radius_m: Annotated[float, _within(0.005, 5.0, "a model car's 5 mm to a mining truck's 2 m")]
    drive: Literal["front", "rear", "all"] = "rear"
    rolling_resistance: float = Field(0.012, ge=0.0, le=0.1)
    tyres: Tyres = Tyres()
    engine: Engine
    gearbox: Gearbox
    brakes: Brakes
    steering: Steering
    aero: Aero
    throttle_time_constant_s: Annotated[float, _LAG] = 0.05
    brake_time_constant_s: Annotated[float, _LAG] = 0.05
    max_speed_mps: Annotated[float, Field(gt=0.0), _within(0.0, 1000.0, "the land speed record is 341 m/s")] | None = (
        None
    )
    pybullet_urdf: str | None = None
    beamng_model: str | None = None
    beamng_config: str | None = None

    @model_validator(mode="after")
    def _check(self) -> VehicleParams:
        if self.cg_to_front_m >= self.wheelbase_m:
            raise ValueError("cg_to_front_m must be smaller than wheelbase_m")
        if self.engine.redline_rpm < self.gearbox.shift_up_rpm:
            raise ValueError("gearbox.shift_up_rpm must not exceed engine.redline_rpm")
        power = 1e3 * self.engine.max_power_kw / self.mass_kg
        if power > _MAX_POWER_PER_KG:
            raise ValueError(
                f"engine.max_power_kw / mass_kg is {power:.3g} W/kg, above {_MAX_POWER_PER_KG:g} (a top-fuel dragster "
                "has ~8,000): is the mass in kg and the power in kW?"
            )
        brake_g = self.brakes.max_force_n / (self.mass_kg * GRAVITY)
        if brake_g > _MAX_BRAKE_G:
            raise ValueError(
                f"brakes.max_force_n is {brake_g:.3g} g of the car's weight, above {_MAX_BRAKE_G:g} g (a Formula 1 car "
                "peaks at ~6 g): is the mass in kg and the force in N?"
            )
        gyration = math.sqrt(self.yaw_inertia_kgm2 / self.mass_kg) / self.length_m
        low, high = _GYRATION_PER_LENGTH
        if not low <= gyration <= high:
            raise ValueError(
                f"yaw_inertia_kgm2 {self.yaw_inertia_kgm2:g} does not fit mass_kg {self.mass_kg:g} and length_m "
                f"{self.length_m:g}: its radius of gyration sqrt(I/m) is {gyration:.3g} body lengths, outside "
                f"[{low:g}, {high:g}] (a car has ~0.3; about mass_kg x cg_to_front_m x cg_to_rear_m)"
            )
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
        top = self.engine.redline_rpm * 2 * math.pi / 60 * self.wheel_radius_m
        top /= self.gearbox.ratios[-1] * self.gearbox.final_drive
        return min(top, self.max_speed_mps or math.inf)

    @property
    def max_steer_rad(self) -> float:
        return math.radians(self.steering.max_angle_deg)
