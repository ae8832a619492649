"""Every shipped DeepRacer route loads, has a physical limit and drives: the route library of DeepRacer's simulator.

Per route (123): the track built from its ``track=`` option file (repairs warn, nothing is refused); the limit's
cheap level, a minimum-curvature line (the QP the solver chain starts from) and its quasi-steady lap, at twice the
default grid step; and 200 steps of ``simple2d`` with DeepRacer's car, action space and reward function, steered
along the centre line. The full solve (``T_pm`` and ``T_ref`` by IPOPT) takes 10-35 s a route, 20-60 minutes for
the library on one core, and the whole QSS level (eight lines) 1.5-3 s, so both run on three routes only (the
repaired open route, the tightest and the longest), at four times the default grid step.
"""

from __future__ import annotations

import math
import time
import warnings
from importlib.resources import files

import numpy as np
import pytest
import yaml
from drhelpers import DEEPRACER
from racekit_deepracer import Session

from racekit.core.config import load_spec
from racekit.envs import RaceCore
from racekit.laptime.envelope import Envelope
from racekit.laptime.limit import default_margin, solve_limit
from racekit.laptime.mincurv import min_curvature_line
from racekit.laptime.qss import lap_time, speed_profile
from racekit.laptime.reference import default_ds, reference_line
from racekit.tracks import DEEPRACER_ROUTES
from racekit.tracks.builders import DeepRacerParams
from racekit.tracks.repair import RouteRepairWarning

TRACK_CONF = files("racekit") / "conf" / "track"


def _route_options() -> dict[str, str]:
    """route (file stem) -> its ``track=`` option."""
    out = {}
    for entry in TRACK_CONF.iterdir():
        if entry.name.endswith(".yaml"):
            conf = yaml.safe_load(entry.read_text())
            if conf.get("type") == "deepracer":
                out[conf["route"]] = entry.name[: -len(".yaml")]
    return out


OPTIONS = _route_options()
# Composing with Hydra costs 0.4 s: once here, and each route's option file is validated into its track section.
BASE = load_spec([*DEEPRACER, "track=reinvent2018", "reward=deepracer_centerline"])


def _spec_for(route: str):  # type: ignore[no-untyped-def]
    conf = yaml.safe_load((TRACK_CONF / f"{OPTIONS[route]}.yaml").read_text())
    assert conf.pop("type") == "deepracer"
    return BASE.model_copy(update={"track": BASE.track.model_copy(update={"params": DeepRacerParams(**conf)})})


@pytest.mark.parametrize("route", ["2022_april_open", "Austin", "reInvent2019_wide_cw"])
def test_route_options_compose(route: str) -> None:
    spec = load_spec([*DEEPRACER, f"track={OPTIONS[route]}", "reward=deepracer_centerline"])
    assert spec.track == _spec_for(route).track
    assert spec.track.params.route == route and spec.track.params.dedupe is True


def test_every_route_file_has_an_option_and_today_s_indexing() -> None:
    assert sorted(OPTIONS) == sorted(DEEPRACER_ROUTES) and len(OPTIONS) == 123
    for option in OPTIONS.values():
        conf = yaml.safe_load((TRACK_CONF / f"{option}.yaml").read_text())
        assert conf["dedupe"] is True and conf["reverse"] is False, option


def _drive(core: RaceCore, steps: int) -> tuple[float, int]:
    """Steer at a point 0.5 m ahead on the centre line at 1 m/s: (metres driven, laps completed)."""
    track, speed = core.track, 1.0  # action=deepracer_continuous: the top of its 0.5-1 m/s range
    laps = 0
    for _ in range(steps):
        snap = core.snap
        target = track.point_at(np.asarray(snap.s) + 0.5)
        bearing = np.arctan2(target[:, 1] - snap.y, target[:, 0] - snap.x) - snap.yaw
        steer = np.degrees(np.angle(np.exp(1j * bearing))) / 30.0
        result = core.step(np.stack([np.clip(steer, -1.0, 1.0), np.full(core.n, speed)], axis=1))
        if result.terminated.any() or result.truncated.any():
            assert list(result.reason) == ["lap_complete"], result.reason  # a short loop may be lapped, no more
            laps += 1
            core.reset()
    return float(core.snap.distance[0]) + laps * core.track.length, laps


@pytest.mark.parametrize("route", DEEPRACER_ROUTES)
def test_route_loads_has_a_limit_and_drives(route: str) -> None:
    spec = _spec_for(route)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", RouteRepairWarning)
        core = RaceCore(spec, n=1, seed=0)
    repaired = [str(w.message) for w in caught if issubclass(w.category, RouteRepairWarning)]
    assert bool(repaired) == (route == "Straight_track"), repaired  # the only open route of the library
    track = core.track
    assert track.polygon.is_valid and track.license is not None and track.length > 5.0

    ds = 2.0 * default_ds(track, spec.vehicle.wheelbase_m)
    _, line = min_curvature_line(reference_line(track, ds), default_margin(track), ds, 0.0, track=track)
    t_line = lap_time(speed_profile(line.kappa, line.ds, Envelope.from_vehicle(spec.vehicle)), line.ds)
    # The car tops out at 4 m/s (and corners slower): the lap takes longer than the line's length at 4 m/s.
    assert line.length / 4.0 < t_line < 3.0 * track.length / 4.0, t_line

    core.set_stage(1.0, random_start=None)
    core.reset()
    driven, _ = _drive(core, 200)
    # 200 steps at 15 Hz = 13.3 s at up to 1 m/s from rest, never off the road (no other ending but a lap).
    assert driven > 8.0, driven
    last = Session.of(core.world).last
    assert last is not None and bool(last.all_wheels_on_track[0])


@pytest.mark.parametrize("route", ["Straight_track", "reInvent2019_wide", "Mexico_track"])
def test_full_limit_solve_on_three_routes(route: str) -> None:
    spec = _spec_for(route)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RouteRepairWarning)
        track = RaceCore(spec, n=1, seed=0).track
    ds = 4.0 * default_ds(track, spec.vehicle.wheelbase_m)
    t0 = time.perf_counter()
    entry = solve_limit(track, spec.vehicle, ds=ds, check_mesh=False)
    assert entry["t_ref_s"] is not None and entry["t_pm_s"] is not None, entry["stats"]
    assert entry["t_pm_s"] <= entry["t_ref_s"] * 1.0001 and math.isfinite(entry["t_qss_s"])
    assert entry["t_qss_s"] > 0.97 * entry["t_pm_s"]  # the quasi-steady lap is no faster than the optimum
    assert time.perf_counter() - t0 < 120.0
