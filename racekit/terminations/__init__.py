"""Terminations: batched episode-end conditions, each with its kind and penalty."""

from racekit.terminations.terms import TERMINATIONS, Termination

__all__ = ["TERMINATIONS", "Termination"]
