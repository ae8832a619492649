"""A track set's batch: each car drives its own track, as a one-track core would drive it, in the same calls."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from racekit.components.context import snapshot
from racekit.core.config import load_spec
from racekit.core.errors import ConfigError
from racekit.core.spec import ExperimentSpec
from racekit.envs import RaceCore, RaceEnv, RaceVecEnv
from racekit.envs.track_draw import HARDNESS_FLOOR, HARDNESS_MEMORY, TrackDraw

# Three short tracks of three kinds: the oval, a DeepRacer route and a generated track.
SET = "track=[oval,reinvent2018,generated]"
# The racing formulation (LiDAR and track_ahead, normalised by each track's width) and the thesis's (LiDAR, raw
# speeds), each with every termination that reads the track (timeout's lap, the lap fraction).
FORMULATIONS = {
    "racing": [SET, "observation.track_ahead.elevation=false"],
    "thesis": [SET, "experiment=thesis_formulation"],
    # simple2d's walls: each car bounces off its own track's.
    "walls": [SET, "experiment=thesis_formulation", "termination=walls", "backend.barriers.enabled=true"],
}


def _drive(core: RaceCore, steps: int, seed: int) -> np.ndarray:
    """``(steps, N, 2)`` actions: some throttle, a gentle random steer."""
    rng = np.random.default_rng(seed)
    actions = np.empty((steps, core.n, *core.action_shape))
    actions[..., 0] = rng.uniform(0.2, 0.8, (steps, core.n))
    actions[..., 1] = rng.normal(0.0, 0.1, (steps, core.n))
    return actions


def _alone(spec: ExperimentSpec) -> list[RaceCore]:
    """One single-track core per member of ``spec``'s set, one car each."""
    return [RaceCore(alone, n=1, seed=0) for _, alone in spec.per_track()]


@pytest.mark.parametrize("compiled", [True, False])
@pytest.mark.parametrize("formulation", sorted(FORMULATIONS))
def test_each_car_sees_and_earns_what_it_would_on_its_track_alone(formulation: str, compiled: bool) -> None:
    """Car k of the set's batch drives member k; a one-track core on member k drives its car with the same actions.
    Observations, rewards, terminations and the lap completion are the same arrays, bit for bit, through episode
    ends and again from each car's next start."""
    spec = load_spec(FORMULATIONS[formulation])
    core = RaceCore(spec, n=3, seed=0, compiled=compiled)
    alone = _alone(spec)
    for c in [core, *alone]:
        c.set_stage(1.0, random_start=None)  # from the start line at rest: the same state on both sides
    obs = core.reset(tracks=np.arange(3))
    assert core.track_index.tolist() == [0, 1, 2]
    for k, single in enumerate(alone):
        np.testing.assert_array_equal(obs[k], single.reset()[0])
    compared = ends = 0
    for actions in _drive(core, 150, seed=1):
        result = core.step(actions)
        for k, single in enumerate(alone):
            mine = single.step(actions[k : k + 1])
            np.testing.assert_array_equal(result.obs[k], mine.obs[0], err_msg=f"car {k}")
            assert result.reward[k] == mine.reward[0]
            assert result.completion[k] == mine.completion[0]
            assert (result.terminated[k], result.truncated[k]) == (mine.terminated[0], mine.truncated[0])
        compared += 1
        done = np.flatnonzero(result.terminated | result.truncated)
        if done.size:  # each ended car starts again on its track, as on its track alone
            ends += done.size
            obs = core.reset(done, tracks=core.track_index[done])
            for k in done:
                np.testing.assert_array_equal(obs[k], alone[k].reset()[0])
    assert compared == 150 and ends > 0, ends
    # Each car was measured on its own track: its lap and its arc position are that track's.
    lengths = [single.track.length for single in alone]
    np.testing.assert_allclose(core.target_distance, lengths)
    assert all(0.0 <= core.snap.s[k] < lengths[k] for k in range(3))  # type: ignore[union-attr]


