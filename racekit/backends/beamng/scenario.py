"""A BeamNG scenario from a racekit track and vehicle: the road, N cars of the vehicle's BeamNG model, and their
sensors, as beamngpy objects (built without a connection; :func:`build` touches no simulator).

The road (``backend.road``): on a flat track a DecalRoad (looped, over the level's ground, which carries the
cars); where the track has elevation a MeshRoad, its own collision surface, lifted so its lowest point is on the
ground (:func:`~racekit.backends.beamng.geometry.road_z_shift`) and closed by repeating its first node; with
``level`` none, the track being a file of the level's own road. Either way the road's edges are the track's
(:func:`~racekit.backends.beamng.geometry.road_nodes`).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np

from racekit.backends.beamng.connection import BeamNGError
from racekit.backends.beamng.geometry import road_nodes, road_z_shift, spawn_pose
from racekit.backends.beamng.params import BeamNGParams
from racekit.tracks import Track
from racekit.vehicles.params import VehicleParams

# Sensor names on every car (State is attached by beamngpy itself as "state").
ELECTRICS, DAMAGE = "electrics", "damage"


@dataclass
class Built:
    """A scenario ready to make and load.

    Args:
        scenario: the beamngpy ``Scenario``.
        vehicles: its ``Vehicle`` objects, car ``i`` first.
        road: the road kind used (``decal``, ``mesh`` or ``level``).
        z_shift: the road's lift above the track's elevation, m.
        model: the BeamNG model driven.
    """

    scenario: Any
    vehicles: list[Any]
    road: str
    z_shift: float
    model: str


def model_of(vehicle: VehicleParams) -> tuple[str, str | None]:
    """The BeamNG model and part configuration the racekit vehicle drives as, or a :class:`BeamNGError` saying
    which key to set."""
    if not vehicle.beamng_model:
        raise BeamNGError(
            f"vehicle {vehicle.name} has no BeamNG model: set beamng_model in its file "
            f"(racekit/conf/vehicle/{vehicle.name}.yaml) or vehicle.beamng_model=MODEL; the thesis's cars have one "
            "(etk800, legran, bastion, h_series, t_series, dt40l, k_series)"
        )
    return vehicle.beamng_model, vehicle.beamng_config


def road_kind(params: BeamNGParams, track: Track) -> str:
    """``decal``, ``mesh`` or ``level``: ``backend.road`` with ``auto`` resolved by the track's elevation."""
    if params.road == "auto":
        return "mesh" if track.has_elevation else "decal"
    return params.road


def start_poses(track: Track, vehicle: VehicleParams, n: int) -> np.ndarray:
    """``(n, 3)`` rows ``x, y, yaw``: the cars on the centre line one car length and 3 m apart, backwards from the
    start (spawning them on top of each other would wreck them before the first reset moves them)."""
    gap = vehicle.length_m + 3.0
    s = np.mod(-gap * np.arange(n), track.length)
    xy = track.point_at(s)
    return np.column_stack([xy, track.heading_at(s)])


def build(bngpy: ModuleType, params: BeamNGParams, track: Track, vehicle: VehicleParams, n: int, name: str) -> Built:
    """The scenario of ``n`` cars of ``vehicle`` on ``track``.

    Args:
        bngpy: the beamngpy module.
        params: the backend's parameters.
        track: the track.
        vehicle: the car.
        n: number of cars.
        name: the scenario's name (unique per backend: several may share one simulator).
    """
    model, config = model_of(vehicle)
    scenario = bngpy.Scenario(params.level, name, description=f"racekit: {n} x {vehicle.name} on {track.name}")
    kind = road_kind(params, track)
    z_shift = road_z_shift(track, kind)
    ox, oy, oz = params.origin
    nodes = road_nodes(track, z_shift) + np.array([ox, oy, oz, 0.0])
    rows = [tuple(float(v) for v in row) for row in nodes]
    if kind == "decal":
        road = bngpy.Road(params.material, rid=f"{name}_road", interpolate=True, looped=True)
        road.add_nodes(*rows)
        scenario.add_road(road)
    elif kind == "mesh":
        road = bngpy.MeshRoad(params.mesh_material, rid=f"{name}_road", default_depth=params.road_depth_m)
        road.add_nodes(*rows, rows[0])  # a MeshRoad has no loop flag: the first node again closes it
        scenario.add_mesh_road(road)
    electrics, damage = bngpy.sensors.Electrics, bngpy.sensors.Damage
    vehicles = []
    for i, (x, y, yaw) in enumerate(start_poses(track, vehicle, n)):
        car = bngpy.Vehicle(f"racekit_{i}", model=model, part_config=config, license=f"RACEKIT {i}")
        car.sensors.attach(ELECTRICS, electrics())
        car.sensors.attach(DAMAGE, damage())
        pos, rot = spawn_pose(track, float(x), float(y), float(yaw), params.origin, z_shift, params.spawn_lift_m)
        scenario.add_vehicle(car, pos=pos, rot_quat=rot, safe_spawn=params.safe_spawn)
        vehicles.append(car)
    return Built(scenario, vehicles, kind, z_shift, model)
