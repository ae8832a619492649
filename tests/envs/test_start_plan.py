"""random_start.from_plan: training starts on the limit's racing line at its speeds, beside standing starts."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from racekit.core.config import load_spec
from racekit.envs import RaceCore
from racekit.envs.start_plan import StartPlan

PLAN = [
    "curriculum=racing",
    "curriculum.random_start.standing_share=0.0",
    "curriculum.random_start.lateral_m=0.0",
    "curriculum.random_start.heading_deg=0.0",
    "curriculum.random_start.plan_speed=[0.5,1.0]",
]


def _plan(core: RaceCore) -> StartPlan:
    """A line 2 m left of the oval's centre line, its speed growing along the lap (10-30 m/s)."""
    track = core.track
    s = np.linspace(0.0, track.length, 200, endpoint=False)
    centre, heading = track.point_at(s), track.heading_at(s)
    x, y = centre[:, 0] - 2.0 * np.sin(heading), centre[:, 1] + 2.0 * np.cos(heading)
    return StartPlan.from_line(track, x, y, 10.0 + 20.0 * s / track.length)


def test_plan_starts_sit_on_the_plan_at_a_share_of_its_speed() -> None:
    core = RaceCore(load_spec(PLAN), n=64, seed=1)
    plan = _plan(core)
    core.set_start_plan(plan)
    core.reset()
    state, snap = core.backend.state, core.snap
    assert snap is not None
    # Every car on a plan point, 2 m left of the centre line, heading along it.
    gaps = np.hypot(state.x[:, None] - plan.x[None, :], state.y[:, None] - plan.y[None, :]).min(axis=1)
    np.testing.assert_allclose(gaps, 0.0, atol=1e-9)
    np.testing.assert_allclose(snap.d, 2.0, atol=0.05)
    assert np.abs(snap.heading_error).max() < 0.05
    # Speed: 0.5-1.0 of the plan's at that point, spread over the whole range.
    nearest = np.hypot(state.x[:, None] - plan.x[None, :], state.y[:, None] - plan.y[None, :]).argmin(axis=1)
    share = snap.speed / plan.speed[nearest]
    assert share.min() >= 0.5 - 1e-9 and share.max() <= 1.0 + 1e-9
    assert share.max() - share.min() > 0.3
    assert len(set(nearest.tolist())) > 30  # drawn around the lap


def test_standing_share_starts_like_an_evaluation_lap() -> None:
    core = RaceCore(load_spec([*PLAN, "curriculum.random_start.standing_share=1.0"]), n=8, seed=0)
    core.set_start_plan(_plan(core))
    core.reset()
    assert core.snap is not None
    np.testing.assert_allclose(core.snap.speed, 0.0)
    np.testing.assert_allclose(core.snap.s % core.track.length, 0.0, atol=1e-6)
    np.testing.assert_allclose(core.snap.d, 0.0, atol=1e-9)


def test_without_a_plan_starts_fall_back_to_the_centre_line_with_a_warning() -> None:
    core = RaceCore(load_spec(PLAN), n=4, seed=0)
    core.set_start_plan(None)  # as the runner does where the backend has no plan
    with pytest.warns(UserWarning, match="no plan of the limit"):
        core.reset()
    assert core.snap is not None
    np.testing.assert_allclose(core.snap.d, 0.0, atol=1e-6)  # lateral_m=0: on the centre line
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # said once, not at every reset
        core.reset()


def test_the_runner_hands_the_env_the_limits_line() -> None:
    """The lap-time wing's provider (through racekit.envs.start_plan): the T_ref line of the oval, at its speeds."""
    from racekit.envs.start_plan import start_plan_for

    spec = load_spec(PLAN)
    core = RaceCore(spec, n=1, seed=0)
    plan = start_plan_for(spec, core.track)
    assert plan is not None and len(plan) > 100
    # The oval's limit: ~24-25 m/s in the bends, far more on the straights.
    assert 20.0 < plan.speed.min() < 30.0 < 35.0 < plan.speed.max()
    on_road = core.track.contains(np.stack([plan.x, plan.y], axis=1))
    assert on_road.all()


