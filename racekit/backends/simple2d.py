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
from racekit.core.registry import Params
from racekit.objects.collide import OBJ_COLUMNS, first_contact
from racekit.tracks import Track
from racekit.tracks.atlas import TrackAtlas
from racekit.vehicles.params import GRAVITY, VehicleParams
from racekit.vehicles.powertrain import (
    VEHICLE_FIELDS,
    engine_torque,
    lag_gain,
    pack_vehicle,
    rpm_per_mps,
    shift,
    start_gear,
    torque_curve,
)


class Barriers(Params):
    """Walls beside the road: a car that reaches one bounces off and takes damage.

    Args:
        enabled: build the walls.
        offset_m: distance from the road edge to the wall, m (0: right at the edge).
        restitution: share of the normal speed kept after an impact, 0-1.
    """

    enabled: bool = False
    offset_m: float = Field(1.0, ge=0.0)
    restitution: float = Field(0.3, ge=0.0, le=1.0)


class Simple2DParams(Params):
    """Parameters of the built-in 2D backend.

    Args:
        dt: internal integration step, s (at most 10 ms).
        blend_low: below this forward speed the kinematic model is used, m/s. Default (None): 1.5x the speed
            below which an explicit step of ``dt`` would make the tyres' lateral slip dynamics unstable,
            ``dt * B * C * mu * g / 2`` (their time constant is ``u / (B C mu g)``, whatever the car's size).
        blend_high: above this forward speed the dynamic model is used, m/s; default (None): 3x that speed.
        barriers: optional walls at an offset from the road edges; damage is the impact energy absorbed, J.
    """

    dt: float = Field(0.01, gt=0.0, le=0.01)
    blend_low: float | None = Field(None, ge=0.0)
    blend_high: float | None = Field(None, gt=0.0)

    def blend(self, vehicle: VehicleParams) -> tuple[float, float]:
        """(blend_low, blend_high) for ``vehicle``, m/s."""
        t = vehicle.tyres
        critical = self.dt * t.stiffness_b * t.shape_c * t.mu * GRAVITY / 2.0
        low = self.blend_low if self.blend_low is not None else 1.5 * critical
        high = self.blend_high if self.blend_high is not None else 3.0 * critical
        return low, max(high, low + 1e-3)

    barriers: Barriers = Field(default_factory=Barriers)


# Indices into the packed constant vector handed to the kernel (numba cannot take a pydantic model): the vehicle's
# (shared with pybullet's kernel), then this backend's low-speed blend.
_C_FIELDS = [*VEHICLE_FIELDS, "blend_lo", "blend_hi"]


def pack_constants(vehicle: VehicleParams, params: Simple2DParams) -> np.ndarray:
    """The vehicle and backend parameters as one float vector, in the order of ``_C_FIELDS``."""
    return np.append(pack_vehicle(vehicle), params.blend(vehicle))


@numba.njit(cache=True, inline="always")
def _magic_formula(alpha: float, b: float, c: float, e: float) -> float:
    ba = b * alpha
    return math.sin(c * math.atan(ba - e * (ba - math.atan(ba))))


