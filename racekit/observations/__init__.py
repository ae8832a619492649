"""Observation components: each gives its Box bounds and a batched function of the step context."""

from racekit.observations.components import OBSERVATIONS, ObservationComponent

__all__ = ["OBSERVATIONS", "ObservationComponent"]
