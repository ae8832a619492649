"""The shipped train/test splits of tracks: disjoint by layout (every variant of a road on one side), covering
each family, and no training preset drives a test track."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
import yaml

from racekit.core.catalog import options
from racekit.core.config import load_spec
from racekit.core.spec import Component
from racekit.tracks.layouts import curvature_profile, layouts, shape_similarity, stem

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "benchmarks"))
from track_splits import LEFT_OUT, family_tracks  # noqa: E402

SETS = REPO / "racekit" / "conf" / "track_set"


def _members(name: str) -> list[str]:
    return list(yaml.safe_load((SETS / f"{name}.yaml").read_text())["tracks"])


@pytest.fixture(scope="module")
def families() -> dict[str, dict]:
    return {family: family_tracks(family) for family in ("tum", "deepracer")}


@pytest.mark.parametrize("family", ["tum", "deepracer"])
def test_train_and_test_share_no_layout_and_cover_the_family(family: str, families: dict[str, dict]) -> None:
    tracks = families[family]
    train, test = set(_members(f"{family}_train")), set(_members(f"{family}_test"))
    assert train.isdisjoint(test) and train | test == set(tracks) and not LEFT_OUT & (train | test)
    for group in layouts(tracks):
        assert set(group) <= train or set(group) <= test, f"layout {group} is on both sides"
    # Enough to judge by: a fifth to a quarter of the family's tracks held out.
    assert 0.15 <= len(test) / len(tracks) <= 0.3


def test_variants_and_re_releases_are_one_layout(families: dict[str, dict]) -> None:
    tracks = families["deepracer"]
    group_of = {name: tuple(g) for g in layouts(tracks) for name in g}
    assert stem("2022_april_pro_ccw") == "2022_april"
    assert {"2022_april_open", "2022_april_pro_cw"} <= set(group_of["2022_april_open_ccw"])
    # Found by shape alone (no name in common): the re:Invent 2018 loop on a carpet, and the 2024 championship
    # track, which is the 2022 Summit Speedway driven counter-clockwise.
    same = shape_similarity(curvature_profile(tracks["reinvent2018"]), curvature_profile(tracks["reinvent_carpet"]))
    other = shape_similarity(curvature_profile(tracks["reinvent2018"]), curvature_profile(tracks["penbay_pro"]))
    assert same > 0.99 and other < 0.9
    assert group_of["reinvent2024_champ"] == group_of["2022_summit_speedway_ccw"]


def test_no_training_preset_drives_a_test_track() -> None:
    test: list[Component] = []
    for family in ("tum", "deepracer"):
        test += load_spec([f"track_set={family}_test"]).track_set.members
    presets = [o.name for o in options("experiment")]
    assert {"racing_multitrack", "racing_deepracer_multitrack"} <= set(presets)
    for preset in presets:
        spec = load_spec([f"experiment={preset}"])
        driven = [alone.track for _, alone in spec.per_track()]
        assert not [t for t in driven if t in test], f"experiment={preset} trains on a test track"


def test_the_multitrack_presets_train_on_the_training_splits() -> None:
    circuits = load_spec(["experiment=racing_multitrack"])
    assert circuits.track_set.name == "tum_train" and circuits.vehicle.name == "etk800"
    assert list(circuits.track_set.tracks) == _members("tum_train")
    routes = load_spec(["experiment=racing_deepracer_multitrack"])
    assert routes.track_set.name == "deepracer_train" and routes.vehicle.name == "deepracer"
    assert routes.env.action_hz == 15.0  # racing_deepracer's rescaling, kept
    season = load_spec(["track_set=deepracer_2022"]).track_set.tracks
    assert season and all("2022" in name for name in season)
