"""Errors racekit raises for user mistakes.

Every error a user can cause with a config, a track file, a reward function or a checkpoint is a
:class:`RacekitError`. The CLI turns it into a one-paragraph message and exit code 2; anything else is a bug
and keeps its traceback.
"""

from __future__ import annotations


class RacekitError(Exception):
    """A user mistake: bad config, bad file, bad checkpoint. The CLI exits with code 2."""

    exit_code = 2


class ConfigError(RacekitError):
    """The composed config is invalid: an unknown key, a wrong type, an out-of-range value."""


class TrackError(RacekitError):
    """A track file or track parameters cannot make a valid track."""


class CheckpointError(RacekitError):
    """A checkpoint or run directory cannot be used to resume or evaluate."""


class PluginError(RacekitError):
    """A plugin failed to load or registered something invalid."""


class ActionError(RacekitError):
    """An action handed to the env is not a finite number (NaN or infinite): the message names the car and its
    action. A policy that outputs NaN has diverged; stepping on would fill the rollout with NaN."""
