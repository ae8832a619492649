"""demo.bc_steps and demo.dagger_rounds: behaviour cloning before RL, and DAgger with the baseline as the labeller."""

from __future__ import annotations

import numpy as np
import pytest
from stable_baselines3 import PPO, SAC

from racekit.core.config import load_spec
from racekit.core.errors import ConfigError
from racekit.envs import RaceCore, RaceVecEnv
from racekit.run.demo_hook import Demonstrations, demonstrations_for
from racekit.run.warm_start import clone_behaviour

BC = ["experiment=racing_batched", "demo=baseline_bc", "demo.laps=1", "demo.random_laps=0", "demo.dagger_rounds=0"]

pytestmark = pytest.mark.xdist_group("demonstrations")  # the baseline's plans, solved once per worker


def _synthetic(obs: np.ndarray, rewards: np.ndarray, ends: np.ndarray) -> Demonstrations:
    """An expert whose action is a fixed smooth function of the observation (what cloning must recover)."""
    w = np.random.default_rng(1).normal(0.0, 0.3, (obs.shape[1], 2))
    actions = np.tanh(obs @ w).astype(np.float32)
    return Demonstrations(obs, actions, rewards, obs.copy(), ends.copy(), (), ends)


def test_returns_are_discounted_to_each_episodes_end() -> None:
    ends = np.array([False, False, True, False, True])
    demos = Demonstrations(
        np.zeros((5, 1), np.float32), np.zeros((5, 2), np.float32), np.array([1.0, 2.0, 3.0, 4.0, 5.0]),
        np.zeros((5, 1), np.float32), ends, (), ends,
    )  # fmt: skip
    gamma = 0.9
    np.testing.assert_allclose(demos.returns(gamma), [1 + gamma * 2 + gamma**2 * 3, 2 + gamma * 3, 3, 4 + gamma * 5, 5])
    both = demos.joined(demos)
    assert len(both) == 10 and both.ends is not None and both.ends.sum() == 4
    np.testing.assert_allclose(both.returns(gamma), np.tile(demos.returns(gamma), 2))


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_cloning_fits_the_policy_to_the_demonstrators_actions(algo: str) -> None:
    spec = load_spec(["experiment=racing_batched", "n_envs=2"])
    env = RaceVecEnv(spec, 2, seed=0)
    rng = np.random.default_rng(0)
    n = 600
    obs = rng.uniform(env.observation_space.low, env.observation_space.high, (n, env.observation_space.shape[0]))
    obs = np.clip(obs, -3.0, 3.0).astype(np.float32)
    # One-step episodes paying a smooth function of the observation: a return the value head can learn.
    demos = _synthetic(obs, 2.0 + np.sin(obs[:, 0]) + 0.5 * obs[:, 1], np.ones(n, bool))
    kwargs = {"n_steps": 8, "batch_size": 16} if algo == "ppo" else {"learning_starts": 10}
    model = (PPO if algo == "ppo" else SAC)("MlpPolicy", env, seed=0, device="cpu", **kwargs)
    report = clone_behaviour(model, demos, steps=400, seed=0)
    # The per-component action error falls by an order of magnitude from the untrained policy's.
    assert report.action_mse_after < 0.1 * report.action_mse_before, report
    if algo == "ppo":  # an actor-critic's value is fitted to the returns as well
        assert report.value_r2 is not None and report.value_r2 > 0.5, report
    else:
        assert report.value_r2 is None
    assert report.transitions == n and "behaviour cloning on 600 labels" in report.line()


def test_dagger_episodes_are_driven_by_the_driver_and_labelled_by_the_baseline() -> None:
    spec = load_spec(BC)
    track = RaceCore(spec, n=1, seed=0).track
    own = demonstrations_for(spec, track)
    straight = np.array([0.4, 0.0], dtype=np.float32)  # part throttle, wheels straight: off the oval's first bend
    driven = demonstrations_for(spec, track, driver=lambda obs: straight)
    # The baseline laps from rest; the driver leaves the road, so its episode is shorter and ends without a lap.
    assert len(own.laps) == 1 and driven.laps == () and len(driven) < len(own)
    assert driven.dones[-1] and not np.allclose(driven.actions, straight)
    # The labels are the baseline's own: its first action from rest is the same in both.
    np.testing.assert_allclose(driven.actions[0], own.actions[0], atol=1e-6)
    # Where the straight-driven car drifts wide the baseline steers against it (left: the oval turns left).
    assert driven.actions[-5:, 1].mean() > 0.2


def test_ppo_takes_demonstrations_only_as_a_warm_start() -> None:
    from racekit.components.algos import ALGOS
    from racekit.run.runner import make_model

    spec = load_spec([*BC, "demo.share=0.5", "n_envs=2"])
    env = RaceVecEnv(spec, 2, seed=0)
    demos = _synthetic(np.zeros((4, env.observation_space.shape[0]), np.float32), np.zeros(4), np.ones(4, bool))
    with pytest.raises(ConfigError, match=r"demo.share=0.5: ppo learns from its own rollouts only"):
        make_model(spec, ALGOS.get("ppo").factory(spec.algo.params), env, 100, demos)
    with pytest.raises(ConfigError, match="uses its demonstrations nowhere"):
        load_spec([*BC, "demo.bc_steps=0"])


@pytest.mark.parametrize("demo", ["none", "baseline", "baseline_bc"])
def test_every_demo_option_takes_the_cloning_keys_as_plain_overrides(demo: str) -> None:
    # A key missing from an option's YAML would need Hydra's `+` to be set (it did for demo=baseline).
    source = [] if demo == "none" else ["demo.bc_steps=7", "demo.dagger_rounds=2", "demo.random_laps=3"]
    spec = load_spec(["experiment=racing", f"demo={demo}", *source])
    if demo != "none":
        assert (spec.demo.bc_steps, spec.demo.dagger_rounds, spec.demo.random_laps) == (7, 2, 3)
    else:
        assert (spec.demo.bc_steps, spec.demo.dagger_rounds, spec.demo.random_laps) == (0, 0, 0)
