"""The env's generic extension hooks: round-robin starts, the shared scratch space of one env's components and the
stage record in it, action spaces bound to the car state, and a component section given as one component."""

from __future__ import annotations

import numpy as np
import pytest

from racekit.core.config import load_spec
from racekit.core.errors import ConfigError
from racekit.envs import RaceCore


def test_round_robin_starts_advance_by_a_fixed_share_of_the_lap() -> None:
    spec = load_spec(
        [
            "experiment=thesis_formulation",  # centre-line starts (the default's start on the limit's plan)
            "curriculum.random_start.lateral_m=0",
            "curriculum.random_start.heading_deg=0",
            "curriculum.random_start.speed_mps=0",
            "+curriculum.random_start.advance_fraction=0.05",
            "+curriculum.random_start.offset_fraction=0.9",
        ]
    )
    core = RaceCore(spec, n=2, seed=0)
    core.reset()  # episodes 0 and 1: 0.90 and 0.95 of the lap
    length = core.track.length
    assert np.allclose(core.snap.s, np.array([0.90, 0.95]) * length, atol=1e-6)
    core.reset(np.array([1]))  # episode 2 wraps past the start line: 1.00 -> 0.00
    assert core.snap.s[1] == pytest.approx(0.0, abs=1e-6) or core.snap.s[1] == pytest.approx(length, abs=1e-6)
    core.reset(np.array([0]))  # episode 3: 0.05
    assert core.snap.s[0] == pytest.approx(0.05 * length, abs=1e-6)
    assert np.allclose(core.snap.d, 0.0, atol=1e-9)  # on the centre line


def test_one_world_per_env_shared_by_its_components_and_the_stage_recorded() -> None:
    spec = load_spec([])
    core = RaceCore(spec, n=1, seed=0)
    assert core.world.shared["stage"]["random_start"] is spec.curriculum.random_start
    core.set_stage(1.0, random_start=None)
    assert core.world.shared["stage"] == {"fraction": 1.0, "random_start": None}
    assert RaceCore(spec, n=1, seed=0).world.shared is not core.world.shared  # per env, not global


def test_action_space_is_bound_to_the_live_car_state() -> None:
    core = RaceCore(load_spec([]), n=2, seed=0)
    assert core.action_map.state is core.backend.state
    core.reset()
    core.step(np.array([[1.0, 0.0], [0.0, 0.0]]))
    assert core.action_map.state.vx[0] == core.backend.state.vx[0] > 0.0


def test_a_component_section_given_as_one_component_is_named_by_its_type() -> None:
    spec = load_spec(
        ["reward=progress", "~reward.progress", "~reward.time", "+reward.type=constant", "+reward.value=-0.5"]
    )
    assert list(spec.reward) == ["constant"] and spec.reward["constant"].params.value == -0.5
    # Mixed with named components, the other keys are unknown parameters of that one component: an error.
    with pytest.raises(ConfigError, match=r"reward\.constant\.time: unknown key"):
        load_spec(["reward=progress", "~reward.progress", "+reward.type=constant"])
