"""The BeamNG.tech backend: the thesis's own simulator, driven through beamngpy.

Only :class:`BeamNGParams` is imported eagerly; beamngpy (an optional extra, ``racekit[beamng]``) loads when a
BeamNG car is built, so ``racekit list`` and ``gymnasium.make`` never import it.
"""

from racekit.backends.beamng.params import BeamNGParams

__all__ = ["BeamNGParams"]
