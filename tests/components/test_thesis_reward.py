"""The thesis's reward (eqs. 9-15) against hand-computed numbers.

Unit level: the shipped ``reward=thesis_speed2`` terms and ``termination=thesis`` conditions evaluated on
hand-built :class:`StepContext` batches (several cars, one case each): eq. 9 (+/-0.05 v_c^2), eq. 10 (0.5 x rate
fraction, ``|s_dot|`` by default, the thesis code's signed rate with ``absolute: false``), eq. 11 (the code's
``5 * (-|theta| / (pi/2)) * 0.05 * v^2``), the ``when`` masks, and the thresholds of eqs. 12-15.

Env level: a :class:`RaceCore` on the oval where, on one step, cars go off road, drive the wrong way, time out,
complete their lap fraction, take damage and run normally (and several of these at once). The step reward must be
the formula applied to the measured after-step snapshot plus exactly one -200 penalty, from the first termination
in config order (damage, off_road, wrong_way, timeout, lap_done); it must also equal a line-by-line transcription of
the thesis's ``_get_reward`` when the steering term uses the signed rate.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from racekit.backends.base import CarState
from racekit.components.context import Snapshot, StepContext, World, snapshot
from racekit.components.rewards import REWARDS, RewardTerm
from racekit.components.terminations import TERMINATIONS, Termination
from racekit.core.config import load_spec
from racekit.core.spec import ExperimentSpec, RandomStart
from racekit.envs import RaceCore
from racekit.tracks import Track, oval_track

ALPHA, BETA, GAMMA, CRASH_SCALE, PENALTY = 0.05, 0.5, 0.05, 5.0, -200.0
ORDER = ("damage", "off_road", "wrong_way", "timeout", "lap_done")


@pytest.fixture(scope="module")
def spec() -> ExperimentSpec:
    return load_spec(["experiment=thesis_formulation", "track=oval", "reward=thesis_speed2", "termination=thesis"])


@pytest.fixture(scope="module")
def track() -> Track:
    return oval_track(straight=50.0, radius=20.0, width=8.0, spacing=2.0)


@pytest.fixture(scope="module")
def world(spec: ExperimentSpec, track: Track) -> World:
    return World(track, spec.vehicle, 0.2)


def _terms(spec: ExperimentSpec, world: World) -> dict[str, RewardTerm]:
    return {name: REWARDS.get(c.type).factory(c.params, world) for name, c in spec.reward.items()}


def _term(type_name: str, world: World, **params: object) -> RewardTerm:
    entry = REWARDS.get(type_name)
    return entry.factory(entry.params.model_validate(params), world)


def _snap(n: int, **values: object) -> Snapshot:
    """A snapshot of ``n`` cars: zeros, on the road, except the fields given."""
    fields: dict[str, np.ndarray] = {
        name: np.zeros(n)
        for name in ("x", "y", "yaw", "speed", "centreline_speed", "s", "d", "heading_error", "distance", "damage")
    }
    fields["index"] = np.zeros(n, dtype=np.int64)
    fields["on_road"] = np.ones(n, dtype=bool)
    for name, value in values.items():
        fields[name] = np.asarray(value, dtype=fields[name].dtype)
    return Snapshot(**fields)


def _ctx(
    track: Track,
    after: Snapshot,
    steer_rate: object = 0.0,
    failed: object = False,
    truncated: object = False,
    elapsed: object = 0.2,
    target: object | None = None,
) -> StepContext:
    n = after.x.shape[0]
    # The "before" snapshot is deliberately different: every term must read the after-step values.
    before = _snap(n, speed=np.full(n, 99.0), centreline_speed=np.full(n, -99.0), heading_error=np.full(n, 1.0))
    return StepContext(
        track=track,
        state=CarState.zeros(n),
        before=before,
        after=after,
        action=np.zeros((n, 2)),
        steer_rate=np.broadcast_to(np.asarray(steer_rate, dtype=np.float64), (n,)).copy(),
        dt=0.2,
        steps=np.ones(n, dtype=np.int64),
        elapsed=np.broadcast_to(np.asarray(elapsed, dtype=np.float64), (n,)).copy(),
        target_distance=np.full(n, 0.5 * track.length) if target is None else np.asarray(target, dtype=np.float64),
        failed=np.broadcast_to(np.asarray(failed, dtype=bool), (n,)).copy(),
        truncated=np.broadcast_to(np.asarray(truncated, dtype=bool), (n,)).copy(),
    )


# One car per case: (v_c, v, theta, steer rate fraction, failed, truncated) -> hand-computed (speed, steer, crash).
CASES = {
    "forward": ((10.0, 10.0, 0.1, 0.5, False, False), (5.0, -1.25, 0.0)),  # 0.05*100; -5*0.5*0.5
    "backward": ((-4.0, 4.0, math.pi - 0.2, -1.0, False, False), (-0.8, -0.4, 0.0)),  # -0.05*16; -0.8*0.5*|-1|
    "sideways": ((0.0, 3.0, math.pi / 2, 1.0, False, False), (0.0, 0.0, 0.0)),  # v_c = 0: no speed, no steer
    "lap_done": ((8.0, 8.0, 0.0, -0.5, False, False), (3.2, -0.8, 0.0)),  # a success is no failure: counted
    "crash_45deg": ((14.0, 20.0, math.pi / 4, 0.3, True, False), (0.0, 0.0, -50.0)),  # 5*(-0.5)*0.05*400
    "crash_back": ((-6.0, 6.0, -2 * math.pi / 3, 1.0, True, False), (0.0, 0.0, -12.0)),  # 5*(-4/3)*0.05*36
    "crash_headon": ((0.0, 10.0, math.pi / 2, 0.0, True, False), (0.0, 0.0, -25.0)),  # 5*(-1)*0.05*100
    "timeout": ((12.0, 12.0, 0.3, 1.0, False, True), (0.0, 0.0, 0.0)),  # truncation: nothing but the penalty
}


def _case_batch(track: Track) -> tuple[StepContext, dict[str, np.ndarray]]:
    inputs = np.array([c[0] for c in CASES.values()], dtype=np.float64)
    expected = np.array([c[1] for c in CASES.values()], dtype=np.float64)
    after = _snap(len(CASES), centreline_speed=inputs[:, 0], speed=inputs[:, 1], heading_error=inputs[:, 2])
    ctx = _ctx(track, after, steer_rate=inputs[:, 3], failed=inputs[:, 4] > 0, truncated=inputs[:, 5] > 0)
    return ctx, {"speed": expected[:, 0], "steer": expected[:, 1], "crash": expected[:, 2]}


def test_shipped_reward_config_is_the_thesis(spec: ExperimentSpec) -> None:
    """The numbers the hand computations below assume are the ones the shipped config sets."""
    r = spec.reward
    assert [(name, c.type) for name, c in r.items()] == [
        ("speed", "speed_squared"),
        ("steer", "steering_rate"),
        ("crash", "crash"),
    ]
    assert (r["speed"].params.alpha, r["speed"].params.weight, r["speed"].params.when) == (ALPHA, 1.0, "no_failure")
    steer = r["steer"].params
    assert (steer.alpha, steer.beta, steer.absolute, steer.when) == (ALPHA, BETA, True, "no_failure")
    crash = r["crash"].params
    assert (crash.gamma, crash.scale, crash.when) == (GAMMA, CRASH_SCALE, "failure")
    assert tuple(spec.termination) == ORDER
    assert [spec.termination[k].params.penalty for k in ORDER] == [PENALTY] * 4 + [0.0]


@pytest.mark.parametrize("term", ["speed", "steer", "crash"])
def test_thesis_terms_hand_computed_batch(spec: ExperimentSpec, world: World, track: Track, term: str) -> None:
    ctx, expected = _case_batch(track)
    got = _terms(spec, world)[term](ctx)
    assert got.shape == (len(CASES),)
    np.testing.assert_allclose(got, expected[term], rtol=1e-12, atol=1e-12, err_msg=f"{term}: {list(CASES)}")


def test_thesis_total_per_car(spec: ExperimentSpec, world: World, track: Track) -> None:
    ctx, expected = _case_batch(track)
    total = sum(t(ctx) for t in _terms(spec, world).values())
    want = dict(zip(CASES, expected["speed"] + expected["steer"] + expected["crash"], strict=True))
    assert dict(zip(CASES, total.tolist(), strict=True)) == pytest.approx(want, abs=1e-12)
    # Spot values spelled out: forward 5 - 1.25, head-on crash -25, timeout 0 (its -200 is the termination's).
    assert want["forward"] == pytest.approx(3.75)
    assert want["crash_headon"] == pytest.approx(-25.0)
    assert want["timeout"] == 0.0


def test_eq9_sign_and_square() -> None:
    """+alpha v_c^2 forwards, -alpha v_c^2 backwards, 0 at rest, odd in v_c."""
    from racekit.components.rewards import speed_reward

    track = oval_track(straight=50.0, radius=20.0, width=8.0)
    v_c = np.array([-20.0, -5.0, -0.1, 0.0, 0.1, 5.0, 20.0, 33.0])
    got = speed_reward(_ctx(track, _snap(v_c.size, centreline_speed=v_c)), ALPHA)
    np.testing.assert_allclose(got, [-20.0, -1.25, -0.0005, 0.0, 0.0005, 1.25, 20.0, 54.45], rtol=1e-12, atol=1e-15)


def test_eq10_signed_rate_reproduces_thesis_code(world: World, track: Track) -> None:
    """``absolute: false``: -|r_speed| * beta * s_dot/s_dot_max with the sign kept (steering right is rewarded)."""
    v_c = np.array([10.0, 10.0, -4.0, -4.0, 20.0])
    rate = np.array([0.5, -0.5, 1.0, -1.0, 0.0])
    ctx = _ctx(track, _snap(5, centreline_speed=v_c, speed=np.abs(v_c)), steer_rate=rate)
    signed = _term("steering_rate", world, alpha=ALPHA, beta=BETA, absolute=False)(ctx)
    absolute = _term("steering_rate", world, alpha=ALPHA, beta=BETA, absolute=True)(ctx)
    # |r_speed| = 5, 5, 0.8, 0.8, 20.
    np.testing.assert_allclose(signed, [-1.25, 1.25, -0.4, 0.4, 0.0], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(absolute, [-1.25, -1.25, -0.4, -0.4, 0.0], rtol=1e-12, atol=1e-15)


def test_eq10_never_exceeds_half_the_speed_reward(world: World, track: Track) -> None:
    """With beta = 0.5 and |rate| <= 1 the penalty is at most half of |r_speed| (the thesis's design argument)."""
    rng = np.random.default_rng(3)
    v_c = rng.uniform(-30.0, 60.0, 2000)
    rate = rng.uniform(-1.0, 1.0, 2000)
    ctx = _ctx(track, _snap(v_c.size, centreline_speed=v_c), steer_rate=rate)
    steer = _term("steering_rate", world)(ctx)
    r_speed = _term("speed_squared", world)(ctx)
    assert np.all(steer <= 0.0)
    np.testing.assert_allclose(-steer, 0.5 * np.abs(r_speed) * np.abs(rate), rtol=1e-12)
    assert np.all(-steer <= 0.5 * np.abs(r_speed) + 1e-12)


@pytest.mark.parametrize(
    ("when", "expected"),
    [
        # cars: normal, failed, truncated, failed-and-truncated; raw term value 5.0 each (v_c = 10).
        ("no_failure", [5.0, 0.0, 0.0, 0.0]),
        ("failure", [0.0, 5.0, 0.0, 5.0]),
        ("always", [5.0, 5.0, 5.0, 5.0]),
    ],
)
def test_when_masks(world: World, track: Track, when: str, expected: list[float]) -> None:
    ctx = _ctx(
        track,
        _snap(4, centreline_speed=np.full(4, 10.0)),
        failed=[False, True, False, True],
        truncated=[False, False, True, True],
    )
    np.testing.assert_array_equal(_term("speed_squared", world, when=when)(ctx), expected)


def test_weight_scales_and_crash_unmasked(world: World, track: Track) -> None:
    after = _snap(3, speed=[10.0, 20.0, 4.0], heading_error=[math.pi / 2, -math.pi / 4, math.pi])
    ctx = _ctx(track, after)  # nobody failed
    np.testing.assert_array_equal(_term("crash", world)(ctx), [0.0, 0.0, 0.0])
    always = _term("crash", world, when="always", weight=2.0)(ctx)
    # 2 * 5 * (-|theta|/(pi/2)) * 0.05 * v^2: 2*(-25), 2*(-50), 2*5*(-2)*0.05*16.
    np.testing.assert_allclose(always, [-50.0, -100.0, -16.0], rtol=1e-12)


def test_steer_rate_fraction_is_the_applied_rate(world: World) -> None:
    """The thesis's action map integrates the rate (0.2 of full lock per step); s_dot / s_dot_max is what was
    applied, so it drops to 0 once the wheel is at full lock, and eq. 10 then costs nothing."""
    from racekit.components.actions import ACTIONS

    entry = ACTIONS.get("throttle_steer_rate")
    action_map = entry.factory(entry.params(), world, 2)
    rates, steer = [], []
    for a in [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, -0.5, 0.25]:
        controls, rate = action_map.controls(np.array([[0.0, a], [0.0, -a]]))
        rates.append(rate.copy())
        steer.append(controls.steer / world.vehicle.max_steer_rad)
    np.testing.assert_allclose(np.array(rates)[:, 0], [1, 1, 1, 1, 1, 0, -0.5, 0.25], atol=1e-12)
    np.testing.assert_allclose(np.array(rates)[:, 1], [-1, -1, -1, -1, -1, 0, 0.5, -0.25], atol=1e-12)
    np.testing.assert_allclose(np.array(steer)[:, 0], [0.2, 0.4, 0.6, 0.8, 1.0, 1.0, 0.9, 0.95], atol=1e-12)


# -- terminations (eqs. 12-15) ------------------------------------------------------------------------------------


def _terminations(spec: ExperimentSpec, world: World) -> dict[str, Termination]:
    return {name: TERMINATIONS.get(c.type).factory(c.params, world) for name, c in spec.termination.items()}


def test_termination_thresholds(spec: ExperimentSpec, world: World, track: Track) -> None:
    terms = _terminations(spec, world)
    assert [terms[k].kind for k in ORDER] == ["failure", "failure", "failure", "truncation", "success"]
    # eq. 12: damage strictly above 1000 J.
    ctx = _ctx(track, _snap(3, damage=[999.0, 1000.0, 1000.5]))
    np.testing.assert_array_equal(terms["damage"](ctx), [False, False, True])
    # eq. 13: off the road polygon.
    ctx = _ctx(track, _snap(2, on_road=[True, False]))
    np.testing.assert_array_equal(terms["off_road"](ctx), [False, True])
    # eq. 14: v_c strictly below -5 m/s.
    ctx = _ctx(track, _snap(4, centreline_speed=[-4.9, -5.0, -5.001, -30.0]))
    np.testing.assert_array_equal(terms["wrong_way"](ctx), [False, False, True, True])
    # eq. 15: 30 s + 300 s x fraction; fractions 0.5 and 0.1 -> 180 s and 60 s.
    target = np.array([0.5, 0.5, 0.1, 0.1]) * track.length
    ctx = _ctx(track, _snap(4), elapsed=[179.8, 180.0, 59.8, 60.0], target=target)
    np.testing.assert_array_equal(terms["timeout"](ctx), [False, True, False, True])
    # The lap fraction: distance driven reaches the target.
    ctx = _ctx(track, _snap(3, distance=[9.99, 10.0, -50.0]), target=[10.0, 10.0, 10.0])
    np.testing.assert_array_equal(terms["lap_done"](ctx), [False, True, False])


# -- the whole env path --------------------------------------------------------------------------------------------

SPEED = 12.0
STEER_ACTION = 0.5  # steering-rate action: the wheel moves 0.5 x 0.2 of full lock, rate fraction exactly 0.5


def _arrange(core: RaceCore, cars: list[set[str]]) -> None:
    """Put one car per entry of ``cars`` on the lower straight so that each condition named fires next step.

    off_road: 5.5 m left of the centre line (road half-width 6 m) heading 45 deg out of the road;
    wrong_way: heading backwards (v_c ~ -12 m/s; with off_road: 135 deg, v_c ~ -8.5 m/s);
    damage: 1500 J of damage written into the state; timeout: elapsed one step short of the limit;
    lap_done: 0.5 m short of the target distance (the car covers ~2.4 m in the step).
    """
    n = len(cars)
    track = core.track
    core.set_stage(0.5, random_start=RandomStart(enabled=False))
    core.reset()
    s = 15.0 + 25.0 * np.arange(n)  # the lower straight runs s = 0..200 m along +x
    assert s[-1] < 190.0
    d = np.array([5.5 if "off_road" in c else 0.0 for c in cars])
    turn = {frozenset(): 0.0, frozenset({"off_road"}): math.pi / 4, frozenset({"wrong_way"}): math.pi}
    turn[frozenset({"off_road", "wrong_way"})] = 3 * math.pi / 4
    dpsi = np.array([turn[frozenset(c & {"off_road", "wrong_way"})] for c in cars])
    heading = track.heading_at(s)
    xy = track.point_at(s) + d[:, None] * np.stack([-np.sin(heading), np.cos(heading)], axis=1)
    idx = np.arange(n)
    core.backend.place(idx, xy[:, 0], xy[:, 1], heading + dpsi, np.full(n, SPEED))
    for i, c in enumerate(cars):
        if "damage" in c:
            core.backend.state.damage[i] = 1500.0
    core.snap = snapshot(track, core.backend.state, hint=None)
    limit = 30.0 + 300.0 * core.target_distance / track.length
    for i, c in enumerate(cars):
        if "timeout" in c:
            core.elapsed[i] = limit[i] - core.dt
        if "lap_done" in c:
            core.snap.distance[i] = core.target_distance[i] - 0.5
    assert np.all(core.snap.on_road), "every car starts on the road"


def _expected(core: RaceCore, reason: np.ndarray, rate: np.ndarray, absolute: bool = True) -> np.ndarray:
    """Eqs. 9-15 applied to the measured after-step snapshot, given which termination counted."""
    a = core.snap
    assert a is not None
    r_speed = np.sign(a.centreline_speed) * ALPHA * a.centreline_speed**2
    r_steer = -np.abs(r_speed) * BETA * (np.abs(rate) if absolute else rate)
    r_crash = CRASH_SCALE * (-np.abs(a.heading_error) / (math.pi / 2)) * GAMMA * a.speed**2
    failure = np.isin(reason, ["damage", "off_road", "wrong_way"])
    running = np.isin(reason, ["", "lap_done"])
    penalty = np.where(np.isin(reason, ["damage", "off_road", "wrong_way", "timeout"]), PENALTY, 0.0)
    return penalty + np.where(failure, r_crash, 0.0) + np.where(running, r_speed + r_steer, 0.0)


def _step(core: RaceCore, n: int, steer: float = STEER_ACTION):
    actions = np.zeros((n, 2))  # throttle 0, brake 0: coasting, the motion over 0.2 s is ~2.4 m straight on
    actions[:, 1] = steer
    return core.step(actions)


def test_env_step_one_car_per_termination() -> None:
    cars: list[set[str]] = [{"off_road"}, {"wrong_way"}, {"timeout"}, {"lap_done"}, set(), {"damage"}]
    core = RaceCore(load_spec(["experiment=thesis_formulation", "track=oval"]), n=len(cars), seed=0)
    _arrange(core, cars)
    result = _step(core, len(cars))
    np.testing.assert_array_equal(result.reason, ["off_road", "wrong_way", "timeout", "lap_done", "", "damage"])
    np.testing.assert_array_equal(result.terminated, [True, True, False, True, False, True])
    np.testing.assert_array_equal(result.truncated, [False, False, True, False, False, False])
    rate = np.full(len(cars), STEER_ACTION)
    np.testing.assert_allclose(result.reward, _expected(core, result.reason, rate), rtol=1e-12, atol=1e-9)

    # Hand numbers from the placement (coasting loses ~0.03 m/s in 0.2 s; the steering turns the cars < 1 deg):
    # off road at 45 deg: -200 + 5*(-0.5)*0.05*144 = -218; wrong way, |theta| = pi: -200 + 5*(-2)*0.05*144 = -272;
    # timeout: -200 exactly; lap done and running: 0.05*144*(1 - 0.5*0.5) = 5.4; damage at 0 deg: -200 + ~0.
    approx = [-218.0, -272.0, -200.0, 5.4, 5.4, -200.0]
    np.testing.assert_allclose(result.reward, approx, rtol=0.02, atol=0.3)
    assert result.reward[2] == PENALTY
    assert result.lap_time[3] == pytest.approx(0.5 / 2.4 * 0.2, rel=0.05)
    assert np.isnan(result.lap_time[[0, 1, 2, 4, 5]]).all()


@pytest.mark.parametrize(
    ("conditions", "reason", "terminated", "truncated"),
    [
        ({"damage", "off_road"}, "damage", True, False),
        ({"off_road", "wrong_way"}, "off_road", True, False),
        ({"wrong_way", "timeout"}, "wrong_way", True, False),
        ({"off_road", "timeout"}, "off_road", True, False),
        ({"timeout", "lap_done"}, "timeout", False, True),
        ({"damage", "timeout", "lap_done"}, "damage", True, False),
        ({"off_road", "lap_done"}, "off_road", True, False),
    ],
    ids=[
        "damage+off_road",
        "off_road+wrong_way",
        "wrong_way+timeout",
        "off_road+timeout",
        "timeout+lap_done",
        "damage+timeout+lap_done",
        "off_road+lap_done",
    ],
)
def test_env_first_termination_in_config_order_wins(
    conditions: set[str], reason: str, terminated: bool, truncated: bool
) -> None:
    """Several conditions on one step: only the first in config order names the reason and adds its -200."""
    cars = [conditions, set()]  # a normally running car alongside
    core = RaceCore(load_spec(["experiment=thesis_formulation", "track=oval"]), n=2, seed=0)
    _arrange(core, cars)
    result = _step(core, 2)
    assert list(result.reason) == [reason, ""]
    assert (bool(result.terminated[0]), bool(result.truncated[0])) == (terminated, truncated)
    assert not result.terminated[1] and not result.truncated[1]
    expected = _expected(core, result.reason, np.full(2, STEER_ACTION))
    np.testing.assert_allclose(result.reward, expected, rtol=1e-12, atol=1e-9)
    # One penalty, never two: at most -200 plus the largest crash term at this speed (|theta| = pi: -72), not -400.
    worst_crash = -CRASH_SCALE * 2.0 * GAMMA * SPEED**2
    assert PENALTY + worst_crash - 1.0 < result.reward[0] <= PENALTY
    if reason == "timeout":
        assert result.reward[0] == PENALTY


def test_env_timeout_boundary() -> None:
    """The limit is 30 s + 300 s x 0.5 = 180 s: a step ending at 179.8 s runs on, the one ending at 180 s times out."""
    core = RaceCore(load_spec(["experiment=thesis_formulation", "track=oval"]), n=2, seed=0)
    _arrange(core, [set(), set()])
    core.elapsed[:] = [180.0 - 2 * core.dt, 180.0 - core.dt]
    result = _step(core, 2, steer=0.0)
    assert list(result.reason) == ["", "timeout"]
    np.testing.assert_array_equal(result.truncated, [False, True])
    v_c = core.snap.centreline_speed[0]
    assert result.reward[0] == pytest.approx(ALPHA * v_c**2, rel=1e-12)
    assert result.reward[1] == PENALTY


def _thesis_get_reward(
    angle: float,
    velocity: float,
    spine_speed: float,
    damage: float,
    inside: bool,
    remaining_time: float,
    steering_rate_fraction: float,
    curr_dist: float,
    target_dist: float,
) -> tuple[float, bool, bool]:
    """Line-by-line transcription of the thesis's ``_get_reward`` (appendix): reward, terminated, truncated."""
    crash_penalty = 5 * (-np.abs(angle) / (np.pi / 2) * 0.05 * velocity**2)
    if damage > 1000.0:
        return -200.0 + crash_penalty, True, False
    if not inside:
        return -200.0 + crash_penalty, True, False
    if spine_speed < -5:
        return -200.0 + crash_penalty, True, False
    if remaining_time <= 0:
        return -200.0, False, True
    speed_reward = 0.05 * np.sign(spine_speed) * spine_speed**2
    steer_punishment = -np.abs(speed_reward) * 0.5 * steering_rate_fraction
    total_reward = speed_reward + steer_punishment
    if curr_dist > target_dist:
        return total_reward, True, False
    return total_reward, False, False


@pytest.mark.parametrize("steer", [0.5, -0.7])
def test_env_matches_thesis_code_with_signed_rate(steer: float) -> None:
    """``reward.steer.absolute=false`` reproduces the thesis's code exactly, steering left and right."""
    cars: list[set[str]] = [
        {"off_road"},
        {"wrong_way"},
        {"timeout"},
        {"lap_done"},
        set(),
        {"damage"},
        {"off_road", "wrong_way"},
    ]
    core = RaceCore(
        load_spec(["experiment=thesis_formulation", "track=oval", "reward.steer.absolute=false"]), n=len(cars), seed=0
    )
    _arrange(core, cars)
    result = _step(core, len(cars), steer=steer)
    a, st = core.snap, core.backend.state
    limit = 30.0 + 300.0 * core.target_distance / core.track.length
    for i in range(len(cars)):
        want = _thesis_get_reward(
            a.heading_error[i],
            a.speed[i],
            a.centreline_speed[i],
            st.damage[i],
            bool(a.on_road[i]),
            limit[i] - core.elapsed[i],
            steer,
            a.distance[i],
            core.target_distance[i],
        )
        got = (result.reward[i], bool(result.terminated[i]), bool(result.truncated[i]))
        assert got == pytest.approx(want, rel=1e-12, abs=1e-9), f"car {i} {cars[i]}"
    # The signed rate makes steering right a bonus on the running car: +|r_speed| * 0.5 * 0.7.
    if steer < 0:
        assert result.reward[4] > ALPHA * a.centreline_speed[4] ** 2
    else:
        assert result.reward[4] < ALPHA * a.centreline_speed[4] ** 2
