"""Generic option names and their thesis aliases compose to the identical config.

The building blocks the thesis introduced have plain names (``observation=lidar_state``, ``action=steer_rate``,
``reward=speed2_steer_crash``, ``termination=no_stall``); the old names are option files whose defaults list points at
the generic one. The thesis formulation (``racekit train``'s default until the racing preset) and
``experiment=thesis`` must compose exactly what they composed under the old names.
"""

from __future__ import annotations

from importlib.resources import files
from typing import Any

import pytest
import yaml

from racekit.core.config import compose, to_container

# old option -> generic option
ALIASES = {
    "observation=thesis": "observation=lidar_state",
    "action=thesis": "action=steer_rate",
    "reward=thesis_speed2": "reward=speed2_steer_crash",
    "termination=thesis": "termination=no_stall",
}
# The options train.yaml chose by their old names (termination was `default` then as now).
OLD_DEFAULTS = ["observation=thesis", "action=thesis", "reward=thesis_speed2"]


def _composed(overrides: list[str]) -> dict[str, Any]:
    return to_container(compose(overrides))


@pytest.mark.parametrize(("old", "generic"), ALIASES.items(), ids=list(ALIASES))
def test_alias_composes_to_its_generic_option(old: str, generic: str) -> None:
    assert _composed([old]) == _composed([generic])


@pytest.mark.parametrize(
    "preset",
    [["experiment=thesis_formulation"], ["experiment=thesis"]],
    ids=["experiment=thesis_formulation", "experiment=thesis"],
)
def test_default_and_thesis_compose_as_under_the_old_names(preset: list[str]) -> None:
    assert _composed(preset) == _composed([*preset, *OLD_DEFAULTS])


def test_the_speed_alpha_is_the_steering_terms_too() -> None:
    """One value, one name: ``reward.speed.alpha`` sets the steering term's |r_speed| scale as well."""
    base = ["experiment=thesis_formulation"]
    default = _composed(base)["reward"]
    assert default["speed"]["alpha"] == default["steer"]["alpha"] == 0.05
    moved = _composed([*base, "reward.speed.alpha=0.2"])["reward"]
    assert moved["speed"]["alpha"] == moved["steer"]["alpha"] == 0.2
    thesis = _composed(["experiment=thesis", "reward.speed.alpha=0.1"])["reward"]
    assert thesis["steer"]["alpha"] == 0.1
    # An explicit steering override still wins for that term alone.
    apart = _composed([*base, "reward.steer.alpha=0.3"])["reward"]
    assert (apart["speed"]["alpha"], apart["steer"]["alpha"]) == (0.05, 0.3)


def test_the_defaults_use_the_generic_names() -> None:
    defaults = yaml.safe_load((files("racekit") / "conf" / "train.yaml").read_text())["defaults"]
    chosen = {k: v for entry in defaults if isinstance(entry, dict) for k, v in entry.items()}
    assert (chosen["observation"], chosen["action"], chosen["reward"]) == (
        "lidar_state",
        "steer_rate",
        "speed2_steer_crash",
    )
