"""The racing formulation's components against their formulas: the road ahead on the oval, the lap-finish and
kinetic-energy reward terms, and the grip action's steering."""

from __future__ import annotations

import math

import numpy as np
import pytest

from racekit.components import fused as fz
from racekit.core.config import load_spec
from racekit.envs import RaceCore
from racekit.vehicles.params import GRAVITY

RAW_AHEAD = [
    "observation=track_ahead",
    "observation.track_ahead.normalize=false",
    "observation.track_ahead.points=4",
    "observation.track_ahead.horizon_s=2.0",
    "observation.track_ahead.min_m=40.0",
    "observation.track_ahead.smooth_m=0.0",
]
# The car's columns before the points: offset, heading error, vx, vy, yaw rate.
CAR_COLUMNS = 5


def _core(overrides: list[str], n: int = 1) -> RaceCore:
    core = RaceCore(load_spec(overrides), n=n, seed=0)
    core.set_stage(1.0, random_start=None)
    core.reset()
    return core


def test_track_ahead_reads_the_ovals_bend_where_it_begins() -> None:
    """The oval: a 200 m straight from the start line, then a 60 m-radius left bend (curvature 1/60), 12 m wide.
    At rest the reach is min_m (40 m): points at 10, 20, 30, 40 m. From s = 175 m, the first two lie on the
    straight and the last two in the bend."""
    core = _core(RAW_AHEAD)
    obs = core.reset()
    per_point = 3  # curvature, left width, right width
    block = obs[0, CAR_COLUMNS : CAR_COLUMNS + 4 * per_point]
    np.testing.assert_allclose(block[0::per_point], 0.0, atol=1e-6)  # the start line: 40 m of straight ahead
    np.testing.assert_allclose(block[1::per_point], 6.0, rtol=1e-6)
    np.testing.assert_allclose(block[2::per_point], 6.0, rtol=1e-6)
    ahead = next(col.ahead for col in core.observers[0].fused if isinstance(col, fz.AheadColumn))
    at_175 = [fz.ahead_values(ahead, np.array([175.0]), np.array([0.0]), p, fz.CHANNEL_CURVATURE)[0] for p in range(4)]
    np.testing.assert_allclose(at_175[:2], 0.0, atol=1e-6)
    np.testing.assert_allclose(at_175[2:], 1.0 / 60.0, rtol=0.02)


def test_track_ahead_reach_grows_with_speed() -> None:
    """reach = max(min_m, horizon_s * speed): 40 m below 20 m/s, 2 s of driving above."""
    core = _core(RAW_AHEAD)
    ahead = next(col.ahead for col in core.observers[0].fused if isinstance(col, fz.AheadColumn))
    s0 = np.array([100.0])
    # The last point sits at the reach: in the bend (s > 200 m) only when 100 m + reach > 200 m.
    for speed, in_bend in [(10.0, False), (45.0, False), (55.0, True)]:
        value = fz.ahead_values(ahead, s0, np.array([speed]), 3, fz.CHANNEL_CURVATURE)[0]
        assert (value > 0.5 / 60.0) == in_bend, (speed, value)


def test_track_ahead_car_columns_are_the_cars_state() -> None:
    core = _core(RAW_AHEAD)
    for _ in range(15):
        result = core.step(np.array([[1.0, 0.3]]))
    st, snap = core.backend.state, core.snap
    assert snap is not None
    expected = [snap.d[0], snap.heading_error[0], st.vx[0], st.vy[0], st.yaw_rate[0]]
    np.testing.assert_allclose(result.obs[0, :CAR_COLUMNS], np.float32(expected), rtol=1e-6)
    assert st.yaw_rate[0] > 0.0 and snap.d[0] > 0.0  # steering left moves the car left of the centre line


