"""The BeamNG.tech backend without the simulator: the scenario beamngpy's own classes build from a track and a
vehicle (road nodes, widths, elevation, spawn poses, sensors) against the track's geometry; the control and state
mappings on sensor readings shaped as beamngpy decodes them; and the errors a user meets (no beamngpy, nothing
listening, a peer that never answers, a protocol mismatch, a car without a BeamNG model), each a message and exit
code 2, never a hang. The simulator itself is driven only by tests/backends/test_beamng_sim.py (BNG_HOME)."""

from __future__ import annotations

import io
import json
import logging
import math
import os
import re
import socket
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

from racekit.backends import BACKENDS
from racekit.backends.beamng.backend import whole_steps
from racekit.backends.beamng.connection import BeamNGError, explain, import_beamngpy
from racekit.backends.beamng.geometry import MODEL_FORWARD, road_nodes, rotate, yaw_quaternion
from racekit.backends.beamng.mapping import gear, inputs, reading
from racekit.backends.beamng.params import BeamNGParams
from racekit.backends.beamng.scenario import build, model_of, start_poses
from racekit.core.config import load_spec
from racekit.core.errors import ConfigError
from racekit.envs.core import build_track
from racekit.laptime import identify
from racekit.laptime.cache import vehicle_hash
from racekit.tracks.track import vertex_normals
from tests.conftest import run_racekit

ROOT = Path(__file__).resolve().parents[2]


def _spec(*overrides: str):
    return load_spec(["backend=beamng", *overrides])


