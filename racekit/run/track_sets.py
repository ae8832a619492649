"""Evaluation on a track set: each member driven alone, as a one-track evaluation, then the set's numbers.

A set's evaluation is the one-track evaluation (:func:`racekit.run.evaluation.evaluate_model`: deterministic laps
from rest, the limit ``T_ref`` solved once per car and track and cached) of every member in turn, each into a
folder of its own (``tracks/<name>/``, with its ``summary.json``, trajectories and figures), and a summary of the
set in the evaluation's own ``summary.json``: per track the completion, best lap, ``T_ref`` and ratio, whether the
run trained on it, and the median ratio over the trained tracks and over the unseen tracks separately.

A track counts as *trained* when it is one of the tracks the run trained on (its set's members, or its one track),
compared as validated track components (type and parameters), so ``track=spielberg`` and a set that holds
``spielberg`` name the same track. A track without a completed lap counts as infinitely slow in a median (as the
learning benchmark counts a seed without a lap), so a median is a number only where at least half the tracks were
completed; the count of completed tracks is beside it.
"""

from __future__ import annotations

import csv
import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, cast

import numpy as np

from racekit.core.spec import Component, ExperimentSpec
from racekit.envs.core import build_track
from racekit.run.evaluation import evaluate_model
from racekit.run.rundir import EvalDir
from racekit.run.summary import (
    EvalSummary,
    GroupResult,
    SummaryExtras,
    TrackResult,
    with_extras,
    write_summary,
)

#: ``tracks.csv``'s columns: one row per track of the set.
TRACK_COLUMNS = ["track", "trained", "completion", "laps_completed", "lap_time_s", "t_ref_s", "ratio", "length_m"]


def training_tracks(training: ExperimentSpec) -> tuple[Component, ...]:
    """The tracks a run trained on: its set's members, or its one track.

    Args:
        training: the run's spec as it trained (its own overrides, nothing added).
    """
    return training.track_set.members if training.track_set.enabled else (training.track,)


def folder_name(name: str) -> str:
    """A member's folder under ``tracks/``: its name with anything but letters, digits, ``-``, ``_`` and ``.``
    replaced (``file:/data/x.csv`` -> ``file_-data-x.csv``)."""
    return re.sub(r"[^A-Za-z0-9_.-]", "_", name.replace("/", "-").replace("\\", "-")).strip(".") or "track"


def median_ratio(ratios: Sequence[float | None]) -> float | None:
    """The median of ``ratios``, None (no lap) counting as infinitely slow; None where that median is not a number
    (no ratios, or more than half without a lap).

    Args:
        ratios: each track's ratio, None where it has no completed lap (or no limit).
    """
    if not ratios:
        return None
    value = float(np.median([math.inf if r is None else float(r) for r in ratios]))
    return value if math.isfinite(value) else None


def _group(results: Sequence[TrackResult]) -> GroupResult:
    return {
        "tracks": len(results),
        "completed": sum(r["laps_completed"] > 0 for r in results),
        "median_ratio": median_ratio([r["ratio"] for r in results]),
    }


def track_result(name: str, summary: Mapping[str, Any], trained: bool, folder: str) -> TrackResult:
    """One member's :class:`TrackResult` from its one-track summary.

    Args:
        name: the member's name in the set.
        summary: its one-track ``summary.json``.
        trained: the run trained on it.
        folder: its folder, relative to the set's (``tracks/<name>``).
    """
    lap = summary.get("lap_time_s")
    return {
        "name": name,
        "trained": trained,
        "completion": float(summary["completion"]),
        "laps_completed": int(summary["laps_completed"]),
        "lap_time_s": float(lap["best"]) if lap else None,
        "t_ref_s": summary.get("t_ref_s"),
        "ratio": summary.get("ratio"),
        "track_length_m": float(summary["track_length_m"]),
        "summary": f"{folder}/summary.json",
    }


def set_summary(
    spec: ExperimentSpec, results: Sequence[TrackResult], episodes: int, limit_estimated: bool | None
) -> EvalSummary:
    """The set's ``summary.json``: the one-track keys where a set has a meaning (``completion`` the mean over the
    tracks, ``ratio`` the median over them, ``lap_time_s`` and ``t_ref_s`` null: lap times of different tracks do
    not add up), then ``tracks`` (one :class:`TrackResult` each) and ``track_set`` (:class:`SetResult`).

    Args:
        spec: the set's spec.
        results: each member's result, in the set's order.
        episodes: episodes per track.
        limit_estimated: whether any member's limit is an estimate (None: none has a limit).
    """
    trained = [r for r in results if r["trained"]]
    unseen = [r for r in results if not r["trained"]]
    whole = _group(results)
    summary = {
        "episodes": episodes * len(results),
        "completion": float(np.mean([r["completion"] for r in results])),
        "laps_completed": sum(r["laps_completed"] for r in results),
        "lap_time_s": None,
        "t_ref_s": None,
        "ratio": whole["median_ratio"],
        "t_ref_flying_s": None,
        "limit_estimated": limit_estimated,
        "track": set_label(spec),
        "track_length_m": round(sum(r["track_length_m"] for r in results), 3),
        "vehicle": spec.vehicle.name,
        "backend": spec.backend.type,
        "per_episode": [],
        "tracks": list(results),
        "track_set": {
            "name": spec.track_set.name,
            **whole,
            "trained": _group(trained),
            "unseen": _group(unseen),
        },
    }
    return cast(EvalSummary, summary)


