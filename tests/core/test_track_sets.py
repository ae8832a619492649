"""Track sets in the config: ``track=[...]`` and ``track_set=NAME`` compose to validated members."""

from __future__ import annotations

from pathlib import Path

import pytest

from racekit.core.config import expand_track_list, load_spec, split_hydra_args
from racekit.core.errors import ConfigError

BASE = ["experiment=thesis_formulation"]


def test_a_track_list_is_a_set_whose_first_member_is_the_run_s_track() -> None:
    spec = load_spec([*BASE, "track=[spielberg,reinvent2018,oval]"])
    assert spec.track_set.enabled
    assert spec.track_set.tracks == ("spielberg", "reinvent2018", "oval")
    assert [m.type for m in spec.track_set.members] == ["tum", "deepracer", "oval"]
    assert spec.track_set.members[1].params.route == "reinvent_base"
    assert spec.track == spec.track_set.members[0]
    assert spec.track_set.name is None


def test_one_track_is_no_set() -> None:
    spec = load_spec([*BASE, "track=spielberg"])
    assert not spec.track_set.enabled
    assert spec.track.params.circuit == "Spielberg"


def test_a_file_member_keeps_its_path(tmp_path: Path) -> None:
    path = tmp_path / "mine.csv"
    spec = load_spec([*BASE, f"track=[oval,file:{path}]"])
    assert spec.track_set.members[1].type == "file"
    assert spec.track_set.members[1].params.path == str(path)


@pytest.mark.parametrize(
    ("member", "message"),
    [("spielbrg", "track_set.tracks[1]: unknown track option 'spielbrg'"), ("oval", "'oval' is listed twice")],
)
def test_a_bad_member_is_named_by_its_place(member: str, message: str) -> None:
    with pytest.raises(ConfigError, match=message.replace("[", r"\[").replace("]", r"\]")):
        load_spec([*BASE, f"track=[oval,{member}]"])


def test_the_command_line_list_becomes_the_set_override() -> None:
    assert expand_track_list(["track=[a,b]", "seed=1"]) == ["track_set.tracks=[a,b]", "track_set.name=null", "seed=1"]
    assert split_hydra_args(["track=[a,b]", "--cfg", "job"]).overrides[0] == "track_set.tracks=[a,b]"
    assert expand_track_list(["track=spielberg"]) == ["track=spielberg"]


def test_each_member_has_a_spec_of_its_own() -> None:
    spec = load_spec([*BASE, "track=[spielberg,oval]", "seed=7"])
    (first, alone), (second, oval) = spec.per_track()
    assert (first, second) == ("spielberg", "oval")
    assert alone.track.params.circuit == "Spielberg" and not alone.track_set.enabled
    assert oval.track.type == "oval" and oval.seed == 7
    single = load_spec(BASE)
    assert single.per_track() == [("oval", single)]


def test_width_scales_append_a_narrowed_copy_of_every_member() -> None:
    spec = load_spec([*BASE, "track=[oval,spielberg]", "track_set.width_scales=[0.7,0.5]", "track.width_scale=0.8"])
    assert spec.track_set.tracks == ("oval", "spielberg", "oval_w0.7", "spielberg_w0.7", "oval_w0.5", "spielberg_w0.5")
    assert [m.params.width_scale for m in spec.track_set.members] == [1.0, 1.0, 0.7, 0.7, 0.5, 0.5]
    assert spec.track_set.members[3].params.circuit == "Spielberg"
    assert dict(spec.per_track())["oval_w0.5"].track.params.width_scale == 0.5


def test_width_wave_narrows_the_copies_in_waves() -> None:
    spec = load_spec([*BASE, "track=[oval,spielberg]", "track_set.width_scales=[0.6]", "track_set.width_wave_m=8"])
    assert spec.track_set.tracks == ("oval", "spielberg", "oval_w0.6_8m", "spielberg_w0.6_8m")
    assert [m.params.width_wave_m for m in spec.track_set.members] == [None, None, 8.0, 8.0]
    with pytest.raises(ConfigError, match=r"track_set\.width_wave_m"):
        load_spec([*BASE, "track=[oval,spielberg]", "track_set.width_scales=[0.6]", "track_set.width_wave_m=-1"])


@pytest.mark.parametrize("scales", ["[1.0]", "[0]", "[wide]"])
def test_a_bad_width_scale_is_refused(scales: str) -> None:
    with pytest.raises(ConfigError, match=r"track_set\.width_scales"):
        load_spec([*BASE, "track=[oval,spielberg]", f"track_set.width_scales={scales}"])


def test_a_track_s_width_scale_out_of_range_is_refused() -> None:
    with pytest.raises(ConfigError, match=r"track\.width_scale"):
        load_spec([*BASE, "track=oval", "track.width_scale=1.5"])