def test_lap_finish_pays_the_average_speed_on_the_finishing_step() -> None:
    """A 3 % lap (23 m of the oval) at full throttle: the finishing step's reward holds per_mps x distance / time."""
    overrides = ["reward=racing", "termination=racing", "action=direct", "reward.off_track.per_jkg=0.0"]
    finish_only = [*overrides, "reward.progress.weight=0.0", "reward.time.weight=0.0", "reward.finish.per_mps=2.0"]
    core = _core(finish_only)
    core.set_stage(0.03, random_start=None)
    core.reset()
    steps = 0
    while steps < 200:
        result = core.step(np.array([[1.0, 0.0]]))
        steps += 1
        if result.terminated[0]:
            break
    assert result.reason[0] == "lap_done", result.reason
    distance, elapsed = 0.03 * core.track.length, core.elapsed[0]
    assert result.reward[0] == pytest.approx(2.0 * distance / elapsed)
    assert steps > 3  # the finishing step, not the first: every other step paid nothing
    np.testing.assert_allclose(elapsed, steps * core.dt)


def test_off_track_energy_prices_leaving_the_road_by_the_speed() -> None:
    overrides = ["reward=racing", "termination=racing", "action=direct"]
    energy_only = [*overrides, "reward.progress.weight=0.0", "reward.time.weight=0.0", "reward.finish.weight=0.0"]
    core = _core([*energy_only, "termination.off_road.penalty=0.0", "reward.off_track.per_jkg=0.02"])
    for step in range(300):
        # Straight for 3 s, then a gentle left: off the road at speed.
        result = core.step(np.array([[1.0, 0.0 if step < 15 else 0.1]]))
        if result.terminated[0]:
            break
    assert result.reason[0] == "off_road"
    speed = core.snap.speed[0] if core.snap is not None else math.nan
    assert result.reward[0] == pytest.approx(-0.02 * 0.5 * speed**2)
    assert speed > 3.0


@pytest.mark.parametrize("compiled", [True, False])
def test_steering_change_prices_each_swing_by_its_square_per_metre(compiled: bool) -> None:
    """Only the steering-change term, 3 per metre: holding the wheel is free; a swing from -0.1 to +0.1 of full lock
    (a tenth of the lock-to-lock range: rate 0.1) costs 3 x 0.1^2 per metre the step gained; standing still, any
    swing is free."""
    overrides = ["reward=racing", "termination=racing", "action=direct"]
    change_only = [
        *overrides, "reward.progress.weight=0.0", "reward.time.weight=0.0", "reward.finish.weight=0.0",
        "reward.off_track.weight=0.0", "+reward.smooth={type: steering_change, per_metre: 3.0}",
    ]  # fmt: skip
    core = RaceCore(load_spec(change_only), n=1, seed=0, compiled=compiled)
    core.set_stage(1.0, random_start=None)
    core.reset()
    assert (core.fused is not None) == compiled
    assert core.step(np.array([[-1.0, 1.0]])).reward[0] == 0.0  # braking at rest: no metres gained
    assert core.step(np.array([[-1.0, -1.0]])).reward[0] == 0.0
    for _ in range(10):
        core.step(np.array([[1.0, -0.1]]))
    before = core.snap.distance[0] if core.snap is not None else math.nan
    held = core.step(np.array([[1.0, -0.1]])).reward[0]
    middle = core.snap.distance[0] if core.snap is not None else math.nan
    swing = core.step(np.array([[1.0, 0.1]])).reward[0]
    after = core.snap.distance[0] if core.snap is not None else math.nan
    assert held == 0.0
    assert after - middle > 1.0  # under way: metres gained in the step
    assert swing == pytest.approx(-3.0 * 0.1**2 * (after - middle))
    assert middle > before


def test_grip_action_steers_for_the_asked_share_of_the_grip() -> None:
    """Full lateral action at speed v asks for the curvature mu g / v^2, steered as atan(L k); at walking pace
    the lock binds."""
    core = _core(["action=grip"], n=3)
    vehicle = core.vehicle
    core.backend.state.vx[:] = [30.0, 15.0, 0.5]
    controls, _ = core.action_map.controls(np.array([[0.0, 1.0], [0.0, -0.5], [0.0, 1.0]]))
    mu_g = vehicle.tyres.mu * GRAVITY
    expected = [
        math.atan(vehicle.wheelbase_m * mu_g / 30.0**2),
        -math.atan(vehicle.wheelbase_m * 0.5 * mu_g / 15.0**2),
        vehicle.max_steer_rad,
    ]
    np.testing.assert_allclose(controls.steer, expected, rtol=1e-9)
