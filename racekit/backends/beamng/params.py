"""Parameters of the BeamNG.tech backend (importable without beamngpy, for config validation and ``racekit list``)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from racekit.core.registry import Params


class BeamNGParams(Params):
    """Parameters of the BeamNG.tech backend.

    Args:
        host: where a running BeamNG.tech listens (``BeamNG.tech.exe -tcom -tport PORT``).
        port: its port (BeamNG.tech's default is 25252).
        home: the BeamNG.tech install folder to launch when nothing listens at ``host:port``; None reads
            ``BNG_HOME``; neither: connect only.
        user: BeamNG.tech's user folder (``-userpath``), None for the install's default.
        launch: start BeamNG.tech from ``home`` when nothing listens (False: connect only).
        headless: launch without a window (``-headless``; BeamNG.tech 0.32+).
        timeout_s: the most any one call to the simulator (a step, a sensor poll, a teleport) may take, s; past it
            the run stops with a message, it never hangs.
        launch_timeout_s: the most launching BeamNG.tech, loading the level and the scenario may take, s.
        steps_per_second: deterministic mode's step rate, Hz: one step is ``1 / steps_per_second`` of simulated
            time (BeamNG's physics runs at 2 kHz inside it); an action period must be a whole number of steps
            (100: 5, 10, 20, 25 and 50 Hz actions and the 40 ms of the envelope identification).
        level: the level the scenario is built on; ``smallgrid`` is BeamNG's empty flat plane.
        road: how the track becomes a road: ``auto`` (a decal road on a flat track, a mesh road where it has
            elevation), ``decal`` (a DecalRoad on the level's ground), ``mesh`` (a MeshRoad with its own collision
            surface at the track's elevation) or ``level`` (none: the track is a file of the level's own road,
            e.g. the West Coast USA circuit's waypoints, in the level's coordinates).
        material: the DecalRoad's material (must exist in the level).
        mesh_material: the MeshRoad's top material.
        road_depth_m: the MeshRoad's thickness, m.
        origin: where the track's (0, 0, 0) lies in the level, m (0 on smallgrid; a level's own road: 0, the
            track file is in the level's coordinates).
        shift_mode: BeamNG's gearbox mode (the thesis: ``realistic_automatic``).
        start_gear: the gear engaged at every reset (the thesis: 2).
        safe_spawn: let BeamNG put a spawned or teleported car on the ground under the pose asked for (it may move
            it a little where the pose would collide); False: exactly at the pose, ``spawn_lift_m`` above the road.
        spawn_lift_m: with ``safe_spawn`` off, the drop height above the road, m.
        settle_steps: steps simulated after a teleport, with the brake held, before the car is handed over (the
            soft body settles on its springs).
    """

    host: str = "localhost"
    port: int = Field(25252, ge=1, le=65535)
    home: str | None = None
    user: str | None = None
    launch: bool = True
    headless: bool = False
    timeout_s: float = Field(30.0, gt=0.0)
    launch_timeout_s: float = Field(300.0, gt=0.0)
    steps_per_second: int = Field(100, ge=10, le=2000)
    level: str = "smallgrid"
    road: Literal["auto", "decal", "mesh", "level"] = "auto"
    material: str = "track_editor_C_center"
    mesh_material: str = "track_editor_A_center"
    road_depth_m: float = Field(2.0, gt=0.0)
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    shift_mode: Literal["realistic_automatic", "arcade", "realistic_manual_auto_clutch", "realistic_manual"] = (
        "realistic_automatic"
    )
    start_gear: int = Field(2, ge=1, le=20)
    safe_spawn: bool = True
    spawn_lift_m: float = Field(0.5, ge=0.0)
    settle_steps: int = Field(30, ge=0, le=1000)
