"""A set's selection drives its tracks in one batch, and each car's lap is the lap a one-track evaluation drives."""

from __future__ import annotations

import numpy as np
import pytest

from racekit.core.config import load_spec
from racekit.core.errors import ConfigError
from racekit.run.evaluation import run_episodes
from racekit.run.set_selection import drive_selection, selection_tracks


def _follow_the_line(obs: np.ndarray) -> np.ndarray:
    """Gentle throttle, steering back to the centre line from `track_ahead`'s offset and heading columns."""
    obs = np.atleast_2d(obs)
    steer = np.clip(-4.0 * obs[:, 0] - 6.0 * obs[:, 1], -1.0, 1.0)
    return np.stack([np.full(len(obs), 0.1), steer], axis=1)


def test_the_batched_laps_are_the_laps_each_track_alone_drives() -> None:
    spec = load_spec(["experiment=racing", "track=[oval,generated]", "eval.select_tracks=all"])
    selection = selection_tracks(spec)
    assert selection.names == ["oval", "generated"] and selection.core.n == 2
    record = drive_selection(selection, _follow_the_line)
    alone = [run_episodes(one, lambda o: _follow_the_line(o)[0], 1)[0] for _, one in spec.per_track()]
    # The controller laps the oval and leaves the generated track halfway: both outcomes are checked.
    assert alone[0]["lap_time_s"] is not None and alone[1]["lap_time_s"] is None and 0.3 < alone[1]["completion"] < 0.9
    assert record["completion"] == pytest.approx(np.mean([r["completion"] for r in alone]), abs=1e-9)
    ratio = alone[0]["lap_time_s"] / selection.t_ref_s[0]
    assert record["tracks"] == {"oval": round(ratio, 4), "generated": None}
    assert record["tracks_completed"] == 1 and record["pace"] is None  # 1 of 2: the median is not a number
    # A second selection starts afresh: the same laps.
    assert drive_selection(selection, _follow_the_line) == record


def test_a_selection_of_some_tracks_drives_those_spread_over_the_set() -> None:
    spec = load_spec(["experiment=racing", "track=[oval,generated,spielberg]", "eval.select_tracks=2"])
    selection = selection_tracks(spec)
    assert selection.names == ["oval", "generated"] and len(selection) == 2
    record = drive_selection(selection, _follow_the_line)
    assert list(record["tracks"]) == ["oval", "generated"]


def test_select_tracks_takes_a_count_or_all() -> None:
    assert load_spec(["eval.select_tracks=all"]).eval.select_tracks == "all"
    with pytest.raises(ConfigError, match="select_tracks"):
        load_spec(["eval.select_tracks=0"])
    with pytest.raises(ConfigError, match="select_tracks"):
        load_spec(["eval.select_tracks=some"])
