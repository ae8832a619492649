"""Model selection on a track set: which tracks a selection drives, and how its laps are scored.

On one track a selection drives one lap and keeps the model with the best (:func:`racekit.run.evaluation.lap_score`).
On a set it drives one lap on each of ``eval.select_tracks`` of the set's tracks (``all``: every one), spread evenly
over its order (the first, and every ``len/k``-th after it), the *same* ones every time: scores of different
selections then compare like with like, which a rotation over the set would not (a round that happened to draw the
easy tracks would win). The laps are driven at once, one car per track in one batch (the training env's compiled
step), so a lap of each of 99 routes costs about what one lap of the longest does. The score is (the mean
completion, then the median ratio of lap to ``T_ref`` over those tracks, a track without a lap counting as
infinitely slow), best first; where the backend has no limit, lap time over track length stands for the ratio.
Only training tracks are driven: a selection never looks at a track held out for evaluation.

Why all of them can matter: a model that laps the 4 selection circuits best may lap few others. On
``racing_multitrack`` the kept model of one seed was the best of three on its 4 selection circuits and completed
1 of the 5 unseen ones, where the others completed 4 (docs/results/learning/2026-12-18-circuits/).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from racekit.core.spec import ExperimentSpec
from racekit.envs.core import RaceCore, build_track
from racekit.run.evaluation import Policy
from racekit.run.limit_hook import limit_for
from racekit.run.track_sets import median_ratio


@dataclass
class SetSelection:
    """The tracks a selection drives, and the batch that drives them.

    Args:
        names: each track's name in the set.
        core: one car per track, car ``i`` on ``names[i]`` (reused every selection).
        t_ref_s: each track's limit from rest, s (None: none for this car and backend).
        lengths_m: each track's length, m.
        seed: the seed of every selection's reset (the spec's), so selections compare.
    """

    names: list[str]
    core: RaceCore
    t_ref_s: list[float | None]
    lengths_m: list[float]
    seed: int

    def __len__(self) -> int:
        return len(self.names)


def spread(n: int, k: int) -> list[int]:
    """``min(k, n)`` indices of ``range(n)`` spread evenly, the first included (``spread(15, 4) == [0, 3, 7, 11]``)."""
    k = min(k, n)
    return [(i * n) // k for i in range(k)]


def selection_tracks(spec: ExperimentSpec) -> SetSelection:
    """The tracks a selection on ``spec``'s set drives (``eval.select_tracks`` of them, see the module), their
    limits (solved here, before training's clock starts, or read from the cache) and the batch that drives them.

    Args:
        spec: the experiment, with a set.
    """
    members = spec.per_track()
    k = len(members) if spec.eval.select_tracks == "all" else spec.eval.select_tracks
    names, tracks, t_refs = [], [], []
    for i in spread(len(members), k):
        name, alone = members[i]
        track = build_track(alone)
        names.append(name)
        tracks.append(track)
        t_refs.append(limit_for(alone, track).t_ref_s)
    core = RaceCore(spec, n=len(tracks), seed=spec.seed, tracks=tracks)
    return SetSelection(names, core, t_refs, [t.length for t in tracks], spec.seed)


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


def drive_laps(selection: SetSelection, policy: Policy) -> tuple[np.ndarray, np.ndarray]:
    """One lap from rest on each of the selection's tracks, all cars at once: ``(completion, lap time)`` per track,
    each ``(k,)`` (the lap NaN where not completed). A car whose episode ended is restarted on its start line and
    drives on, unrecorded, until the last car ends (the batch steps anyway; a car left off the road would drive
    into places no training car saw).

    Args:
        selection: from :func:`selection_tracks`.
        policy: a batch of observations -> a batch of actions.
    """
    core, k = selection.core, len(selection)
    every = np.arange(k)
    core.set_stage(1.0, random_start=None)
    obs = core.reset(seed=selection.seed, tracks=every)
    completion, lap = np.zeros(k), np.full(k, np.nan)
    done = np.zeros(k, dtype=bool)
    while not done.all():
        result = core.step(policy(obs))
        ended = result.terminated | result.truncated
        new = ended & ~done
        # Clipped as an evaluation lap's is (a lap's last step carries the car past the line).
        completion[new], lap[new] = np.clip(result.completion[new], 0.0, 1.0), result.lap_time[new]
        done |= new
        obs = core.reset(np.flatnonzero(ended), tracks=every[ended]) if ended.any() else result.obs
    return completion, lap


def drive_selection(selection: SetSelection, policy: Policy) -> dict[str, Any]:
    """One lap on each of the selection's tracks: ``{"completion"`` (mean), ``"ratio"`` (median, None where not a
    number), ``"lap_time_s"`` (None: lap times of different tracks do not add up), ``"tracks_completed"``,
    ``"tracks"`` (each track's ratio, or None), ``"pace"`` (the median normalised lap that orders selections)``}``.

    Args:
        selection: from :func:`selection_tracks`.
        policy: a batch of observations -> a batch of actions.
    """
    completion, laps = drive_laps(selection, policy)
    ratios, paces, per_track = [], [], {}
    for name, lap_raw, t_ref, length in zip(selection.names, laps, selection.t_ref_s, selection.lengths_m, strict=True):
        lap = None if np.isnan(lap_raw) else float(lap_raw)
        ratio = lap / t_ref if (lap is not None and t_ref) else None
        ratios.append(ratio)
        paces.append(lap_pace(lap, t_ref, length))
        per_track[name] = None if ratio is None else round(ratio, 4)
    return {
        "completion": float(np.mean(completion)),
        "ratio": median_ratio(ratios),
        "lap_time_s": None,
        "tracks_completed": sum(p is not None for p in paces),
        "tracks": per_track,
        "pace": median_ratio(paces),
    }


def selection_score(record: dict[str, Any]) -> tuple[float, float]:
    """Orders selections on a set: more of the laps driven first, then the lower median pace."""
    pace = record.get("pace")
    return (float(record["completion"]), -pace if pace is not None else -math.inf)
