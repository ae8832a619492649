"""demo=baseline: the baseline's laps as transitions in the training spec's env, and a replay buffer that mixes
them into every minibatch."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from stable_baselines3.common.buffers import ReplayBuffer

from racekit.core.config import load_spec
from racekit.core.errors import ConfigError
from racekit.envs import RaceCore
from racekit.laptime.limit import cached_limit
from racekit.run.demo_buffer import DemoReplayBuffer
from racekit.run.demo_hook import Demonstrations, demonstrations_for

DEMO = ["experiment=racing", "demo=baseline", "demo.laps=1", "demo.flying_laps=1"]


# One worker under pytest-xdist, so the module fixture (the baseline's demonstration laps) is built once.
pytestmark = pytest.mark.xdist_group("demonstrations")


@pytest.fixture(scope="module")
def demos() -> Demonstrations:
    spec = load_spec(DEMO)
    return demonstrations_for(spec, RaceCore(spec, n=1, seed=0).track)


def test_the_baselines_laps_are_transitions_of_the_agents_env(demos: Demonstrations) -> None:
    spec = load_spec(DEMO)
    core = RaceCore(spec, n=1, seed=0)
    # Two laps of the oval (29.25 s from rest at 5 Hz: ~146 steps each), both completed near the limit.
    assert len(demos.laps) == 2 and all(25.0 < lap < 31.0 for lap in demos.laps), demos.laps
    assert 250 < len(demos) < 400
    assert demos.observations.shape == (len(demos), core.observation_space.shape[0])
    assert demos.actions.shape == (len(demos), 2) and np.abs(demos.actions).max() <= 1.0
    # Consecutive transitions chain (next observation = the following observation) within an episode.
    ends = np.flatnonzero(demos.dones)
    assert ends.tolist() == [ends[0], len(demos) - 1]
    np.testing.assert_array_equal(demos.next_observations[: ends[0]], demos.observations[1 : ends[0] + 1])
    # The racing reward's finishing bonus is in the last step of each lap: more than any other step pays.
    assert demos.rewards[ends].min() > np.delete(demos.rewards, ends).max()


def test_half_of_every_minibatch_comes_from_the_demonstrations(demos: Demonstrations) -> None:
    spec = load_spec(DEMO)
    core = RaceCore(spec, n=1, seed=0)
    buffer = DemoReplayBuffer(
        1000, core.observation_space, core.action_space, device="cpu", demonstrations=demos, share=0.5
    )
    rng = np.random.default_rng(0)
    for _ in range(50):  # the agent's own transitions: random, far from any demonstration
        obs = rng.uniform(-1, 1, (1, demos.observations.shape[1])).astype(np.float32)
        buffer.add(obs, obs, rng.uniform(-1, 1, (1, 2)).astype(np.float32), np.array([-7.0]), np.array([0.0]), [{}])
    batch = buffer.sample(64)
    assert batch.observations.shape == (64, demos.observations.shape[1])
    from_demos = (batch.rewards[:, 0] != -7.0).sum().item()
    assert from_demos == 32
    # Every demonstration row is one of the demonstrations, unchanged.
    rows = batch.observations[32:].numpy()
    assert all(np.any(np.all(demos.observations == row, axis=1)) for row in rows)
    assert isinstance(buffer, ReplayBuffer)


def test_the_plans_the_demonstrations_drove_are_kept_in_the_limits_cache(demos: Demonstrations) -> None:
    """The replay and standing plans (~30 CPU s on the oval) are solved once: the next run with demonstrations, an
    evaluation of the baseline or the residual action reads them from the limit's cache entry."""
    spec = load_spec(DEMO)
    entry = cached_limit(RaceCore(spec, n=1, seed=0).track, spec.vehicle)
    assert entry is not None and entry["replay_plan"]["plan"] and entry["standing_plan"]["plan"]


def test_demonstrations_need_the_steering_angle_action() -> None:
    spec = load_spec([*DEMO, "action=steer_rate"])
    with pytest.raises(ConfigError, match="action=direct"):
        demonstrations_for(spec, RaceCore(spec, n=1, seed=0).track)


@pytest.mark.slow
def test_training_with_demonstrations_says_so_in_its_summary(tmp_path: Path) -> None:
    from racekit.run.runner import train

    spec = load_spec([*DEMO, "budget.steps=400", "algo.learning_starts=100", "eval.select_every_steps=null"])
    summary = train(spec, tmp_path)
    assert summary["train"]["steps"] == 400
    assert summary["demonstrations"]["source"] == "baseline" and summary["demonstrations"]["transitions"] > 250
    assert summary["completion"] > 0.0
