"""Where things go in BeamNG's world: road nodes from a track, spawn poses, and BeamNG's frame conventions.

Pure numpy, no beamngpy: the scenario (:mod:`racekit.backends.beamng.scenario`) and the state mapping
(:mod:`racekit.backends.beamng.mapping`) read these.

BeamNG's world is z-up with x and y as racekit's track frame (plus ``origin``). A BeamNG vehicle's body points
along its local -y axis, so a car heading ``yaw`` (CCW from +x, racekit's convention) is turned by
``yaw + pi/2`` about z.
"""

from __future__ import annotations

import math

import numpy as np

from racekit.tracks import Track

# The turn from a BeamNG vehicle's rest orientation (nose along -y) to nose along +x, rad.
MODEL_YAW_OFFSET = math.pi / 2
# A BeamNG vehicle's forward axis in its own frame.
MODEL_FORWARD = np.array([0.0, -1.0, 0.0])


def road_nodes(track: Track, z_shift: float = 0.0) -> np.ndarray:
    """``(K, 4)`` rows ``x, y, z, width`` of a BeamNG road covering the track, in the track frame.

    A BeamNG road node is centred on its point; racekit's widths may differ left and right, so each node sits
    midway between the track's left and right edge points and is as wide as the distance between them: the road's
    edges are the track's edges.

    Args:
        track: the track.
        z_shift: added to the elevation (lifts a mesh road above a level's ground), m.
    """
    mid = 0.5 * (track.left_edge + track.right_edge)
    width = np.linalg.norm(track.left_edge - track.right_edge, axis=1)
    return np.column_stack([mid, track.z + z_shift, width])


def road_z_shift(track: Track, road: str) -> float:
    """How far a mesh road is lifted so that its lowest point is on the level's ground (z = 0), m; 0 otherwise."""
    return float(-track.z.min()) if road == "mesh" else 0.0


def yaw_quaternion(yaw: float, pitch: float = 0.0) -> tuple[float, float, float, float]:
    """BeamNG's ``(x, y, z, w)`` rotation of a vehicle heading ``yaw`` (racekit's convention), nose up ``pitch``.

    Args:
        yaw: heading, rad CCW from +x.
        pitch: nose-up angle, rad (the road's grade), about the car's own lateral axis.
    """
    # At rest the model's nose is -y and its left +x; a positive turn about the left axis dips the nose, so nose up
    # is a turn by -pitch about the model's x, then the heading about world z.
    half_yaw, half_pitch = 0.5 * (yaw + MODEL_YAW_OFFSET), -0.5 * pitch
    cz, sz, cx, sx = math.cos(half_yaw), math.sin(half_yaw), math.cos(half_pitch), math.sin(half_pitch)
    # q = q_z(yaw') * q_x(pitch'), Hamilton product, (x, y, z, w) order.
    return (cz * sx, sz * sx, sz * cx, cz * cx)


def rotate(q: tuple[float, float, float, float], v: np.ndarray) -> np.ndarray:
    """The vector ``v`` rotated by the unit quaternion ``q`` = ``(x, y, z, w)``."""
    x, y, z, w = q
    u = np.array([x, y, z])
    return 2.0 * np.dot(u, v) * u + (w * w - np.dot(u, u)) * v + 2.0 * w * np.cross(u, v)


def spawn_pose(
    track: Track, x: float, y: float, yaw: float, origin: tuple[float, float, float], z_shift: float, lift: float
) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
    """BeamNG position and rotation of a car put at ``(x, y)`` heading ``yaw`` on the track.

    Args:
        track: the track (its elevation and grade at the nearest centre-line point).
        x, y: position in the track frame, m.
        yaw: heading, rad.
        origin: the track frame's origin in the level, m.
        z_shift: the road's lift (:func:`road_z_shift`), m.
        lift: height above the road the car is dropped from, m.
    """
    s = track.project(np.array([[x, y]])).s
    z = float(track.elevation_at(s)[0]) + z_shift + lift
    pitch = float(track.grade_at(s)[0])
    pos = (float(x + origin[0]), float(y + origin[1]), float(z + origin[2]))
    return pos, yaw_quaternion(yaw, pitch)
