"""Evaluation: whole laps from the start line, ``eval/summary.json``, trajectories, the path figures and the
telemetry beside the limit's plan (:mod:`racekit.run.telemetry`)."""

from __future__ import annotations

import csv
import math
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from racekit.core.spec import ExperimentSpec
from racekit.envs.core import build_track, track_name
from racekit.envs.race_env import RaceEnv
from racekit.run.figures import plot_path, plot_telemetry, section_around, tightest_section
from racekit.run.limit_hook import LimitPlan, LimitReference, limit_for
from racekit.run.rundir import EvalDir
from racekit.run.summary import (
    CornerSummary,
    EvalSummary,
    SummaryExtras,
    TelemetrySummary,
    WorstCorner,
    with_extras,
    write_summary,
)
from racekit.run.telemetry import (
    REVERSAL_GAP_DEG,
    Corner,
    LapTrace,
    SteeringTrace,
    corner_loss,
    find_corners,
    lap_trace,
    steering_trace,
    worst,
)
from racekit.tracks import Track

Policy = Callable[[np.ndarray], np.ndarray]

# steer_deg, throttle and brake: the actuators after the step (the road-wheel angle, the pedals 0-1).
TRAJECTORY_FIELDS = ["episode", "t", "x", "y", "s", "speed", "completion", "gear", "steer_deg", "throttle", "brake"]

TELEMETRY_FIELDS = ["episode", "s_m", "t_s", "speed_mps", "t_plan_s", "speed_plan_mps", "delta_t_s"]

PLAN_TRACE_FIELDS = ["s_m", "t_s", "speed_mps", "speed_flying_mps"]


def lap_env(spec: ExperimentSpec, seed: int | None = None, track: Track | None = None) -> RaceEnv:
    """An env for evaluation laps: the whole track, from the start line, at rest.

    Args:
        spec: the experiment.
        seed: the env's seed (default ``spec.seed``).
        track: ``spec``'s track, where the caller has built it already (default: built here).
    """
    env = RaceEnv(spec, seed=seed if seed is not None else spec.seed, track=track)
    env.set_stage(1.0, random_start=None)
    return env


def run_episodes(
    spec: ExperimentSpec,
    policy: Policy,
    episodes: int,
    seed: int | None = None,
    env: RaceEnv | None = None,
    track: Track | None = None,
) -> list[dict[str, Any]]:
    """Drive ``episodes`` full laps from the start line with ``policy``; one record per episode with its trajectory.

    Args:
        spec: the experiment.
        policy: observation -> action.
        episodes: how many laps to try.
        seed: base seed of the episodes (default ``spec.seed``).
        env: an env from :func:`lap_env` to reuse (default: a new one).
        track: ``spec``'s track for a new env, where the caller has built it already.
    """
    env = env if env is not None else lap_env(spec, seed, track)
    records = []
    for episode in range(episodes):
        obs, info = env.reset(seed=(seed if seed is not None else spec.seed) + episode)
        rows = [_row(env, episode, info)]
        done, ret = False, 0.0
        while not done:
            obs, reward, terminated, truncated, info = env.step(policy(obs))
            ret += reward
            done = terminated or truncated
            rows.append(_row(env, episode, info))
        lap = info.get("lap_time")
        records.append(
            {
                "episode": episode,
                "completion": float(min(max(info["completion"], 0.0), 1.0)),
                "lap_time_s": lap,
                "termination": info.get("termination", "truncated" if truncated else ""),
                "return": ret,
                "steps": len(rows) - 1,
                "trajectory": rows,
            }
        )
    return records


def _row(env: RaceEnv, episode: int, info: dict[str, Any]) -> list[Any]:
    """One trajectory row (``TRAJECTORY_FIELDS``) of car 0."""
    snap, state = env.core.snap, env.core.backend.state
    assert snap is not None
    return [
        episode, info["elapsed"], float(snap.x[0]), float(snap.y[0]), info["s"], float(snap.speed[0]),
        info["completion"], int(state.gear[0]), math.degrees(float(state.steer[0])), float(state.throttle[0]),
        float(state.brake[0]),
    ]  # fmt: skip


