"""action=residual: the policy corrects the LQR baseline's command by a bounded amount."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from racekit.core.config import load_spec
from racekit.envs import RaceCore
from racekit.envs.start_plan import start_plan_for
from racekit.laptime.drivers.replay import replay_plan, standing_driver
from racekit.laptime.limit import solve_limit
from racekit.run.evaluation import lap_env, run_episodes

RESIDUAL = ["experiment=racing", "action=residual"]


def test_a_zero_correction_drives_the_baselines_lap() -> None:
    # The baseline as `racekit evaluate controller=baseline` drives it (drive_baseline): action=direct, 5 Hz.
    direct = load_spec(["experiment=racing"])
    env = lap_env(direct)
    entry = solve_limit(env.core.track, direct.vehicle, check_mesh=False)
    plan, _ = replay_plan(env.core.track, direct.vehicle, entry)
    assert plan is not None
    baseline = run_episodes(direct, standing_driver(env, entry, plan), 1, env=env)[0]
    spec = load_spec(RESIDUAL)
    residual = run_episodes(spec, lambda obs: np.zeros(2, dtype=np.float32), 1, track=env.core.track)[0]
    assert baseline["lap_time_s"] is not None and 29.0 < baseline["lap_time_s"] < 30.5  # 1.01 of T_ref 29.25 s
    assert residual["lap_time_s"] == pytest.approx(baseline["lap_time_s"], abs=1e-6)
    np.testing.assert_allclose(
        np.asarray(residual["trajectory"])[:, 2:6], np.asarray(baseline["trajectory"])[:, 2:6], atol=1e-6
    )


def test_a_correction_moves_the_command_by_its_scale_and_plan_starts_are_tracked() -> None:
    spec = load_spec([*RESIDUAL, "action.scale_throttle=0.25", "action.scale_steer=0.05"])
    core = RaceCore(spec, n=8, seed=3)
    core.set_start_plan(start_plan_for(spec, core.track))
    rs = spec.curriculum.random_start
    # On the plan's points without the curriculum's jitter (up to 0.5 m, which starts some cars past the road's edge
    # on T_ref's line, 2 % of the width from it).
    exact = {"standing_share": 0.0, "lateral_m": 0.0, "heading_deg": 0.0}
    core.set_stage(1.0, random_start=rs.model_copy(update=exact))
    obs = core.reset()
    assert obs.shape == (8, core.observation_space.shape[0]) and core.observation_space.shape[0] == 41
    assert np.abs(core.backend.state.vx).min() > 5.0  # all on the plan, at speed, around the lap
    command = obs[:, -2:].astype(np.float64)
    a = np.random.default_rng(0).uniform(-1.0, 1.0, (8, 2))
    controls, _ = core.action_map.controls(a)
    pedal = np.clip(command[:, 0] + 0.25 * a[:, 0], -1.0, 1.0)
    np.testing.assert_allclose(controls.throttle - controls.brake, pedal, atol=1e-12)
    steer = np.clip(command[:, 1] + 0.05 * a[:, 1], -1.0, 1.0) * spec.vehicle.max_steer_rad
    np.testing.assert_allclose(controls.steer, steer, atol=1e-12)
    # With no correction the baseline drives the cars on from wherever they started. Plan starts put a car on
    # T_ref's line (0.24 m from the edge in the oval's bends) with no yaw rate or steering yet: two of these eight
    # leave the road in the first step whatever they command (action=direct with the same command does the same),
    # and the LQR, linearised along its own plan 8 % of the width from the edges, loses two more on the way back.
    start = core.snap.distance.copy()
    alive = np.ones(8, dtype=bool)
    for _ in range(41):  # 8 s at 5 Hz
        alive &= ~core.step(np.zeros((8, 2))).terminated
    assert alive.sum() >= 4
    # ...and those that stay on drive on at speed: over 15 m/s on average (the plan's slowest apex is 21.5 m/s).
    assert (core.snap.distance - start)[alive].min() > 8.0 * 15.0


@pytest.mark.slow
def test_a_tiny_residual_training_runs(tmp_path: Path) -> None:
    from racekit.run.runner import train

    spec = load_spec([
        "experiment=racing_residual", "n_envs=16", "budget.steps=2048", "algo.n_steps=64", "algo.batch_size=512",
        "eval.select_every_steps=null", "log.progress_bar=false",
    ])  # fmt: skip
    summary = train(spec, tmp_path)
    assert summary["train"]["steps"] >= 2048
    # Barely trained, the correction is small beside the baseline: it still laps, near the baseline's 1.01.
    assert summary["completion"] == 1.0 and summary["ratio"] < 1.3, summary
