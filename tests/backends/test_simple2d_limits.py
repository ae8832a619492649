"""Limits of the built-in 2D backend against numbers from formulas, for every shipped vehicle YAML.

- Steady cornering at the limit: a closed loop holds a circle of radius R (60 m for the full-size vehicles, 20
  wheelbases for the F1TENTH, 1.4 m for the 4 m/s-governed DeepRacer) while the speed rises at 0.05 m/s^2. The
  largest lateral acceleration held (speed x course rate, while yaw rate and course rate both stay within 1 % of
  v / R) never beats the tyre bound mu (m g + 0.5 rho ClA v^2) / m (+0.5 %), and gets within 10 % of it and within
  4 % of that bound derated by the friction ellipse of the driven axle at the drive force then used. The bus and
  the truck run out of engine first (full throttle, circle still held): only the bound is asserted for them.
- Straight-line top speed from rest at full throttle: the speed where the wheel force of the gear the automatic box
  holds (torque curve x max torque, capped by max power / omega, x ratios x efficiency / r) equals drag + rolling
  resistance, or the redline / governor speed, within 1 %; never above the naive bound P eta = 0.5 rho CdA v^3 +
  c_rr m g v nor the gearing top speed.
- Acceleration from rest in first gear: (min(drive force at the rpm of the speed, mu x driven-axle load with the
  longitudinal load transfer) - drag - rolling) / m with the first-order throttle lag, within 1 %.
- Energy: coasting for 20 s straight, at full lock both ways and from a yawing, side-slipping start, the kinetic
  energy 0.5 m (vx^2 + vy^2) + 0.5 Iz r^2 never rises while the dynamic model runs. Through the low-speed blend it
  does not lose what the resistances take (a known defect: xfail).
- Time-step independence: dt = 10 ms and 5 ms give the same positions after 5 s of throttle then a step steer within
  1 % of the distance travelled, and the error halves with the step (first-order integration).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.optimize import brentq

from racekit.backends.base import Controls
from racekit.backends.simple2d import GRAVITY, Simple2DBackend, Simple2DParams
from racekit.tracks import Track, oval_track
from racekit.vehicles.params import VehicleParams

VEHICLE_DIR = Path(__file__).resolve().parents[2] / "racekit" / "conf" / "vehicle"
VEHICLES = sorted(p.stem for p in VEHICLE_DIR.glob("*.yaml"))


@pytest.fixture(scope="module")
def track() -> Track:
    """A big flat oval (the backend reads the track for elevation only; the cars may leave it)."""
    return oval_track(straight=2000.0, radius=500.0, width=20.0, spacing=10.0)


def _vehicle(name: str) -> VehicleParams:
    return VehicleParams.model_validate(yaml.safe_load((VEHICLE_DIR / f"{name}.yaml").read_text()))


def _backend(
    track: Track, vehicle: VehicleParams, speeds: np.ndarray, params: Simple2DParams | None = None
) -> Simple2DBackend:
    n = len(speeds)
    backend = Simple2DBackend(params or Simple2DParams(), track, vehicle, n)
    backend.place(np.arange(n), np.zeros(n), np.zeros(n), np.zeros(n), np.asarray(speeds, float))
    return backend


def _controls(n: int, throttle: object = 0.0, brake: float = 0.0, steer: object = 0.0) -> Controls:
    def full(value: object) -> np.ndarray:
        return np.broadcast_to(np.asarray(value, float), (n,)).copy()

    return Controls(full(throttle), full(brake), full(steer))


def _resistance(v: VehicleParams, u: float | np.ndarray, at_rest: bool = False) -> float | np.ndarray:
    """Drag + rolling resistance on the flat, N (rolling on weight and downforce). ``at_rest``: with the model's
    tanh(u / 0.2) fade of rolling resistance towards standstill (it matters below ~0.5 m/s)."""
    k = 0.5 * v.aero.air_density
    rolling = v.rolling_resistance * (v.mass_kg * GRAVITY + k * v.aero.lift_area_m2 * u * u)
    if at_rest:
        rolling = rolling * np.tanh(np.asarray(u) / 0.2)
    return k * v.aero.drag_area_m2 * u * u + rolling


def _rpm_per_mps(v: VehicleParams) -> float:
    """Engine rpm per m/s of road speed per unit gear ratio."""
    return 60.0 / (2.0 * math.pi * v.wheel_radius_m) * v.gearbox.final_drive


def _drive_force(v: VehicleParams, u: float, gear: int, throttle: float = 1.0) -> float:
    """Wheel force, N: torque curve x max torque x throttle, capped by max power x throttle / omega, cut at the
    redline and the governor, through gear, final drive and efficiency (engine speed at least idle)."""
    e, g = v.engine, v.gearbox
    rpm = max(u * _rpm_per_mps(v) * g.ratios[gear - 1], e.idle_rpm)
    if rpm >= e.redline_rpm or (v.max_speed_mps is not None and u >= v.max_speed_mps):
        return 0.0
    curve = np.asarray(e.torque_curve, dtype=float)
    torque = float(np.interp(rpm, curve[:, 0], curve[:, 1])) * e.max_torque_nm * throttle
    torque = min(torque, e.max_power_kw * 1000.0 * throttle / (rpm * 2.0 * math.pi / 60.0))
    return torque * g.ratios[gear - 1] * g.final_drive * g.efficiency / v.wheel_radius_m


def _drive_split(v: VehicleParams) -> float:
    """Share of the drive force on the front axle (all-wheel drive: by static load, as the backend does)."""
    return {"front": 1.0, "rear": 0.0, "all": v.cg_to_rear_m / v.wheelbase_m}[v.drive]


def _kinetic_energy(v: VehicleParams, backend: Simple2DBackend) -> np.ndarray:
    st = backend.state
    return 0.5 * v.mass_kg * (st.vx**2 + st.vy**2) + 0.5 * v.yaw_inertia_kgm2 * st.yaw_rate**2


def test_vehicle_library_found() -> None:
    assert len(VEHICLES) >= 10 and {"etk800", "deepracer", "f1tenth", "dt40l", "t_series"} <= set(VEHICLES)


# ---------------------------------------------------------------------------------------------------------------
# 1. Steady cornering at the limit
# ---------------------------------------------------------------------------------------------------------------

# Circle radius: 60 m for the full-size vehicles; 20 wheelbases for the F1TENTH (limit ~8.2 m/s, under its 10 m/s
# governor); the DeepRacer's 4 m/s governor caps v^2 / R at 11.4 m/s^2 only for R < 1.63 m, so 1.4 m (8.5 wheelbases).
RADIUS = {"f1tenth": 6.6, "mit_racecar": 6.6, "deepracer": 1.4}  # the MIT racecar: the F1TENTH's size and motor
# At 60 m the bus and the truck cannot push through their cornering drag (Magic-Formula peaks at ~28 deg of slip
# with their B, C, E) at full throttle before the tyres give up: 0.69 and 0.84 mu g held, engine-limited.
ENGINE_LIMITED = {"dt40l", "t_series"}
# The kinematic model has no tyre limit; the DeepRacer's limit is also measured with the blend moved well below
# its speed range (0.5-1 m/s), beside the default blend (derived from dt and the tyres: 1.4-2.8 m/s).
LOW_BLEND = Simple2DParams(blend_low=0.5, blend_high=1.0)
# The blend as it was fixed for every car before it was derived from the tyres: the coasting test keeps probing it.
FIXED_BLEND = Simple2DParams(blend_low=1.5, blend_high=4.0)


def _hold_circle(
    track: Track, v: VehicleParams, radius: float, params: Simple2DParams, ramp: float = 0.05, t_max: float = 300.0
) -> dict[str, float]:
    """Drive a circle of ``radius`` (left) while raising the target speed by ``ramp`` m/s^2, from 70 % of the tyre
    limit, until the circle is lost for 1 s (or ``t_max``). Steering: kinematic feed-forward atan(L / R) plus PI on
    the relative curvature error 1 - r R / V, gains scaled by the steering actuator's time constant (slow steering
    boxes get slower loops). Throttle: P on the speed error (no brake).

    Returns the best held sample: ``ratio`` = V chi' / bound with chi' the course rate (yaw + sideslip angle) and
    bound = mu (m g + 0.5 rho ClA V^2) / m; its speed, throttle and gear; and how the run ended."""
    m, mu, wb = v.mass_kg, v.tyres.mu, v.wheelbase_m
    lift = 0.5 * v.aero.air_density * v.aero.lift_area_m2
    a_limit = mu * GRAVITY / (1.0 - mu * lift * radius / m)  # v^2 / R = mu (g + lift v^2 / m) solved for v^2 / R
    v0 = math.sqrt(0.7 * a_limit * radius)
    if v.max_speed_mps is not None:
        v0 = min(v0, 0.9 * v.max_speed_mps)
    backend = _backend(track, v, np.array([v0]), params)
    st = backend.state
    ki = 0.25 / v.steering.time_constant_s  # rad of steer per unit relative curvature error per second
    kp = 0.1 * ki
    feed_forward = math.atan(wb / radius)
    step, t, integral, target, lost, settled = 0.02, 0.0, 0.0, v0, 0.0, False
    chi = float(st.yaw[0])
    best = {"ratio": 0.0, "speed": 0.0, "throttle": 0.0, "gear": 1.0, "held_to_end": 0.0, "t": 0.0}
    while t < t_max:
        speed = float(st.speed[0])
        error = 1.0 - float(st.yaw_rate[0]) * radius / speed
        integral += error * step
        steer = feed_forward + kp * error + ki * integral
        throttle = min(max(0.5 * (target - speed), 0.0), 1.0)
        backend.advance(_controls(1, throttle=throttle, steer=steer), step)
        t += step
        target += ramp * step
        speed = float(st.speed[0])
        chi_new = float(st.yaw[0]) + math.atan2(float(st.vy[0]), float(st.vx[0]))
        course_rate = ((chi_new - chi + math.pi) % (2.0 * math.pi) - math.pi) / step
        chi = chi_new
        lateral = speed * course_rate
        yaw_ok = abs(float(st.yaw_rate[0]) * radius / speed - 1.0) < 0.01
        held = yaw_ok and abs(lateral * radius / speed**2 - 1.0) < 0.01
        settled = settled or (held and t > 5.0)
        lost = lost + step if (settled and not held) else 0.0
        if lost > 1.0:
            break
        ratio = lateral / (mu * (GRAVITY + lift * speed * speed / m))
        if held and settled and ratio > best["ratio"]:
            best.update(ratio=ratio, speed=speed, throttle=float(st.throttle[0]), gear=float(st.gear[0]), t=t)
    best["held_to_end"] = float(lost <= 1.0)
    best["end_throttle"] = float(st.throttle[0])
    return best


def _ellipse_factor(v: VehicleParams, speed: float, gear: int, throttle: float) -> float:
    """sqrt(1 - (F_x / mu F_z)^2) of the more loaded driven axle: the share of its grip left for lateral force
    after the drive force (static axle loads + downforce)."""
    fz = v.mass_kg * GRAVITY + 0.5 * v.aero.air_density * v.aero.lift_area_m2 * speed**2
    force, front = _drive_force(v, speed, gear, throttle), _drive_split(v)
    wb, mu = v.wheelbase_m, v.tyres.mu
    use_f = front * force / (mu * fz * v.cg_to_rear_m / wb)
    use_r = (1.0 - front) * force / (mu * fz * v.cg_to_front_m / wb)
    return math.sqrt(max(1.0 - max(use_f, use_r) ** 2, 0.0))


@pytest.mark.parametrize("name", VEHICLES)
def test_steady_cornering_limit(track: Track, name: str) -> None:
    """Max steady v^2 / R on a circle vs the tyre bound mu (g + 0.5 rho ClA v^2 / m).

    Upper: 1.005 x the bound. The Magic Formula gives at most mu F_z per axle (sin <= 1) and the ellipse shares it
    with F_x, so the resultant tyre force is at most mu F_z total; drag and rolling resistance only subtract.
    0.5 %: sampling of the course rate over one 20 ms control step.
    Lower (tyre-limited cars): the larger of 0.90 and 0.96 x ellipse factor. Systematic gaps: (a) the drive force
    that holds the speed against drag, rolling and cornering drag (front lateral force x sin(steer), sideslip)
    uses the driven axle's friction ellipse -- 0.93-0.99 at the limit, lowest for the F1TENTH whose low-B tyres
    need ~0.4 g of drive at ~13 deg of sideslip; (b) the Magic Formula is flat at its peak, so the last ~3 % of
    grip needs far more slip angle and the closed loop loses the radius (1 %) just before the true peak.
    Measured (ratio to the bound): 0.92 (f1tenth) to 0.97; the bus and truck stop at 0.69 / 0.84, engine-limited.
    """
    v = _vehicle(name)
    params = LOW_BLEND if name == "deepracer" else Simple2DParams()
    best = _hold_circle(track, v, RADIUS.get(name, 60.0), params)
    assert best["ratio"] > 0.5, "the closed loop held the circle"
    assert best["ratio"] <= 1.005, f"{best['ratio']:.4f} x mu g: beyond what the tyres can give"
    if name in ENGINE_LIMITED:
        # Full throttle and still on the circle at the end: the engine, not the tyres, limits the speed.
        assert best["held_to_end"] == 1.0 and best["end_throttle"] > 0.99
        return
    factor = _ellipse_factor(v, best["speed"], int(best["gear"]), best["throttle"])
    assert best["ratio"] >= max(0.90, 0.96 * factor), f"{best['ratio']:.4f} x mu g, ellipse factor {factor:.4f}"


def test_deepracer_cornering_limit_with_default_blend(track: Track) -> None:
    v = _vehicle("deepracer")
    best = _hold_circle(track, v, RADIUS["deepracer"], Simple2DParams())
    assert best["ratio"] <= 1.005, f"{best['ratio']:.4f} x mu g at {best['speed']:.2f} m/s"


# ---------------------------------------------------------------------------------------------------------------
# 2. Straight-line top speed
# ---------------------------------------------------------------------------------------------------------------


def _top_speed(v: VehicleParams) -> tuple[float, int, str]:
    """The top speed full throttle from rest settles at, the gear it settles in, and what limits it.

    Follows the automatic box: in gear g the car speeds up while the wheel force beats drag + rolling; it shifts up
    at shift_up_rpm (not in top gear); if it reaches the balance first, that is the top speed ("power"). After an
    upshift to a gear whose force is below the resistance, it slows to the balance in that gear (it downshifts only
    below shift_down_rpm, which none of the shipped cars reaches). The drive is cut at the redline and at the
    governor ("redline" / "governor"): the speed saw-tooths there."""
    gb = v.gearbox
    u, g = 0.0, 1
    for _ in range(3 * len(gb.ratios)):
        per = _rpm_per_mps(v) * gb.ratios[g - 1]
        caps = {"redline": v.engine.redline_rpm / per}
        if v.max_speed_mps is not None:
            caps["governor"] = v.max_speed_mps
        cap_kind = min(caps, key=caps.__getitem__)
        cap = caps[cap_kind] * (1.0 - 1e-9)
        v_up = gb.shift_up_rpm / per if g < len(gb.ratios) else math.inf
        v_down = gb.shift_down_rpm / per if g > 1 else 0.0

        def net(s: float, gear: int = g) -> float:
            return _drive_force(v, s, gear) - float(_resistance(v, s))

        if net(u) > 0.0:
            hi = min(cap, v_up)
            grid = np.linspace(u, hi, 4001)
            f = np.array([net(s) for s in grid])
            below = np.nonzero(f <= 0.0)[0]
            if below.size:
                return brentq(net, grid[below[0] - 1], grid[below[0]]), g, "power"
            if hi == cap:
                return caps[cap_kind], g, cap_kind
            u, g = v_up, g + 1
        else:
            grid = np.linspace(u, v_down, 4001)
            f = np.array([net(s) for s in grid])
            above = np.nonzero(f >= 0.0)[0]
            if above.size:
                return brentq(net, grid[above[0]], grid[above[0] - 1]), g, "power"
            u, g = v_down, g - 1
    raise AssertionError("the gearbox hunts")


def _naive_top_speed(v: VehicleParams) -> float:
    """P_max eta = 0.5 rho CdA v^3 + c_rr m g v."""
    power = v.engine.max_power_kw * 1000.0 * v.gearbox.efficiency
    drag = 0.5 * v.aero.air_density * v.aero.drag_area_m2
    crr = v.rolling_resistance * v.mass_kg * GRAVITY
    return brentq(lambda s: power - (drag * s * s + crr) * s, 0.01, 1000.0)


@pytest.mark.parametrize("name", VEHICLES)
def test_top_speed(track: Track, name: str) -> None:
    """900 s of full throttle (the bus needs ~300 s to settle within 1e-4), then the mean of 10 s of speed.

    Power-limited: within 1 % of the force balance (the model integrates to that balance exactly; 1 % covers the
    last of the exponential approach). Redline / governor: the drive is cut once the limit is reached, so the speed
    saw-tooths between the limit and one step's full-throttle acceleration above it: mean within [limit - 1 %,
    limit + a dt]."""
    v = _vehicle(name)
    expected, gear, kind = _top_speed(v)
    backend = _backend(track, v, np.zeros(1))
    st = backend.state
    full = _controls(1, throttle=1.0)
    backend.advance(full, 890.0)
    speeds = []
    for _ in range(1000):
        backend.advance(full, 0.01)
        speeds.append(float(st.vx[0]))
    mean, top = float(np.mean(speeds)), float(np.max(speeds))
    dt = Simple2DParams().dt
    overshoot = _drive_force(v, 0.999 * expected, gear) / v.mass_kg * dt  # one step of full drive past the cut
    assert int(st.gear[0]) == gear
    if kind == "power":
        assert mean == pytest.approx(expected, rel=0.01)
        assert np.ptp(speeds) < 1e-3 * expected, "steady"
    else:
        assert expected * 0.99 <= mean <= expected + overshoot
        assert top <= expected + overshoot + 1e-9
    assert mean <= _naive_top_speed(v) * (1.0 + 1e-4), "no faster than max power against drag and rolling allows"
    assert mean <= v.gearing_top_speed_mps + overshoot


def test_top_speed_cases_are_exercised() -> None:
    """The shipped cars cover all three limits, including a car that tops out below max power in its gear."""
    kinds = {name: _top_speed(_vehicle(name)) for name in VEHICLES}
    assert {k for _, _, k in kinds.values()} == {"power", "redline", "governor"}
    below = [n for n, (s, _, k) in kinds.items() if k == "power" and s < 0.99 * _naive_top_speed(_vehicle(n))]
    assert {"etk800", "h_series"} <= set(below)
    # The van shifts up into 4th at 48.8 m/s, where its wheel force is below drag: it settles back at 47.0 m/s.
    van = _vehicle("h_series")
    speed, gear, _ = kinds["h_series"]
    assert gear == 4 and speed < van.gearbox.shift_up_rpm / (_rpm_per_mps(van) * van.gearbox.ratios[2])


# ---------------------------------------------------------------------------------------------------------------
# 3. Acceleration from rest
# ---------------------------------------------------------------------------------------------------------------


def _launch_acceleration(v: VehicleParams, u: float, throttle: float) -> tuple[float, bool]:
    """Acceleration in first gear at speed u and throttle position, m/s^2, and whether an axle is at its traction
    limit: per axle min(drive share x F_drive, mu F_z,axle), with F_z moved rearwards by m a h / L (fixed point)."""
    m, wb, h, mu = v.mass_kg, v.wheelbase_m, v.cg_height_m, v.tyres.mu
    fz = m * GRAVITY + 0.5 * v.aero.air_density * v.aero.lift_area_m2 * u * u
    force, front = _drive_force(v, u, 1, throttle), _drive_split(v)
    a, limited = 0.0, False
    for _ in range(500):
        transfer = m * a * h / wb
        fz_f = max(fz * v.cg_to_rear_m / wb - transfer, 0.05 * fz)
        fz_r = max(fz * v.cg_to_front_m / wb + transfer, 0.05 * fz)
        limited = front * force > mu * fz_f or (1.0 - front) * force > mu * fz_r
        traction = min(front * force, mu * fz_f) + min((1.0 - front) * force, mu * fz_r)
        a_new = (traction - float(_resistance(v, u, at_rest=True))) / m
        if abs(a_new - a) < 1e-13:
            break
        a = a_new
    return a, limited


# Traction-limited at launch (mu x driven-axle load below the first-gear drive force): the rear-drive saloon and
# coupe, the truck (14.4:1 crawler first gear), and the all-wheel-drive F1TENTH (its front axle, unloaded by the
# transfer, saturates first).
TRACTION_LIMITED = {"etk800", "k_series", "t_series", "f1tenth", "mit_racecar"}  # rear drive, F1TENTH motor


@pytest.mark.parametrize("name", VEHICLES)
def test_launch_acceleration(track: Track, name: str) -> None:
    """Mean acceleration over a first-gear window after the throttle lag: [max(0.5, 5 tau), +0.5 s] (throttle
    within e^-5 of full), cut short before the first upshift or the governor (the truck leaves first gear at
    1.7 m/s, after ~0.45 s: its window starts earlier and the lag is in the formula).

    Expected: the mean over the window's steps of a(u, 1 - exp(-t / tau)) from the formula above, at the speed of
    each step (the torque curve is read at that rpm). 1 %: the model's load transfer lags one step (10 ms) behind
    the fixed point used here; measured agreement is better than 0.05 %."""
    v = _vehicle(name)
    dt, tau = 0.01, v.throttle_time_constant_s
    backend = _backend(track, v, np.zeros(1))
    st = backend.state
    start, steps = round(max(0.5, 5.0 * tau) / dt), round((max(0.5, 5.0 * tau) + 0.5) / dt)
    speeds, gears = [0.0], []
    for _ in range(steps):
        backend.advance(_controls(1, throttle=1.0), dt)
        speeds.append(float(st.vx[0]))
        gears.append(int(st.gear[0]))
    u = np.array(speeds)
    governor = v.max_speed_mps if v.max_speed_mps is not None else math.inf
    leaves = [k for k in range(steps) if gears[k] != 1 or u[k + 1] >= 0.98 * governor]
    k1 = min(steps, (leaves[0] - 2) if leaves else steps)
    k0 = min(start, k1 - 20)
    assert k0 >= 10 and all(g == 1 for g in gears[:k1])
    measured = (u[k1] - u[k0]) / ((k1 - k0) * dt)
    # Step k starts at u[k] and uses the throttle after k + 1 lag updates.
    predicted = [_launch_acceleration(v, float(u[k]), 1.0 - math.exp(-(k + 1) * dt / tau)) for k in range(k0, k1)]
    expected = float(np.mean([a for a, _ in predicted]))
    assert measured == pytest.approx(expected, rel=0.01)
    assert any(lim for _, lim in predicted) == (name in TRACTION_LIMITED)
    if name in TRACTION_LIMITED:
        # Then it is no faster than mu x (driven-axle load) / m could push it, with all of the load on it.
        assert measured <= v.tyres.mu * GRAVITY


# ---------------------------------------------------------------------------------------------------------------
# 4. Energy while coasting
# ---------------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", VEHICLES)
def test_coasting_never_gains_energy(track: Track, name: str) -> None:
    """20 s of coasting (no throttle, no brake) from 25 m/s (or the governor): straight; full lock left and right;
    and full lock from a yawing, side-slipping start (r = v0 / (10 L), vy = -0.2 v0, as after a flick).

    Straight: every 10 ms step loses at least 99 % of the work of drag and rolling resistance (explicit Euler
    leaves the square of one step's speed change, ~1e-6 of it) and never gains. Turning: the kinetic energy never
    rises in any step in which the dynamic model runs (forward speed above blend_high before and after); the
    lateral tyre force opposes the slip, so it can only dissipate. The low-speed blend: see the xfail below."""
    v = _vehicle(name)
    dt, v0 = 0.01, min(25.0, v.max_speed_mps or math.inf)
    lock = v.max_steer_rad
    backend = _backend(track, v, np.full(4, v0))
    st = backend.state
    st.yaw_rate[3] = v0 / (10.0 * v.wheelbase_m)
    st.vy[3] = -0.2 * v0
    coast = _controls(4, steer=[0.0, lock, -lock, lock])
    blend_high = Simple2DParams().blend(v)[1]
    energy = _kinetic_energy(v, backend)
    dynamic_steps = 0
    for _ in range(int(20.0 / dt)):
        u = st.vx.copy()
        backend.advance(coast, dt)
        new = _kinetic_energy(v, backend)
        u_mid = 0.5 * (u[0] + st.vx[0])
        work = float(_resistance(v, u_mid, at_rest=True)) * u_mid * dt
        assert new[0] <= energy[0] - 0.99 * work, "straight coasting loses the work of the resistances"
        dynamic = (u > blend_high) & (st.vx > blend_high)
        assert np.all(new[dynamic] <= energy[dynamic]), f"kinetic energy rose: {new - energy}"
        dynamic_steps += int(dynamic[1:].sum())
        energy = new
    if v0 > blend_high:
        assert dynamic_steps > 50, "the turning cars spent time in the dynamic model"
    assert np.all(np.isfinite(energy)) and energy[0] < 0.5 * v.mass_kg * v0**2


BLEND_SHORTFALL = {
    # Energy never rises in a step for these two either, but over 15-20 s at full lock in the blend they lose only
    # ~76 % of the drag + rolling work: some positive work by the blended tyre forces on the two longest wheelbases,
    # not yet explained. Strict, so a fix shows up.
    "dt40l": "bus at full lock in the 1.5-4 m/s blend loses 13.9 kJ of 18.2 kJ resistance work over 15-20 s",
    "t_series": "truck at full lock in the 1.5-4 m/s blend loses 14.3 kJ of 18.5 kJ resistance work over 15-20 s",
}


@pytest.mark.parametrize(
    "name",
    [
        pytest.param(n, marks=pytest.mark.xfail(strict=True, reason=BLEND_SHORTFALL[n])) if n in BLEND_SHORTFALL else n
        for n in VEHICLES
    ],
)
def test_coasting_at_full_lock_through_the_blend_loses_energy(track: Track, name: str) -> None:
    """Coasting at full lock from 6 m/s (or the governor): by 15 s every car is in the blend (1.5-4 m/s here). Over
    [15, 20] s the kinetic energy must fall by at least 90 % of the work of drag and rolling resistance (the lateral
    tyre forces and the kinematic constraint do no positive work), and it must never rise."""
    v = _vehicle(name)
    dt, v0 = 0.01, min(6.0, v.max_speed_mps or math.inf)
    backend = _backend(track, v, np.array([v0]), FIXED_BLEND)
    st = backend.state
    coast = _controls(1, steer=v.max_steer_rad)
    energy, rise, work, e15 = float(_kinetic_energy(v, backend)[0]), 0.0, 0.0, 0.0
    for k in range(int(20.0 / dt)):
        if k == 1500:
            e15, work = energy, 0.0
        u = float(st.vx[0])
        backend.advance(coast, dt)
        u_mid = 0.5 * (u + float(st.vx[0]))
        work += float(_resistance(v, u_mid, at_rest=True)) * u_mid * dt
        new = float(_kinetic_energy(v, backend)[0])
        rise = max(rise, new - energy)
        energy = new
    assert rise <= 0.0, f"kinetic energy rose by {rise:.3g} J in a step"
    assert e15 - energy >= 0.9 * work, f"lost {e15 - energy:.3f} J of the {work:.3f} J the resistances took"


# ---------------------------------------------------------------------------------------------------------------
# 5. Time-step independence
# ---------------------------------------------------------------------------------------------------------------


def _manoeuvre(track: Track, v: VehicleParams, dt: float, steer: float) -> tuple[np.ndarray, float, float]:
    """2.5 s of full throttle from half of min(20 m/s, governor), then 2.5 s at 30 % throttle with a step steer,
    commands at 20 Hz. Returns the final position, the distance travelled and the speed at the step."""
    v0 = 0.5 * min(20.0, v.max_speed_mps or math.inf)
    backend = _backend(track, v, np.array([v0]), Simple2DParams(dt=dt))
    st = backend.state
    path, x, y, at_step = 0.0, 0.0, 0.0, 0.0
    for k in range(100):
        turning = k >= 50
        if k == 50:
            at_step = float(st.speed[0])
        backend.advance(_controls(1, throttle=0.3 if turning else 1.0, steer=steer if turning else 0.0), 0.05)
        path += math.hypot(float(st.x[0]) - x, float(st.y[0]) - y)
        x, y = float(st.x[0]), float(st.y[0])
    return np.array([x, y]), path, at_step


@pytest.mark.parametrize("name", VEHICLES)
def test_time_step_independence(track: Track, name: str) -> None:
    """dt = 10 ms vs 5 ms (and 2.5 ms): the step steer is the kinematic angle for 0.6 mu g at the speed reached.

    The integration (explicit Euler on velocities, semi-implicit pose) is first order: |p(10) - p(5)| must be
    < 1 % of the distance travelled (measured 0.1-0.3 %), and halve with the step (|p(5) - p(2.5)| / |p(10) - p(5)|
    in [0.35, 0.65]), so the 10 ms run's own error, ~2 |p(10) - p(5)| (Richardson), is < 1 % too."""
    v = _vehicle(name)
    _, _, speed = _manoeuvre(track, v, 0.01, 0.0)
    steer = math.atan(v.wheelbase_m * 0.6 * v.tyres.mu * GRAVITY / speed**2)
    p10, distance, _ = _manoeuvre(track, v, 0.01, steer)
    p5, _, _ = _manoeuvre(track, v, 0.005, steer)
    p25, _, _ = _manoeuvre(track, v, 0.0025, steer)
    gap, finer = float(np.linalg.norm(p10 - p5)), float(np.linalg.norm(p5 - p25))
    assert gap < 0.01 * distance and 2.0 * gap < 0.01 * distance
    assert 0.35 <= finer / gap <= 0.65, f"first-order convergence: {finer / gap:.3f}"


@pytest.mark.parametrize("name", ["deepracer", "f1tenth"])
def test_the_governor_caps_the_speed_over_ground_not_the_forward_speed(track: Track, name: str) -> None:
    """A governed car sliding at 0.98 of its governor's speed forward and 0.3 of it sideways is over the cap over
    ground (1.02x): at full throttle the engine gives nothing, so for the first 10 ms its forward speed falls at the
    resistance's rate and the friction's share; the same car straight at 0.98 accelerates. The tyres have no
    longitudinal slip, so a cap on the forward speed alone let f1tenth's optimum crab past the governor."""
    v = _vehicle(name)
    assert v.max_speed_mps is not None
    cap = v.max_speed_mps
    backend = _backend(track, v, np.array([0.98 * cap, 0.98 * cap]))
    st = backend.state
    st.throttle[:] = 1.0  # the pedal already down: no lag in the 10 ms measured
    st.vy[0] = 0.3 * cap
    backend.advance(_controls(2, throttle=1.0), 0.01)
    sliding, straight = float(st.vx[0]), float(st.vx[1])
    assert straight > 0.98 * cap  # under the cap: driven
    # Over the cap over ground: no drive, so the forward speed cannot rise by more than the yaw coupling vy r,
    # which is zero at the start (r = 0) and second order in 10 ms.
    assert sliding < 0.98 * cap + 1e-3
    assert sliding < straight
