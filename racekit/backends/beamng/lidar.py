"""BeamNG's own LiDAR as racekit's LiDAR observation (``observation.lidar.source=backend`` on ``backend=beamng``).

BeamNG's ``Lidar`` sensor returns a point cloud of everything its beams hit in the level (the road's barriers, other
cars, the scenery), in world coordinates. racekit's LiDAR is a planar fan: one distance per ray, evenly spread over
the field of view around the car's heading. :func:`lidar_arguments` asks BeamNG for a flat fan at the sensor's
height (a few vertical beams over a narrow angle), and :func:`rays_from_point_cloud` bins the returns by bearing:
each ray reads the nearest horizontal distance of the points within half a ray spacing of it and within
``slice_m`` of the sensor's height, or the range where nothing came back.

Pure numpy, no beamngpy: the backend (:mod:`racekit.backends.beamng.backend`) creates the sensors and polls them.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from racekit.backends.beamng.geometry import MODEL_FORWARD

# The sensor on the roof centre, as the thesis's LiDAR was mounted: height above the car's reference point, m.
MOUNT_HEIGHT_M = 1.7
# Vertical beams and the angle they span, degrees: a fan flat enough to read as one plane, with a beam above and
# below the horizontal so a barrier's top or a low kerb still returns.
VERTICAL_BEAMS, VERTICAL_ANGLE_DEG = 3, 2.0


def lidar_arguments(fov_deg: float, range_m: float, rays: int, action_hz: float) -> dict[str, Any]:
    """Keyword arguments of beamngpy's ``Lidar`` (1.36) for a fan that covers racekit's rays.

    Args:
        fov_deg: racekit's field of view, degrees (360: all round).
        range_m: racekit's range, m (BeamNG's ``max_distance``).
        rays: racekit's ray count; BeamNG's horizontal density is set so at least 4 returns fall in each ray's bin.
        action_hz: the env's action rate; the sensor updates at least as often.
    """
    return {
        "pos": (0.0, 0.0, MOUNT_HEIGHT_M),
        "dir": tuple(float(v) for v in MODEL_FORWARD),
        "up": (0.0, 0.0, 1.0),
        "vertical_resolution": VERTICAL_BEAMS,
        "vertical_angle": VERTICAL_ANGLE_DEG,
        "horizontal_angle": float(min(fov_deg, 360.0)),
        "is_360_mode": fov_deg >= 360.0,
        "max_distance": float(range_m),
        "density": float(max(10, 4 * rays)),
        "frequency": float(max(20.0, action_hz)),
        "requested_update_time": float(min(0.05, 1.0 / action_hz)),
        "is_using_shared_memory": False,  # the socket: shared memory needs BeamNG on the same machine
        "is_visualised": False,
        "is_dir_world_space": False,  # pos and dir in the car's frame: the fan turns with the car
    }


def rays_from_point_cloud(
    points: np.ndarray,
    sensor: tuple[float, float, float],
    yaw: float,
    angles: np.ndarray,
    range_m: float,
    slice_m: float = 0.5,
) -> np.ndarray:
    """One distance per ray from a point cloud: the nearest horizontal distance of the returns in each ray's bin.

    Args:
        points: ``(M, 3)`` returns in the track frame (BeamNG's world less the backend's ``origin``), m.
        sensor: the sensor's position in the same frame, m.
        yaw: the car's heading, rad CCW from +x.
        angles: ``(R,)`` ray bearings relative to the heading, rad, evenly spread and increasing.
        range_m: what a ray with no return reads, m.
        slice_m: returns farther than this above or below the sensor's height are ignored (the ground, a bridge
            overhead), m.
    """
    out = np.full(angles.shape, float(range_m))
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if points.size == 0:
        return out
    dx, dy, dz = (points[:, k] - sensor[k] for k in range(3))
    keep = np.abs(dz) <= slice_m
    dist = np.hypot(dx[keep], dy[keep])
    bearing = (np.arctan2(dy[keep], dx[keep]) - yaw + math.pi) % (2.0 * math.pi) - math.pi
    if angles.size == 1:
        index = np.zeros(bearing.shape, dtype=np.int64)
        inside = np.abs(bearing - angles[0]) <= math.radians(0.5)
    else:
        spacing = float(angles[1] - angles[0])
        index = np.rint((bearing - angles[0]) / spacing).astype(np.int64)
        full_circle = spacing * angles.size >= 2.0 * math.pi - 1e-9
        if full_circle:
            index %= angles.size
        inside = (index >= 0) & (index < angles.size)
    inside &= dist <= range_m
    np.minimum.at(out, index[inside], dist[inside])
    return out