def physical_limit(spec: ExperimentSpec, track: Track | None = None) -> dict[str, Any]:
    """``t_ref_s`` (the limit for the lap as evaluations drive it: from rest at the start line),
    ``t_ref_flying_s`` and ``limit_estimated`` for the spec's car, track and backend (:mod:`racekit.run.limit_hook`).

    Args:
        spec: the experiment.
        track: ``spec``'s track, where the caller has built it already (default: built here).
    """
    return _limit_numbers(limit_for(spec, track if track is not None else build_track(spec)))


def _limit_numbers(limit: LimitReference) -> dict[str, Any]:
    return {"t_ref_s": limit.t_ref_s, "t_ref_flying_s": limit.t_ref_flying_s, "limit_estimated": limit.estimated}


def summarize(spec: ExperimentSpec, records: list[dict[str, Any]], track: Track | None = None) -> EvalSummary:
    """The ``eval/summary.json`` contract: completion, laps, lap times, the physical limit and ratio, what ran,
    and the best lap's telemetry beside the limit's plan.

    Each record with a trajectory gets its :class:`~racekit.run.telemetry.LapTrace` as ``telemetry`` (and the plan
    as ``plan``), which :func:`write_evaluation` writes.

    Args:
        spec: the experiment evaluated.
        records: the episodes of :func:`run_episodes`.
        track: ``spec``'s track, where the caller has built it already (default: built here).
    """
    track = track if track is not None else build_track(spec)
    laps = [r["lap_time_s"] for r in records if r["lap_time_s"] is not None]
    best = min(laps) if laps else None
    reference = limit_for(spec, track)
    limit = _limit_numbers(reference)
    t_ref = limit["t_ref_s"]
    telemetry = attach_telemetry(records, reference, track.length)
    # Types with several tracks are named by theirs (the route, the circuit); the others by the type.
    named = spec.track.type in ("deepracer", "tum")
    return {
        "episodes": len(records),
        "completion": float(np.mean([r["completion"] for r in records])),
        "laps_completed": len(laps),
        "lap_time_s": {"best": best, "mean": float(np.mean(laps))} if best is not None else None,
        "t_ref_s": t_ref,
        "ratio": (best / t_ref) if (best is not None and t_ref) else None,
        "t_ref_flying_s": limit["t_ref_flying_s"],
        "limit_estimated": limit["limit_estimated"],
        "track": (track_name(spec) or spec.track.type) if named else spec.track.type,
        "track_length_m": round(track.length, 3),
        "vehicle": spec.vehicle.name,
        "backend": spec.backend.type,
        "per_episode": [{k: v for k, v in r.items() if k not in _WORKING} for r in records],  # type: ignore[misc]
        **({"telemetry": telemetry} if telemetry is not None else {}),  # type: ignore[typeddict-item]
    }


# What a record carries for the writer, beside its per-episode numbers.
_WORKING = ("trajectory", "telemetry", "plan", "steering", "steering_path")

# Why there is no plan to set a lap beside, by what the limit has.
_NO_PLAN = {
    True: "the limit has no plan to set the lap beside: the lap's trace only",
    False: "no limit for this car and backend: the lap's trace only",
}


def attach_telemetry(
    records: list[dict[str, Any]], reference: LimitReference, length: float
) -> TelemetrySummary | None:
    """Give each record with a trajectory its :class:`~racekit.run.telemetry.LapTrace` (``telemetry``) and the plan
    (``plan``); the best lap's :class:`~racekit.run.summary.TelemetrySummary`, None where there are no trajectories.

    Args:
        records: the episodes of :func:`run_episodes`.
        reference: the limit (its plan, where it has one).
        length: the track's length, m.
    """
    driven = [r for r in records if r.get("trajectory")]
    if not driven:
        return None
    plan = reference.plan
    for r in driven:
        rows = np.asarray(r["trajectory"], dtype=np.float64)
        r["telemetry"] = lap_trace(
            rows[:, 1], rows[:, 6] * length, rows[:, 5], length, plan, completed=r["lap_time_s"] is not None
        )
        r["plan"] = plan
        r["steering"] = steering_trace(rows[:, 1], rows[:, 8])
        r["steering_path"] = (rows[:, 6] * length, rows[:, 8])
    best = max(driven, key=lap_score)
    return telemetry_summary(
        best["episode"], best["telemetry"], plan, reference.t_ref_s is not None, best["steering"]
    )  # fmt: skip


