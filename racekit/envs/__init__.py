"""Environments: the batched core, the gymnasium env (a batch of one) and the SB3 VecEnv (a batch of N)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from racekit.envs.core import RaceCore, StepResult, build_track
from racekit.envs.race_env import RaceEnv

if TYPE_CHECKING:
    from racekit.envs.vec_env import RaceVecEnv

__all__ = ["RaceCore", "RaceEnv", "RaceVecEnv", "StepResult", "build_track"]


def __getattr__(name: str) -> Any:
    # RaceVecEnv subclasses SB3's VecEnv: imported on first use, so the gymnasium env loads neither SB3 nor torch.
    if name == "RaceVecEnv":
        from racekit.envs.vec_env import RaceVecEnv

        return RaceVecEnv
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
