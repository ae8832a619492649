"""Helpers: a DeepRacer env composed from the plugin's options, and a way to put a car at an exact pose."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from racekit_deepracer import Session
from racekit_deepracer.params import StepParams

from racekit.components.context import snapshot
from racekit.core.config import load_spec
from racekit.core.spec import ExperimentSpec
from racekit.envs import RaceCore

ROUTES = Path(__file__).resolve().parents[3] / "racekit" / "tracks" / "data" / "deepracer"
DEEPRACER = ["experiment=deepracer"]  # the car, its observation, actions, reset rules, 15 Hz and PPO


def deepracer_spec(*overrides: str) -> ExperimentSpec:
    """The DeepRacer setup on reinvent2018 with the centre-line example reward, plus ``overrides``."""
    return load_spec([*DEEPRACER, "track=reinvent2018", "reward=deepracer_centerline", *overrides])


def route(name: str) -> np.ndarray:
    """A shipped DeepRacer route file, (N, 6)."""
    return np.load(ROUTES / f"{name}.npy")


def start_line_core(spec: ExperimentSpec, n: int = 1) -> RaceCore:
    """An env whose episodes start at the start line (evaluation), reset, and stepped once (the prepare step)."""
    core = RaceCore(spec, n=n, seed=0)
    core.set_stage(1.0, random_start=None)
    core.reset()
    core.step(np.zeros((n, 2)))
    return core


def params_at(
    core: RaceCore, x: np.ndarray, y: np.ndarray, yaw: np.ndarray, action: np.ndarray | None = None
) -> StepParams:
    """Put the cars at rest at (x, y, yaw) and step once: the step's params, measured before the action acts."""
    n = core.n
    core.backend.place(np.arange(n), np.asarray(x, float), np.asarray(y, float), np.asarray(yaw, float), np.zeros(n))
    core.snap = snapshot(core.track, core.backend.state, hint=None)
    core.step(np.zeros((n, 2)) if action is None else action)
    last = Session.of(core.world).last
    assert last is not None
    return last
