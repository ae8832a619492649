"""sbx's SAC and CrossQ (JAX) through racekit's algorithm registry: a real tiny training, saved and loaded."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from racekit.components.algos import ALGOS
from racekit.core.config import load_spec
from racekit.envs.vec_env import RaceVecEnv
from racekit.run.runner import load_model, make_model

pytest.importorskip("sbx", reason="the optional extra racekit[sbx] (JAX) is not installed")


@pytest.mark.parametrize("algo", ["sbx_sac", "sbx_crossq"])
def test_sbx_algorithm_trains_saves_and_loads(algo: str, tmp_path: Path) -> None:
    spec = load_spec([f"algo={algo}", "experiment=racing", "algo.learning_starts=50", "n_envs=2"])
    entry = ALGOS.get(spec.algo.type).factory(spec.algo.params)
    env = RaceVecEnv(spec, spec.n_envs, seed=0)
    model = make_model(spec, entry, env, total_steps=400)
    model.learn(300)
    assert model.num_timesteps >= 300 and model.replay_buffer.size() > 100  # type: ignore[attr-defined]
    obs = env.reset()
    action, _ = model.predict(obs, deterministic=True)
    model.save(tmp_path / "m.zip")
    again = load_model(entry, tmp_path / "m.zip", None, "cpu")
    np.testing.assert_allclose(again.predict(obs, deterministic=True)[0], action, rtol=1e-6)
