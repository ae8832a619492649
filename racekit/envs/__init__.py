"""Environments: the batched core, the gymnasium env (a batch of one) and the SB3 VecEnv (a batch of N)."""

from racekit.envs.core import RaceCore, StepResult, build_track
from racekit.envs.race_env import RaceEnv
from racekit.envs.vec_env import RaceVecEnv

__all__ = ["RaceCore", "RaceEnv", "RaceVecEnv", "StepResult", "build_track"]
