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