def _free_port() -> int:
    """A localhost port that nothing listens on (bound, then released)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


# -- geometry, without beamngpy ---------------------------------------------------------------------------------


def test_road_nodes_put_the_road_edges_on_the_track_edges_with_unequal_widths() -> None:
    track = build_track(_spec("track=oschersleben"))
    assert np.ptp(track.w_left - track.w_right) > 0.5  # the circuit's road is off-centre in places
    nodes = road_nodes(track)
    assert nodes.shape == (len(track.centre), 4)
    # Each node is centred between the edges and as wide as the road: its half-width reaches each edge.
    mid, half = nodes[:, :2], nodes[:, 3:4] / 2
    across = (track.left_edge - track.right_edge) / np.linalg.norm(track.left_edge - track.right_edge, axis=1)[:, None]
    np.testing.assert_allclose(mid + half * across, track.left_edge, atol=1e-9)
    np.testing.assert_allclose(mid - half * across, track.right_edge, atol=1e-9)
    # Widths given along the vertex normals: the node is the full width, off the centre line by half the difference.
    np.testing.assert_allclose(nodes[:, 3], track.w_left + track.w_right, rtol=1e-9)
    offset = np.sum((mid - track.centre) * vertex_normals(track.centre), axis=1)
    np.testing.assert_allclose(offset, (track.w_left - track.w_right) / 2, atol=1e-9)


@pytest.mark.parametrize(("yaw", "pitch"), [(0.0, 0.0), (0.7, 0.0), (-2.5, 0.1), (math.pi, -0.08)])
def test_spawn_rotation_points_a_beamng_model_along_the_heading(yaw: float, pitch: float) -> None:
    forward = rotate(yaw_quaternion(yaw, pitch), MODEL_FORWARD)
    expected = [math.cos(yaw) * math.cos(pitch), math.sin(yaw) * math.cos(pitch), math.sin(pitch)]
    np.testing.assert_allclose(forward, expected, atol=1e-12)
    up = rotate(yaw_quaternion(yaw, pitch), np.array([0.0, 0.0, 1.0]))
    assert up[2] == pytest.approx(math.cos(pitch), abs=1e-12)


def test_an_action_period_must_be_a_whole_number_of_steps() -> None:
    assert whole_steps(0.2, 100) == 20  # the thesis's 5 Hz
    assert whole_steps(0.04, 100) == 4  # the envelope identification's control period
    with pytest.raises(ConfigError, match=r"backend.steps_per_second=100.*action_hz=15"):
        whole_steps(1 / 15, 100)
    assert whole_steps(1 / 15, 300) == 20


# -- the scenario, from beamngpy's own classes ------------------------------------------------------------------


@pytest.fixture
def bngpy() -> ModuleType:
    """beamngpy itself (its scenario, road, vehicle and sensor classes need no simulator)."""
    return pytest.importorskip("beamngpy", reason="beamngpy is not installed: pip install 'racekit[beamng]'")


def _prefab(scenario) -> dict[str, dict]:
    """The scenario's prefab as beamngpy writes it for the simulator, by object name (BeamNG's reader takes a
    trailing comma in a list, which beamngpy's template leaves after a road's last node; JSON does not)."""
    lines = [re.sub(r",\s*([\]}])", r"\1", line) for line in scenario._get_prefab().splitlines()]
    objects = [json.loads(line) for line in lines if line.strip().startswith("{")]
    return {o["name"]: o for o in objects}


def test_a_flat_track_becomes_a_looped_decal_road_with_the_cars_on_the_centre_line(bngpy: ModuleType) -> None:
    spec = _spec("track=oschersleben")
    track, params = build_track(spec), spec.backend.params
    built = build(bngpy, params, track, spec.vehicle, 3, "racekit_test")
    assert built.road == "decal" and built.z_shift == 0.0 and built.model == "etk800"
    (road,) = built.scenario.roads
    assert isinstance(road, bngpy.Road) and road.looped and road.material == params.material
    np.testing.assert_allclose(np.array(road.nodes), road_nodes(track), atol=1e-12)
    prefab = _prefab(built.scenario)
    assert prefab["racekit_test_road"]["class"] == "DecalRoad" and prefab["racekit_test_road"]["looped"] is True
    assert len(prefab["racekit_test_road"]["nodes"]) == len(track.centre)
    poses = start_poses(track, spec.vehicle, 3)
    for i, car in enumerate(built.vehicles):
        obj = prefab[f"racekit_{i}"]
        assert obj["class"] == "BeamNGVehicle" and obj["jBeam"] == "etk800"
        np.testing.assert_allclose(obj["position"][:2], poses[i, :2], atol=1e-9)
        assert track.contains(np.array([obj["position"][:2]]))[0]
        # beamngpy's rotation matrix takes the model's nose (-y) to the track's heading at the spawn point.
        rot = np.array(obj["rotationMatrix"]).reshape(3, 3)
        nose = rot @ MODEL_FORWARD
        assert math.atan2(nose[1], nose[0]) == pytest.approx(poses[i, 2], abs=1e-9)
        assert set(car.sensors.data) == {"state", "electrics", "damage"}
        assert isinstance(car.sensors["electrics"], bngpy.sensors.Electrics)
        assert isinstance(car.sensors["damage"], bngpy.sensors.Damage)
    # One car length and 3 m apart along the centre line, backwards from the start.
    gaps = np.hypot(*np.diff(poses[:, :2], axis=0).T)
    np.testing.assert_allclose(gaps, spec.vehicle.length_m + 3.0, rtol=0.02)


def test_a_hilly_track_becomes_a_closed_mesh_road_at_its_elevation(bngpy: ModuleType) -> None:
    spec = _spec("track=generated", "track.elevation_amplitude=10", "backend.road_depth_m=3")
    track = build_track(spec)
    assert track.has_elevation and track.z.min() < 0.0
    built = build(bngpy, spec.backend.params, track, spec.vehicle, 1, "racekit_hills")
    assert built.road == "mesh" and not built.scenario.roads
    (road,) = built.scenario.mesh_roads
    nodes = np.array(road.nodes)
    assert nodes.shape == (len(track.centre) + 1, 5)
    np.testing.assert_allclose(nodes[-1], nodes[0])  # closed by its first node again
    np.testing.assert_allclose(nodes[:-1, 2], track.z - track.z.min(), atol=1e-12)  # lowest point on the ground
    assert nodes[:, 2].min() == 0.0 and nodes[:, 4].tolist() == [3.0] * len(nodes)
    np.testing.assert_allclose(nodes[:-1, 3], track.w_left + track.w_right, rtol=1e-9)
    obj = _prefab(built.scenario)["racekit_0"]
    s0 = track.project(np.array([obj["position"][:2]])).s
    lift = spec.backend.params.spawn_lift_m
    assert obj["position"][2] == pytest.approx(float(track.elevation_at(s0)[0]) - track.z.min() + lift, abs=1e-9)
    nose = np.array(obj["rotationMatrix"]).reshape(3, 3) @ MODEL_FORWARD
    assert math.asin(nose[2]) == pytest.approx(float(track.grade_at(s0)[0]), abs=1e-9)


def test_the_level_road_mode_adds_no_road_and_an_origin_moves_everything(bngpy: ModuleType) -> None:
    spec = _spec("backend.road=level", "backend.level=west_coast_usa", "backend.origin=[100,-50,20]")
    track = build_track(spec)
    built = build(bngpy, spec.backend.params, track, spec.vehicle, 1, "racekit_wcusa")
    assert built.scenario.level == "west_coast_usa" and not built.scenario.roads and not built.scenario.mesh_roads
    obj = _prefab(built.scenario)["racekit_0"]
    np.testing.assert_allclose(obj["position"][:2], track.centre[0] + [100.0, -50.0], atol=1e-9)


def test_each_thesis_car_drives_its_beamng_model_and_a_part_config_passes_through(bngpy: ModuleType) -> None:
    models = {
        "etk800": "etk800", "legran": "legran", "bastion": "bastion", "h_series": "van", "t_series": "us_semi",
        "dt40l": "citybus", "k_series": "etkc",
    }  # fmt: skip
    for name, model in models.items():
        assert model_of(_spec(f"vehicle={name}").vehicle) == (model, None)
    spec = _spec("vehicle=etk800", "+vehicle.beamng_config=vehicles/etk800/856x_A.pc")
    built = build(bngpy, spec.backend.params, build_track(spec), spec.vehicle, 1, "racekit_pc")
    assert built.vehicles[0].options["partConfig"] == "vehicles/etk800/856x_A.pc"


def test_a_car_without_a_beamng_model_is_refused_naming_the_key(bngpy: ModuleType) -> None:
    spec = _spec("vehicle=f1tenth")
    with pytest.raises(BeamNGError, match=r"f1tenth has no BeamNG model: set beamng_model .*f1tenth.yaml"):
        build(bngpy, spec.backend.params, build_track(spec), spec.vehicle, 1, "racekit_none")


# -- the mappings, on readings shaped as beamngpy decodes them --------------------------------------------------


def test_controls_map_to_beamng_inputs() -> None:
    vehicle = _spec().vehicle
    lock = vehicle.max_steer_rad
    left = inputs(0.3, 0.0, lock, vehicle)
    assert (left.steering, left.throttle, left.brake) == (-1.0, 0.3, 0.0)  # racekit left = BeamNG's -1
    half_right = inputs(1.4, -0.2, -0.5 * lock, vehicle)
    assert half_right.steering == pytest.approx(0.5) and half_right.throttle == 1.0 and half_right.brake == 0.0
    assert inputs(0.0, 0.7, 3.0 * lock, vehicle).steering == -1.0  # clipped at the lock
    assert inputs(0.0, 0.7, 0.0, vehicle).brake == 0.7


def _electrics(bngpy: ModuleType, **values: object) -> dict:
    """Electrics values as beamngpy's Electrics sensor decodes the simulator's raw names."""
    return bngpy.sensors.Electrics().decode_response({"values": dict(values)})


def test_sensor_readings_map_to_the_car_state(bngpy: ModuleType) -> None:
    vehicle = _spec().vehicle
    yaw, pitch = math.radians(30.0), math.radians(4.0)
    fwd = [math.cos(yaw) * math.cos(pitch), math.sin(yaw) * math.cos(pitch), math.sin(pitch)]
    # 20 m/s along the heading and 1 m/s to its left, in world axes.
    vel = [20 * math.cos(yaw) - math.sin(yaw), 20 * math.sin(yaw) + math.cos(yaw), 0.3]
    state = {"time": 12.5, "pos": [110.0, -45.0, 23.5], "dir": fwd, "up": [0, 0, 1], "vel": vel,
             "rotation": [0, 0, 0, 1], "front": [0, 0, 0]}  # fmt: skip
    raw = {"rpm": 4200.0, "gear_index": 3, "gear_A": 3, "gear": "D", "throttle": 0.8, "brake": 0.0,
           "steering_input": -0.25, "wheelspeed": 20.4, "steering": -120.0}  # fmt: skip
    electrics = _electrics(bngpy, **raw)
    assert electrics["gear_a"] == 3  # beamngpy renamed it: the shape is beamngpy's
    damage = {"damage": 1234.5, "deform_group_damage": {}, "part_damage": {}, "lowpressure": False, "damage_ext": 0}
    r = reading(state, electrics, damage, vehicle, (100.0, -50.0, 20.0), 1.5)
    assert (r.x, r.y, r.z) == pytest.approx((10.0, 5.0, 2.0))
    assert r.yaw == pytest.approx(yaw) and r.pitch == pytest.approx(pitch)
    assert r.vx == pytest.approx(20.0) and r.vy == pytest.approx(1.0)
    assert r.steer == pytest.approx(0.25 * vehicle.max_steer_rad)  # BeamNG's left (-) is racekit's left (+)
    assert (r.gear, r.rpm, r.throttle, r.brake, r.wheel_speed) == (3, 4200.0, 0.8, 0.0, 20.4)
    assert r.damage == 1234.5 and r.yaw_rate == 0.0
    # 0.2 s later the heading has turned 0.1 rad left (through -pi/pi): the yaw rate is 0.5 rad/s.
    for start in (yaw, math.pi - 0.05):
        first = reading({**state, "dir": [math.cos(start), math.sin(start), 0.0]}, electrics, damage, vehicle,
                        (0, 0, 0), 0.0)  # fmt: skip
        turned = start + 0.1
        later = {**state, "time": 12.7, "dir": [math.cos(turned), math.sin(turned), 0.0]}
        assert reading(later, electrics, damage, vehicle, (0, 0, 0), 0.0, first).yaw_rate == pytest.approx(0.5)


def test_gears_read_from_any_gearbox_mode(bngpy: ModuleType) -> None:
    assert gear(_electrics(bngpy, gear_index=2, gear="D"), 8) == 2
    assert gear(_electrics(bngpy, gear="R", gear_A=-1), 8) == 1  # reverse reads as first
    assert gear(_electrics(bngpy, gear_M=6), 4) == 4  # never past the car's top gear
    assert gear(_electrics(bngpy, gear="N"), 6) == 1


# -- caches ------------------------------------------------------------------------------------------------------


def test_naming_a_beamng_model_keeps_the_limit_caches_but_keys_the_beamng_envelope() -> None:
    car = _spec("vehicle=etk800").vehicle
    bare = car.model_copy(update={"beamng_model": None})
    assert vehicle_hash(car) == vehicle_hash(bare)  # no limit is solved again for the new key
    speeds = np.zeros(0)
    assert identify.cache_key(car, "pybullet", None, speeds) == identify.cache_key(bare, "pybullet", None, speeds)
    assert identify.cache_key(car, "beamng", None, speeds) != identify.cache_key(bare, "beamng", None, speeds)


# -- errors ------------------------------------------------------------------------------------------------------


def _without_beamngpy(tmp_path: Path) -> tuple[dict[str, str], Path]:
    """An environment in which ``import beamngpy`` fails (a package of that name first on the path, which notes
    each attempt in a log and raises ImportError), to test racekit's own error path; and that log."""
    shim, log = tmp_path / "shim" / "beamngpy", tmp_path / "imports.log"
    shim.mkdir(parents=True)
    (shim / "__init__.py").write_text(
        f"open({str(log)!r}, 'a').write('import beamngpy\\n')\nraise ImportError('beamngpy absent (test shim)')\n"
    )
    path = os.pathsep.join([str(shim.parent), str(ROOT), os.environ.get("PYTHONPATH", "")])
    return {**os.environ, "PYTHONPATH": path}, log


