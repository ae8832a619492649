"""Every option of every config group, plugins included: composes, resolves with nothing missing, validates,
builds its environment (one car and a batched VecEnv) and constructs (not trains) the algorithm."""

from __future__ import annotations

import importlib.util
from importlib.resources import files

import gymnasium
import numpy as np
import pytest

from racekit.components.algos import ALGOS
from racekit.core.catalog import GROUPS, options
from racekit.core.config import compose, load_spec, to_container
from racekit.core.errors import ConfigError, RacekitError
from racekit.envs import RaceEnv, RaceVecEnv
from racekit.run.runner import make_model

SHIPPED_ROUTE = str(files("racekit") / "tracks" / "data" / "deepracer" / "reinvent_base.npy")

# Options that need a value only the user can give.
REQUIRED_EXTRA = {
    ("track", "file"): [f"track.path={SHIPPED_ROUTE}"],
    ("reward", "deepracer"): ["reward.sample=ex1"],  # plugin racekit-deepracer: the user's file, or a shipped one
    ("action", "deepracer_discrete"): ["algo=ppo"],  # a Discrete space: SAC (the default) cannot take it
}


@pytest.fixture(autouse=True)
def _shipped_limits(monkeypatch):
    """The presets that start on the limit's plan read their tracks' shipped limits (racekit.laptime.shipped), as a
    user's first run does, instead of solving them here (minutes for a circuit): the limit is not what this tests."""
    monkeypatch.setenv("RACEKIT_SHIPPED_LIMITS", "on")


# Options whose env drives an external simulator the project's machines lack: here they compose and validate, and
# building their env is a RacekitError (exit 2) saying what to install or start; tests/backends/test_beamng_sim.py
# builds and steps it where BNG_HOME points at BeamNG.tech.
EXTERNAL = {("backend", "beamng"): ["backend.launch=false"]}

# Options whose learner is an optional extra (`racekit[sbx]`, JAX, not in `dev`): without it, building the model is
# a ConfigError (exit 2) naming the extra; tests/components/test_sbx_algos.py trains them where sbx is installed.
OPTIONAL_LEARNER = {("algo", "sbx_sac"), ("algo", "sbx_crossq")}

ALL_OPTIONS = [(o.group, o.name) for o in options()]


def test_every_group_has_options() -> None:
    have = {g for g, _ in ALL_OPTIONS}
    assert have == set(GROUPS)


def test_the_thesis_options_exist() -> None:
    names = set(ALL_OPTIONS)
    for needed in [
        ("reward", "thesis_speed2"),
        ("curriculum", "stages8"),
        ("curriculum", "progressive"),
        ("curriculum", "none"),
        ("observation", "thesis"),
        ("action", "thesis"),
        ("termination", "thesis"),
        ("observation", "lidar_state"),
        ("action", "steer_rate"),
        ("reward", "speed2_steer_crash"),
        ("termination", "no_stall"),
        ("algo", "sac"),
        ("algo", "ppo"),
        ("algo", "td3"),
        ("experiment", "thesis"),
        ("track", "reinvent2018"),
        ("track", "reinvent2018_2020"),
        ("track", "oval"),
    ]:
        assert needed in names


@pytest.mark.parametrize(("group", "name"), ALL_OPTIONS, ids=[f"{g}={n}" for g, n in ALL_OPTIONS])
def test_option_composes_validates_and_builds(group: str, name: str) -> None:
    # On the thesis formulation: the default's starts on the limit's plan would solve every track's limit (minutes
    # for a circuit) at its first reset. The default itself is one of the experiment options.
    base = [] if group == "experiment" else ["experiment=thesis_formulation"]
    overrides = [*base, f"{group}={name}", *REQUIRED_EXTRA.get((group, name), [])]
    cfg = compose(overrides)
    container = to_container(cfg)  # raises on any ??? left or broken interpolation
    assert "hydra" not in container
    spec = load_spec(overrides)
    if (group, name) in EXTERNAL:
        with pytest.raises(RacekitError, match="BeamNG") as err:
            RaceEnv(load_spec([*overrides, *EXTERNAL[group, name]]))
        assert err.value.exit_code == 2
        return
    env = RaceEnv(spec)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    obs, reward, _terminated, _truncated, _ = env.step(env.action_space.sample())
    assert np.isfinite(reward) and env.observation_space.contains(obs)
    venv = RaceVecEnv(spec, n_envs=2, seed=0)
    venv.reset()
    if (group, name) in OPTIONAL_LEARNER and importlib.util.find_spec("sbx") is None:
        with pytest.raises(ConfigError, match=r"pip install 'racekit\[sbx\]'") as missing:
            ALGOS.get(spec.algo.type).factory(spec.algo.params)
        assert missing.value.exit_code == 2
        return
    entry = ALGOS.get(spec.algo.type).factory(spec.algo.params)
    model = make_model(spec, entry, venv, total_steps=1000)
    assert model.observation_space.shape == env.observation_space.shape