def test_a_car_past_its_start_line_wraps_on_its_own_lap() -> None:
    """Cars started just before their start line (s = L - 1 m) cross it: their arc positions wrap to a few metres
    on their own track, and the distance driven keeps counting up."""
    spec = load_spec(FORMULATIONS["racing"])
    core = RaceCore(spec, n=3, seed=0)
    core.set_stage(1.0, random_start=None)
    core.reset(tracks=np.arange(3))
    hints = []
    for k, track in enumerate(core.tracks):
        points, heading, _, _, seg = track.frame_at(np.array([track.length - 1.0]))
        core.backend.place(np.array([k]), points[:, 0], points[:, 1], heading, np.array([4.0]))
        hints.append(core.atlas.base[k] + seg[0])
    core.snap = snapshot(core.atlas, core.backend.state, hint=np.array(hints))
    start = core.snap.s.copy()
    np.testing.assert_allclose(start, [t.length - 1.0 for t in core.tracks], atol=1e-6)
    for _ in range(2):  # about 1.6 m at 4 m/s
        core.step(np.tile([0.0, 0.0], (3, 1)))
    s, distance = core.snap.s, core.snap.distance
    assert (s < 1.0).all() and (distance > 1.0).all(), (s, distance)
    np.testing.assert_allclose(distance, s + 1.0, atol=1e-6)  # the wrap is each car's own lap
    assert (core.atlas.row_member[core.snap.index] == np.arange(3)).all()


def test_the_spaces_are_the_same_for_every_track() -> None:
    """Every member's observation has the same columns: the set's space has their shape, dtype and lower bounds,
    and the largest of their upper bounds (LiDAR ranges read per track's width)."""
    spec = load_spec(FORMULATIONS["racing"])
    core = RaceCore(spec, n=2, seed=0)
    spaces = [single.observation_space for single in _alone(spec)]
    for space in spaces:
        assert space.shape == core.observation_space.shape and space.dtype == core.observation_space.dtype
        np.testing.assert_array_equal(space.low, core.observation_space.low)
    np.testing.assert_array_equal(np.max([s.high for s in spaces], axis=0), core.observation_space.high)
    assert all(single.action_space == core.action_space for single in _alone(spec))


def _frequencies(tracks: np.ndarray, count: int) -> np.ndarray:
    return np.bincount(tracks, minlength=count) / tracks.size


def test_uniform_and_length_draws_follow_their_formulas_over_many_episode_ends() -> None:
    """64 cars start 150 times (every car's episode ends and it draws again): the tracks' shares match 1/T and
    L_k / sum(L) within four standard errors."""
    for draw in ("uniform", "length"):
        spec = load_spec([*FORMULATIONS["thesis"], f"track_set.draw={draw}"])
        core = RaceCore(spec, n=64, seed=5)
        drawn = []
        for _ in range(150):
            core.reset()
            drawn.append(core.track_index.copy())
        shares = _frequencies(np.concatenate(drawn), 3)
        lengths = core.atlas.lengths
        want = np.full(3, 1 / 3) if draw == "uniform" else lengths / lengths.sum()
        np.testing.assert_allclose(core.draw.probabilities(), want)
        error = np.sqrt(want * (1 - want) / (64 * 150))
        assert (np.abs(shares - want) < 4 * error).all(), (draw, shares, want)
    assert not np.allclose(want, 1 / 3)  # the set's lengths differ, so the two draws do


def test_hardness_weighs_each_track_by_its_recent_completion() -> None:
    """Episodes that complete on track 0, reach half way on track 1 and fail at once on track 2: the weights are
    max(1 - c_k, floor) of the exponential averages c_k, and 30,000 draws follow them."""
    draw = TrackDraw("hardness", np.array([100.0, 200.0, 300.0]))
    np.testing.assert_allclose(draw.probabilities(), 1 / 3)  # nothing driven yet: every track is the hardest
    for _ in range(100):
        draw.record(np.array([0, 1, 2]), np.array([1.3, 0.5, 0.0]))  # shares beyond the target count as 1
    c = 1.0 - (1.0 - 1.0 / HARDNESS_MEMORY) ** 100  # the average after 100 episodes of share 1 from 0
    np.testing.assert_allclose(draw.completion, [c, 0.5 * c, 0.0])
    weights = np.array([max(1.0 - c, HARDNESS_FLOOR), 1.0 - 0.5 * c, 1.0])
    np.testing.assert_allclose(draw.probabilities(), weights / weights.sum())
    assert weights[0] == HARDNESS_FLOOR  # the mastered track is not starved
    shares = _frequencies(draw.sample(np.random.default_rng(0), 30_000), 3)
    np.testing.assert_allclose(shares, weights / weights.sum(), atol=0.012)


