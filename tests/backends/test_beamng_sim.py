"""The BeamNG.tech backend against the real simulator: gymnasium's and SB3's env checkers, a few hundred steps
whose state follows the controls (throttle speeds the car up, racekit-left steering turns it left, a reset puts
it where it was asked to in gear 2), and a tiny `racekit train backend=beamng`.

Runs only where ``BNG_HOME`` points at a BeamNG.tech install (and beamngpy is installed); elsewhere every test here
is skipped with that reason. These tests have not been run on the project's machines, which have no BeamNG.tech.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest

BNG_HOME = os.environ.get("BNG_HOME", "")
pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(
        not BNG_HOME or not Path(BNG_HOME).is_dir(),
        reason="BeamNG.tech not installed here: set BNG_HOME to a BeamNG.tech install to run these (docs/beamng.md)",
    ),
]
pytest.importorskip("beamngpy", reason="beamngpy is not installed: pip install 'racekit[beamng]'")

from gymnasium.utils.env_checker import check_env as gym_check_env  # noqa: E402
from stable_baselines3.common.env_checker import check_env as sb3_check_env  # noqa: E402

from racekit.backends.base import Controls  # noqa: E402
from racekit.core.config import load_spec  # noqa: E402
from racekit.envs import RaceCore, RaceEnv  # noqa: E402
from tests.conftest import TINY, run_racekit  # noqa: E402

OVERRIDES = ["backend=beamng", "track=oval", "vehicle=etk800", f"backend.home={BNG_HOME}"]


def test_env_checkers_and_random_steps_on_beamng() -> None:
    env = RaceEnv(overrides=OVERRIDES, seed=0)
    gym_check_env(env, skip_render_check=True)
    sb3_check_env(env, warn=False)
    env.action_space.seed(0)
    obs, _ = env.reset(seed=0)
    for _ in range(300):
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs) and np.isfinite(reward)
        if terminated or truncated:
            obs, _ = env.reset()


def test_the_car_follows_the_controls_and_resets_in_gear_2() -> None:
    core = RaceCore(load_spec(OVERRIDES), n=1, seed=0)
    sim, track = core.backend, core.track
    x0, y0 = track.centre[0]
    yaw0 = float(track.heading[0])
    sim.place(np.array([0]), np.array([x0]), np.array([y0]), np.array([yaw0]), np.zeros(1))
    st = sim.state
    assert math.hypot(st.x[0] - x0, st.y[0] - y0) < 1.0
    assert abs(math.remainder(st.yaw[0] - yaw0, math.tau)) < 0.05  # the spawn rotation's convention holds
    assert st.gear[0] == 2 and st.damage[0] < 1.0
    full = Controls(throttle=np.ones(1), brake=np.zeros(1), steer=np.zeros(1))
    for _ in range(25):  # 5 s at 5 Hz
        sim.advance(full, 0.2)
    assert sim.state.vx[0] > 10.0
    left = Controls(throttle=np.full(1, 0.3), brake=np.zeros(1), steer=np.full(1, 0.5 * sim.vehicle.max_steer_rad))
    yaw_before = float(sim.state.yaw[0])
    for _ in range(5):
        sim.advance(left, 0.2)
    assert sim.state.yaw_rate[0] > 0.05  # racekit's left is BeamNG's left
    assert math.remainder(sim.state.yaw[0] - yaw_before, math.tau) > 0.1
    assert sim.state.steer[0] > 0.0
    sim.close()


def test_tiny_training_on_beamng(tmp_path: Path) -> None:
    run = tmp_path / "run"
    result = run_racekit(
        "train", *OVERRIDES, *TINY, f"hydra.run.dir={run}", cwd=tmp_path, env={"RACEKIT_LIMIT": "off"}, timeout=1800
    )
    assert result.returncode == 0, result.stderr[-2000:]
    summary = json.loads((run / "eval" / "summary.json").read_text())
    assert summary["backend"] == "beamng" and summary["episodes"] == 1