def telemetry_summary(
    episode: int, trace: LapTrace, plan: LimitPlan | None, has_limit: bool, steering: SteeringTrace | None = None
) -> TelemetrySummary:
    """``summary.json``'s ``telemetry`` of one lap.

    Args:
        episode: the lap's episode.
        trace: its trace.
        plan: the limit's plan (None: the lap's trace only).
        has_limit: there is a limit (without a plan: a provider that gives none).
        steering: how the lap steered (None: not recorded).
    """
    corners = lap_corners(trace, plan)
    out: TelemetrySummary = {
        "episode": int(episode),
        "plan": plan.source if plan is not None else None,
        "distance_m": round(trace.distance_m, 2),
        "completed": trace.completed,
        "delta_t_s": trace.delta_at(trace.distance_m) if plan is not None else None,
        "corners": [_corner_summary(trace, c, loss) for c, loss in corners],
        "worst_corners": [
            WorstCorner(corner=c.label(), time_lost_s=loss)
            for c, loss in worst([(c, loss) for c, loss in corners if loss is not None])
        ],
    }
    if steering is not None:
        out["steering"] = {
            "reversals_per_s": round(steering.reversals_per_s, 3),
            "mean_rate_deg_s": round(steering.mean_rate_deg_s, 2),
            "gap_deg": REVERSAL_GAP_DEG,
        }
    if plan is None:
        out["note"] = _NO_PLAN[has_limit]
    return out


def lap_corners(trace: LapTrace, plan: LimitPlan | None) -> list[tuple[Corner, float | None]]:
    """The plan's corners with what ``trace`` lost in each (None: not reached); none without a plan."""
    if plan is None:
        return []
    return [(c, corner_loss(trace, c)) for c in find_corners(plan.s, plan.v_flying)]


def _corner_summary(trace: LapTrace, corner: Corner, loss: float | None) -> CornerSummary:
    reached = corner.apex <= trace.distance_m
    return {
        "name": corner.name,
        "label": corner.label(),
        "s_start_m": round(corner.s_start, 2),
        "s_end_m": round(corner.s_end, 2),
        "apex_m": round(corner.apex, 2),
        "v_plan_apex_mps": round(corner.v_apex, 3),
        "v_apex_mps": round(float(np.interp(corner.apex, trace.s, trace.v)), 3) if reached else None,
        "time_lost_s": loss,
    }