def test_a_core_records_each_ended_episode_on_its_track_and_draws_reproducibly() -> None:
    spec = load_spec([*FORMULATIONS["thesis"], "track_set.draw=hardness"])
    runs = []
    for _ in range(2):
        core = RaceCore(spec, n=8, seed=11)
        core.reset()
        tracks = [core.track_index.copy()]
        for actions in _drive(core, 120, seed=2):
            result = core.step(actions)
            done = np.flatnonzero(result.terminated | result.truncated)
            if done.size:
                core.reset(done)
                tracks.append(core.track_index.copy())
        runs.append((np.array(tracks), core.draw.episodes.copy(), core.draw.completion.copy()))
    (first, episodes, completion), (again, *_) = runs
    np.testing.assert_array_equal(first, again)  # the same seed, the same draws
    assert episodes.sum() > 8 and (completion >= 0).all() and (completion <= 1).all()


def test_info_names_each_car_s_track() -> None:
    spec = load_spec(FORMULATIONS["thesis"])
    env = RaceEnv(spec, seed=0)
    _, info = env.reset(seed=0)
    assert info["track"] == spec.track_set.tracks[info["track_index"]]
    assert info["completion"] == 0.0
    vec = RaceVecEnv(spec, 6, seed=0)
    vec.reset()
    ended: list[dict[str, object]] = []
    for actions in _drive(vec.core, 200, seed=3):
        before = vec.core.track_index.copy()
        _, _, done, infos = vec.step(actions.astype(np.float32))
        for i in np.flatnonzero(done):
            assert infos[i]["track_index"] == before[i]  # the episode's track, not the next one's
            ended.append(infos[i])
    assert ended and all(info["track"] == spec.track_set.tracks[int(info["track_index"])] for info in ended)  # type: ignore[call-overload]
    one = RaceEnv(load_spec(["experiment=thesis_formulation"]), seed=0)
    assert one.reset(seed=0)[1]["track"] == "oval" and one.core.atlas.size == 1


def test_a_set_of_one_is_a_one_track_run() -> None:
    spec = load_spec(["experiment=thesis_formulation", "track=[oval]"])
    single = load_spec(["experiment=thesis_formulation"])
    a, b = RaceCore(spec, n=4, seed=3), RaceCore(single, n=4, seed=3)
    np.testing.assert_array_equal(a.reset(), b.reset())
    for actions in _drive(a, 30, seed=4):
        np.testing.assert_array_equal(a.step(actions).obs, b.step(actions).obs)


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ("objects=deepracer_boxes", "objects"),
        ("+observation.camera.type=camera", "observation.camera"),
        ("backend=pybullet", "backend"),
        ("reward=smooth_speed2", "reward."),
    ],
)
def test_what_a_set_cannot_drive_yet_is_refused_by_its_key(override: str, key: str) -> None:
    try:
        spec = load_spec([*FORMULATIONS["thesis"], override])
    except ConfigError as exc:  # refused by the config already
        pytest.skip(f"{override}: {exc}")
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        RaceCore(spec, n=1, seed=0)


@pytest.mark.slow
def test_a_tiny_training_run_on_a_set_finishes(tmp_path: Path) -> None:
    from racekit.run.runner import train

    spec = load_spec(["track=[oval,reinvent2018]", "experiment=thesis_formulation", "budget.steps=300"])
    summary = train(spec, tmp_path)
    assert summary["train"]["steps"] == 300