def test_an_env_made_by_gymnasium_asks_for_the_limits_plan_itself() -> None:
    """No plan handed over: the first reset asks the lap-time wing, as racekit train's runner does."""
    import gymnasium

    import racekit  # noqa: F401  # registers racekit/Race-v0

    env = gymnasium.make("racekit/Race-v0", overrides=PLAN)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no fallback warning: the plan was found
        env.reset(seed=3)
    core = env.unwrapped.core  # type: ignore[attr-defined]
    assert core.start_plan is not None and len(core.start_plan) > 100
    assert core.snap.speed[0] > 0.5 * core.start_plan.speed.min()  # a flying start on the plan, not from rest
    gaps = np.hypot(core.start_plan.x - core.backend.state.x[0], core.start_plan.y - core.backend.state.y[0])
    assert gaps.min() < 1e-9


def test_plan_starts_shifted_sideways_stay_on_the_road_where_the_plan_runs_at_its_edges() -> None:
    # The oval's limit runs 0.24 m from the edges in and out of its bends: shifted up to 0.5 m unclipped, 6.4 % of
    # the starts had the car's centre off the road before its first step.
    spec = load_spec(["curriculum=racing", "curriculum.random_start.standing_share=0.0"])
    assert spec.curriculum.random_start.lateral_m == 0.5
    core = RaceCore(spec, n=2048, seed=0)
    core.reset()
    plan, st = core.start_plan, core.backend.state
    assert plan is not None and plan.edge_left is not None and plan.edge_right is not None
    assert core.snap is not None and core.snap.on_road.all()
    # Each car's shift from its plan point, along the plan's left normal (its nearest point: the line's points are
    # 2.5 m apart, the shifts at most 0.5 m).
    j = _nearest(plan, st.x, st.y)
    shift = -(st.x - plan.x[j]) * np.sin(plan.yaw[j]) + (st.y - plan.y[j]) * np.cos(plan.yaw[j])
    half = 0.5 * core.vehicle.width_m
    assert np.all(shift <= np.minimum(0.5, np.maximum(plan.edge_left[j] - half, 0.0)) + 1e-9)
    assert np.all(-shift <= np.minimum(0.5, np.maximum(plan.edge_right[j] - half, 0.0)) + 1e-9)
    # Still spread over the whole 0.5 m either way where the road leaves room.
    assert shift.min() < -0.45 and shift.max() > 0.45
    # Where the plan hugs an edge the car is shifted away from it only.
    hugging = plan.edge_left[j] < half
    assert hugging.sum() > 50 and np.all(shift[hugging] <= 1e-9)


# -------------------------------------------------------------------------------- settled starts (the plan's motion)

SETTLED = [*PLAN, "curriculum.random_start.settled=true"]


