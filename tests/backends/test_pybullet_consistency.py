"""pybullet against the built-in 2D model, same vehicle config (the ETK 800), same test-driver runs
(:mod:`racekit.laptime.identify`): straight-line acceleration, top speed, braking and the steady
cornering limit agree within the tolerances below, each with the reason for the gap; the identified envelope is
cached and gives an estimated lap time that lies between physical bounds.

Why they can differ at all: pybullet's tyres are Bullet contacts with Coulomb friction (full grip up to ``mu F_z``,
no slip curve, a friction pyramid rather than a circle), its wheels spin (their inertia is 3 % of the car's mass in
a straight line, and a wheel can spin up or lock), and its load transfer comes from a rigid body on sprung
contacts; the 2D model has Magic-Formula lateral tyres inside a friction ellipse, clips drive and brake forces to
each axle's traction limit, and takes its load transfer from the last step's acceleration.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from racekit.core.config import load_spec
from racekit.laptime.identify import (
    cornering_limit,
    identify_envelope,
    qss_lap_time,
    straight_run,
)
from racekit.tracks import oval_track

G = 9.81
KMH100 = 100.0 / 3.6
SPEEDS = np.array([20.0, 35.0, 50.0])


# One worker under pytest-xdist, so the module fixture (the two backends' runs) is built once.
pytestmark = pytest.mark.xdist_group("pybullet_consistency")


@pytest.fixture(scope="module")
def runs() -> dict[str, dict[str, object]]:
    vehicle = load_spec(["vehicle=etk800"]).vehicle
    out: dict[str, dict[str, object]] = {}
    for backend in ("pybullet", "simple2d"):
        t, v = straight_run(vehicle, backend)
        tb, _ = straight_run(vehicle, backend, brake=True, start_speed=30.0)
        out[backend] = {
            "t_100": float(np.interp(KMH100, v, t)),
            "top": float(v.max()),
            "t_brake": float(tb[-1]),
            "ay": cornering_limit(vehicle, SPEEDS, backend),
        }
    out["vehicle"] = {"v": vehicle}
    return out


def test_zero_to_100_kmh(runs: dict) -> None:
    """Within 8 %: both are traction-limited in first gear (rear axle, mu 1) and then power-limited; pybullet's
    wheels add 3 % of rotating inertia and spin up at the launch. Measured: 5.60 s against 5.56 s."""
    bullet, flat = runs["pybullet"]["t_100"], runs["simple2d"]["t_100"]
    assert 4.0 < flat < 8.0
    assert bullet == pytest.approx(flat, rel=0.08)


def test_top_speed(runs: dict) -> None:
    """Within 1 %: the top speed is where power at the wheels meets drag and rolling resistance, the same forces
    in both (pybullet's rolling resistance is a wheel torque, the 2D model's a force). Measured: 74.05 / 74.06 m/s."""
    bullet, flat = runs["pybullet"]["top"], runs["simple2d"]["top"]
    assert 60.0 < flat < 80.0
    assert bullet == pytest.approx(flat, rel=0.01)


def test_braking_from_30_mps(runs: dict) -> None:
    """Within 12 %: 17 kN of brakes (1.02 g) split 65/35 lock the rear wheels in both; the 2D model then clips each
    axle at mu F_z with quasi-static load transfer, pybullet slides the locked wheel on Coulomb friction with the
    rigid body's own (larger, sprung) pitch transfer, and takes longer. Measured: 3.32 s against 3.12 s."""
    bullet, flat = runs["pybullet"]["t_brake"], runs["simple2d"]["t_brake"]
    assert flat == pytest.approx(30.0 / G, rel=0.1)  # about 1 g
    assert bullet == pytest.approx(flat, rel=0.12)


def test_steady_cornering_limit(runs: dict) -> None:
    """Within 8 % of each other and within 10 % of mu g at 20, 35 and 50 m/s: the lateral limit of a car with
    load-proportional grip is mu g (no downforce on the ETK 800); pybullet's friction pyramid lets a corner reach a
    little more, the 2D model's friction ellipse (drive force to hold the speed) a little less.
    Measured ~9.7 against ~9.4-9.7 m/s^2."""
    mu_g = runs["vehicle"]["v"].tyres.mu * G
    bullet, flat = runs["pybullet"]["ay"], runs["simple2d"]["ay"]
    assert flat == pytest.approx(np.full(3, mu_g), rel=0.1)
    assert bullet == pytest.approx(np.full(3, mu_g), rel=0.1)
    assert bullet == pytest.approx(flat, rel=0.08)


def test_identified_envelope_is_cached_and_bounds_the_estimated_lap(tmp_path, monkeypatch) -> None:
    """``identify_envelope`` on pybullet: net acceleration positive below the top speed and falling with speed
    (drag), net braking about -1 g (within 10 %; measured -9.4 m/s^2 at 10 m/s, -9.4 ... -10.5 with drag above,
    where the 2D model gives -9.7 ... -10.7), lateral limit about mu g; the second call reads the cache. The
    estimated QSS
    lap of the oval lies between the lap at top speed and the lap at the slowest corner's limit speed."""
    monkeypatch.setenv("RACEKIT_CACHE", str(tmp_path))
    vehicle = load_spec(["vehicle=etk800"]).vehicle
    speeds = np.array([10.0, 25.0, 40.0, 55.0])
    env = identify_envelope(vehicle, "pybullet", speeds=speeds)
    assert set(env) == {"speeds_mps", "ay_max", "ax_max", "ax_min"}
    assert np.all(env["ax_max"] > 0.0) and np.all(np.diff(env["ax_max"]) < 0.0)
    assert env["ax_min"] == pytest.approx(np.full(4, -G), rel=0.1)
    assert env["ay_max"][1:] == pytest.approx(np.full(3, G), rel=0.1)
    # At 10 m/s full lock (35 deg) asks for only v^2 tan(lock) / L.
    assert env["ay_max"][0] <= 100.0 * math.tan(vehicle.max_steer_rad) / vehicle.wheelbase_m + 0.2
    cached = list((tmp_path / "envelope").glob("pybullet_etk800_*.json"))
    assert len(cached) == 1 and '"label": "estimated"' in cached[0].read_text()
    again = identify_envelope(vehicle, "pybullet", speeds=speeds)
    for key in env:
        assert np.array_equal(again[key], env[key])
    track = oval_track()
    lap = qss_lap_time(track, env)
    r_min = 1.0 / float(np.abs(track.curvature).max())
    assert track.length / speeds.max() < lap < track.length / math.sqrt(float(env["ay_max"][1:].min()) * r_min)
