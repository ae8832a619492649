"""Identify a car's g-g envelope by driving it in a backend, and an estimated lap time from it.

pybullet has no closed-form limit (its tyres are Bullet contacts, not a formula), so the envelope is measured the
way a test driver would (``docs/laptime.md``, point 8), all on a flat plane:

- ``ax_max(v)``: full throttle from rest on a straight; the NET forward acceleration (drag, rolling resistance and
  wheel spin included) against speed, until the car stops gaining speed (its top speed);
- ``ax_min(v)``: full brake from above the top speed to rest; the net (negative) acceleration against speed;
- ``ay_max(v)``: quasi-steady cornering, one car per speed: a speed controller holds the speed while the steering
  slowly winds on (the angle that would ask for 0 ... 1.6 mu g on a kinematic car); the highest steady lateral
  acceleration ``v_x r`` reached while the speed is held within 5 %.

The same runs work on any backend (the consistency tests drive the built-in 2D model through them too). Results
are cached as JSON in the limit cache's store (:mod:`racekit.laptime.cache`, folder ``envelope/`` beside
``limits/``) by a hash of the vehicle, the backend and the method, so an evaluation never waits for them twice. A
lap time from this envelope is an *estimated* limit: the envelope is measured, not derived, and the QSS on the
centre line is not the optimal line.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import sys
from typing import Any

import numpy as np

from racekit.backends import BACKENDS, Backend
from racekit.backends.base import Controls
from racekit.core.registry import Params
from racekit.laptime import cache as limit_cache
from racekit.laptime.envelope import Envelope
from racekit.laptime.qss import lap_time, speed_profile
from racekit.tracks import Track, oval_track
from racekit.vehicles.params import GRAVITY, SIMULATOR_KEYS, VehicleParams

METHOD_VERSION = 1
# The limit cache's folder for identified envelopes.
CACHE_FOLDER = "envelope"
KEYS = ("speeds_mps", "ay_max", "ax_max", "ax_min")
# The control period of the test driver, s (a multiple of both backends' default internal steps).
CONTROL_DT = 0.04


def _backend(backend: str, params: Params | None, vehicle: VehicleParams, n: int, track: Track) -> Backend:
    entry = BACKENDS.get(backend)
    return entry.factory(params if params is not None else entry.params(), track, vehicle, n)


def _controls(throttle: np.ndarray, brake: np.ndarray, steer: np.ndarray) -> Controls:
    return Controls(
        throttle=np.asarray(throttle, float), brake=np.asarray(brake, float), steer=np.asarray(steer, float)
    )


def _smooth(x: np.ndarray, k: int) -> np.ndarray:
    """Centred moving average over ``k`` samples (shorter at the ends)."""
    if k <= 1 or x.size < k:
        return x
    kernel = np.ones(k) / k
    return np.convolve(np.pad(x, (k // 2, k - 1 - k // 2), mode="edge"), kernel, mode="valid")


def straight_run(
    vehicle: VehicleParams,
    backend: str = "pybullet",
    params: Params | None = None,
    brake: bool = False,
    start_speed: float = 0.0,
    max_time: float = 120.0,
    track: Track | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Full throttle (or, with ``brake``, full brake) in a straight line.

    Args:
        vehicle: the car.
        backend: registered backend name.
        params: its parameters (default: its defaults).
        brake: brake instead of accelerating.
        start_speed: speed at the start, m/s.
        max_time: stop after this long, s (also stops once the speed settles: the top speed, or rest).
        track: the track the backend is built on (only its ground matters; default an oval).

    Returns:
        ``(t, v)``: time, s, and speed, m/s, every :data:`CONTROL_DT`.
    """
    sim = _backend(backend, params, vehicle, 1, track or oval_track())
    zero = np.zeros(1)
    sim.place(np.array([0]), zero, zero, zero, np.array([start_speed]))
    ctrl = _controls(zero if brake else np.ones(1), np.ones(1) if brake else zero, zero)
    # The speed, not the forward velocity: locked rear wheels can turn a braking car (pybullet's can lock; the 2D
    # model clips each axle's force instead), and then v_x falls faster than the car slows.
    times, speeds = [0.0], [float(sim.state.speed[0])]
    steps = int(max_time / CONTROL_DT)
    window = round(3.0 / CONTROL_DT)
    for k in range(1, steps + 1):
        sim.advance(ctrl, CONTROL_DT)
        times.append(k * CONTROL_DT)
        speeds.append(float(sim.state.speed[0]))
        if brake and speeds[-1] < 0.05:
            break
        # Settled at the top speed: under 0.02 % a second gained over the last 3 s.
        if not brake and k > window and speeds[-1] - speeds[-1 - window] < 2e-4 * 3.0 * max(speeds[-1], 1.0):
            break
    _close(sim)
    return np.asarray(times), np.asarray(speeds)


