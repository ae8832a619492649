"""Model selection on a track set: which tracks a selection drives, and how its laps are scored.

On one track a selection drives one lap and keeps the model with the best (:func:`racekit.run.evaluation.lap_score`).
On a set, one lap per track of the whole set every selection would cost a 15-circuit lap round every time, so a
selection drives ``eval.select_tracks`` of the set's tracks, spread evenly over its order (the first, and every
``len/k``-th after it), the *same* ones every time: scores of different selections then compare like with like,
which a rotation over the set would not (a round that happened to draw the easy tracks would win). The score is
(the mean completion, then the median ratio of lap to ``T_ref`` over those tracks, a track without a lap counting
as infinitely slow), best first; where the backend has no limit, lap time over track length stands for the ratio.
Only training tracks are driven: a selection never looks at a track held out for evaluation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from racekit.core.spec import ExperimentSpec
from racekit.envs.core import build_track
from racekit.envs.race_env import RaceEnv
from racekit.run.evaluation import Policy, lap_env, run_episodes
from racekit.run.limit_hook import limit_for
from racekit.run.track_sets import median_ratio


@dataclass
class SelectionTrack:
    """One track a selection drives.

    Args:
        name: its name in the set.
        spec: the spec of that track alone.
        env: its evaluation env (:func:`racekit.run.evaluation.lap_env`), reused every selection.
        t_ref_s: its limit from rest, s (None: none for this car and backend).
        length_m: its length, m.
    """

    name: str
    spec: ExperimentSpec
    env: RaceEnv
    t_ref_s: float | None
    length_m: float


def spread(n: int, k: int) -> list[int]:
    """``min(k, n)`` indices of ``range(n)`` spread evenly, the first included (``spread(15, 4) == [0, 3, 7, 11]``)."""
    k = min(k, n)
    return [(i * n) // k for i in range(k)]


def selection_tracks(spec: ExperimentSpec) -> list[SelectionTrack]:
    """The tracks a selection on ``spec``'s set drives (``eval.select_tracks`` of them, see the module), each with
    its env and limit (solved here, before training's clock starts, or read from the cache).

    Args:
        spec: the experiment, with a set.
    """
    members = spec.per_track()
    chosen = []
    for i in spread(len(members), spec.eval.select_tracks):
        name, alone = members[i]
        track = build_track(alone)
        chosen.append(SelectionTrack(name, alone, lap_env(alone, track=track), limit_for(alone, track).t_ref_s,
                                     track.length))  # fmt: skip
    return chosen


def lap_pace(lap_s: float | None, t_ref_s: float | None, length_m: float) -> float | None:
    """The number that ranks one track's lap among a set's: its ratio to ``T_ref``, or where the backend has no
    limit its lap time over the track's length, s/m (None: no lap).

    Args:
        lap_s: the lap, s (None: not completed).
        t_ref_s: the track's limit from rest, s (None: none for this car and backend).
        length_m: the track's length, m.
    """
    if lap_s is None:
        return None
    return lap_s / t_ref_s if t_ref_s else lap_s / length_m


def drive_selection(tracks: list[SelectionTrack], policy: Policy) -> dict[str, Any]:
    """One lap on each of ``tracks``: ``{"completion"`` (mean), ``"ratio"`` (median, None where not a number),
    ``"lap_time_s"`` (None: lap times of different tracks do not add up), ``"tracks_completed"``, ``"tracks"``
    (each track's ratio, or None), ``"pace"`` (the median normalised lap that orders selections)``}``.

    Args:
        tracks: from :func:`selection_tracks`.
        policy: observation -> action.
    """
    completions, ratios, paces, per_track = [], [], [], {}
    for t in tracks:
        record = run_episodes(t.spec, policy, 1, env=t.env)[0]
        lap = record["lap_time_s"]
        ratio = lap / t.t_ref_s if (lap is not None and t.t_ref_s) else None
        completions.append(record["completion"])
        ratios.append(ratio)
        paces.append(lap_pace(lap, t.t_ref_s, t.length_m))
        per_track[t.name] = None if ratio is None else round(ratio, 4)
    return {
        "completion": float(np.mean(completions)),
        "ratio": median_ratio(ratios),
        "lap_time_s": None,
        "tracks_completed": sum(r is not None for r in paces),
        "tracks": per_track,
        "pace": median_ratio(paces),
    }


def selection_score(record: dict[str, Any]) -> tuple[float, float]:
    """Orders selections on a set: more of the laps driven first, then the lower median pace."""
    pace = record.get("pace")
    return (float(record["completion"]), -pace if pace is not None else -math.inf)