def test_without_beamngpy_lists_and_envs_work_and_the_backend_says_what_to_install(tmp_path: Path) -> None:
    env, log = _without_beamngpy(tmp_path)
    code = textwrap.dedent(f"""
        import gymnasium, racekit
        from pathlib import Path
        from racekit.backends import BACKENDS
        from racekit.core.catalog import render
        from racekit.core.config import load_spec
        from racekit.core.errors import RacekitError
        from racekit.envs.core import build_track
        assert "beamng" in BACKENDS.names() and "beamng" in render("backend")
        gymnasium.make("racekit/Race-v0")
        print("tried before:", Path({str(log)!r}).exists())
        spec = load_spec(["backend=beamng"])
        try:
            BACKENDS.get("beamng").factory(spec.backend.params, build_track(spec), spec.vehicle, 1)
        except RacekitError as exc:
            print(exc.exit_code, exc)
    """)
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=180, env=env)
    assert result.returncode == 0, result.stderr[-2000:]
    before, message = result.stdout.strip().splitlines()
    assert before == "tried before: False"  # racekit list and gymnasium.make never import beamngpy
    assert log.read_text() == "import beamngpy\n"  # building a BeamNG car does, once
    assert message.startswith("2 backend=beamng needs beamngpy 1.36")
    assert "pip install 'racekit[beamng]'" in message


