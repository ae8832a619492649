"""The TRACKS registry and the shipped Hydra options in racekit/conf/track/."""

from __future__ import annotations

import importlib.resources
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from omegaconf import OmegaConf

import racekit.tracks
from racekit.core.errors import ConfigError, TrackError
from racekit.tracks import DEEPRACER_ROUTES, TRACKS, TUM_CIRCUITS, Track

CONF = Path(racekit.tracks.__file__).resolve().parents[1] / "conf" / "track"


def _option(name: str) -> dict[str, Any]:
    cfg = OmegaConf.to_container(OmegaConf.load(CONF / f"{name}.yaml"), resolve=False)
    assert isinstance(cfg, dict)
    return {str(k): v for k, v in cfg.items()}


def _options() -> list[str]:
    return sorted(p.stem for p in CONF.glob("*.yaml"))


def test_registry_entries() -> None:
    assert set(TRACKS.names()) >= {"oval", "generated", "deepracer", "tum", "file"}
    for entry in TRACKS:
        assert entry.doc, entry.name
        assert {"reverse", "width_scale"} <= set(entry.params.model_fields), entry.name


def test_required_options_are_shipped() -> None:
    required = {
        "oval",
        "generated",
        "file",
        "reinvent2018",
        "reinvent2018_2020",
        "reinvent2019",
        "reinvent2022_champ",
        "reinvent2024_champ",
        "summit_speedway2022",
        *(c.lower() for c in TUM_CIRCUITS),
    }
    assert required <= set(_options())
    routes = {_option(n)["route"] for n in _options() if _option(n)["type"] == "deepracer"}
    assert routes == set(DEEPRACER_ROUTES)
    assert _option("reinvent2018")["route"] == "reinvent_base"
    assert _option("reinvent2018_2020")["route"] == "reinvent_base_2020"


@pytest.mark.parametrize("name", [n for n in _options() if n != "file"])
def test_every_shipped_option_loads(name: str) -> None:
    text = (CONF / f"{name}.yaml").read_text()
    assert text.startswith("# ") and len(text.splitlines()[0]) > 10  # the one-line description
    cfg = _option(name)
    track = TRACKS.build(cfg, key="track")
    assert isinstance(track, Track)
    assert track.length > 0 and track.polygon.is_valid
    reversed_track = TRACKS.build({**cfg, "reverse": True}, key="track")
    assert reversed_track.length == pytest.approx(track.length)
    np.testing.assert_allclose(reversed_track.w_left[1:], track.w_right[:0:-1])


def test_file_option(tmp_path: Path) -> None:
    cfg = _option("file")
    assert cfg["path"] == "???"  # Hydra's "must be set"
    route = Path(str(importlib.resources.files("racekit.tracks").joinpath("data", "deepracer", "reinvent_base.npy")))
    copy = tmp_path / "mine.npy"
    copy.write_bytes(route.read_bytes())
    track = TRACKS.build({**cfg, "path": str(copy)}, key="track")
    assert track.name == "mine" and track.length == pytest.approx(17.709, abs=1e-3)
    named = TRACKS.build({**cfg, "path": str(copy), "format": "deepracer", "name": "x"}, key="track")
    assert named.name == "x"
    missing = tmp_path / "missing.npy"
    with pytest.raises(TrackError, match=r"track\.path: file not found: .*missing\.npy"):
        TRACKS.build({**cfg, "path": str(missing)}, key="track")
    with pytest.raises(ConfigError, match=r"track\.path: missing"):
        TRACKS.build({"type": "file"}, key="track")


def test_param_validation_messages() -> None:
    with pytest.raises(ConfigError, match=r"track\.route: .*unknown DeepRacer route 'nope'.*reinvent_base"):
        TRACKS.build({"type": "deepracer", "route": "nope"}, key="track")
    with pytest.raises(ConfigError, match=r"track\.circuit: .*unknown TUM circuit.*Spielberg"):
        TRACKS.build({"type": "tum", "circuit": "Monza"}, key="track")
    with pytest.raises(ConfigError, match=r"track\.radius"):
        TRACKS.build({"type": "oval", "radius": -1.0}, key="track")
    with pytest.raises(ConfigError, match=r"track\.wheelbase: unknown key"):
        TRACKS.build({"type": "oval", "wheelbase": 2.0}, key="track")
    with pytest.raises(ConfigError, match=r"track\.format"):
        TRACKS.build({"type": "file", "path": "x.npy", "format": "gpx"}, key="track")
    # Case-insensitive circuit names, as the option files are lower case.
    assert TRACKS.build({"type": "tum", "circuit": "spielberg"}, key="track").name == "spielberg"


def test_generated_option_with_hills() -> None:
    cfg = {**_option("generated"), "seed": 3, "elevation_amplitude": 5.0}
    track = TRACKS.build(cfg, key="track")
    assert track.has_elevation and np.max(np.abs(track.z)) == pytest.approx(5.0)