def acceleration_curve(t: np.ndarray, v: np.ndarray, smooth_s: float = 0.4) -> tuple[np.ndarray, np.ndarray]:
    """``(v, a)``: net forward acceleration against speed from a straight run (a moving average over
    ``smooth_s`` of the finite difference, which gear shifts and wheel-spin bursts make noisy)."""
    a = np.gradient(v, t)
    return v, _smooth(a, max(1, round(smooth_s / (t[1] - t[0]))))


def cornering_limit(
    vehicle: VehicleParams,
    speeds: np.ndarray,
    backend: str = "pybullet",
    params: Params | None = None,
    ramp_s: float = 16.0,
    track: Track | None = None,
) -> np.ndarray:
    """Highest steady lateral acceleration at each speed, m/s^2 (one car per speed, run together).

    The steering winds on so that a kinematic car would ask for ``1.6 mu g`` after ``ramp_s``; a speed controller
    (integral action on the throttle, proportional on the brake) holds each car's speed. The lateral acceleration
    ``v_x r + dv_y/dt``, smoothed over 0.5 s, is taken at its maximum while the speed is within 5 % of the target.
    At low speed full lock may come first: the value is then the lock's limit, ``v^2 tan(lock) / L``.
    """
    speeds = np.asarray(speeds, dtype=np.float64)
    n = speeds.size
    sim = _backend(backend, params, vehicle, n, track or oval_track())
    idx = np.arange(n)
    # Far apart, so nothing but the ground is shared (the pybullet cars do not collide with each other anyway).
    sim.place(idx, 1000.0 * idx, np.zeros(n), np.zeros(n), speeds)
    wheelbase, lock = vehicle.wheelbase_m, vehicle.max_steer_rad
    a_final = 1.6 * vehicle.tyres.mu * GRAVITY
    throttle = np.zeros(n)
    vy_last = np.zeros(n)
    history: list[np.ndarray] = []
    held: list[np.ndarray] = []
    steps = int(ramp_s / CONTROL_DT)
    for k in range(steps):
        demand = a_final * (k + 1) / steps
        steer = np.minimum(np.arctan(wheelbase * demand / np.maximum(speeds, 0.1) ** 2), lock)
        st = sim.state
        error = speeds - st.vx
        throttle = np.clip(throttle + 0.5 * error / np.maximum(speeds, 1.0), 0.0, 1.0)
        brake = np.clip(-0.5 * error / np.maximum(speeds, 1.0), 0.0, 1.0)
        sim.advance(_controls(np.where(brake > 0.0, 0.0, throttle), brake, steer), CONTROL_DT)
        # Lateral acceleration of the centre of mass in the body frame: v_x r + dv_y/dt.
        history.append(st.vx * st.yaw_rate + (st.vy - vy_last) / CONTROL_DT)
        vy_last = st.vy.copy()
        held.append(np.abs(st.vx - speeds) <= 0.05 * speeds)
    _close(sim)
    ay = np.stack(history)  # (steps, n)
    ok = np.stack(held)
    k = max(1, round(0.5 / CONTROL_DT))
    smooth = np.stack([_smooth(ay[:, j], k) for j in range(n)], axis=1)
    return np.where(ok, smooth, 0.0).max(axis=0)


def _close(sim: Backend) -> None:
    close = getattr(sim, "close", None)
    if close is not None:
        close()


def cache_key(vehicle: VehicleParams, backend: str, params: Params | None, speeds: np.ndarray) -> str:
    """The cache entry name of one identification: backend, vehicle, and a digest of the vehicle's parameters, the
    backend's, the speeds asked for and :data:`METHOD_VERSION`.

    Args:
        vehicle: the car.
        backend: registered backend name.
        params: its parameters (None: its defaults).
        speeds: the speeds asked for, m/s (empty: the default table).
    """
    key = json.dumps(
        {
            "v": METHOD_VERSION,
            # BeamNG drives its own model of the car: its name is part of the key there, and only there.
            "vehicle": vehicle.model_dump(mode="json", exclude=None if backend == "beamng" else set(SIMULATOR_KEYS)),
            "backend": backend,
            "params": params.model_dump(mode="json") if params is not None else None,
            "speeds": np.round(speeds, 6).tolist(),
        },
        sort_keys=True,
    )
    digest = hashlib.sha256(key.encode()).hexdigest()[:16]
    return f"{backend}_{vehicle.name}_{digest}"


def identify_envelope(
    vehicle: VehicleParams,
    backend: str = "pybullet",
    params: Params | None = None,
    speeds: np.ndarray | None = None,
    cache: bool = True,
) -> dict[str, np.ndarray]:
    """The car's g-g envelope, measured in ``backend`` (see the module doc).

    Args:
        vehicle: the car.
        backend: registered backend name (``pybullet`` by default).
        params: the backend's parameters (default: its defaults).
        speeds: speeds to tabulate, m/s; default 12 from 10 % to 95 % of the measured top speed.
        cache: read and write the JSON cache.

    Returns:
        ``speeds_mps``, ``ay_max`` (steady lateral limit, m/s^2), ``ax_max`` (net forward acceleration at full
        throttle, drag and rolling included; 0 at and above the top speed), ``ax_min`` (net, negative, at full
        brake), each ``(K,)``.
    """
    key = cache_key(vehicle, backend, params, speeds if speeds is not None else np.zeros(0))
    if not cache:
        return _identify(vehicle, backend, params, speeds, key, False)
    with limit_cache.locked(key, CACHE_FOLDER):  # a second process identifying the same car waits and reads it
        data = limit_cache.load_json(key, CACHE_FOLDER)
        if data is not None:
            return {k: np.asarray(data[k]) for k in KEYS}
        return _identify(vehicle, backend, params, speeds, key, True)


