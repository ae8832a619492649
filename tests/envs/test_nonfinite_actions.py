"""Non-finite actions are refused: a NaN or infinite action raises :class:`ActionError` naming the car and its
action, from the gymnasium env, the batched core and the SB3 VecEnv, before anything moves; nothing of it is
left for the next steps or a reset (on simple2d and on pybullet, which used to carry NaN for 8-33 steps)."""

from __future__ import annotations

import numpy as np
import pytest

from racekit.core.config import load_spec
from racekit.core.errors import ActionError, RacekitError
from racekit.core.spec import ExperimentSpec
from racekit.envs.core import RaceCore
from racekit.envs.race_env import RaceEnv
from racekit.envs.vec_env import RaceVecEnv

BAD = {"nan": np.nan, "inf": np.inf, "-inf": -np.inf}


@pytest.fixture(scope="module")
def oval() -> ExperimentSpec:
    return load_spec(["track=oval"])


def _state(core: RaceCore) -> dict[str, np.ndarray]:
    """Everything a step changes: the cars' pose and speed, the counters, the last observation."""
    st = core.backend.state
    assert core._last_obs is not None
    return {
        "x": st.x.copy(), "y": st.y.copy(), "yaw": st.yaw.copy(), "vx": st.vx.copy(), "steps": core.steps.copy(),
        "elapsed": core.elapsed.copy(), "total": np.array(core.total_steps), "obs": core._last_obs.copy(),
    }  # fmt: skip


def _assert_same(before: dict[str, np.ndarray], after: dict[str, np.ndarray]) -> None:
    for key, value in before.items():
        np.testing.assert_array_equal(after[key], value, err_msg=key)


def _drive(core: RaceCore, steps: int) -> tuple[np.ndarray, np.ndarray]:
    """Step with moderate finite actions; the observations and rewards of every step."""
    obs, rewards = [], []
    for _ in range(steps):
        result = core.step(np.tile([0.5, 0.1], (core.n, 1)))
        obs.append(result.obs.copy())
        rewards.append(result.reward.copy())
        ended = np.flatnonzero(result.terminated | result.truncated)
        if ended.size:
            core.reset(ended)
    return np.array(obs), np.array(rewards)


def test_action_error_is_a_user_error_with_exit_code_2() -> None:
    assert issubclass(ActionError, RacekitError) and ActionError.exit_code == 2


@pytest.mark.parametrize("value", BAD.values(), ids=BAD.keys())
def test_the_core_refuses_the_batch_naming_the_car(oval: ExperimentSpec, value: float) -> None:
    core = RaceCore(oval, n=4, seed=0)
    core.reset()
    _drive(core, 3)
    before = _state(core)
    actions = np.tile([0.5, 0.1], (4, 1))
    actions[2, 1] = value
    with pytest.raises(ActionError, match=r"car 2: \[0\.5, -?(nan|inf)\]") as caught:
        core.step(actions)
    assert "car 0" not in str(caught.value) and "car 3" not in str(caught.value)
    _assert_same(before, _state(core))  # refused before anything moved
    obs, rewards = _drive(core, 20)
    assert np.isfinite(obs).all() and np.isfinite(rewards).all()
    core.reset()
    obs, rewards = _drive(core, 5)
    assert np.isfinite(obs).all() and np.isfinite(rewards).all()


def test_the_message_counts_the_cars_past_three(oval: ExperimentSpec) -> None:
    core = RaceCore(oval, n=6, seed=0)
    core.reset()
    actions = np.full((6, 2), np.nan)
    with pytest.raises(ActionError, match=r"car 0: .*car 1: .*car 2: .* and 3 more cars"):
        core.step(actions)


@pytest.mark.parametrize("value", BAD.values(), ids=BAD.keys())
def test_the_gymnasium_env_refuses_it_and_resets_clean(oval: ExperimentSpec, value: float) -> None:
    env = RaceEnv(oval, seed=0)
    env.reset(seed=0)
    env.step(np.array([0.3, 0.0]))
    with pytest.raises(ActionError, match=r"car 0: \[-?(nan|inf), 0\]"):
        env.step(np.array([value, 0.0]))
    obs, _ = env.reset(seed=1)
    assert np.isfinite(obs).all()
    for _ in range(10):
        obs, reward, terminated, truncated, _ = env.step(np.array([0.5, 0.05]))
        assert np.isfinite(obs).all() and np.isfinite(reward)
        if terminated or truncated:
            env.reset()


def test_the_vec_env_refuses_it_and_steps_on_finite(oval: ExperimentSpec) -> None:
    vec = RaceVecEnv(oval, n_envs=3, seed=0)
    vec.reset()
    actions = np.tile(np.float32([0.5, 0.0]), (3, 1))
    vec.step(actions)
    bad = actions.copy()
    bad[1, 0] = np.nan
    with pytest.raises(ActionError, match=r"car 1: \[nan, 0\]"):
        vec.step(bad)
    for _ in range(10):
        obs, rewards, _, infos = vec.step(actions)
        assert np.isfinite(obs).all() and np.isfinite(rewards).all()
        assert all(np.isfinite(i["terminal_observation"]).all() for i in infos if "terminal_observation" in i)
    assert np.isfinite(vec.reset()).all()


def test_pybullet_keeps_no_nan_after_a_refused_action() -> None:
    """pybullet took NaN steering into its joint targets and gave NaN observations for 8-33 finite steps after;
    refused before the backend sees it, the next steps and a reset are finite."""
    pytest.importorskip("pybullet")
    spec = load_spec(["backend=pybullet", "track=oval"])
    core = RaceCore(spec, n=2, seed=0)
    core.set_stage(1.0, random_start=None)
    core.reset()
    _drive(core, 3)
    before = _state(core)
    with pytest.raises(ActionError, match=r"car 1: \[0\.5, nan\]"):
        core.step(np.array([[0.5, 0.1], [0.5, np.nan]]))
    _assert_same(before, _state(core))
    obs, rewards = _drive(core, 35)
    assert np.isfinite(obs).all() and np.isfinite(rewards).all()
    core.reset()
    obs, rewards = _drive(core, 5)
    assert np.isfinite(obs).all() and np.isfinite(rewards).all()
