"""The environments pass gymnasium's and stable-baselines3's env checkers for every config option.

Every backend, every track option and every vehicle option (enumerated with :func:`racekit.core.catalog.options`, so a
new YAML is picked up; the ``file`` track reads a shipped DeepRacer route) builds a :class:`RaceEnv` from
``load_spec`` that passes ``gymnasium.utils.env_checker.check_env`` (with no warnings) and
``stable_baselines3.common.env_checker.check_env``, and keeps its observations inside the observation space over
random-action steps. Every backend is also checked with every vehicle. :class:`RaceVecEnv` steps 4 cars with
random actions, keeps observations in the space and auto-resets finished cars, handing back the terminal observation.
``gymnasium.make("racekit/Race-v0", overrides=...)`` builds the configured env and ``reset(seed=s)`` is
deterministic.
"""

from __future__ import annotations

import importlib.resources
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import racekit  # noqa: F401  (registers racekit/Race-v0)
from racekit.core.catalog import options
from racekit.core.config import load_spec
from racekit.core.spec import ExperimentSpec, RandomStart
from racekit.envs import RaceCore, RaceEnv, RaceVecEnv

# Every backend that runs on this machine: beamng needs a BeamNG.tech install, and its env checks run in
# tests/backends/test_beamng_sim.py where BNG_HOME points at one.
BACKENDS = [o.name for o in options("backend") if o.name != "beamng"]
TRACKS = [o.name for o in options("track")]
VEHICLES = [o.name for o in options("vehicle")]
REINVENT_NPY = importlib.resources.files("racekit") / "tracks" / "data" / "deepracer" / "reinvent_base.npy"


def _track_overrides(name: str) -> list[str]:
    if name == "file":
        return ["track=file", f"track.path={REINVENT_NPY}"]
    return [f"track={name}"]


def test_options_enumerated() -> None:
    assert "simple2d" in BACKENDS
    assert {"oval", "file", "generated", "spielberg", "reinvent2018"} <= set(TRACKS)
    assert {"etk800", "bastion", "deepracer"} <= set(VEHICLES)


CASES = (
    [pytest.param([f"backend={b}", "track=oval"], id=f"backend={b}") for b in BACKENDS]
    + [pytest.param(_track_overrides(t), id=f"track={t}") for t in TRACKS]
    + [pytest.param([f"vehicle={v}"], id=f"vehicle={v}") for v in VEHICLES]
    + [
        pytest.param([f"backend={b}", f"vehicle={v}", "track=generated"], id=f"backend={b},vehicle={v}")
        for b in BACKENDS
        for v in VEHICLES
        if v != "etk800"
    ]
)


def _random_steps(env: RaceEnv, steps: int, seed: int) -> int:
    """Random actions (reset at episode ends); every observation in the space. Returns the episodes ended."""
    env.action_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    assert env.observation_space.contains(obs)
    ended = 0
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs), f"observation outside the space: {obs}"
        assert np.isfinite(reward)
        assert not (terminated and truncated)
        if terminated or truncated:
            assert info["termination"] in env.experiment.termination
            ended += 1
            obs, _ = env.reset()
    return ended


def _obs_size(spec: ExperimentSpec) -> int:
    sizes = {"lidar": lambda p: p.rays, "electrics": lambda p: len(p.fields)}
    return sum(sizes.get(c.type, lambda p: 1)(c.params) for c in spec.observation.values())


@pytest.mark.parametrize("overrides", CASES)
def test_env_checkers(overrides: list[str]) -> None:
    # On the thesis's formulation: the default preset's plan starts need the plan the runner hands the env.
    spec = load_spec(["experiment=thesis_formulation", *overrides])
    env = RaceEnv(spec)
    assert env.observation_space.dtype == np.float32
    assert env.observation_space.shape == (_obs_size(spec),)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        gym_check_env(env, skip_render_check=True)  # the env has no render modes yet: nothing to render
    messages = [str(w.message) for w in caught]
    assert not messages, messages
    sb3_check_env(env, warn=True)
    _random_steps(env, 40, seed=1)