def _identify(
    vehicle: VehicleParams, backend: str, params: Params | None, speeds: np.ndarray | None, key: str, cache: bool
) -> dict[str, np.ndarray]:
    """:func:`identify_envelope`'s drives, for a cache miss (stored under ``key`` with ``cache``)."""
    t, v = straight_run(vehicle, backend, params)
    top = float(v.max())
    if speeds is None:
        speeds = np.linspace(0.1, 0.95, 12) * top
    speeds = np.asarray(speeds, dtype=np.float64)
    v_acc, a_acc = acceleration_curve(t, v)
    # Speed is not monotonic over a gear shift: tabulate the best acceleration seen at or above each speed.
    order = np.argsort(v_acc)
    best_above = np.maximum.accumulate(a_acc[order][::-1])[::-1]
    ax_max = np.where(speeds < top, np.interp(speeds, v_acc[order], best_above), 0.0)
    tb, vb = straight_run(vehicle, backend, params, brake=True, start_speed=1.05 * float(speeds.max()))
    v_dec, a_dec = acceleration_curve(tb, vb, smooth_s=0.6)
    keep = tb > 0.4  # past the brake's lag and the smoothing window
    order = np.argsort(v_dec[keep])
    ax_min = np.interp(speeds, v_dec[keep][order], a_dec[keep][order])
    ay_max = cornering_limit(vehicle, speeds, backend, params)
    result = {"speeds_mps": speeds, "ay_max": ay_max, "ax_max": ax_max, "ax_min": ax_min}
    if cache:
        payload: dict[str, Any] = {k: np.asarray(result[k]).tolist() for k in KEYS}
        payload.update(vehicle=vehicle.name, backend=backend, top_speed_mps=top, label="estimated")
        limit_cache.store_json(key, payload, CACHE_FOLDER, indent=1)
    return result


def qss_lap_time(track: Track, envelope: dict[str, np.ndarray], ds: float = 2.0) -> float:
    """Estimated minimum lap time on the track's centre line from an identified envelope, s.

    The quasi-steady-state speed profile of :mod:`racekit.laptime.qss` (a flying lap) inside
    :meth:`Envelope.from_table`'s envelope, on the centre line sampled every ``ds`` or less: the lateral limit (up to
    the table's highest speed), a forward pass with the acceleration the friction ellipse leaves and a backward pass
    braking likewise. Not a bound, and slower than the optimal line: an *estimated* limit.

    Args:
        track: the track.
        envelope: :func:`identify_envelope`'s tables.
        ds: largest grid step, m.
    """
    n = max(math.ceil(track.length / ds), 8)
    s = np.arange(n) * (track.length / n)
    step = np.full(n, track.length / n)
    # Capped at the table's highest speed, not extrapolated past it as :meth:`Envelope.from_table` does for the
    # point-mass problem: this lap has always been the table's own.
    env = dataclasses.replace(
        Envelope.from_table(envelope, source="identified"), v_max=float(envelope["speeds_mps"].max())
    )
    v = speed_profile(np.abs(track.curvature_at(s)), step, env)
    return lap_time(v, step)


def main(args: list[str] | None = None) -> int:
    """``python -m racekit.laptime.identify [vehicle=NAME] [track=NAME] [backend=pybullet]``: identify
    (or read from the cache) the envelope, print it and the estimated QSS lap time on the track's centre line."""
    # The command line's own: Hydra's composition and the env's track builder, which identifying an envelope (in an
    # evaluation) does not need.
    from racekit.core.config import load_spec
    from racekit.envs.core import build_track

    options = dict(a.partition("=")[::2] for a in (sys.argv[1:] if args is None else args))
    backend = options.pop("backend", "pybullet")
    spec = load_spec([f"{k}={v}" for k, v in options.items()])
    env = identify_envelope(spec.vehicle, backend)
    print(f"g-g envelope of {spec.vehicle.name} identified in {backend} (estimated)")
    print(f"{'v m/s':>8} {'ay_max':>8} {'ax_max':>8} {'ax_min':>8}")
    for row in zip(*(env[k] for k in KEYS), strict=True):
        print(" ".join(f"{x:8.2f}" for x in row))
    track = build_track(spec)
    print(f"estimated limit (QSS, centre line) on {track.name}: {qss_lap_time(track, env):.2f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
