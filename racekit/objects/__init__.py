"""Objects on the track: static obstacles and bot cars, per car, as AWS DeepRacer's simulator places and moves them.

:class:`ObjectWorld` holds them (built by the env from the ``objects`` config section); the simple2d backend tests
each car's footprint against them in its integration loop, the LiDAR sees them, the ``collision`` termination ends
an episode on contact, and the DeepRacer plugin's ``params`` measure them.
"""

from racekit.objects.collide import OBJ_COLUMNS, contacts, corners, first_contact
from racekit.objects.lanes import Lanes, Ring
from racekit.objects.world import BOT, BOT_HALF, BOX_HALF, OBSTACLE, VISUAL_SIZE, ObjectWorld

__all__ = [
    "BOT",
    "BOT_HALF",
    "BOX_HALF",
    "OBJ_COLUMNS",
    "OBSTACLE",
    "VISUAL_SIZE",
    "Lanes",
    "ObjectWorld",
    "Ring",
    "contacts",
    "corners",
    "first_contact",
]