def _nearest(plan: StartPlan, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    return np.hypot(x[:, None] - plan.x[None, :], y[:, None] - plan.y[None, :]).argmin(axis=1)


def test_the_limits_plan_carries_the_cars_motion_and_its_yaw_rate_turns_its_line() -> None:
    from racekit.envs.start_plan import start_plan_for

    spec = load_spec(PLAN)
    plan = start_plan_for(spec, RaceCore(spec, n=1, seed=0).track)
    assert plan is not None and plan.has_motion
    assert plan.yaw_rate is not None and plan.vy is not None and plan.steer is not None
    # Kinematics: the body turns at its yaw rate, so between two points of the line r = d(yaw)/ds x speed.
    ds = np.hypot(np.roll(plan.x, -1) - plan.x, np.roll(plan.y, -1) - plan.y)
    turn = np.angle(np.exp(1j * (np.roll(plan.yaw, -1) - plan.yaw))) / ds * 0.5 * (plan.speed + np.roll(plan.speed, -1))
    r = 0.5 * (plan.yaw_rate + np.roll(plan.yaw_rate, -1))
    bends = np.abs(r) > 0.5 * np.abs(r).max()
    assert bends.sum() > 20
    assert np.median(np.abs(turn[bends] - r[bends]) / np.abs(r[bends])) < 0.02
    # And the car moves along the line: its heading plus its body slip angle atan(vy / vx) is the line's direction
    # (the limit's car slides: up to ~12 degrees of body slip on the oval).
    path = np.arctan2(np.roll(plan.y, -1) - np.roll(plan.y, 1), np.roll(plan.x, -1) - np.roll(plan.x, 1))
    vx = np.sqrt(plan.speed**2 - plan.vy**2)
    slip = np.angle(np.exp(1j * (path - plan.yaw)))
    assert np.abs(slip).max() > 0.05  # a slip worth setting
    np.testing.assert_allclose(np.arctan2(plan.vy, vx), slip, atol=0.01)


def test_settled_plan_starts_begin_in_the_plans_motion_and_standing_ones_at_rest() -> None:
    core = RaceCore(load_spec([*SETTLED, "curriculum.random_start.standing_share=0.25"]), n=64, seed=2)
    core.reset()
    plan, st = core.start_plan, core.backend.state
    assert plan is not None and plan.yaw_rate is not None and plan.vy is not None and plan.steer is not None
    moving = st.vx > 0.0
    assert 8 <= np.count_nonzero(~moving) <= 30  # a quarter from rest, at the start line
    j = _nearest(plan, st.x[moving], st.y[moving])
    share = np.hypot(st.vx[moving], st.vy[moving]) / plan.speed[j]  # the speed over ground is the plan's share
    assert share.min() >= 0.5 - 1e-9 and share.max() <= 1.0 + 1e-9 and share.max() - share.min() > 0.3
    np.testing.assert_allclose(st.yaw_rate[moving], share * plan.yaw_rate[j], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(st.vy[moving], share * plan.vy[j], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(st.steer[moving], plan.steer[j], atol=1e-12)
    # The action space starts from the wheels' angle (no steering change charged for holding the plan's).
    lock = core.vehicle.max_steer_rad
    np.testing.assert_allclose(core.action_map.previous[moving], plan.steer[j] / lock, atol=1e-12)  # type: ignore[attr-defined]
    for row in (st.vy, st.yaw_rate, st.steer):
        np.testing.assert_allclose(row[~moving], 0.0)
    # Unsettled (the default): the same draws, the car at rest but for its forward speed.
    core = RaceCore(load_spec([*PLAN, "curriculum.random_start.standing_share=0.25"]), n=64, seed=2)
    core.reset()
    np.testing.assert_allclose(core.backend.state.yaw_rate, 0.0)
    np.testing.assert_allclose(core.backend.state.steer, 0.0)


def test_settled_starts_on_a_plan_of_poses_only_warn_once_and_start_unsettled() -> None:
    core = RaceCore(load_spec(SETTLED), n=8, seed=0)
    core.set_start_plan(_plan(core))  # a line and speeds, no motion
    with pytest.warns(UserWarning, match="settled: this plan has only poses and speeds"):
        core.reset()
    np.testing.assert_allclose(core.backend.state.yaw_rate, 0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        core.reset()


def _wide_after(settled: bool, seconds: float) -> np.ndarray:
    """Cars started in the oval's bends at the plan's speed, holding the plan's steering and pedals there: how far
    each is from the plan's line after ``seconds``, m."""
    from racekit.backends.base import Controls
    from racekit.laptime.limit import limit_for_evaluation

    spec = load_spec([*(SETTLED if settled else PLAN), "curriculum.random_start.plan_speed=1.0"])
    core = RaceCore(spec, n=256, seed=5)
    core.reset()
    plan, st = core.start_plan, core.backend.state
    assert plan is not None and plan.yaw_rate is not None
    entry = limit_for_evaluation(core.track, core.vehicle)
    assert entry is not None
    solution = entry["line"]["solution"]
    j = _nearest(plan, st.x, st.y)
    bend = np.abs(plan.yaw_rate[j]) > 0.8 * np.abs(plan.yaw_rate).max()
    assert bend.sum() > 20
    controls = Controls(
        throttle=np.asarray(solution["throttle"])[j], brake=np.asarray(solution["brake"])[j], steer=plan.steer[j]
    )
    for _ in range(round(seconds / 0.05)):
        core.backend.advance(controls, 0.05)
    # Distance to the line, densified tenfold between its points.
    t = np.linspace(0.0, 1.0, 10, endpoint=False)
    lx = (plan.x[:, None] + (np.roll(plan.x, -1) - plan.x)[:, None] * t).ravel()
    ly = (plan.y[:, None] + (np.roll(plan.y, -1) - plan.y)[:, None] * t).ravel()
    gap = np.hypot(st.x[bend, None] - lx[None, :], st.y[bend, None] - ly[None, :]).min(axis=1)
    return gap


def test_a_settled_start_in_a_bend_corners_on_the_plan_where_an_unsettled_one_runs_wide() -> None:
    settled, unsettled = _wide_after(True, 0.6), _wide_after(False, 0.6)
    print(f"after 0.6 s, m from the line: settled median {np.median(settled):.3f} max {settled.max():.3f}; "
          f"unsettled median {np.median(unsettled):.3f} max {unsettled.max():.3f}")  # fmt: skip
    # Measured: 0.08 m settled, 1.02 m unsettled (wheels straight, no yaw rate: it slides on before it turns in).
    assert np.median(settled) < 0.15
    assert np.median(unsettled) > 5.0 * np.median(settled)
