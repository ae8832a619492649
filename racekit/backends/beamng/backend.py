"""The BeamNG.tech backend: N cars of a BeamNG model on a road built from the track, stepped deterministically.

Per :meth:`BeamNGBackend.advance`: each car's controls go out as one ``Vehicle.control`` (steering, throttle,
brake; :func:`~racekit.backends.beamng.mapping.inputs`), the simulation steps ``duration x steps_per_second``
steps in deterministic mode, and every car's State, Electrics and Damage sensors are polled into :attr:`state`
(:func:`~racekit.backends.beamng.mapping.reading`). A reset teleports the car (BeamNG repairs it), holds the brake
in the start gear (the thesis's gear 2) for ``settle_steps``, and, for a moving start, lets ``set_velocity`` bring
it up to speed.

Several backends in one process (a training env and its evaluation env) share one simulator per host and port;
BeamNG holds one scenario at a time, so a backend whose scenario was replaced loads its own again and puts its
cars back where they were (:meth:`BeamNGBackend._activate`).
"""

from __future__ import annotations

import atexit
import contextlib
import itertools
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from racekit.backends.base import CarState, Controls
from racekit.backends.beamng import scenario as scenario_builder
from racekit.backends.beamng.connection import (
    BeamNGError,
    bound_simulator,
    bound_vehicle,
    call,
    check_install,
    import_beamngpy,
    open_simulator,
    translated,
)
from racekit.backends.beamng.geometry import spawn_pose
from racekit.backends.beamng.lidar import MOUNT_HEIGHT_M, lidar_arguments, rays_from_point_cloud
from racekit.backends.beamng.mapping import Reading, inputs, reading
from racekit.backends.beamng.params import BeamNGParams
from racekit.core.errors import ConfigError
from racekit.tracks import Track
from racekit.vehicles.params import VehicleParams

# Shares of a whole step a duration may miss by and still count as a whole number of steps.
STEP_TOLERANCE = 1e-6
_names = itertools.count()


def whole_steps(duration: float, steps_per_second: int) -> int:
    """The number of BeamNG steps in ``duration``, or a :class:`ConfigError` where it is not a whole number.

    Args:
        duration: simulated time, s (one action period).
        steps_per_second: ``backend.steps_per_second``.
    """
    steps = duration * steps_per_second
    whole = round(steps)
    if whole < 1 or abs(steps - whole) > STEP_TOLERANCE * max(1.0, steps):
        raise ConfigError(
            f"backend.steps_per_second={steps_per_second}: {duration:g} s (one action at env.action_hz="
            f"{1.0 / duration:g}) is not a whole number of BeamNG steps; set backend.steps_per_second to a multiple "
            "of the action rate"
        )
    return whole


class _Simulator:
    """One connection to BeamNG.tech, shared by the backends of one host and port, and who holds its scenario."""

    def __init__(self, params: BeamNGParams) -> None:
        self.params = params
        self.bng = open_simulator(params)
        self.owner: BeamNGBackend | None = None
        self.users = 0

    def close(self) -> None:
        with contextlib.suppress(Exception):  # closing after the simulator went away must not fail the run
            self.bng.close()


_SIMULATORS: dict[tuple[str, int], _Simulator] = {}


def _simulator(params: BeamNGParams) -> _Simulator:
    key = (params.host, params.port)
    sim = _SIMULATORS.get(key)
    if sim is None:
        sim = _SIMULATORS[key] = _Simulator(params)
    sim.users += 1
    return sim


@atexit.register
def _close_all() -> None:
    """Disconnect (and quit what was launched) when the process ends: the envs do not close their backends."""
    while _SIMULATORS:
        _SIMULATORS.popitem()[1].close()


