"""``summary.json``, typed: the keys of an evaluation's summary, and its one writer and reader.

:class:`EvalSummary` is a ``TypedDict``, not a dataclass: the file's contract distinguishes a key that is absent
(``selection`` without lap selection, ``t_replay_flying_s`` off simple2d) from one that is present and null
(``t_replay_flying_s`` of a plan that left the road), which ``NotRequired`` says as it is and a dataclass would
need a sentinel for; and every reader (``racekit report``, the DeepRacer plugin's report, ``racekit tune``, the
tests) indexes the summary as the JSON object it is, so the value ``train()`` returns stays a plain dict.

Only :func:`write_summary` writes the file (called by :func:`racekit.run.evaluation.write_evaluation`); what the
runner, ``racekit evaluate`` and the baseline add goes in as :class:`SummaryExtras` before it is written.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, NotRequired, TypedDict, cast


class LapTimes(TypedDict):
    """``lap_time_s``: the best and mean completed lap, seconds."""

    best: float
    mean: float


#: One ``per_episode`` entry: a lap from the start line (functional form: ``return`` is a key of the file).
EpisodeSummary = TypedDict(
    "EpisodeSummary",
    {
        "episode": int,
        "completion": float,
        "lap_time_s": float | None,
        "termination": str,
        "return": float,
        "steps": int,
    },
)


class CornerSummary(TypedDict):
    """One ``telemetry.corners`` entry: a corner of the limit's plan (:mod:`racekit.run.telemetry`) and what the
    lap lost in it.

    Keys:
        name: ``T1``, ``T2``, ... by order along the lap.
        label: the name with where it is, ``T3 (s=412-480 m)``.
        s_start_m: its braking point, m along the centre line from the start line.
        s_end_m: its exit, m (a corner across the start line ends or starts there).
        apex_m: the plan's slowest point in it, m.
        v_plan_apex_mps: the plan's (flying) speed there, m/s.
        v_apex_mps: the lap's speed there, m/s (None: it did not get there).
        time_lost_s: the growth of the delta-time trace across the corner, s (None: the lap did not reach it).
    """

    name: str
    label: str
    s_start_m: float
    s_end_m: float
    apex_m: float
    v_plan_apex_mps: float
    v_apex_mps: float | None
    time_lost_s: float | None


class WorstCorner(TypedDict):
    """One ``telemetry.worst_corners`` entry.

    Keys:
        corner: the corner's label (``T3 (s=412-480 m)``).
        time_lost_s: what the lap lost in it against the plan, s (> 0).
    """

    corner: str
    time_lost_s: float


class SteeringSummary(TypedDict):
    """``telemetry.steering``: how the lap steered (:class:`racekit.run.telemetry.SteeringTrace`).

    Keys:
        reversals_per_s: turning points of the road-wheel angle with a swing of at least ``gap_deg``, per second.
            Sawing at the wheel between actions reads the action rate; it scrubs speed through the tyres.
        mean_rate_deg_s: the road-wheel angle's total travel over the lap's duration, deg/s.
        gap_deg: the swing that counts as a reversal, degrees of road-wheel angle.
    """

    reversals_per_s: float
    mean_rate_deg_s: float
    gap_deg: float


class TelemetrySummary(TypedDict):
    """``telemetry``: the best lap's speed and time against distance beside the limit's plan (the traces are in
    ``telemetry.csv``, the figure in ``telemetry.png``).

    Keys:
        episode: the lap the numbers are of (the evaluation's best, :func:`racekit.run.evaluation.lap_score`).
        plan: what the lap is set beside (``t_ref``: ``T_ref``'s solution from rest; ``qss``: the
            minimum-curvature line's speeds at the estimated limit's pace); None: no limit, the lap's trace only.
        distance_m: how far the lap got along the centre line, m.
        completed: it drove the whole lap.
        delta_t_s: the time it lost against the plan over that distance, s (at the finish: its lap time minus
            ``t_ref_s``); None without a plan.
        corners: every corner of the plan, in order along the lap.
        worst_corners: the (up to) three corners that lost the most, most first.
        steering: how the lap steered (:class:`SteeringSummary`).
        note: what is missing and why (no limit for this backend).
    """

    episode: int
    plan: str | None
    distance_m: float
    completed: bool
    delta_t_s: float | None
    corners: list[CornerSummary]
    worst_corners: list[WorstCorner]
    steering: NotRequired[SteeringSummary]
    note: NotRequired[str]


class TrainSummary(TypedDict):
    """``train``: how the run trained."""

    steps: int
    wall_time_s: float
    stages: int


class TrackResult(TypedDict):
    """One ``tracks`` entry of a set's summary: a member's one-track evaluation in short.

    Keys:
        name: the member as the set names it (a track option, or ``file:PATH``).
        trained: the run trained on it.
        completion: mean share of the lap driven over its episodes, 0-1.
        laps_completed: episodes that finished the lap.
        lap_time_s: the best lap, s (None: none completed).
        t_ref_s: the limit from rest on it, s (None: not computed for this car and backend).
        ratio: best lap over ``t_ref_s`` (None without either).
        track_length_m: its length, m.
        summary: its own ``summary.json``, relative to the set's folder.
    """

    name: str
    trained: bool
    completion: float
    laps_completed: int
    lap_time_s: float | None
    t_ref_s: float | None
    ratio: float | None
    track_length_m: float
    summary: str


class GroupResult(TypedDict):
    """The trained or the unseen tracks of a set's evaluation.

    Keys:
        tracks: how many.
        completed: how many of them have a completed lap.
        median_ratio: the median ratio over them (a track without a lap counts as infinitely slow); None where
            there are none, or more than half were not completed.
    """

    tracks: int
    completed: int
    median_ratio: float | None


class SetResult(TypedDict):
    """``track_set`` of a set's summary.

    Keys:
        name: the named set (``track_set=NAME``), None for a list (``track=[a,b]``).
        tracks: how many tracks were evaluated.
        completed: how many have a completed lap.
        median_ratio: over every track (as :class:`GroupResult`'s).
        trained: the tracks the run trained on.
        unseen: the others.
    """

    name: str | None
    tracks: int
    completed: int
    median_ratio: float | None
    trained: GroupResult
    unseen: GroupResult


class SummaryExtras(TypedDict, total=False):
    """What the writer of an evaluation adds to what its laps give, in the file's key order.

    Keys:
        model: the model evaluated (``final``, ``best``, ``stage_<i>``, ``baseline``).
        selection: the lap selection's best lap (``{"completion", "lap_time_s", "step"}``), where it ran.
        train: after training, :class:`TrainSummary`.
        overrides: ``racekit evaluate``'s overrides of this evaluation.
        controller: the baseline's tracker (``{"type", "line", "speed_scale"?, "plan"?}``).
        t_replay_flying_s: the baseline's flying replay lap, s (null: not completed); simple2d with a plan only.
        t_replay_flying_ratio: that over the flying ``t_ref``.
        t_replay_ratio: the baseline's best lap from rest over ``t_ref`` from rest, where it completed one.
        demonstrations: a run trained with demonstrations (``demo=``), so not pure RL: ``{"source",
            "transitions", "share", "laps_s", "bc_steps", "dagger_rounds"}``.
    """

    model: str
    selection: dict[str, Any]
    train: TrainSummary
    overrides: list[str]
    controller: dict[str, Any]
    t_replay_flying_s: float | None
    t_replay_flying_ratio: float | None
    t_replay_ratio: float
    demonstrations: dict[str, Any]


class EvalSummary(TypedDict):
    """``summary.json`` (the README's contract): completion, laps, lap times, the limit and ratio, what ran, the
    best lap's :class:`TelemetrySummary` (absent where the episodes have no trajectories), then the
    :class:`SummaryExtras` its writer added. A track set's evaluation (:mod:`racekit.run.track_sets`) adds
    ``tracks`` (a :class:`TrackResult` per track) and ``track_set`` (:class:`SetResult`)."""

    episodes: int
    completion: float
    laps_completed: int
    lap_time_s: LapTimes | None
    t_ref_s: float | None
    ratio: float | None
    t_ref_flying_s: float | None
    limit_estimated: bool | None
    track: str
    track_length_m: float
    vehicle: str
    backend: str
    per_episode: list[EpisodeSummary]
    telemetry: NotRequired[TelemetrySummary]
    model: NotRequired[str]
    selection: NotRequired[dict[str, Any]]
    train: NotRequired[TrainSummary]
    overrides: NotRequired[list[str]]
    controller: NotRequired[dict[str, Any]]
    t_replay_flying_s: NotRequired[float | None]
    t_replay_flying_ratio: NotRequired[float | None]
    t_replay_ratio: NotRequired[float]
    demonstrations: NotRequired[dict[str, Any]]
    tracks: NotRequired[list[TrackResult]]
    track_set: NotRequired[SetResult]


def with_extras(summary: EvalSummary, extras: SummaryExtras | None) -> EvalSummary:
    """``summary`` followed by ``extras``' keys (in ``extras``' order, after the laps' keys, as the file has them)."""
    return cast(EvalSummary, {**summary, **(extras or {})})


def to_json(summary: EvalSummary) -> str:
    """The text of ``summary.json``."""
    return json.dumps(summary, indent=2)


def from_json(text: str) -> EvalSummary:
    """A summary from the text of ``summary.json``."""
    return cast(EvalSummary, json.loads(text))


def write_summary(path: Path, summary: EvalSummary) -> None:
    """Write ``summary.json`` (the one place that does), atomically: a killed evaluation leaves none or a whole one."""
    from racekit.run.checkpoints import atomic_write_text

    atomic_write_text(path, to_json(summary))


def read_summary(path: Path) -> EvalSummary:
    """Read a ``summary.json``."""
    return from_json(path.read_text())