def _backend(params: BeamNGParams, n: int = 1):
    spec = _spec()
    return BACKENDS.get("beamng").factory(params, build_track(spec), spec.vehicle, n)


def test_nothing_listening_and_nothing_to_launch_fails_at_once(
    bngpy: ModuleType, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("BNG_HOME", raising=False)
    port = _free_port()
    start = time.monotonic()
    with pytest.raises(BeamNGError) as err:
        _backend(BeamNGParams(host="127.0.0.1", port=port, timeout_s=5.0))
    assert time.monotonic() - start < 5.0
    message = str(err.value)
    assert f"not reachable at 127.0.0.1:{port}" in message
    assert f"-tcom -tport {port}" in message and "backend.home (or BNG_HOME)" in message


def test_a_home_without_beamng_is_named(bngpy: ModuleType, tmp_path: Path) -> None:
    with pytest.raises(BeamNGError, match=r"backend.home / BNG_HOME is not a BeamNG\.tech install"):
        _backend(BeamNGParams(host="127.0.0.1", port=_free_port(), home=str(tmp_path), timeout_s=5.0))


def test_a_peer_that_never_answers_times_out(bngpy: ModuleType) -> None:
    # Not a simulator: a socket that accepts the connection and never says a word, where BeamNG.tech would answer
    # beamngpy's hello. The hello must give up after timeout_s.
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(4)
    accepted: list[socket.socket] = []
    stop = threading.Event()

    def accept() -> None:
        server.settimeout(0.2)
        while not stop.is_set():
            try:
                accepted.append(server.accept()[0])
            except OSError:
                continue

    thread = threading.Thread(target=accept, daemon=True)
    thread.start()
    try:
        start = time.monotonic()
        with pytest.raises(BeamNGError, match=r"127.0.0.1:\d+ did not answer within 1 s while connecting"):
            _backend(BeamNGParams(host="127.0.0.1", port=server.getsockname()[1], launch=False, timeout_s=1.0))
        # The hello (and beamngpy's one reconnect on a socket error) waits timeout_s each, not forever.
        assert time.monotonic() - start < 10.0
    finally:
        stop.set()
        thread.join(2.0)
        for conn in accepted:
            conn.close()
        server.close()


def test_a_protocol_mismatch_says_what_to_install(bngpy: ModuleType) -> None:
    mismatch = bngpy.logging.BNGError(
        "Mismatching BeamNGpy protocol versions. Please ensure both BeamNG.tech and BeamNGpy are using the desired "
        "versions.\nBeamNGpy's is: v1.27\nBeamNG.tech's is: v1.25"
    )
    message = str(explain(mismatch, BeamNGParams(), "connecting"))
    assert "another API version than beamngpy 1.36" in message and "v1.25" in message
    assert "install the BeamNG.tech build" in message
    timeout = str(explain(TimeoutError("timed out"), BeamNGParams(timeout_s=7.0), "stepping"))
    assert "did not answer within 7 s while stepping" in timeout and "backend.timeout_s" in timeout


@pytest.mark.slow
def test_beamngpy_keeps_its_debug_records_out_of_racekits_log_and_passes_info_on(bngpy: ModuleType) -> None:
    # A root handler without a level, as Hydra's console and job log are; beamngpy's object loggers are at DEBUG.
    stream = io.StringIO()
    handler, top = logging.StreamHandler(stream), logging.getLogger("beamngpy")
    saved = (top.propagate, list(top.handlers))
    top.propagate, top.handlers[:] = True, []  # beamngpy as it comes (an earlier test may have quieted it)
    logging.getLogger().addHandler(handler)
    try:
        bngpy.BeamNGpy("localhost", _free_port())  # sets its logger to DEBUG; connects only on open()
        chatty = logging.getLogger("beamngpy.BeamNGpy")
        assert chatty.getEffectiveLevel() == logging.DEBUG
        chatty.debug("raw beamngpy: socket chatter")
        assert "raw beamngpy: socket chatter" in stream.getvalue()  # what reached the console before
        import_beamngpy()
        chatty.debug("quieted: socket chatter")
        chatty.info("quieted: Opening BeamNGpy instance")
        chatty.warning("quieted: a warning")
    finally:
        logging.getLogger().removeHandler(handler)
        top.propagate, top.handlers[:] = saved[0], saved[1]
    out = stream.getvalue()
    assert "quieted: socket chatter" not in out
    assert "quieted: Opening BeamNGpy instance" in out and "quieted: a warning" in out


def test_racekit_train_on_an_unreachable_beamng_exits_2_in_time(bngpy: ModuleType, tmp_path: Path) -> None:
    port = _free_port()
    start = time.monotonic()
    result = run_racekit(
        "train", "backend=beamng", f"backend.port={port}", "backend.timeout_s=5", "budget.steps=100",
        "log.progress_bar=false", f"hydra.run.dir={tmp_path / 'run'}", cwd=tmp_path, timeout=120,
        env={"BNG_HOME": ""},  # nothing to launch
    )  # fmt: skip
    assert result.returncode == 2, result.stderr[-2000:]
    assert f"BeamNG.tech is not reachable at localhost:{port}" in result.stderr
    assert "Traceback" not in result.stderr
    assert time.monotonic() - start < 90.0