def set_label(spec: ExperimentSpec) -> str:
    """The set as ``summary.json``'s ``track`` names it: ``set:NAME``, or ``set:a,b,c`` for a list."""
    return f"set:{spec.track_set.name or ','.join(spec.track_set.tracks)}"


def evaluate_set(
    spec: ExperimentSpec,
    model: Any,
    out: EvalDir,
    trained: Sequence[Component],
    episodes: int | None = None,
    extras: SummaryExtras | None = None,
) -> EvalSummary:
    """Evaluate ``model`` on every track of ``spec``'s set, each alone, and write the set's summary.

    Each member's evaluation is :func:`~racekit.run.evaluation.evaluate_model` on its own spec
    (:meth:`~racekit.core.spec.ExperimentSpec.per_track`) into ``out/tracks/<name>/``; ``out/summary.json`` is
    :func:`set_summary`'s and ``out/tracks.csv`` its table.

    Args:
        spec: the experiment, with its set (``spec.track_set.enabled``).
        model: the SB3 model.
        out: the evaluation's folder.
        trained: the tracks the run trained on (:func:`training_tracks`).
        episodes: laps per track (default ``spec.eval.episodes``).
        extras: what the caller adds to the set's summary (the model's name, the training's numbers); each track's
            summary gets the model's name.
    """
    per_track = spec.per_track()
    results: list[TrackResult] = []
    estimated: list[bool] = []
    for name, alone in per_track:
        folder = f"tracks/{folder_name(name)}"
        mine: SummaryExtras = {"model": extras["model"]} if extras and "model" in extras else {}
        summary = evaluate_model(alone, model, EvalDir(out.root / folder), episodes, track=build_track(alone),
                                 extras=mine)  # fmt: skip
        results.append(track_result(name, summary, alone.track in trained, folder))
        if summary.get("limit_estimated") is not None:
            estimated.append(bool(summary["limit_estimated"]))
    limit_estimated = any(estimated) if estimated else None
    summary = with_extras(set_summary(spec, results, episodes or spec.eval.episodes, limit_estimated), extras)
    out.root.mkdir(parents=True, exist_ok=True)
    write_summary(out.summary, summary)
    write_track_table(summary, out.root / "tracks.csv")
    return summary


def write_track_table(summary: Mapping[str, Any], path: Path) -> None:
    """``tracks.csv``: one row per track (:data:`TRACK_COLUMNS`), empty cells where there is no lap or limit."""
    with open(path, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(TRACK_COLUMNS)
        for r in summary["tracks"]:
            row = [r["name"], r["trained"], r["completion"], r["laps_completed"], r["lap_time_s"], r["t_ref_s"],
                   r["ratio"], r["track_length_m"]]  # fmt: skip
            writer.writerow(["" if v is None else v for v in row])


def _ratio_text(value: float | None) -> str:
    return "—" if value is None else f"{value:.3f}"


def format_set_summary(summary: Mapping[str, Any]) -> str:
    """The lines ``racekit train`` and ``racekit evaluate`` end with for a set: a row per track, then the medians."""
    result = summary["track_set"]
    lines = [
        f"{summary['track']}: {result['tracks']} tracks, vehicle {summary['vehicle']}, backend {summary['backend']}",
        f"{'track':<28} {'trained':>7} {'completion':>10} {'lap time':>9} {'t_ref':>8} {'ratio':>6}",
    ]
    for r in summary["tracks"]:
        lap = "—" if r["lap_time_s"] is None else f"{r['lap_time_s']:.2f} s"
        t_ref = "—" if r["t_ref_s"] is None else f"{r['t_ref_s']:.2f} s"
        lines.append(
            f"{r['name']:<28} {'yes' if r['trained'] else 'no':>7} {r['completion']:>10.1%} {lap:>9} {t_ref:>8} "
            f"{_ratio_text(r['ratio']):>6}"
        )
    for kind in ("trained", "unseen"):
        group = result[kind]
        if group["tracks"]:
            lines.append(
                f"{kind} tracks: {group['completed']}/{group['tracks']} completed, median ratio "
                f"{_ratio_text(group['median_ratio'])}"
            )
    lines.append("(a track without a lap counts as infinitely slow in a median; each track's files: tracks/NAME/)")
    return "\n".join(lines)