@numba.njit(cache=True)
def _advance_car(
    i: int,
    st: np.ndarray,
    gear: np.ndarray,
    cmd: np.ndarray,
    k: np.ndarray,
    ratios: np.ndarray,
    curve_rpm: np.ndarray,
    curve_frac: np.ndarray,
    n_sub: int,
    dt: float,
    walls: np.ndarray,
    wall_seg: np.ndarray,
    damage: np.ndarray,
    restitution: float,
    objs: np.ndarray,
    car_half: np.ndarray,
    contact: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Integrate car ``i`` over ``n_sub`` steps of ``dt``. ``st`` rows follow ``STATE_ROWS``; ``cmd`` rows are
    throttle, brake, steering angle. ``walls`` (9, N) rows [x0, y0, dir_x, dir_y, length, left, right, loop start,
    loop rows] of the centre segments with the wall distances at their start and the first row and number of rows
    of their loop (no walls: zero columns); ``wall_seg`` is each car's segment.
    ``objs`` (N, M, 6) are each car's objects (:mod:`racekit.objects.collide`; none: M = 0): the first one the
    footprint (half length and width ``car_half``) touches at any internal step goes to ``contact[i]`` (if -1)."""
    m, iz, lf, lr, h = k[0], k[1], k[2], k[3], k[4]
    mu, tb, tc, te, rw = k[5], k[6], k[7], k[8], k[9]
    final, eff, max_torque, max_power = k[10], k[11], k[12], k[13]
    idle, redline, up, down = k[14], k[15], k[16], k[17]
    brake_max, brake_front, drive_front = k[18], k[19], k[20]
    drag, lift, crr = k[21], k[22], k[23]
    steer_max, steer_rate, tau_s, tau_t, tau_b = k[24], k[25], k[26], k[27], k[28]
    vmax, blend_lo, blend_hi = k[29], k[30], k[31]
    wheelbase = lf + lr
    per_mps = rpm_per_mps(rw, final)
    gain_t, gain_b, gain_s = lag_gain(tau_t, dt), lag_gain(tau_b, dt), lag_gain(tau_s, dt)
    max_step = steer_rate * dt
    x, y, yaw, u, v, r = st[0, i], st[1, i], st[2, i], st[3, i], st[4, i], st[5, i]
    delta, throttle, brake, ax_prev = st[6, i], st[7, i], st[8, i], st[12, i]
    g = gear[i]
    target_steer = min(max(cmd[2, i], -steer_max), steer_max)
    t_cmd = min(max(cmd[0, i], 0.0), 1.0)
    b_cmd = min(max(cmd[1, i], 0.0), 1.0)
    sin_p = math.sin(st[11, i])
    cos_p = math.cos(st[11, i])
    engine_rpm = idle
    inv_m, inv_iz, inv_l = 1.0 / m, 1.0 / iz, 1.0 / wheelbase
    # The steering angle's trigonometry, recomputed only when the angle moves (held steering is common).
    trig_delta = math.nan
    cos_d = sin_d = tan_d = cos_b = sin_b = 0.0
    # cos/sin of the heading and of this step's turn r dt, carried from step to step: the turn that moves the
    # pose at the end of one step is the one that rotates the body frame at the start of the next.
    cos_y, sin_y = math.cos(yaw), math.sin(yaw)
    cos_t, sin_t = math.cos(r * dt), math.sin(r * dt)
    for _ in range(n_sub):
        # Actuators: first-order lags; the steering also rate-limited and clipped at full lock.
        throttle += (t_cmd - throttle) * gain_t
        brake += (b_cmd - brake) * gain_b
        d_steer = min(max((target_steer - delta) * gain_s, -max_step), max_step)
        delta = min(max(delta + d_steer, -steer_max), steer_max)
        if delta != trig_delta:
            trig_delta = delta
            cos_d = math.cos(delta)
            sin_d = math.sin(delta)
            tan_d = sin_d / cos_d
            # Slip angle at the centre of mass, beta = atan(lr tan(delta) / L), as its cosine and sine.
            tan_b = lr * tan_d * inv_l
            cos_b = 1.0 / math.sqrt(1.0 + tan_b * tan_b)
            sin_b = tan_b * cos_b
        # Drivetrain: automatic gearbox on engine speed.
        g, engine_rpm = shift(u, g, per_mps, ratios, up, down, idle)
        torque = engine_torque(engine_rpm, throttle, curve_rpm, curve_frac, max_torque, max_power)
        # The governor caps the speed over ground: the tyres here have no longitudinal slip, so a cap on the wheels'
        # speed (u) would let a car crab past it sideways (f1tenth's optimum on the oval slalomed 1.3 % under the
        # point mass at the same speed cap).
        if engine_rpm >= redline or u * u + v * v >= vmax * vmax:
            torque = 0.0
        f_drive = torque * ratios[g - 1] * final * eff / rw
        # Smooth sign of the speed for brakes and rolling resistance (tanh is exactly 1.0 beyond 19.1).
        moving = 1.0 if u >= 3.82 else math.tanh(u / 0.2)
        f_brake = brake * brake_max * moving
        fx_f = drive_front * f_drive - brake_front * f_brake
        fx_r = (1.0 - drive_front) * f_drive - (1.0 - brake_front) * f_brake
        # Quasi-static axle loads: weight on the grade, downforce, longitudinal transfer.
        fz_total = m * GRAVITY * cos_p + lift * u * u
        transfer = m * ax_prev * h / wheelbase
        fz_f = max(fz_total * lr / wheelbase - transfer, 0.05 * fz_total)
        fz_r = max(fz_total * lf / wheelbase + transfer, 0.05 * fz_total)
        # Traction limit, then the friction ellipse leaves the rest for lateral force.
        lim_f = mu * fz_f
        lim_r = mu * fz_r
        fx_f = min(max(fx_f, -lim_f), lim_f)
        fx_r = min(max(fx_r, -lim_r), lim_r)
        resist = drag * u * abs(u) + crr * fz_total * moving + m * GRAVITY * sin_p
        # Kinematic bicycle for low speed (no tyre slip), blended in below blend_hi. Its state is the speed
        # magnitude and the slip angle beta at the centre of mass, so it redistributes the velocity between u and v
        # without adding to it; the blend of two velocities then never exceeds the larger (no energy from nowhere).
        # Each model is evaluated only where its blend weight is not zero.
        w = min(max((u - blend_lo) / (blend_hi - blend_lo), 0.0), 1.0)
        u_new = v_new = r_new = 0.0
        if w > 0.0:
            u_safe = max(u, 0.5)
            alpha_f = delta - math.atan2(v + lf * r, u_safe)
            alpha_r = -math.atan2(v - lr * r, u_safe)
            fy_f = lim_f * _magic_formula(alpha_f, tb, tc, te) * math.sqrt(max(1.0 - (fx_f / lim_f) ** 2, 0.0))
            fy_r = lim_r * _magic_formula(alpha_r, tb, tc, te) * math.sqrt(max(1.0 - (fx_r / lim_r) ** 2, 0.0))
            # Dynamic single-track model.
            # Forces only: the body frame's rotation (the +v r, -u r terms) is applied exactly below, because its
            # explicit-Euler form grows |velocity| by (r dt)^2 a step, energy from nowhere in a spin.
            dvx = (fx_r + fx_f * cos_d - fy_f * sin_d - resist) * inv_m
            dvy = (fy_r + fy_f * cos_d + fx_f * sin_d) * inv_m
            dr = (lf * (fy_f * cos_d + fx_f * sin_d) - lr * fy_r) * inv_iz
            u_new = w * (u * cos_t + v * sin_t + dvx * dt)
            v_new = w * (v * cos_t - u * sin_t + dvy * dt)
            r_new = w * (r + dr * dt)
        if w < 1.0:
            speed_kin = math.sqrt(u * u + v * v) + (fx_r + fx_f * cos_d - resist) * inv_m * dt
            if speed_kin < 1e-6:  # stopped: no creeping from rounding residue
                speed_kin = 0.0
            u_kin = speed_kin * cos_b
            u_new += (1.0 - w) * u_kin
            v_new += (1.0 - w) * speed_kin * sin_b
            r_new += (1.0 - w) * (u_kin * tan_d * inv_l)
        u_new = max(u_new, 0.0)
        ax_prev = (u_new - u) / dt - v * r
        u, v, r = u_new, v_new, r_new
        # Pose, semi-implicit: the new velocities move the car.
        turn = r * dt
        cos_t, sin_t = math.cos(turn), math.sin(turn)
        yaw += turn
        cos_y, sin_y = cos_y * cos_t - sin_y * sin_t, sin_y * cos_t + cos_y * sin_t
        x += (u * cos_y - v * sin_y) * dt
        y += (u * sin_y + v * cos_y) * dt
        if walls.shape[1] > 0:
            x, y, u, v, r_wall = _bounce(i, x, y, yaw, u, v, r, m, walls, wall_seg, damage, restitution)
            if r_wall != r:
                r = r_wall
                cos_t, sin_t = math.cos(r * dt), math.sin(r * dt)
        if objs.shape[1] > 0 and contact[i] < 0:
            contact[i] = first_contact(i, x, y, yaw, car_half[0], car_half[1], objs)
    st[0, i], st[1, i], st[2, i] = x, y, (yaw + math.pi) % (2.0 * math.pi) - math.pi
    st[3, i], st[4, i], st[5, i] = u, v, r
    st[6, i], st[7, i], st[8, i] = delta, throttle, brake
    st[9, i], st[10, i], st[12, i] = engine_rpm, u, ax_prev
    gear[i] = g


@numba.njit(cache=True, inline="always")
def _bounce(
    i: int,
    x: float,
    y: float,
    yaw: float,
    u: float,
    v: float,
    r: float,
    m: float,
    walls: np.ndarray,
    wall_seg: np.ndarray,
    damage: np.ndarray,
    restitution: float,
) -> tuple[float, float, float, float, float]:  # pragma: no cover - compiled
    """Keep car ``i`` inside the walls: follow its centre segment, and at a wall remove the normal velocity
    (keeping ``restitution`` of it, reversed), push it back to the wall and add the energy absorbed to damage.

    The hops wrap within the segment's own loop (rows 7 and 8: its first row and number of rows), so a car of a
    track set's batch follows the walls of its own track."""
    j = wall_seg[i]
    base, count = int(walls[7, j]), int(walls[8, j])
    t = 0.0
    for _ in range(8):  # a car moves well under a segment per 10 ms step; a few hops always suffice
        t = (x - walls[0, j]) * walls[2, j] + (y - walls[1, j]) * walls[3, j]
        if t < 0.0:
            j = base + (j - base - 1) % count
        elif t > walls[4, j]:
            j = base + (j - base + 1) % count
        else:
            break
    wall_seg[i] = j
    nx, ny = -walls[3, j], walls[2, j]  # left normal of the segment
    d = (x - walls[0, j]) * nx + (y - walls[1, j]) * ny
    k = base + (j - base + 1) % count
    w = min(max(t / walls[4, j], 0.0), 1.0)
    limit = walls[5, j] + w * (walls[5, k] - walls[5, j]) if d > 0.0 else walls[6, j] + w * (walls[6, k] - walls[6, j])
    if abs(d) <= limit:
        return x, y, u, v, r
    side = 1.0 if d > 0.0 else -1.0
    ox, oy = side * nx, side * ny  # outward normal
    c, s = math.cos(yaw), math.sin(yaw)
    vwx, vwy = u * c - v * s, u * s + v * c
    vn = vwx * ox + vwy * oy
    if vn > 0.0:
        damage[i] += 0.5 * m * vn * vn * (1.0 - restitution * restitution)
        vwx -= (1.0 + restitution) * vn * ox
        vwy -= (1.0 + restitution) * vn * oy
    x -= (abs(d) - limit) * ox
    y -= (abs(d) - limit) * oy
    u = max(vwx * c + vwy * s, 0.0)
    v = -vwx * s + vwy * c
    return x, y, u, v, 0.5 * r


@numba.njit(cache=True)
def _advance_serial(
    st: np.ndarray,
    gear: np.ndarray,
    cmd: np.ndarray,
    k: np.ndarray,
    ratios: np.ndarray,
    curve_rpm: np.ndarray,
    curve_frac: np.ndarray,
    n_sub: int,
    dt: float,
    walls: np.ndarray,
    wall_seg: np.ndarray,
    damage: np.ndarray,
    restitution: float,
    objs: np.ndarray,
    car_half: np.ndarray,
    contact: np.ndarray,
) -> None:  # pragma: no cover - compiled
    for i in range(st.shape[1]):
        _advance_car(
            i, st, gear, cmd, k, ratios, curve_rpm, curve_frac, n_sub, dt, walls, wall_seg, damage, restitution,
            objs, car_half, contact,
        )  # fmt: skip


@numba.njit(cache=True, parallel=True)
def _advance_parallel(
    st: np.ndarray,
    gear: np.ndarray,
    cmd: np.ndarray,
    k: np.ndarray,
    ratios: np.ndarray,
    curve_rpm: np.ndarray,
    curve_frac: np.ndarray,
    n_sub: int,
    dt: float,
    walls: np.ndarray,
    wall_seg: np.ndarray,
    damage: np.ndarray,
    restitution: float,
    objs: np.ndarray,
    car_half: np.ndarray,
    contact: np.ndarray,
) -> None:  # pragma: no cover - compiled
    for i in numba.prange(st.shape[1]):
        _advance_car(
            i, st, gear, cmd, k, ratios, curve_rpm, curve_frac, n_sub, dt, walls, wall_seg, damage, restitution,
            objs, car_half, contact,
        )  # fmt: skip


@numba.njit(cache=True)
def _place_cars(
    st: np.ndarray,
    gear: np.ndarray,
    damage: np.ndarray,
    index: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    yaw: np.ndarray,
    speed: np.ndarray,
    ratios: np.ndarray,
    per_mps: float,
    idle: float,
    shift_down: float,
) -> None:  # pragma: no cover - compiled
    """:meth:`Simple2DBackend.place` for cars ``index`` (no walls): pose, forward speed, everything else at rest,
    the highest gear that keeps the engine above its downshift speed (first gear when none does)."""
    for r in range(index.shape[0]):
        i = index[r]
        st[0, i], st[1, i], st[2, i], st[3, i] = x[r], y[r], yaw[r], speed[r]
        for row in (4, 5, 6, 7, 8, 12):  # vy, yaw rate, steering, throttle, brake, last acceleration (not pitch)
            st[row, i] = 0.0
        damage[i] = 0.0
        g = 0
        for j in range(ratios.shape[0]):
            if speed[r] * per_mps * ratios[j] >= shift_down:
                g += 1
        g = max(g, 1)
        gear[i] = g
        st[9, i] = max(speed[r] * per_mps * ratios[g - 1], idle)
        st[10, i] = speed[r]


# Rows of the packed state array the kernel integrates (CarState fields are views of these rows).
STATE_ROWS = ("x", "y", "yaw", "vx", "vy", "yaw_rate", "steer", "throttle", "brake", "rpm", "wheel_speed", "pitch")
# Above this many cars the kernel runs on all cores; below, thread start-up costs more than it saves.
PARALLEL_FROM = 64


class Simple2DBackend:
    """N cars on a dynamic single-track model.

    Args:
        params: backend parameters (internal step, low-speed blend).
        track: the track (its walls, where ``barriers`` has them; the env judges on/off road), or a track set's
            :class:`~racekit.tracks.atlas.TrackAtlas` (every car then follows the walls of its own track).
        vehicle: the car.
        n: number of cars.
    """

    def __init__(self, params: Simple2DParams, track: Track | TrackAtlas, vehicle: VehicleParams, n: int) -> None:
        self.params = params
        self.track = track if isinstance(track, Track) else track.tracks[0]
        self._geometry = track  # the walls' (a set's atlas: every track's)
        self.vehicle = vehicle
        self.n = n
        # One (rows, N) array the kernel integrates in place; CarState's fields are views of its rows.
        self._packed = np.zeros((len(STATE_ROWS) + 1, n))
        views = {name: self._packed[row] for row, name in enumerate(STATE_ROWS)}
        self._ax = self._packed[len(STATE_ROWS)]  # last step's longitudinal acceleration (load transfer)
        self.state = CarState(**views, gear=np.ones(n, dtype=np.int64), damage=np.zeros(n), z=np.zeros(n))
        self._constants = pack_constants(vehicle, params)
        self._ratios = np.asarray(vehicle.gearbox.ratios, dtype=np.float64)
        self._curve_rpm, self._curve_frac = torque_curve(vehicle)
        self._rpm_per_mps = rpm_per_mps(vehicle.wheel_radius_m, vehicle.gearbox.final_drive)
        self._kernel = _advance_parallel if n >= PARALLEL_FROM else _advance_serial
        barriers = params.barriers
        self._wall_seg = np.zeros(n, dtype=np.int64)
        if barriers.enabled:
            c = track.centre
            self._walls = np.ascontiguousarray(np.stack([
                c[:, 0], c[:, 1], track.seg_dir[:, 0], track.seg_dir[:, 1], track.seg_len,
                track.w_left + barriers.offset_m, track.w_right + barriers.offset_m,
                track.row_base.astype(np.float64), track.row_count.astype(np.float64),
            ]))  # fmt: skip
        else:
            self._walls = np.zeros((9, 0))
        # Objects (set_objects): none by default, an empty loop in the kernel.
        self._objects = np.zeros((n, 0, OBJ_COLUMNS))
        self._car_half = np.array([0.5 * vehicle.length_m, 0.5 * vehicle.width_m])
        self._contact = np.full(n, -1, dtype=np.int64)

    def set_objects(self, packed: np.ndarray, contact: np.ndarray) -> None:
        """Test every car's footprint against its objects at each internal step from now on.

        Args:
            packed: ``(N, M, 6)`` objects (:attr:`racekit.objects.ObjectWorld.packed`), read in place at every
                :meth:`advance`.
            contact: ``(N,)`` int64: each car's first object touched goes here where it holds -1 (the owner
                clears it before each step).
        """
        self._objects = packed
        self._contact = contact

    def place(
        self,
        index: np.ndarray,
        x: np.ndarray,
        y: np.ndarray,
        yaw: np.ndarray,
        speed: np.ndarray,
        segment: np.ndarray | None = None,
    ) -> None:
        """Put cars ``index`` at rest but for ``speed`` along their heading; ``segment``: their centre segments
        (rows of a track set's atlas, whose tracks overlap in the plane), where the walls start following them
        (default: found by projecting the positions)."""
        st = self.state
        if (
            not self._walls.shape[1]
            and isinstance(index, np.ndarray)
            and index.dtype == np.int64
            and index.ndim == 1
            and all(isinstance(v, np.ndarray) and v.shape == index.shape for v in (x, y, yaw, speed))
        ):
            # The env's resets: one compiled call instead of a dozen indexed assignments.
            x, y, yaw, speed = (np.ascontiguousarray(v, dtype=np.float64) for v in (x, y, yaw, speed))
            _place_cars(
                self._packed, st.gear, st.damage, index, x, y, yaw, speed, self._ratios, self._rpm_per_mps,
                float(self.vehicle.engine.idle_rpm), float(self.vehicle.gearbox.shift_down_rpm),
            )  # fmt: skip
            return
        st.x[index], st.y[index], st.yaw[index] = x, y, yaw
        st.vx[index] = speed
        for name in ("vy", "yaw_rate", "steer", "throttle", "brake", "damage"):
            getattr(st, name)[index] = 0.0
        self._ax[index] = 0.0
        speed = np.broadcast_to(np.asarray(speed, dtype=np.float64), np.shape(index) or (1,))
        gear = start_gear(speed, self._rpm_per_mps, self._ratios, self.vehicle.gearbox.shift_down_rpm)
        st.gear[index] = gear
        st.rpm[index] = np.maximum(speed * self._rpm_per_mps * self._ratios[gear - 1], self.vehicle.engine.idle_rpm)
        st.wheel_speed[index] = speed
        if self._walls.shape[1] and segment is not None:
            self._wall_seg[index] = segment
        elif self._walls.shape[1]:
            xy = np.stack([np.atleast_1d(st.x[index]), np.atleast_1d(st.y[index])], axis=1)
            self._wall_seg[index] = self._geometry.project(xy).index

    def settle(self, index: np.ndarray, vy: np.ndarray, yaw_rate: np.ndarray, steer: np.ndarray) -> None:
        """Give cars ``index``, just placed, the rest of a cornering car's motion: lateral velocity (body frame),
        m/s, yaw rate, rad/s, and road-wheel angle, rad (clipped to the lock; a plan start from the ``T_ref``
        solution, ``random_start.settled``)."""
        st = self.state
        lock = self.vehicle.max_steer_rad
        st.vy[index], st.yaw_rate[index] = vy, yaw_rate
        st.steer[index] = np.clip(steer, -lock, lock)

    def advance(self, controls: Controls, duration: float) -> None:
        n_sub = max(1, round(duration / self.params.dt))
        cmd = controls.packed
        if cmd is None or cmd.shape != (3, self.n) or cmd.dtype != np.float64 or not cmd.flags.c_contiguous:
            cmd = np.empty((3, self.n))
            cmd[0], cmd[1], cmd[2] = controls.throttle, controls.brake, controls.steer
        self._kernel(
            self._packed, self.state.gear, cmd, self._constants, self._ratios, self._curve_rpm, self._curve_frac,
            n_sub, duration / n_sub, self._walls, self._wall_seg, self.state.damage, self.params.barriers.restitution,
            self._objects, self._car_half, self._contact,
        )  # fmt: skip
