"""Physics of the built-in 2D backend against numbers from formulas, for every shipped vehicle YAML.

- Coast-down on the flat (no throttle, no brake): the deceleration is (0.5 rho CdA v^2 + c_rr F_z) / m with
  F_z = m g + 0.5 rho ClA v^2 (the model's rolling resistance also acts on the downforce), within 2 %; a 20 s
  coast-down follows the same ODE integrated by scipy within 0.5 %.
- Full brake from 20 m/s (or the governor speed): the stopping distance lies between the distance with the brake
  applied instantly, int v dv / a(v), and that plus v0 tau_b (the first-order brake lag delays the pedal by at most
  tau_b). a(v) = (min(brake share x F_b, mu F_z,axle) summed over the axles + drag + rolling) / m, with the
  quasi-static longitudinal load transfer; where no axle is friction-limited this is min(F_b, mu m g) / m + drag +
  rolling, the textbook v^2 / (2 a_brake) with drag.
- Identical placements and actions give bit-identical trajectories on two backends.
- 20 s of full throttle at full lock (both ways, and straight), then full brake: no NaN/inf, forward speed never
  negative, the car stops, and speed never rises while braking except by what the still-open (lagged) throttle
  can push; with the throttle actuator closed, braking never raises the speed at all.
- Steady circles at low lateral acceleration: yaw rate = v / R with R = wheelbase / tan(delta), within 2 %.
- A flying start reads the engine speed of its speed and gear.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.integrate import quad, solve_ivp

from racekit.backends.base import CarState, Controls
from racekit.backends.simple2d import GRAVITY, Simple2DBackend, Simple2DParams
from racekit.tracks import Track, oval_track
from racekit.vehicles.params import VehicleParams

VEHICLE_DIR = Path(__file__).resolve().parents[2] / "racekit" / "conf" / "vehicle"
VEHICLES = sorted(p.stem for p in VEHICLE_DIR.glob("*.yaml"))
STATE_FIELDS = tuple(CarState.__dataclass_fields__)


def test_vehicle_library_found() -> None:
    assert len(VEHICLES) >= 10 and "etk800" in VEHICLES


@pytest.fixture(scope="module")
def track() -> Track:
    """A big flat oval: 2 km straights, 500 m radius (the backend reads the track for elevation only)."""
    return oval_track(straight=2000.0, radius=500.0, width=20.0, spacing=10.0)


def _vehicle(name: str) -> VehicleParams:
    return VehicleParams.model_validate(yaml.safe_load((VEHICLE_DIR / f"{name}.yaml").read_text()))


def _backend(track: Track, vehicle: VehicleParams, speeds: np.ndarray, yaw: float = 0.0) -> Simple2DBackend:
    n = len(speeds)
    backend = Simple2DBackend(Simple2DParams(), track, vehicle, n)
    backend.place(np.arange(n), np.full(n, -1000.0), np.full(n, -500.0), np.full(n, yaw), np.asarray(speeds, float))
    return backend


def _controls(n: int, throttle: float = 0.0, brake: float = 0.0, steer: object = 0.0) -> Controls:
    return Controls(np.full(n, throttle), np.full(n, brake), np.broadcast_to(np.asarray(steer, float), (n,)).copy())


def _resistance(v: VehicleParams, u: float | np.ndarray) -> float | np.ndarray:
    """Drag + rolling resistance, N, on the flat (rolling on weight and downforce)."""
    k = 0.5 * v.aero.air_density
    rolling = v.rolling_resistance * (v.mass_kg * GRAVITY + k * v.aero.lift_area_m2 * u * u)
    return k * v.aero.drag_area_m2 * u * u + rolling


def _start_speed(v: VehicleParams, wanted: float) -> float:
    return min(wanted, v.max_speed_mps) if v.max_speed_mps is not None else wanted


@pytest.mark.parametrize("name", VEHICLES)
def test_coast_down_deceleration(track: Track, name: str) -> None:
    v = _vehicle(name)
    v0 = _start_speed(v, 30.0)
    backend = _backend(track, v, np.array([v0]))
    backend.advance(_controls(1), 0.1)
    v1 = float(backend.state.vx[0])
    measured = (v0 - v1) / 0.1
    expected = float(_resistance(v, 0.5 * (v0 + v1))) / v.mass_kg
    assert measured == pytest.approx(expected, rel=0.02)
    assert backend.state.vy[0] == 0.0 and backend.state.yaw_rate[0] == 0.0  # straight on, no steering


@pytest.mark.parametrize("name", ["etk800", "formula", "t_series"])
def test_coast_down_trajectory(track: Track, name: str) -> None:
    """20 s of coasting from 30 m/s follows m dv/dt = -(drag + rolling) (scipy, rtol 1e-10) within 0.5 %."""
    v = _vehicle(name)
    backend = _backend(track, v, np.array([30.0]))
    times = np.arange(1, 21, dtype=float)
    measured = []
    for _ in times:
        backend.advance(_controls(1), 1.0)
        measured.append(float(backend.state.vx[0]))
    ode = solve_ivp(lambda t, u: -_resistance(v, u) / v.mass_kg, (0.0, 20.0), [30.0], t_eval=times, rtol=1e-10)
    np.testing.assert_allclose(measured, ode.y[0], rtol=0.005)
    assert measured[-1] < 30.0 - 20.0 * 0.2  # it did slow down, by at least 0.2 m/s^2 on average


def _braking(v: VehicleParams, u: float) -> tuple[float, bool]:
    """Full-brake deceleration at speed u, m/s^2 (per-axle min(brake share, mu F_z) with load transfer, +
    resistance), and whether an axle is friction-limited."""
    m, h, wb = v.mass_kg, v.cg_height_m, v.wheelbase_m
    fz = m * GRAVITY + 0.5 * v.aero.air_density * v.aero.lift_area_m2 * u * u
    fb, front = v.brakes.max_force_n, v.brakes.front_share
    a = 0.0
    for _ in range(200):  # fixed point: the deceleration moves load to the front axle
        transfer = m * a * h / wb
        fz_f = max(fz * v.cg_to_rear_m / wb + transfer, 0.05 * fz)
        fz_r = max(fz * v.cg_to_front_m / wb - transfer, 0.05 * fz)
        limited = front * fb > v.tyres.mu * fz_f or (1 - front) * fb > v.tyres.mu * fz_r
        force = min(front * fb, v.tyres.mu * fz_f) + min((1 - front) * fb, v.tyres.mu * fz_r)
        a_new = (force + float(_resistance(v, u))) / m
        if abs(a_new - a) < 1e-12:
            break
        a = a_new
    return a, limited


def _braking_deceleration(v: VehicleParams, u: float) -> float:
    return _braking(v, u)[0]


@pytest.mark.parametrize("name", VEHICLES)
def test_full_brake_stopping_distance(track: Track, name: str) -> None:
    v = _vehicle(name)
    v0 = _start_speed(v, 20.0)
    backend = _backend(track, v, np.array([v0]))
    st = backend.state
    x0, speeds = float(st.x[0]), [v0]
    for _ in range(1500):
        backend.advance(_controls(1, brake=1.0), 0.01)
        speeds.append(float(st.vx[0]))
        if st.vx[0] < 1e-4:
            break
    distance = float(st.x[0]) - x0
    instant = quad(lambda u: u / _braking_deceleration(v, u), 0.0, v0)[0]
    lagged = instant + v0 * v.brake_time_constant_s
    assert speeds[-1] < 1e-4, "the car stops"
    assert np.all(np.diff(speeds) <= 0.0), "braking from coasting never speeds the car up"
    assert abs(float(st.y[0]) + 500.0) < 1e-9  # braking straight stays straight
    assert instant * 0.998 <= distance <= lagged * 1.002, f"{distance:.3f} m not in [{instant:.3f}, {lagged:.3f}]"
    # Where neither axle is friction-limited, a(v0) is the textbook min(F_b, mu m g) / m plus drag and rolling.
    m, mu = v.mass_kg, v.tyres.mu
    if not _braking(v, v0)[1]:
        textbook = (min(v.brakes.max_force_n, mu * m * GRAVITY) + float(_resistance(v, v0))) / m
        assert _braking_deceleration(v, v0) == pytest.approx(textbook, rel=1e-12)


def test_textbook_case_is_exercised() -> None:
    """At least two shipped vehicles brake below the friction limit on both axles (the textbook branch above)."""
    below_limit = [n for n in VEHICLES if not _braking(_vehicle(n), _start_speed(_vehicle(n), 20.0))[1]]
    assert len(below_limit) >= 2


@pytest.mark.parametrize("name", ["etk800", "f1tenth"])
def test_identical_inputs_give_bit_identical_trajectories(track: Track, name: str) -> None:
    v = _vehicle(name)
    rng = np.random.default_rng(0)
    n, steps = 4, 150
    throttle = rng.uniform(0.0, 1.0, (steps, n))
    brake = np.where(rng.uniform(size=(steps, n)) < 0.2, rng.uniform(0.0, 1.0, (steps, n)), 0.0)
    steer = rng.uniform(-1.0, 1.0, (steps, n)) * v.max_steer_rad
    speeds = np.array([0.0, 2.0, 5.0, 8.0]) * min(1.0, (v.max_speed_mps or 99.0) / 8.0)
    a, b, c = (_backend(track, v, speeds) for _ in range(3))
    for k in range(steps):
        controls = Controls(throttle[k], brake[k], steer[k])
        a.advance(controls, 0.2)
        b.advance(Controls(throttle[k].copy(), brake[k].copy(), steer[k].copy()), 0.2)
        c.advance(Controls(throttle[k], brake[k], steer[k] * (1.0 + 1e-9)), 0.2)
        for f in STATE_FIELDS:
            assert np.array_equal(getattr(a.state, f), getattr(b.state, f)), f"{f} differs at step {k}"
    # A perturbation of one part in 1e9 of the steering does show up (the comparison above can fail).
    assert not np.array_equal(a.state.x, c.state.x)


def _max_drive_force(v: VehicleParams) -> float:
    """The largest drive force at full throttle, N: peak torque through first gear."""
    g = v.gearbox
    return v.engine.max_torque_nm * max(g.ratios) * g.final_drive * g.efficiency / v.wheel_radius_m


@pytest.mark.parametrize("name", VEHICLES)
def test_full_throttle_full_lock_then_full_brake(track: Track, name: str) -> None:
    v = _vehicle(name)
    n, dt = 3, 0.01
    steer = np.array([v.max_steer_rad, -v.max_steer_rad, 0.0])
    backend = _backend(track, v, np.zeros(n))
    st = backend.state
    drive = _controls(n, throttle=1.0, steer=steer)
    peak = np.zeros(n)
    for _ in range(int(20.0 / dt)):
        backend.advance(drive, dt)
        assert np.all(st.vx >= 0.0)
        peak = np.maximum(peak, st.speed)
    assert np.all(peak > 0.5), "full throttle moved every car"
    brake = _controls(n, brake=1.0, steer=steer)

    def energy() -> np.ndarray:
        return 0.5 * v.mass_kg * (st.vx**2 + st.vy**2) + 0.5 * v.yaw_inertia_kgm2 * st.yaw_rate**2

    previous, throttle, previous_speed = energy(), st.throttle.copy(), st.speed.copy()
    for _ in range(int(15.0 / dt)):
        backend.advance(brake, dt)
        assert np.all(st.vx >= 0.0), "no reverse"
        # The throttle actuator closes with its lag: only the work of the drive it still gives may add energy, plus
        # the first-order step's error in a turn, (r dt)^2 / 2 of it (a spinning car's yaw energy goes into speed:
        # f1tenth, spinning at 7.6 rad/s after the full-lock launch, gains 0.04 m/s with 0.03 % more energy).
        now = energy()
        drive_work = throttle * _max_drive_force(v) * np.maximum(st.speed, previous_speed) * dt  # pedal closing
        assert np.all(now - previous <= drive_work + 0.5 * (st.yaw_rate * dt) ** 2 * previous + 1e-9)
        previous, throttle, previous_speed = now, st.throttle.copy(), st.speed.copy()
    for f in STATE_FIELDS:
        assert np.all(np.isfinite(getattr(st, f))), f
    assert np.all(st.speed < 1e-3), "full brake stopped every car"
    assert np.all(st.gear >= 1) and np.all(st.gear <= len(v.gearbox.ratios))


@pytest.mark.parametrize("name", VEHICLES)
def test_braking_with_the_throttle_closed_never_adds_speed(track: Track, name: str) -> None:
    """Straight, and spinning at full lock at speed (placed: actuators at rest), under full brake."""
    v = _vehicle(name)
    v0 = _start_speed(v, 25.0)
    backend = _backend(track, v, np.full(3, v0))
    st = backend.state
    backend.advance(_controls(3, steer=[v.max_steer_rad, -v.max_steer_rad, 0.0]), 1.0)  # coast into the turn
    assert np.all(st.throttle == 0.0)
    previous = st.speed.copy()
    for _ in range(1500):
        backend.advance(_controls(3, brake=1.0, steer=[v.max_steer_rad, -v.max_steer_rad, 0.0]), 0.01)
        assert np.all(st.speed <= previous) and np.all(st.vx >= 0.0)
        previous = st.speed.copy()
    assert np.all(st.speed < 1e-3)


def test_never_backwards_uphill_and_stopped(track: Track) -> None:
    """No reverse gear: a car rolling up a 10 % grade without throttle stops and stays put; braking at rest is 0."""
    v = _vehicle("etk800")
    backend = _backend(track, v, np.array([3.0, 0.0]))
    st = backend.state
    st.pitch[:] = [math.atan(0.1), 0.0]
    x = []
    for _ in range(500):
        backend.advance(_controls(2), 0.01)
        st.pitch[:] = [math.atan(0.1), 0.0]
        assert np.all(st.vx >= 0.0)
        x.append(st.x.copy())
    x_arr = np.array(x)
    # Up the grade the car decelerates at ~g sin + rolling ~1.1 m/s^2: it stops after ~4 m and never rolls back.
    assert np.all(np.diff(x_arr[:, 0]) >= 0.0)
    assert 3.0 < x_arr[-1, 0] + 1000.0 < 5.0
    assert st.vx[0] == 0.0
    assert np.all(x_arr[:, 1] == -1000.0) and st.vx[1] == 0.0  # at rest on the flat it never moves


@pytest.mark.parametrize("name", VEHICLES)
@pytest.mark.parametrize("lateral_accel", [0.05, 0.3, 1.0])
def test_steady_circle_yaw_rate(track: Track, name: str, lateral_accel: float) -> None:
    """Fixed road-wheel angle for R = 40 wheelbases: yaw rate = v / R (v: speed now) and the path curvature 1 / R."""
    v = _vehicle(name)
    wb = v.wheelbase_m
    radius = 40.0 * wb
    delta = math.atan(wb / radius)
    speed = math.sqrt(lateral_accel * radius)
    backend = _backend(track, v, np.array([speed]))
    st = backend.state
    controls = _controls(1, steer=delta)
    backend.advance(controls, 3.0)  # the steering actuator settles (lag and rate limit), the car turns in
    assert st.steer[0] == pytest.approx(delta, rel=1e-6)
    yaw, path, ratio = [float(st.yaw[0])], 0.0, []
    for _ in range(100):
        x, y = float(st.x[0]), float(st.y[0])
        backend.advance(controls, 0.01)
        path += math.hypot(float(st.x[0]) - x, float(st.y[0]) - y)
        yaw.append(float(st.yaw[0]))
        ratio.append(float(st.yaw_rate[0]) * radius / float(st.speed[0]))
    assert np.mean(ratio) == pytest.approx(1.0, rel=0.02)
    assert np.ptp(ratio) < 0.01, "steady state"
    curvature = float(np.sum(np.diff(np.unwrap(yaw)))) / path
    assert curvature * radius == pytest.approx(1.0, rel=0.02)


def test_flying_start_reports_the_engine_speed_of_its_gear(track: Track) -> None:
    v = _vehicle("etk800")
    backend = _backend(track, v, np.array([20.0]))
    st = backend.state
    rpm_per_mps = 60.0 / (2.0 * math.pi * v.wheel_radius_m) * v.gearbox.final_drive
    expected = max(20.0 * rpm_per_mps * v.gearbox.ratios[int(st.gear[0]) - 1], v.engine.idle_rpm)
    assert expected == pytest.approx(3044.5, abs=1.0)  # 4th gear at 20 m/s: what the first 10 ms step reports
    assert st.rpm[0] == pytest.approx(expected, rel=1e-9)
