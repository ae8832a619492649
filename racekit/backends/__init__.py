"""Backends: simulators that step N cars at once behind one interface."""

from __future__ import annotations

from racekit.backends.base import Backend, CarState, Controls
from racekit.backends.beamng import BeamNGParams
from racekit.backends.pybullet import PybulletParams
from racekit.backends.simple2d import Simple2DBackend, Simple2DParams
from racekit.core.extras import require
from racekit.core.registry import Registry
from racekit.tracks import Track
from racekit.vehicles.params import VehicleParams

BACKENDS: Registry[Backend] = Registry("backend")


@BACKENDS.register("simple2d", Simple2DParams)
def simple2d(params: Simple2DParams, track: Track, vehicle: VehicleParams, n: int) -> Backend:
    """Built-in 2D dynamic single-track model (numba), N cars per call; the default."""
    return Simple2DBackend(params, track, vehicle, n)


@BACKENDS.register("pybullet", PybulletParams)
def pybullet(params: PybulletParams, track: Track, vehicle: VehicleParams, n: int) -> Backend:
    """pybullet 3D rigid-body physics (DIRECT mode): URDF cars, Coulomb tyre contacts, optional walls, elevation."""
    # pybullet's module (and its C extension) loads only when a pybullet car is built: simple2d runs never pay.
    require("pybullet", "pybullet", "backend=pybullet")  # missing: exit 2 naming the extra, not a traceback
    from racekit.backends.pybullet.backend import PybulletBackend

    return PybulletBackend(params, track, vehicle, n)


@BACKENDS.register("beamng", BeamNGParams)
def beamng(params: BeamNGParams, track: Track, vehicle: VehicleParams, n: int) -> Backend:
    """BeamNG.tech soft-body cars through beamngpy (optional extra racekit[beamng]; needs a BeamNG.tech install)."""
    # beamngpy (and its dependencies) load only when a BeamNG car is built: no other run imports it.
    from racekit.backends.beamng.backend import BeamNGBackend

    return BeamNGBackend(params, track, vehicle, n)


__all__ = [
    "BACKENDS",
    "Backend",
    "BeamNGParams",
    "CarState",
    "Controls",
    "PybulletParams",
    "Simple2DBackend",
    "Simple2DParams",
]