def write_evaluation(
    summary: EvalSummary,
    records: list[dict[str, Any]],
    track: Track,
    out: EvalDir,
    zoom: tuple[float, float] | None = None,
) -> EvalSummary:
    """Write trajectories.csv, episodes.csv, path.png, path_zoom.png, the telemetry (telemetry.csv, plan_trace.csv
    where there is a plan, telemetry.png) and, last, summary.json into ``out``.

    Args:
        summary: the evaluation's summary (:func:`summarize`, with its writer's :class:`SummaryExtras`), written as
            it is: this is the one place ``summary.json`` is written.
        records: the episodes of :func:`run_episodes`, with their ``telemetry`` from :func:`summarize`.
        track: the track they were driven on.
        out: the evaluation's folder.
        zoom: ``(s0, s1)`` metres of arc length for ``path_zoom.png`` (default: :func:`zoom_section`).

    Returns:
        The summary.
    """
    out.root.mkdir(parents=True, exist_ok=True)
    out.summary.unlink(missing_ok=True)  # written last, so a summary.json means the whole evaluation is there
    with open(out.trajectories, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(TRAJECTORY_FIELDS)
        for r in records:
            writer.writerows(r["trajectory"])
    plot_path(track, records, out.path_figure, title=_title(summary))
    plot_path(track, records, out.path_zoom_figure, title=_title(summary), section=zoom or zoom_section(records, track))
    write_episode_table(summary, out.episodes)
    write_telemetry(summary, records, out)
    write_summary(out.summary, summary)
    return summary


def zoom_section(records: list[dict[str, Any]], track: Track) -> tuple[float, float]:
    """``path_zoom.png``'s default section: the track's tightest (:func:`racekit.run.figures.tightest_section`), or,
    where no episode completed a lap, the approach to where the first one left the road.

    Args:
        records: the episodes of :func:`run_episodes`.
        track: the track they were driven on.
    """
    if records and all(r["lap_time_s"] is None for r in records) and records[0]["trajectory"]:
        return section_around(track, float(records[0]["trajectory"][-1][TRAJECTORY_FIELDS.index("s")]))
    return tightest_section(track)


def write_telemetry(summary: Mapping[str, Any], records: list[dict[str, Any]], out: EvalDir) -> None:
    """``telemetry.csv`` (every lap with a trace), ``plan_trace.csv`` (where there is a plan) and ``telemetry.png``
    (the summary's lap); nothing where :func:`summarize` attached no trace."""
    traced = [r for r in records if r.get("telemetry") is not None]
    if not traced or "telemetry" not in summary:
        return
    with open(out.telemetry, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(TELEMETRY_FIELDS)
        for r in traced:
            writer.writerows(_telemetry_rows(r["episode"], r["telemetry"]))
    plan: LimitPlan | None = traced[0]["plan"]
    if plan is not None:
        with open(out.plan_trace, "w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow(PLAN_TRACE_FIELDS)
            writer.writerows(
                zip(*(np.round(a, 4).tolist() for a in (plan.s, plan.t, plan.v, plan.v_flying)), strict=True)
            )
    shown = summary["telemetry"]
    lap = next(r for r in traced if r["episode"] == shown["episode"])
    plot_telemetry(
        lap["telemetry"], plan, lap_corners(lap["telemetry"], plan), out.telemetry_figure,
        title=f"{_title(summary)}, episode {shown['episode']}", note=shown.get("note", ""),
        steering=lap.get("steering_path"),
    )  # fmt: skip


def _telemetry_rows(episode: int, trace: LapTrace) -> list[list[Any]]:
    """``TELEMETRY_FIELDS`` rows of one lap (empty plan cells without a plan)."""
    columns = [trace.s, trace.t, trace.v]
    delta = trace.delta
    if trace.t_plan is not None and trace.v_plan is not None and delta is not None:
        columns += [trace.t_plan, trace.v_plan, delta]
    rounded = [np.round(c, 4).tolist() for c in columns]
    return [[episode, *row, *([""] * (6 - len(row)))] for row in zip(*rounded, strict=True)]


EPISODE_COLUMNS = ["episode", "completion", "lap_time_s", "ratio", "termination", "steps", "return"]


def episode_rows(summary: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Per episode: completion, lap time, ratio to the limit (lap / ``t_ref_s``, None without either), why it ended."""
    t_ref = summary.get("t_ref_s")
    rows = []
    for e in summary["per_episode"]:
        lap = e.get("lap_time_s")
        ratio = e.get("ratio")
        if ratio is None and lap is not None and t_ref:
            ratio = lap / t_ref
        rows.append({**{k: e.get(k) for k in EPISODE_COLUMNS}, "ratio": ratio})
    return rows


def write_episode_table(summary: Mapping[str, Any], path: Path) -> None:
    """``episodes.csv``: :func:`episode_rows`, empty cells for a missing lap or limit."""
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, EPISODE_COLUMNS)
        writer.writeheader()
        for row in episode_rows(summary):
            writer.writerow({k: "" if v is None else v for k, v in row.items()})


def format_episodes(summary: Mapping[str, Any]) -> str:
    """The per-episode table ``racekit evaluate`` prints ("—" where there is no lap or no limit yet)."""
    lines = [f"{'episode':>7}  {'completion':>10}  {'lap time':>9}  {'ratio':>6}  {'steps':>6}  ended by"]
    for row in episode_rows(summary):
        lap = "—" if row["lap_time_s"] is None else f"{row['lap_time_s']:.2f} s"
        ratio = "—" if row["ratio"] is None else f"{row['ratio']:.3f}"
        lines.append(
            f"{row['episode']:>7}  {row['completion']:>10.1%}  {lap:>9}  {ratio:>6}  {row['steps']:>6}  "
            f"{row['termination'] or '—'}"
        )
    return "\n".join(lines)


def _title(summary: Mapping[str, Any]) -> str:
    lap = summary["lap_time_s"]
    lap_text = f"best lap {lap['best']:.2f} s" if lap else f"no lap (completion {summary['completion']:.0%})"
    return f"{summary['vehicle']} on {summary['track']} ({summary['backend']}): {lap_text}"


def model_policy(model: Any, deterministic: bool) -> Policy:
    """An SB3 model as an observation -> action function."""

    def policy(obs: np.ndarray) -> np.ndarray:
        action, _ = model.predict(obs, deterministic=deterministic)
        return np.asarray(action)

    return policy


def lap_score(record: dict[str, Any]) -> tuple[float, float]:
    """Orders evaluation laps: more of the lap driven first, then the faster lap."""
    lap = record["lap_time_s"]
    return (record["completion"], -lap if lap is not None else -np.inf)


def evaluate_model(
    spec: ExperimentSpec,
    model: Any,
    out: EvalDir,
    episodes: int | None = None,
    zoom: tuple[float, float] | None = None,
    track: Track | None = None,
    extras: SummaryExtras | None = None,
) -> EvalSummary:
    """Evaluate an SB3 model on whole laps and write the results to ``out`` (see :func:`write_evaluation`).

    Args:
        spec: the experiment.
        model: the SB3 model.
        out: the evaluation's folder.
        episodes: how many laps (default ``spec.eval.episodes``).
        zoom: the section of ``path_zoom.png`` (see :func:`write_evaluation`).
        track: ``spec``'s track, where the caller has built it already (default: built here, once).
        extras: what the caller adds to the summary (the model's name, the training's numbers).
    """
    from racekit.run.model_files import check_spaces  # SB3's: what evaluating a model loads anyway

    track = track if track is not None else build_track(spec)
    env = lap_env(spec, track=track)
    check_spaces(model, env)
    policy = model_policy(model, spec.eval.deterministic)
    records = run_episodes(spec, policy, episodes or spec.eval.episodes, env=env)
    summary = with_extras(summarize(spec, records, track), extras)
    return write_evaluation(summary, records, track, out, zoom=zoom)


def format_summary(summary: Mapping[str, Any]) -> str:
    """The lines ``racekit train`` and ``racekit evaluate`` end with (a track set's:
    :func:`racekit.run.track_sets.format_set_summary`)."""
    lap = summary["lap_time_s"]
    lines = [
        f"track {summary['track']} ({summary.get('track_length_m')} m), vehicle {summary['vehicle']}, "
        f"backend {summary['backend']}",
        f"episodes {summary['episodes']}: completion {summary['completion']:.1%}, "
        f"laps completed {summary['laps_completed']}",
    ]
    if lap:
        lines.append(f"lap time: best {lap['best']:.2f} s, mean {lap['mean']:.2f} s")
    else:
        lines.append("lap time: no lap completed")
    if summary.get("t_ref_s"):
        ratio = f"{summary['ratio']:.3f}" if summary.get("ratio") else "n/a (no lap)"
        kind = "estimated limit (identified envelope)" if summary.get("limit_estimated") else "physical limit"
        lines.append(f"{kind} t_ref {summary['t_ref_s']:.2f} s (from rest), ratio {ratio}")
    else:
        lines.append("physical limit: not computed for this car and track yet (t_ref_s: null)")
    if summary.get("telemetry"):
        lines.append(format_telemetry(summary["telemetry"]))
    return "\n".join(lines)


def format_telemetry(telemetry: Mapping[str, Any]) -> str:
    """The line on the time lost against the plan and where (``racekit train``, ``racekit evaluate``)."""
    if telemetry.get("delta_t_s") is None:
        return f"telemetry: {telemetry.get('note', 'no plan to compare with')}"
    where = "over the lap" if telemetry["completed"] else f"over the {telemetry['distance_m']:.0f} m driven"
    text = f"time lost against the plan: {telemetry['delta_t_s']:+.2f} s {where} (episode {telemetry['episode']})"
    worst_corners = telemetry.get("worst_corners") or []
    if worst_corners:
        text += "; most in " + ", ".join(f"{w['corner']} {w['time_lost_s']:+.2f} s" for w in worst_corners)
    steering = telemetry.get("steering")
    if steering:
        text += f"; steering reversals {steering['reversals_per_s']:.2f}/s"
    return text
