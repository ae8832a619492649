"""The built-in 2D backend: a dynamic single-track (bicycle) model of N cars, compiled with numba.

Physics, per car and per internal step ``dt`` (fixed, independent of the action rate):

- actuators: throttle and brake follow their commands through first-order lags; the road-wheel angle follows the
  steering command through a first-order lag and a rate limit, clipped to full lock;
- drivetrain: engine speed from wheel speed and the selected gear; an automatic gearbox shifts on rpm
  thresholds; engine torque = torque curve x throttle, capped by power and cut at the redline (and above the
  vehicle's governor speed, where it has one); drive force split by drive layout;
- brakes: total force x pedal, split front/rear;
- tyres: simplified Magic Formula lateral force per axle on quasi-static axle loads (longitudinal load transfer
  from the last step's acceleration, downforce), inside a friction ellipse with the longitudinal force;
- resistances: aerodynamic drag, rolling resistance, gravity along the road grade;
- low speed: the dynamic model blends into the kinematic bicycle between ``blend_low`` and ``blend_high`` m/s,
  where slip angles are ill-conditioned.

The cars do not reverse (no reverse gear): forward speed is clamped at zero, so braking never pushes a car
backwards and a stopped car stays stopped.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from pydantic import Field

from racekit.backends.base import CarState, Controls
from racekit.registry import Params
from racekit.tracks import Track
from racekit.vehicles.params import VehicleParams

GRAVITY = 9.81


class Simple2DParams(Params):
    """Parameters of the built-in 2D backend.

    Args:
        dt: internal integration step, s (at most 10 ms).
        blend_low: below this forward speed the kinematic model is used, m/s.
        blend_high: above this forward speed the dynamic model is used, m/s.
    """

    dt: float = Field(0.01, gt=0.0, le=0.01)
    blend_low: float = Field(1.5, ge=0.0)
    blend_high: float = Field(4.0, gt=0.0)


# Indices into the packed constant vector handed to the kernel (numba cannot take a pydantic model).
_C_FIELDS = [
    "m",
    "iz",
    "lf",
    "lr",
    "h",
    "mu",
    "tb",
    "tc",
    "te",
    "rw",
    "final",
    "eff",
    "max_torque",
    "max_power",
    "idle",
    "redline",
    "up",
    "down",
    "brake_max",
    "brake_front",
    "drive_front",
    "drag",
    "lift",
    "crr",
    "steer_max",
    "steer_rate",
    "tau_s",
    "tau_t",
    "tau_b",
    "vmax",
    "blend_lo",
    "blend_hi",
]


def pack_constants(vehicle: VehicleParams, params: Simple2DParams) -> np.ndarray:
    """The vehicle and backend parameters as one float vector, in the order of ``_C_FIELDS``."""
    drive_front = {"front": 1.0, "rear": 0.0, "all": vehicle.cg_to_rear_m / vehicle.wheelbase_m}[vehicle.drive]
    values = {
        "m": vehicle.mass_kg,
        "iz": vehicle.yaw_inertia_kgm2,
        "lf": vehicle.cg_to_front_m,
        "lr": vehicle.cg_to_rear_m,
        "h": vehicle.cg_height_m,
        "mu": vehicle.tyres.mu,
        "tb": vehicle.tyres.stiffness_b,
        "tc": vehicle.tyres.shape_c,
        "te": vehicle.tyres.curvature_e,
        "rw": vehicle.wheel_radius_m,
        "final": vehicle.gearbox.final_drive,
        "eff": vehicle.gearbox.efficiency,
        "max_torque": vehicle.engine.max_torque_nm,
        "max_power": vehicle.engine.max_power_kw * 1000.0,
        "idle": vehicle.engine.idle_rpm,
        "redline": vehicle.engine.redline_rpm,
        "up": vehicle.gearbox.shift_up_rpm,
        "down": vehicle.gearbox.shift_down_rpm,
        "brake_max": vehicle.brakes.max_force_n,
        "brake_front": vehicle.brakes.front_share,
        "drive_front": drive_front,
        "drag": 0.5 * vehicle.aero.air_density * vehicle.aero.drag_area_m2,
        "lift": 0.5 * vehicle.aero.air_density * vehicle.aero.lift_area_m2,
        "crr": vehicle.rolling_resistance,
        "steer_max": vehicle.max_steer_rad,
        "steer_rate": math.radians(vehicle.steering.max_rate_deg_s),
        "tau_s": vehicle.steering.time_constant_s,
        "tau_t": vehicle.throttle_time_constant_s,
        "tau_b": vehicle.brake_time_constant_s,
        "vmax": vehicle.max_speed_mps if vehicle.max_speed_mps is not None else np.inf,
        "blend_lo": params.blend_low,
        "blend_hi": max(params.blend_high, params.blend_low + 1e-3),
    }
    return np.array([values[name] for name in _C_FIELDS], dtype=np.float64)


@numba.njit(cache=True, inline="always")
def _lag(value: float, target: float, tau: float, dt: float) -> float:
    if tau <= 0.0:
        return target
    return value + (target - value) * (1.0 - math.exp(-dt / tau))


@numba.njit(cache=True, inline="always")
def _magic_formula(alpha: float, b: float, c: float, e: float) -> float:
    ba = b * alpha
    return math.sin(c * math.atan(ba - e * (ba - math.atan(ba))))


@numba.njit(cache=True)
def _advance(
    x: np.ndarray,
    y: np.ndarray,
    yaw: np.ndarray,
    vx: np.ndarray,
    vy: np.ndarray,
    r: np.ndarray,
    steer: np.ndarray,
    throttle: np.ndarray,
    brake: np.ndarray,
    gear: np.ndarray,
    rpm: np.ndarray,
    wheel_speed: np.ndarray,
    ax_prev: np.ndarray,
    pitch: np.ndarray,
    cmd_throttle: np.ndarray,
    cmd_brake: np.ndarray,
    cmd_steer: np.ndarray,
    k: np.ndarray,
    ratios: np.ndarray,
    curve_rpm: np.ndarray,
    curve_frac: np.ndarray,
    n_sub: int,
    dt: float,
) -> None:  # pragma: no cover - compiled
    m, iz, lf, lr, h = k[0], k[1], k[2], k[3], k[4]
    mu, tb, tc, te, rw = k[5], k[6], k[7], k[8], k[9]
    final, eff, max_torque, max_power = k[10], k[11], k[12], k[13]
    idle, redline, up, down = k[14], k[15], k[16], k[17]
    brake_max, brake_front, drive_front = k[18], k[19], k[20]
    drag, lift, crr = k[21], k[22], k[23]
    steer_max, steer_rate, tau_s, tau_t, tau_b = k[24], k[25], k[26], k[27], k[28]
    vmax, blend_lo, blend_hi = k[29], k[30], k[31]
    wheelbase = lf + lr
    n_gears = ratios.shape[0]
    rpm_per_mps = 60.0 / (2.0 * math.pi * rw) * final
    for i in range(x.shape[0]):
        target_steer = min(max(cmd_steer[i], -steer_max), steer_max)
        t_cmd = min(max(cmd_throttle[i], 0.0), 1.0)
        b_cmd = min(max(cmd_brake[i], 0.0), 1.0)
        sin_p = math.sin(pitch[i])
        cos_p = math.cos(pitch[i])
        for _ in range(n_sub):
            # Actuators.
            throttle[i] = _lag(throttle[i], t_cmd, tau_t, dt)
            brake[i] = _lag(brake[i], b_cmd, tau_b, dt)
            d_steer = _lag(steer[i], target_steer, tau_s, dt) - steer[i]
            d_steer = min(max(d_steer, -steer_rate * dt), steer_rate * dt)
            delta = min(max(steer[i] + d_steer, -steer_max), steer_max)
            steer[i] = delta
            u = vx[i]
            # Drivetrain: automatic gearbox on engine speed.
            g = gear[i]
            engine_rpm = u * rpm_per_mps * ratios[g - 1]
            if engine_rpm > up and g < n_gears:
                g += 1
            elif engine_rpm < down and g > 1:
                g -= 1
            gear[i] = g
            engine_rpm = max(u * rpm_per_mps * ratios[g - 1], idle)
            rpm[i] = engine_rpm
            torque = np.interp(engine_rpm, curve_rpm, curve_frac) * max_torque * throttle[i]
            omega = engine_rpm * 2.0 * math.pi / 60.0
            torque = min(torque, max_power * throttle[i] / omega)
            if engine_rpm >= redline or u >= vmax:
                torque = 0.0
            f_drive = torque * ratios[g - 1] * final * eff / rw
            f_brake = brake[i] * brake_max * math.tanh(u / 0.2)
            fx_f = drive_front * f_drive - brake_front * f_brake
            fx_r = (1.0 - drive_front) * f_drive - (1.0 - brake_front) * f_brake
            # Quasi-static axle loads: weight on the grade, downforce, longitudinal transfer.
            downforce = lift * u * u
            fz_total = m * GRAVITY * cos_p + downforce
            transfer = m * ax_prev[i] * h / wheelbase
            fz_f = max(fz_total * lr / wheelbase - transfer, 0.05 * fz_total)
            fz_r = max(fz_total * lf / wheelbase + transfer, 0.05 * fz_total)
            # Traction limit, then the friction ellipse leaves the rest for lateral force.
            lim_f = mu * fz_f
            lim_r = mu * fz_r
            fx_f = min(max(fx_f, -lim_f), lim_f)
            fx_r = min(max(fx_r, -lim_r), lim_r)
            u_safe = max(u, 0.5)
            alpha_f = delta - math.atan2(vy[i] + lf * r[i], u_safe)
            alpha_r = -math.atan2(vy[i] - lr * r[i], u_safe)
            fy_f = lim_f * _magic_formula(alpha_f, tb, tc, te) * math.sqrt(max(1.0 - (fx_f / lim_f) ** 2, 0.0))
            fy_r = lim_r * _magic_formula(alpha_r, tb, tc, te) * math.sqrt(max(1.0 - (fx_r / lim_r) ** 2, 0.0))
            resist = drag * u * abs(u) + crr * fz_total * math.tanh(u / 0.2) + m * GRAVITY * sin_p
            cos_d = math.cos(delta)
            sin_d = math.sin(delta)
            # Dynamic single-track model.
            dvx = (fx_r + fx_f * cos_d - fy_f * sin_d - resist) / m + vy[i] * r[i]
            dvy = (fy_r + fy_f * cos_d + fx_f * sin_d) / m - u * r[i]
            dr = (lf * (fy_f * cos_d + fx_f * sin_d) - lr * fy_r) / iz
            u_dyn = u + dvx * dt
            vy_dyn = vy[i] + dvy * dt
            r_dyn = r[i] + dr * dt
            # Kinematic bicycle for low speed (no tyre slip).
            u_kin = u + (fx_r + fx_f * cos_d - resist) / m * dt
            tan_d = math.tan(delta)
            w = min(max((u - blend_lo) / (blend_hi - blend_lo), 0.0), 1.0)
            u_new = max(w * u_dyn + (1.0 - w) * u_kin, 0.0)
            vy_new = w * vy_dyn + (1.0 - w) * (u_new * lr / wheelbase * tan_d)
            r_new = w * r_dyn + (1.0 - w) * (u_new * tan_d / wheelbase)
            ax_prev[i] = (u_new - u) / dt - vy[i] * r[i]
            vx[i] = u_new
            vy[i] = vy_new
            r[i] = r_new
            # Pose, semi-implicit: the new velocities move the car.
            yaw[i] += r_new * dt
            c = math.cos(yaw[i])
            s = math.sin(yaw[i])
            x[i] += (u_new * c - vy_new * s) * dt
            y[i] += (u_new * s + vy_new * c) * dt
        wheel_speed[i] = vx[i]
        yaw[i] = (yaw[i] + math.pi) % (2.0 * math.pi) - math.pi


class Simple2DBackend:
    """N cars on a dynamic single-track model.

    Args:
        params: backend parameters (internal step, low-speed blend).
        track: the track (used for elevation only; the env judges on/off road).
        vehicle: the car.
        n: number of cars.
    """

    def __init__(self, params: Simple2DParams, track: Track, vehicle: VehicleParams, n: int) -> None:
        self.params = params
        self.track = track
        self.vehicle = vehicle
        self.n = n
        self.state = CarState.zeros(n)
        self._constants = pack_constants(vehicle, params)
        self._ratios = np.asarray(vehicle.gearbox.ratios, dtype=np.float64)
        curve = np.asarray(vehicle.engine.torque_curve, dtype=np.float64)
        self._curve_rpm = np.ascontiguousarray(curve[:, 0])
        self._curve_frac = np.ascontiguousarray(curve[:, 1])
        self._ax = np.zeros(n)
        self._rpm_per_mps = 60.0 / (2.0 * math.pi * vehicle.wheel_radius_m) * vehicle.gearbox.final_drive

    def place(self, index: np.ndarray, x: np.ndarray, y: np.ndarray, yaw: np.ndarray, speed: np.ndarray) -> None:
        st = self.state
        st.x[index], st.y[index], st.yaw[index] = x, y, yaw
        st.vx[index] = speed
        for name in ("vy", "yaw_rate", "steer", "throttle", "brake", "damage"):
            getattr(st, name)[index] = 0.0
        self._ax[index] = 0.0
        speed = np.broadcast_to(np.asarray(speed, dtype=np.float64), np.shape(index) or (1,))
        gear = self._gear_for(speed)
        st.gear[index] = gear
        st.rpm[index] = np.maximum(speed * self._rpm_per_mps * self._ratios[gear - 1], self.vehicle.engine.idle_rpm)
        st.wheel_speed[index] = speed

    def _gear_for(self, speed: np.ndarray) -> np.ndarray:
        """The highest gear that keeps the engine above its downshift speed, so a flying start pulls."""
        rpm = speed[..., None] * self._rpm_per_mps * self._ratios[None, :]
        ok = rpm >= self.vehicle.gearbox.shift_down_rpm
        return np.where(ok.any(axis=-1), ok.sum(axis=-1), 1).astype(np.int64)

    def advance(self, controls: Controls, duration: float) -> None:
        n_sub = max(1, round(duration / self.params.dt))
        st = self.state
        _advance(
            st.x,
            st.y,
            st.yaw,
            st.vx,
            st.vy,
            st.yaw_rate,
            st.steer,
            st.throttle,
            st.brake,
            st.gear,
            st.rpm,
            st.wheel_speed,
            self._ax,
            st.pitch,
            np.ascontiguousarray(controls.throttle, dtype=np.float64),
            np.ascontiguousarray(controls.brake, dtype=np.float64),
            np.ascontiguousarray(controls.steer, dtype=np.float64),
            self._constants,
            self._ratios,
            self._curve_rpm,
            self._curve_frac,
            n_sub,
            duration / n_sub,
        )
