"""BeamNG's own LiDAR read as racekit's rays (racekit.backends.beamng.lidar), on point clouds whose distances are
known: a ring of returns, a wall ahead, returns off the height slice; and the source refused where a backend has
no sensor of its own."""

from __future__ import annotations

import math

import numpy as np
import pytest

from racekit.backends.beamng.geometry import MODEL_FORWARD
from racekit.backends.beamng.lidar import MOUNT_HEIGHT_M, lidar_arguments, rays_from_point_cloud
from racekit.core.config import load_spec
from racekit.core.errors import ConfigError
from racekit.envs import RaceCore

SENSOR = (3.0, -2.0, 1.7)


def _fan(rays: int, fov_deg: float) -> np.ndarray:
    half = math.radians(fov_deg) / 2.0
    return np.linspace(-half, half, rays, endpoint=fov_deg < 360.0)


def test_a_ring_of_returns_reads_its_radius_on_every_ray() -> None:
    bearings = np.linspace(0.0, 2.0 * math.pi, 7200, endpoint=False)
    ring = np.column_stack([SENSOR[0] + 12.0 * np.cos(bearings), SENSOR[1] + 12.0 * np.sin(bearings),
                            np.full(bearings.size, SENSOR[2])])  # fmt: skip
    for fov in (270.0, 360.0):
        dist = rays_from_point_cloud(ring, SENSOR, 0.7, _fan(31, fov), range_m=100.0)
        np.testing.assert_allclose(dist, 12.0, atol=1e-9)


def test_a_wall_ahead_reads_its_distance_over_the_cosine() -> None:
    """A wall 8 m ahead of a car heading +y: the ray at bearing b reads 8 / cos(b) where it meets the wall."""
    yaw = math.pi / 2
    along = np.linspace(-40.0, 40.0, 160_001)  # 0.5 mm apart: the nearest return in a bin is the ray's own
    wall = np.column_stack([SENSOR[0] + along, np.full(along.size, SENSOR[1] + 8.0), np.full(along.size, 1.9)])
    angles = _fan(9, 120.0)
    dist = rays_from_point_cloud(wall, SENSOR, yaw, angles, range_m=200.0)
    # The nearest point of a bin +-7.5 deg around a ray is the one nearest the wall's normal.
    spacing = angles[1] - angles[0]
    nearest = np.maximum(np.abs(angles) - spacing / 2.0, 0.0)
    # Returns 0.5 mm apart: the one nearest a bin edge is within 0.5 mm x sin(b) of it (a relative 3e-5 at 13 m).
    np.testing.assert_allclose(dist, 8.0 / np.cos(nearest), rtol=5e-5)


def test_returns_off_the_slice_behind_the_fan_or_past_the_range_read_the_range() -> None:
    ahead = np.array([[SENSOR[0] + 5.0, SENSOR[1], SENSOR[2] - 1.6],  # the ground under the beam
                      [SENSOR[0] + 6.0, SENSOR[1], SENSOR[2] + 3.0],  # a gantry overhead
                      [SENSOR[0] - 4.0, SENSOR[1], SENSOR[2]],  # behind a 180-degree fan
                      [SENSOR[0] + 90.0, SENSOR[1], SENSOR[2]]])  # fmt: skip  # past the range
    dist = rays_from_point_cloud(ahead, SENSOR, 0.0, _fan(5, 180.0), range_m=50.0)
    np.testing.assert_array_equal(dist, 50.0)
    assert rays_from_point_cloud(np.zeros((0, 3)), SENSOR, 0.0, _fan(5, 180.0), 50.0).tolist() == [50.0] * 5


def test_the_sensor_is_asked_for_a_flat_fan_on_the_roof_that_turns_with_the_car() -> None:
    args = lidar_arguments(270.0, 120.0, rays=31, action_hz=5.0)
    assert args["pos"] == (0.0, 0.0, MOUNT_HEIGHT_M) and args["dir"] == tuple(MODEL_FORWARD)
    assert args["horizontal_angle"] == 270.0 and not args["is_360_mode"] and args["max_distance"] == 120.0
    assert args["density"] >= 4 * 31 and args["vertical_resolution"] == 3 and args["vertical_angle"] <= 2.0
    assert args["requested_update_time"] <= 0.2 and not args["is_dir_world_space"]
    assert lidar_arguments(360.0, 50.0, 8, 50.0)["is_360_mode"]


def test_a_backend_without_a_lidar_of_its_own_is_refused_naming_the_key() -> None:
    spec = load_spec(["experiment=thesis_formulation", "observation.lidar.source=backend"])
    with pytest.raises(ConfigError, match=r"observation\.lidar\.source=backend: the Simple2DBackend backend has no"):
        RaceCore(spec, n=1)