class BeamNGBackend:
    """N cars in one BeamNG.tech scenario.

    Args:
        params: backend parameters.
        track: the track (becomes the road).
        vehicle: the car (its ``beamng_model`` is driven; its lock scales the steering).
        n: number of cars (they share the road and, unlike pybullet's, can collide).
    """

    def __init__(self, params: BeamNGParams, track: Track, vehicle: VehicleParams, n: int) -> None:
        self.params = params
        self.track = track
        self.vehicle = vehicle
        self.n = n
        bngpy = import_beamngpy()
        self.built = scenario_builder.build(bngpy, params, track, vehicle, n, f"racekit_{next(_names)}_{track.name}")
        self.cars: list[Any] = self.built.vehicles
        self.state = CarState.zeros(n)
        self._last: list[Reading | None] = [None] * n
        self._sim = _simulator(params)
        self._closed = False
        self._bngpy = bngpy
        sim = self._sim
        check_install(sim.bng, params, self.built.model, vehicle.name)
        with translated(params, "making the scenario"):
            self.built.scenario.make(sim.bng)
        self._activate()

    # -- the simulator -----------------------------------------------------------------------------------------

    def _activate(self) -> None:
        """Load this backend's scenario if another one holds the simulator, and put the cars back."""
        sim, p = self._sim, self.params
        if sim.owner is self:
            return
        bng = sim.bng
        bound_simulator(bng, p.launch_timeout_s)
        with translated(p, "loading the scenario"):
            bng.settings.set_deterministic(steps_per_second=p.steps_per_second)
            bng.scenario.load(self.built.scenario)
            bng.scenario.start()
            bng.control.pause()
            for car in self.cars:
                bound_vehicle(car, p.timeout_s)
                car.set_shift_mode(p.shift_mode)
        bound_simulator(bng, p.timeout_s)
        sim.owner = self
        if self._last[0] is None:  # first load: the state of the cars as spawned
            self._poll(np.arange(self.n))
        else:  # loaded again: the cars where they were
            st = self.state
            self.place(np.arange(self.n), st.x.copy(), st.y.copy(), st.yaw.copy(), st.speed.copy())

    def _step(self, steps: int) -> None:
        if steps > 0:
            call(self.params, "stepping", self._sim.bng.control.step, steps, True)

    def _poll(self, idx: np.ndarray) -> None:
        p, st = self.params, self.state
        for i in idx:
            car = self.cars[i]
            call(p, "polling the sensors", car.sensors.poll)
            r = reading(
                car.sensors["state"], car.sensors[scenario_builder.ELECTRICS], car.sensors[scenario_builder.DAMAGE],
                self.vehicle, p.origin, self.built.z_shift, self._last[i],
            )  # fmt: skip
            self._last[i] = r
            st.x[i], st.y[i], st.z[i], st.yaw[i], st.pitch[i] = r.x, r.y, r.z, r.yaw, r.pitch
            st.vx[i], st.vy[i], st.yaw_rate[i], st.steer[i] = r.vx, r.vy, r.yaw_rate, r.steer
            st.throttle[i], st.brake[i], st.gear[i], st.rpm[i] = r.throttle, r.brake, r.gear, r.rpm
            st.wheel_speed[i], st.damage[i] = r.wheel_speed, r.damage

    # -- Backend -----------------------------------------------------------------------------------------------

    def place(self, index: np.ndarray, x: np.ndarray, y: np.ndarray, yaw: np.ndarray, speed: np.ndarray) -> None:
        self._activate()
        p = self.params
        idx = np.atleast_1d(np.asarray(index))
        x, y, yaw, speed = (np.broadcast_to(np.asarray(a, dtype=np.float64), idx.shape) for a in (x, y, yaw, speed))
        for k, i in enumerate(idx):
            car = self.cars[i]
            pos, rot = spawn_pose(
                self.track, float(x[k]), float(y[k]), float(yaw[k]), p.origin, self.built.z_shift, p.spawn_lift_m
            )
            with translated(p, "resetting a car"):
                car.teleport(pos, rot, reset=True, safe_spawn=p.safe_spawn)
                car.control(steering=0.0, throttle=0.0, brake=1.0, gear=p.start_gear)
        self._step(p.settle_steps)
        moving = idx[speed > 0.0]
        if moving.size:
            # set_velocity pushes the car up to speed over `ramp` seconds (BeamNG has no velocity to teleport with).
            ramp = max(0.5, float(speed.max()) / 30.0)
            with translated(p, "setting a start speed"):
                for k, i in enumerate(idx):
                    if speed[k] > 0.0:
                        self.cars[i].control(brake=0.0)
                        self.cars[i].set_velocity(float(speed[k]), ramp)
            self._step(math.ceil(ramp * p.steps_per_second))
        for i in idx:
            self._last[i] = None  # no yaw rate across a teleport
        self._poll(idx)

    def advance(self, controls: Controls, duration: float) -> None:
        self._activate()
        steps = whole_steps(duration, self.params.steps_per_second)
        throttle, brake, steer = (np.broadcast_to(np.asarray(a, float), (self.n,)) for a in
                                  (controls.throttle, controls.brake, controls.steer))  # fmt: skip
        with translated(self.params, "sending the controls"):
            for i, car in enumerate(self.cars):
                cmd = inputs(float(throttle[i]), float(brake[i]), float(steer[i]), self.vehicle)
                car.control(steering=cmd.steering, throttle=cmd.throttle, brake=cmd.brake)
        self._step(steps)
        self._poll(np.arange(self.n))

    def own_lidar(
        self, fov_deg: float, range_m: float, angles: np.ndarray, action_hz: float
    ) -> Callable[[np.ndarray | None], np.ndarray]:
        """BeamNG's ``Lidar`` sensor on every car, read as racekit's rays (``observation.lidar.source=backend``).

        Args:
            fov_deg: the observation's field of view, degrees.
            range_m: its range, m.
            angles: ``(R,)`` its ray bearings relative to the heading, rad.
            action_hz: the env's action rate (the sensor updates at least this often).

        Returns:
            A function of the cars to read (None: all) giving their ``(len(cars), R)`` distances, m, from the
            sensors' latest point clouds and the cars' poses after the step (:mod:`racekit.backends.beamng.lidar`).
        """
        self._activate()
        kwargs = lidar_arguments(fov_deg, range_m, angles.size, action_hz)
        with translated(self.params, "attaching BeamNG's LiDAR"):
            sensors = [
                self._bngpy.sensors.Lidar(f"racekit_lidar_{i}", self._sim.bng, car, **kwargs)
                for i, car in enumerate(self.cars)
            ]
        origin = np.asarray(self.params.origin, dtype=np.float64)

        def read(cars: np.ndarray | None) -> np.ndarray:
            idx = np.arange(self.n) if cars is None else np.asarray(cars)
            st, out = self.state, np.empty((idx.size, angles.size))
            for k, i in enumerate(idx):
                data = call(self.params, "polling BeamNG's LiDAR", sensors[i].poll)
                cloud = np.asarray(data.get("pointCloud", ()), dtype=np.float64).reshape(-1, 3) - origin
                # The sensor's place from the pose just polled: the roof mount above the reference point (the
                # car's pitch and roll move it by centimetres, within the height slice).
                sensor = (float(st.x[i]), float(st.y[i]), float(st.z[i] + self.built.z_shift + MOUNT_HEIGHT_M))
                out[k] = rays_from_point_cloud(cloud, sensor, float(st.yaw[i]), angles, range_m)
            return out

        return read

    def close(self) -> None:
        """Release the simulator; the last backend of a host and port disconnects (and quits what it launched)."""
        if self._closed:
            return
        self._closed = True
        sim = self._sim
        if sim.owner is self:
            sim.owner = None
        sim.users -= 1
        if sim.users <= 0:
            key = (self.params.host, self.params.port)
            if _SIMULATORS.get(key) is sim:
                del _SIMULATORS[key]
            sim.close()

    def __del__(self) -> None:
        with contextlib.suppress(Exception):  # at interpreter shutdown beamngpy may already be gone
            if getattr(self, "_sim", None) is not None:
                self.close()


__all__ = ["BeamNGBackend", "BeamNGError"]