def test_algorithm_hyperparameters_reach_sb3() -> None:
    spec = load_spec(["algo=sac", "algo.batch_size=64", "algo.gamma=0.95", "algo.policy_kwargs.net_arch=[32,32]"])
    venv = RaceVecEnv(spec, n_envs=1)
    model = make_model(spec, ALGOS.get("sac").factory(spec.algo.params), venv, total_steps=5000)
    assert model.batch_size == 64 and model.gamma == 0.95
    assert model.replay_buffer.buffer_size == 5000  # capped at the run's steps
    first = model.policy.actor.latent_pi[0]
    assert first.out_features == 32
    ppo = load_spec(["algo=ppo", "algo.n_steps=128", "algo.ent_coef=0.01"])
    model = make_model(ppo, ALGOS.get("ppo").factory(ppo.algo.params), RaceVecEnv(ppo, n_envs=4), total_steps=5000)
    assert model.n_steps == 128 and model.ent_coef == 0.01 and model.n_envs == 4


def test_budget_scales_the_curriculum_in_proportion() -> None:
    spec = load_spec(["curriculum=stages8", "budget.steps=8000"])
    assert spec.curriculum.scaled(8000) == [1000] * 8
    spec = load_spec(["curriculum=stages8"])
    assert sum(spec.curriculum.scaled(None)) == 400_000
    assert sum(spec.curriculum.scaled(999)) == 999


def test_gymnasium_make_uses_the_same_groups() -> None:
    overrides = ["experiment=thesis_formulation", "track=spielberg", "observation.lidar.rays=61"]
    env = gymnasium.make("racekit/Race-v0", overrides=overrides)
    obs, _ = env.reset(seed=3)
    direct = RaceEnv(load_spec(overrides))
    assert obs.shape == direct.observation_space.shape
    assert env.unwrapped.track.name.lower().startswith("spielberg")


def test_thesis_experiment_is_the_thesis() -> None:
    spec = load_spec(["experiment=thesis"])
    assert spec.algo.type == "sac" and spec.algo.params.learning_starts == 100 and spec.seed == 42
    assert [s.fraction for s in spec.curriculum.stages] == [0.05, 0.1, 0.3, 0.5, 0.7, 0.9, 1.0, 1.0]
    assert all(s.steps == 50_000 for s in spec.curriculum.stages)
    lidar = spec.observation["lidar"].params
    assert (lidar.rays, lidar.fov_deg, lidar.range_m) == (31, 270.0, 500.0)
    assert spec.env.action_hz == 5.0 and spec.action.params.steer_rate_per_step == 0.2
    assert spec.reward["speed"].params.alpha == 0.05 and spec.reward["steer"].params.beta == 0.5
    rs = spec.curriculum.random_start
    assert (rs.lateral_m, rs.heading_deg) == (2.5, 20.0)
    # the thesis's four penalised ends (eqs. 12-15) at -200, plus `stalled` (simple2d's cars do not creep)
    assert {name: term.params.penalty for name, term in spec.termination.items()} == {
        "damage": -200.0,
        "off_road": -200.0,
        "wrong_way": -200.0,
        "stalled": -200.0,
        "timeout": -200.0,
        "lap_done": 0.0,
    }