def test_thesis_observation_size() -> None:
    """The thesis's table 1: heading, elevation, speed, 6 electrics, 31 LiDAR rays, centre-line speed."""
    assert _obs_size(load_spec(["experiment=thesis_formulation"])) == 1 + 1 + 1 + 6 + 31 + 1


def test_vec_env_steps_and_auto_resets() -> None:
    spec = load_spec(["experiment=thesis_formulation", "track=oval"])
    n = 4
    # A short lap fraction (about 8 m) and a flying start, so every car finishes or crashes within the 50 steps.
    stage = (0.01, RandomStart(enabled=True, lateral_m=2.5, heading_deg=30.0, speed_mps=15.0))
    vec = RaceVecEnv(spec, n_envs=n, seed=0)
    vec.set_stage(stage[0], random_start=stage[1])
    # A twin core driven in lockstep: what the cars' observations are before and after the auto-reset.
    twin = RaceCore(spec, n=n, seed=0)
    twin.set_stage(stage[0], random_start=stage[1])
    vec.action_space.seed(0)
    obs = vec.reset()
    np.testing.assert_array_equal(obs, twin.reset())
    assert obs.shape == (n, *vec.observation_space.shape) and obs.dtype == np.float32
    done_count = np.zeros(n, dtype=int)
    for _ in range(50):
        actions = np.stack([vec.action_space.sample() for _ in range(n)])
        obs, rewards, dones, infos = vec.step(actions)
        expected = twin.step(actions)
        expected_done = expected.terminated | expected.truncated
        np.testing.assert_array_equal(dones, expected_done)
        np.testing.assert_array_equal(rewards, expected.reward.astype(np.float32))
        assert obs.shape == (n, *vec.observation_space.shape) and rewards.shape == (n,) and dones.shape == (n,)
        assert all(vec.observation_space.contains(o) for o in obs)
        assert np.all(np.isfinite(rewards))
        for i in np.flatnonzero(dones):
            done_count[i] += 1
            terminal = infos[i]["terminal_observation"]
            np.testing.assert_array_equal(terminal, expected.obs[i])  # the last step's, not the new episode's
            assert vec.observation_space.contains(terminal)
            assert infos[i]["termination"] == expected.reason[i] and infos[i]["termination"] in spec.termination
            assert infos[i]["TimeLimit.truncated"] == bool(expected.truncated[i])
            # Auto-reset: the car starts over (no steps, no distance) at the flying-start speed.
            assert vec.core.steps[i] == 0 and vec.core.snap.distance[i] == 0.0
            assert vec.core.backend.state.vx[i] == pytest.approx(15.0)
        for i in np.flatnonzero(~dones):
            assert "terminal_observation" not in infos[i]
            assert vec.core.steps[i] > 0
        twin_obs = twin.reset(np.flatnonzero(expected_done)) if expected_done.any() else expected.obs
        np.testing.assert_array_equal(obs, twin_obs)
    assert np.all(done_count >= 2), done_count
    vec.close()


def test_gymnasium_make_and_seeded_reset() -> None:
    env = gymnasium.make("racekit/Race-v0", overrides=["track=oval", "vehicle=bastion"])
    inner = env.unwrapped
    assert isinstance(inner, RaceEnv)
    assert inner.experiment.vehicle.name == "bastion" and inner.track.name == "oval"
    gym_check_env(inner, skip_render_check=True)

    def rollout(seed: int) -> tuple[np.ndarray, list[np.ndarray]]:
        obs, _ = env.reset(seed=seed)
        env.action_space.seed(seed)
        trajectory = []
        for _ in range(10):
            step_obs, *_ = env.step(env.action_space.sample())
            trajectory.append(step_obs)
        return obs, trajectory

    first, traj_a = rollout(7)
    second, traj_b = rollout(7)
    other, _ = rollout(8)
    np.testing.assert_array_equal(first, second)
    np.testing.assert_array_equal(np.array(traj_a), np.array(traj_b))
    assert not np.array_equal(first, other), "another seed starts somewhere else (random start is on)"
    env.close()
