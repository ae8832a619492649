"""Action spaces: how a policy's action becomes throttle, brake and steering commands for the backend."""

from racekit.actions.maps import ACTIONS, ActionMap

__all__ = ["ACTIONS", "ActionMap"]
