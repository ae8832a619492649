"""The limits shipped with racekit: each answers a problem racekit poses today, the oval's is what the solver
solves, and they are read only where the user's cache has no entry."""

from __future__ import annotations

import json
import lzma
from pathlib import Path

import numpy as np
import pytest

from racekit.core.config import load_spec
from racekit.envs.core import build_track
from racekit.laptime import cache, shipped, shipping
from racekit.laptime.limit import cached_limit, default_key, limit_for_evaluation, solve_limit

# With tests/laptime/test_laptime.py, whose module solves the oval's limit into the session's cache first.
pytestmark = pytest.mark.xdist_group("laptime")


@pytest.fixture(scope="module")
def oval():
    spec = load_spec(["track=oval", "vehicle=etk800"])
    track = build_track(spec)
    return track, spec.vehicle, cache.file_stem(default_key(track, spec.vehicle))


@pytest.fixture
def shipped_on(monkeypatch, tmp_path: Path) -> Path:
    """An empty user cache, shipped limits read (the suite turns them off); its limits' folder."""
    monkeypatch.setenv("RACEKIT_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv(shipped.SWITCH, "on")
    return cache.cache_dir()


def test_every_shipped_limit_answers_a_problem_racekit_poses_today():
    wanted = {name: (track, vehicle) for name, track, vehicle in shipping.problems()}
    on_disk = shipped.names()
    stale = sorted(set(on_disk) - set(wanted))
    assert not stale, f"shipped limits no run asks for (re-solve, then run benchmarks/ship_limits.py): {stale}"
    tracks = {wanted[name][0] for name in on_disk}
    # The default's oval, a circuit of each split and the DeepRacer car's re:Invent 2018 track.
    assert {"oval", "spielberg", "sochi", "reinvent2018"} <= tracks


def test_the_shipped_oval_is_what_the_solver_solves(oval):
    track, vehicle, name = oval
    solved = solve_limit(track, vehicle, check_mesh=False)  # the suite's own solve (shipped limits are off)
    assert not solved["stats"].get("shipped")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv(shipped.SWITCH, "on")
        kept = shipped.load(name)
    assert kept is not None and kept["stats"]["shipped"] is True
    for key in ("t_ref_s", "t_pm_s", "t_qss_s", "t_ref_standing_s"):
        assert kept[key] == pytest.approx(solved[key], rel=1e-6), key
    for key in ("x", "y", "speed", "t", "steer"):
        np.testing.assert_allclose(kept["line"][key], solved["line"][key], rtol=1e-6, atol=1e-6, err_msg=key)


def test_a_run_reads_a_shipped_limit_instead_of_solving(oval, shipped_on):
    track, vehicle, _ = oval
    entry = limit_for_evaluation(track, vehicle)
    assert entry is not None and entry["stats"]["shipped"] is True
    assert entry["t_ref_standing_s"] > entry["t_ref_s"] > 0.0
    # Read, not solved: nothing was written to the user's cache.
    assert not list(shipped_on.glob("*.json"))


def test_the_user_cache_comes_before_the_shipped_limit(oval, shipped_on):
    track, vehicle, name = oval
    mine = shipped.load(name)
    assert mine is not None
    mine["t_ref_s"] = 12.5
    mine["stats"].pop("shipped")
    shipped_on.mkdir(parents=True)
    (shipped_on / f"{name}.json").write_text(json.dumps(mine))
    entry = cached_limit(track, vehicle)
    assert entry is not None and entry["t_ref_s"] == 12.5 and not entry["stats"].get("shipped")


def test_a_shipped_limit_stored_into_the_user_cache_is_the_user_s(oval, shipped_on):
    """As when its cheap level is redone for a newer QSS version: the stored copy is no longer a shipped one."""
    track, vehicle, _ = oval
    key = default_key(track, vehicle)
    entry = cache.load(key)
    assert entry is not None and entry["stats"]["shipped"] is True
    cache.store(key, entry)
    stored = json.loads(next(shipped_on.glob("*.json")).read_text())
    assert "shipped" not in stored["stats"] and stored["t_ref_s"] == entry["t_ref_s"]
    again = cached_limit(track, vehicle)
    assert again is not None and not again["stats"].get("shipped")


def test_switched_off_no_shipped_limit_is_read(oval, shipped_on, monkeypatch):
    track, vehicle, _ = oval
    assert cached_limit(track, vehicle) is not None
    monkeypatch.setenv(shipped.SWITCH, "off")
    assert cached_limit(track, vehicle) is None


def test_compact_keeps_the_solve_and_rounds_its_arrays(oval, tmp_path: Path):
    _, _, name = oval
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv(shipped.SWITCH, "on")
        entry = shipped.load(name)
    assert entry is not None
    entry["line"]["x"][0] = 123.456789012345
    entry["t_replay_s"], entry["t_replay_ratio"], entry["replay_plan"] = 30.0, 1.02, {"s": [0.0]}
    path = shipped.write(entry, "probe", tmp_path)
    back = json.loads(lzma.decompress(path.read_bytes()))
    assert back["line"]["x"][0] == 123.4568
    assert back["t_ref_s"] == entry["t_ref_s"]  # lap times as solved
    assert back["t_replay_s"] is None and "replay_plan" not in back and "t_replay_ratio" not in back
    assert back["stats"]["cache_hit"] is False and "shipped" not in back["stats"]
