"""Demonstrations for ``demo=baseline``: the classical baseline's laps, driven in the training spec's own env.

The baseline is the LQR tracker on the limit's replay plan (:mod:`racekit.laptime.drivers.replay`), which laps at
about 1.01 of ``T_ref`` at the agents' 5 Hz as well as at 50 Hz. It drives ``demo.laps`` laps from rest (the
evaluation's start: the launch, then the standing plan) and ``demo.flying_laps`` flying laps from the plan's own
state at the start line, in an env built from the training spec, so every transition has the agent's observation,
action space, action rate and reward. With ``demo.random_laps`` it also drives episodes from the training's own random
starts, so the demonstrations cover the states beside the line that the agent meets, and the baseline's way back.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from racekit.core.errors import ConfigError
from racekit.core.spec import ExperimentSpec
from racekit.envs import RaceEnv
from racekit.laptime import cache
from racekit.laptime.drivers.lqr import LqrTracker
from racekit.laptime.drivers.replay import place_on_plan, replay_plan, standing_driver
from racekit.laptime.limit import solve_limit
from racekit.run.demo_hook import Demonstrations, register_demos
from racekit.run.evaluation import Policy, lap_env
from racekit.tracks import Track


def _drive(
    env: RaceEnv, expert: Policy, obs: np.ndarray, rows: list[tuple[Any, ...]], driver: Policy | None = None
) -> float | None:
    """One episode from ``obs``, each transition appended to ``rows`` with ``expert``'s action; ``driver`` (if
    given) chooses the actions taken. The lap time, None where not completed."""
    while True:
        label = np.asarray(expert(obs), dtype=np.float32)  # first: the tracker localises itself on this state
        action = label if driver is None else np.asarray(driver(obs), dtype=np.float32)
        next_obs, reward, terminated, truncated, info = env.step(action)
        ended = np.bool_(terminated or truncated)
        rows.append((obs, label, np.float64(reward), next_obs, np.bool_(terminated), ended))
        obs = next_obs
        if terminated or truncated:
            lap = info.get("lap_time")
            return float(lap) if lap is not None and np.isfinite(lap) else None


def baseline_demonstrations(spec: ExperimentSpec, track: Track, driver: Policy | None = None) -> Demonstrations:
    """``spec.demo``'s laps of the baseline on ``track`` (the replay plan is solved once and cached); with
    ``driver``, its episodes driven by ``driver`` and labelled by the baseline (:func:`demonstrations_for`)."""
    if spec.action.type != "throttle_steer":
        raise ConfigError(
            f"demo=baseline: the baseline commands a steering angle, so the agent's action space must be "
            f"action=direct (got action={spec.action.type})"
        )
    if spec.backend.type != "simple2d":
        raise ConfigError(f"demo=baseline: the replay plan is simple2d's model (got backend={spec.backend.type})")
    entry = solve_limit(track, spec.vehicle, check_mesh=False)
    kept = (entry.get("replay_plan"), entry.get("standing_plan"))
    plan, stats = replay_plan(track, spec.vehicle, entry)
    if plan is None:
        raise ConfigError(f"demo=baseline: no replay plan for {spec.vehicle.name} on {track.name} ({stats})")
    rows: list[tuple[Any, ...]] = []
    laps: list[float] = []
    env = lap_env(spec, track=track)
    for _ in range(spec.demo.laps):
        launcher = standing_driver(env, entry, plan)  # resets the env at the start line, at rest
        obs, _ = env.reset(seed=spec.seed)
        launcher.reset()
        lap = _drive(env, launcher, obs, rows, driver)
        laps += [lap] if lap is not None else []
    for _ in range(spec.demo.flying_laps):
        tracker = LqrTracker(env, plan)
        env.reset(seed=spec.seed)
        place_on_plan(env, plan)
        tracker.reset()
        obs = env.core.observe()[0]  # the placed car's observation
        lap = _drive(env, tracker, obs, rows, driver)
        laps += [lap] if lap is not None else []
    if spec.demo.random_laps:
        # The training's own starts (on the limit's plan, off its line and speed), never the standing ones: the
        # tracker launches only through the standing plan, and the laps from rest above are those.
        starts = spec.curriculum.random_start.model_copy(update={"standing_share": 0.0})
        env.core.set_stage(1.0, random_start=starts)
        tracker = LqrTracker(env, plan)
        for episode in range(spec.demo.random_laps):
            obs, _ = env.reset(seed=spec.seed + 1 + episode)
            tracker.reset()
            _drive(env, tracker, obs, rows, driver)  # a lap from anywhere is not a lap time
    if (entry.get("replay_plan"), entry.get("standing_plan")) != kept:
        # Solved here (the replay plan, and the standing plan at the first lap from rest: ~30 CPU s on the oval):
        # kept in the limit's cache entry for the next run, as the baseline and the residual action keep theirs.
        cache.store(entry["key"], entry)
    obs_, actions, rewards, next_obs, dones, ends = (np.stack(column) for column in zip(*rows, strict=True))
    return Demonstrations(
        observations=obs_.astype(np.float32), actions=actions.astype(np.float32), rewards=rewards.astype(np.float64),
        next_observations=next_obs.astype(np.float32), dones=dones.astype(bool), laps=tuple(laps),
        ends=ends.astype(bool),
    )  # fmt: skip


register_demos(baseline_demonstrations)
