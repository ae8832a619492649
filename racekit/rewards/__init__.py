"""Reward terms: batched functions of the step context, summed with weights."""

from racekit.rewards.terms import REWARDS, RewardTerm, TermParams

__all__ = ["REWARDS", "RewardTerm", "TermParams"]
