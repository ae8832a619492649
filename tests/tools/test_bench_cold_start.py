"""``racekit bench cold_start``: fresh processes timed beside ``python -c pass``, and the env loads no torch."""

from __future__ import annotations

import json

import pytest

from racekit.core.errors import ConfigError
from racekit.tools.bench import cold_start, format_cold_start, main


@pytest.mark.parametrize("args", [["cold_start", "repeats=0"], ["cold_start", "repeats=x"], ["cold_start", "fast"]])
def test_bad_arguments_are_config_errors(args: list[str]) -> None:
    with pytest.raises(ConfigError, match=r"repeats|unknown argument 'fast'"):
        main(args)


@pytest.mark.slow
def test_cold_start_measures_fresh_processes_against_the_reference() -> None:
    r = json.loads(json.dumps(cold_start(repeats=1, warmup=False)))  # as `out=` writes it
    t, x = r["seconds"], r["ratio_to_reference"]
    assert set(t) == {"reference", "env_make", "list", "sb3_import"}
    # Every item starts python and imports more than nothing; the ratios are the seconds over the reference's.
    assert 0 < t["reference"] < min(t["env_make"], t["list"], t["sb3_import"])
    assert all(abs(x[k] - t[k] / t["reference"]) < 1e-9 for k in x)
    assert r["env_make_loads"] == []  # gymnasium.make loaded neither torch nor SB3
    table = format_cold_start(r)
    assert "neither torch nor SB3" in table and f"{x['env_make']:.1f}" in table
