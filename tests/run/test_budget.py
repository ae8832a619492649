"""``budget.steps`` is the number of env steps trained, whatever the algorithm's rollout length (racekit.run.budget)."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import pytest
from stable_baselines3.common.vec_env import VecMonitor

from racekit.components.algos import ALGOS
from racekit.core.config import load_spec
from racekit.envs.vec_env import RaceVecEnv
from racekit.run.budget import learn_exactly
from racekit.run.runner import make_model, train

# Rollouts of 128 steps (PPO) or updates every 64 steps (SAC, TD3) against a budget of 300 = 2 x 128 + 44 =
# 4 x 64 + 44 steps: SB3's learn() alone trains 384 (PPO) or 320 steps. SAC and TD3 on PPO's 64x64 networks: what is
# counted is steps, and their presets' 256x256 and 400x300 updates (one per step) were most of the seconds.
ALGOS_UNDER_TEST = {
    "ppo": ["algo=ppo", "algo.n_steps=128", "algo.batch_size=64", "algo.n_epochs=1"],
    "sac": [
        "algo=sac",
        "algo.train_freq=64",
        "algo.gradient_steps=-1",
        "algo.learning_starts=50",
        "algo.batch_size=32",
        "algo.buffer_size=2000",
        "algo.policy_kwargs.net_arch=[64,64]",
    ],
    "td3": [
        "algo=td3",
        "algo.train_freq=64",
        "algo.gradient_steps=-1",
        "algo.learning_starts=50",
        "algo.batch_size=32",
        "algo.buffer_size=2000",
        "algo.policy_kwargs.net_arch=[64,64]",
    ],
}


@pytest.mark.parametrize("n_envs", [1, pytest.param(4, marks=pytest.mark.slow)])
@pytest.mark.parametrize("algo", sorted(ALGOS_UNDER_TEST))
def test_learn_exactly_trains_the_budget(
    algo: str, n_envs: int, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # where SB3's own logger makes its SB3-<time> folder
    spec = load_spec(["track=oval", f"n_envs={n_envs}", "seed=3", *ALGOS_UNDER_TEST[algo]])
    env = VecMonitor(RaceVecEnv(spec, n_envs, seed=3))
    model = make_model(spec, ALGOS.get(spec.algo.type).factory(spec.algo.params), env, 300)
    learn_exactly(model, 300, reset_num_timesteps=False)
    assert model.num_timesteps == 300  # 300 is a multiple of 1 and of 4
    learn_exactly(model, 302, reset_num_timesteps=False)  # not a multiple of 4: every car steps, so up to 304
    assert model.num_timesteps == (602 if n_envs == 1 else 604)
    # The model keeps its own rollout length and update frequency for the next stage and the saved file.
    if algo == "ppo":
        assert model.n_steps == 128 and model.rollout_buffer.buffer_size == 128
    else:
        assert model.train_freq.frequency == 64
    assert list(tmp_path.glob("SB3-*")) == []  # make_model's model logs nowhere
    env.close()


@pytest.mark.slow
def test_a_deepracer_ppo_run_trains_exactly_its_budget(tmp_path: Path) -> None:
    """The issue's case: a DeepRacer preset (PPO, 2,360-step rollouts) with budget.steps=3000 trained 4,720."""
    spec = load_spec([
        "experiment=deepracer_ex1", "budget.steps=3000", "log.progress_bar=false", "log.tensorboard=false",
        "eval.select_every_steps=null", "reward.simtrace=false", "algo.n_epochs=1",
    ])  # fmt: skip
    summary = train(spec, tmp_path)
    assert summary["train"]["steps"] == 3000
    assert json.loads((tmp_path / "models" / "progress.json").read_text())["total_steps"] == 3000
