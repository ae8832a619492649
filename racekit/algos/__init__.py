"""Algorithms: stable-baselines3 SAC (default), PPO and TD3 with their hyperparameters."""

from racekit.algos.sb3 import ALGOS, AlgoEntry

__all__ = ["ALGOS", "AlgoEntry"]
