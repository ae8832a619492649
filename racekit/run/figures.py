"""Figures: the driven path coloured by speed (whole track and a zoomed section), the telemetry beside the limit's
plan (speed and delta-time against distance), and episode reward over training per stage."""

from __future__ import annotations

import csv
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from racekit.run.limit_hook import LimitPlan
from racekit.run.telemetry import Corner, LapTrace, worst
from racekit.tracks import Track

# Reference results drawn beside racekit's, one grey each (the first as the thesis's always was).
_REFERENCE_GREYS = ("0.4", "0.6", "0.2")
_REFERENCE_BAR_GREYS = ("0.6", "0.4", "0.8")


def _draw_track(ax: Any, track: Track) -> None:
    for edge in (track.left_edge, track.right_edge):
        closed = np.vstack([edge, edge[:1]])
        ax.plot(closed[:, 0], closed[:, 1], color="0.35", lw=0.8)
    ax.plot(*track.centre[0], marker="|", color="k", ms=12)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def _speed_points(records: list[dict[str, Any]]) -> np.ndarray:
    """(n, k) trajectory rows of every episode (``TRAJECTORY_FIELDS``, however many), float; (0, 0) for none."""
    rows = [row for r in records for row in r["trajectory"]]
    return np.array(rows, dtype=float) if rows else np.empty((0, 0))


def plot_path(
    track: Track,
    records: list[dict[str, Any]],
    out: Path,
    title: str = "",
    section: tuple[float, float] | None = None,
) -> None:
    """The track's edges and each episode's path, coloured by speed (the thesis's figures 5.9-5.24).

    Args:
        track: the track driven.
        records: episode records of :func:`racekit.run.evaluation.run_episodes` (their ``trajectory`` rows).
        out: the PNG to write.
        title: the figure's title.
        section: ``(s0, s1)`` metres of arc length: zoom on that stretch of the track (the thesis's close-ups of
            its chicane); wraps across the start line when ``s1 < s0``. None: the whole track.
    """
    out.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(8, 7))
    _draw_track(ax, track)
    points = _speed_points(records)
    if len(points):
        size = 4 if section is None else 14
        sc = ax.scatter(points[:, 2], points[:, 3], c=points[:, 5] * 3.6, s=size, cmap="viridis", zorder=3)
        fig.colorbar(sc, ax=ax, label="speed (km/h)", shrink=0.8)
        # Where each episode ended: the thesis reads crashes off the points that stop inside its chicane.
        for r in records:
            last = r["trajectory"][-1]
            if r["lap_time_s"] is None:
                ax.plot(last[2], last[3], "x", color="crimson", ms=9, mew=2, zorder=4)
    if section is not None:
        _zoom(ax, track, *section)
        title = f"{title}\nsection {section[0]:.0f}-{section[1]:.0f} m of {track.length:.0f} m"
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def plot_telemetry(
    trace: LapTrace,
    plan: LimitPlan | None,
    corners: list[tuple[Corner, float | None]],
    out: Path,
    title: str = "",
    note: str = "",
    steering: tuple[np.ndarray, np.ndarray] | None = None,
) -> None:
    """Speed against distance for the lap and the limit's plan from rest, the delta-time trace below (time lost
    against the plan, rising where the lap is slower), the lap's road-wheel angle at the bottom, the plan's corners
    shaded and the worst three marked.

    Args:
        trace: the lap's trace.
        plan: the limit's plan (None: the lap's speed alone, and ``note`` where the delta would be).
        corners: the plan's corners with what the lap lost in each (:func:`racekit.run.evaluation.lap_corners`).
        out: the PNG to write.
        title: the figure's title.
        note: why there is no plan.
        steering: ``(distance m, road-wheel angle deg)`` of the lap's steps (None: no steering panel).
    """
    out.parent.mkdir(parents=True, exist_ok=True)
    ratios = [3, 2, 1.5] if steering is not None else [3, 2]
    fig, axes = plt.subplots(
        len(ratios), 1, figsize=(11, 6.5 + 1.6 * (len(ratios) - 2)), sharex=True, gridspec_kw={"height_ratios": ratios}
    )  # fmt: skip
    ax_v, ax_d = axes[0], axes[1]
    if plan is not None:
        ax_v.plot(plan.s, plan.v * 3.6, color="0.45", lw=1.2, label=f"plan ({plan.source}, from rest)")
    ax_v.plot(trace.s, trace.v * 3.6, color="tab:blue", lw=1.2, label="lap")
    ax_v.set_ylabel("speed (km/h)")
    ax_v.legend(loc="lower right", fontsize=8)
    ax_v.set_title(title, fontsize=10)
    bad = {c.name: loss for c, loss in worst([(c, loss) for c, loss in corners if loss is not None])}
    for corner, _ in corners:
        for ax in axes:
            ax.axvspan(
                corner.s_start, corner.s_end, color="crimson" if corner.name in bad else "0.85", alpha=0.18, lw=0
            )
        text = corner.name + (f"\n{bad[corner.name]:+.2f} s" if corner.name in bad else "")
        ax_v.annotate(
            text, (corner.apex, 1.0), xycoords=("data", "axes fraction"), ha="center", va="top", fontsize=8,
            color="crimson" if corner.name in bad else "0.3",
        )  # fmt: skip
    delta = trace.delta
    if delta is not None:
        ax_d.plot(trace.s, delta, color="tab:red", lw=1.2)
        ax_d.axhline(0.0, color="0.5", lw=0.8)
        ax_d.set_ylabel("time lost to plan (s)")
        ax_d.set_title(f"delta-time: {delta[-1]:+.2f} s at {trace.distance_m:.0f} m", fontsize=9, loc="left")
    else:
        ax_d.text(0.5, 0.5, note or "no plan: no delta-time", ha="center", va="center", transform=ax_d.transAxes)
        ax_d.set_yticks([])
    if steering is not None:
        distance, angle = steering
        ax_s = axes[2]
        ax_s.plot(distance, angle, color="tab:green", lw=0.8)
        ax_s.axhline(0.0, color="0.5", lw=0.8)
        ax_s.set_ylabel("steering (deg)")
    axes[-1].set_xlabel("distance along the centre line (m)")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def _zoom(ax: Any, track: Track, s0: float, s1: float) -> None:
    """Limit ``ax`` to the road between arc lengths ``s0`` and ``s1`` (wrapping), with a road width of margin."""
    s = np.asarray(track.s[:-1])
    inside = (s >= s0) & (s <= s1) if s0 <= s1 else (s >= s0) | (s <= s1)
    pts = np.vstack([track.left_edge[inside], track.right_edge[inside], track.point_at(np.array([s0, s1]))])
    margin = float(np.max(track.w_left + track.w_right))
    (x0, y0), (x1, y1) = pts.min(axis=0) - margin, pts.max(axis=0) + margin
    # Equal aspect: widen the shorter side so the section stays centred.
    half = max(x1 - x0, y1 - y0) / 2
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    ax.set_xlim(cx - half, cx + half)
    ax.set_ylim(cy - half, cy + half)


def _section_length(track: Track, length_m: float | None) -> float:
    """A zoom window's length, m: ``length_m``, else 8 % of the lap between 150 m and 400 m, and never more than a
    quarter of a short lap (a DeepRacer route is 17-80 m: a 150 m window would be the whole lap)."""
    if length_m is None:
        length_m = float(np.clip(0.08 * track.length, min(150.0, 0.25 * track.length), 400.0))
    return min(float(length_m), track.length)


def tightest_section(track: Track, length_m: float | None = None) -> tuple[float, float]:
    """The stretch of track that turns the most: the window of ``length_m`` with the largest total |curvature|.

    The thesis zooms on its track's chicane, two turns in opposite directions in a row; the most total turning in
    a short window finds such a sequence (or the tightest hairpin) on any track.

    Args:
        track: the track.
        length_m: window length, m (default 8 % of the lap, between 150 m and 400 m, at most a quarter of the lap).

    Returns:
        ``(s0, s1)``, metres of arc length; ``s1 < s0`` when the window crosses the start line.
    """
    length = _section_length(track, length_m)
    turning = np.abs(np.asarray(track.curvature)) * np.asarray(track.seg_len)  # rad per segment
    s = np.asarray(track.s[:-1])
    # Cumulative turning over two laps, so windows that cross the start line count too.
    s2 = np.concatenate([s, s + track.length])
    c2 = np.concatenate([[0.0], np.cumsum(np.concatenate([turning, turning]))])
    end = np.searchsorted(s2, s + length)
    total = c2[end] - c2[np.arange(len(s))]
    i = int(np.argmax(total))
    return float(s[i]), float((s[i] + length) % track.length)


def section_around(track: Track, s_m: float, length_m: float | None = None) -> tuple[float, float]:
    """The window of ``length_m`` (default as :func:`tightest_section`'s) that leads up to arc length ``s_m``: two
    thirds of it before, one third after (where a car left the road: the approach shows why).

    Args:
        track: the track.
        s_m: the arc length to frame, m.
        length_m: window length, m.

    Returns:
        ``(s0, s1)``, metres of arc length; ``s1 < s0`` when the window crosses the start line.
    """
    length = _section_length(track, length_m)
    return float((s_m - 2.0 * length / 3.0) % track.length), float((s_m + length / 3.0) % track.length)


def _read_episodes(episodes_csv: Path) -> dict[str, np.ndarray] | None:
    with open(episodes_csv) as handle:
        rows = list(csv.DictReader(handle))
    if not rows:
        return None
    return {
        "stage": np.array([int(r["stage"]) for r in rows]),
        "step": np.array([int(r["step"]) for r in rows]),
        "reward": np.array([float(r["reward"]) for r in rows]),
    }


def _smoothed(ax: Any, step: np.ndarray, reward: np.ndarray, color: Any) -> None:
    """A moving mean over a twentieth of the episodes, drawn over the points."""
    if len(reward) >= 5:
        k = max(1, len(reward) // 20)
        smooth = np.convolve(reward, np.ones(k) / k, mode="valid")
        ax.plot(step[k - 1 :], smooth, lw=1.5, color=color)


def plot_training(episodes_csv: Path, out: Path) -> None:
    """Episode reward against training step, one colour per stage (all the thesis's figures 5.1-5.7 in one)."""
    data = _read_episodes(episodes_csv)
    if data is None:
        return
    out.parent.mkdir(parents=True, exist_ok=True)
    stage, step, reward = data["stage"], data["step"], data["reward"]
    fig, ax = plt.subplots(figsize=(9, 4))
    for s in np.unique(stage):
        m = stage == s
        (points,) = ax.plot(step[m], reward[m], ".", ms=3, alpha=0.5, label=f"stage {s}")
        _smoothed(ax, step[m], reward[m], points.get_color())
    ax.set_xlabel("training step")
    ax.set_ylabel("episode reward")
    ax.legend(fontsize=8, ncol=4)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def plot_training_stages(episodes_csv: Path, out_dir: Path, fractions: list[float] | None = None) -> list[Path]:
    """One figure per stage, episode reward against step (the thesis's figures 5.1-5.7, one per stage).

    Args:
        episodes_csv: the run's ``logs/episodes.csv``.
        out_dir: where ``episode_reward_stage_<i>.png`` go.
        fractions: each stage's share of the track, for the titles (None: titles without it).

    Returns:
        The figures written, in stage order.
    """
    data = _read_episodes(episodes_csv)
    if data is None:
        return []
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for s in np.unique(data["stage"]):
        m = data["stage"] == s
        fig, ax = plt.subplots(figsize=(7, 3.5))
        color = colors[int(s) % len(colors)]
        ax.plot(data["step"][m], data["reward"][m], ".", ms=3, alpha=0.5, color=color)
        _smoothed(ax, data["step"][m], data["reward"][m], color)
        share = f" ({fractions[int(s)]:.0%} track)" if fractions and int(s) < len(fractions) else ""
        ax.set_title(f"Stage {s}{share} training episode rewards", fontsize=10)
        ax.set_xlabel("training step")
        ax.set_ylabel("episode reward")
        fig.tight_layout()
        path = out_dir / f"episode_reward_stage_{s}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written


# ------------------------------------------------------------------------------------------------ report figures


def plot_report_members(rows: list[dict[str, Any]], out: Path) -> None:
    """Per member of a report: completion, best and mean lap, ratio to the limit, wall time and steps. A member that
    did not finish is a hatched bar labelled with its status."""
    names = [r["member"] for r in rows]
    x = np.arange(len(rows))

    def values(key: str) -> np.ndarray:
        return np.array([np.nan if r.get(key) is None else float(r[key]) for r in rows])

    fig, axes = plt.subplots(2, 2, figsize=(max(9, 0.8 * len(rows) + 5), 7))
    (ax1, ax2), (ax3, ax4) = axes
    ax1.bar(x, np.nan_to_num(values("completion")), color="tab:blue")
    for i, r in enumerate(rows):
        if r["status"] != "ok":
            ax1.bar(i, 1.0, fill=False, hatch="//", edgecolor="crimson")
            ax1.text(i, 0.5, r["status"], rotation=90, ha="center", va="center", color="crimson", fontsize=8)
    ax1.set_ylim(0, 1.05)
    ax1.set_ylabel("completion (share of a lap)")
    best, mean = values("best_lap_s"), values("mean_lap_s")
    ax2.bar(x - 0.2, best, 0.4, label="best lap")
    ax2.bar(x + 0.2, mean, 0.4, label="mean lap")
    ax2.set_ylabel("lap time (s)")
    ratio = values("ratio")
    ax3.bar(x, ratio, color="tab:green")
    if not np.all(np.isnan(ratio)):
        ax3.axhline(1.0, color="0.3", lw=0.8)  # the limit itself
    ax3.set_ylabel("best lap / t_ref (the physical limit)")
    for ax, data, empty in ((ax2, best, "no lap completed"), (ax3, ratio, "no limit computed yet")):
        if np.all(np.isnan(data)):
            ax.text(0.5, 0.5, empty, transform=ax.transAxes, ha="center", va="center", color="0.4")
    if not np.all(np.isnan(best)):
        ax2.legend(fontsize=8)
    ax4.bar(x, np.nan_to_num(values("wall_time_s")), color="tab:gray")
    ax4.set_ylabel("training wall time (s)")
    for i, steps in enumerate(values("steps")):
        if np.isfinite(steps):
            ax4.text(i, 0, f"{int(steps)} steps", rotation=90, ha="center", va="bottom", fontsize=7, color="white")
    for ax in axes.flat:
        ax.set_xticks(x, names, rotation=45, ha="right", fontsize=8)
        ax.set_xlim(-0.5, len(rows) - 0.5)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def plot_report_stages(rows: list[dict[str, Any]], out: Path, references: Mapping[str, str] | None = None) -> None:
    """Per stage, the evaluation's completion and mean lap time relative to the best stage, with each reference's
    where the report has them (the thesis's: its figure 5.8).

    Args:
        rows: the report's stage rows.
        out: the PNG to write.
        references: column label (``thesis``: ``thesis_completion``, ...) -> legend, of each reference to draw.
    """
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    for member in dict.fromkeys(r["member"] for r in rows):
        mine = [r for r in rows if r["member"] == member]
        stage = [r["stage"] for r in mine]
        label = "racekit" if member == "." else member
        ax1.plot(stage, [np.nan if r["completion"] is None else r["completion"] for r in mine], "o-", label=label)
        ax2.plot(stage, [np.nan if r["lap_vs_best_stage"] is None else r["lap_vs_best_stage"] for r in mine], "o-",
                 label=label)  # fmt: skip
    for i, (key, legend) in enumerate((references or {}).items()):
        ref = [r for r in rows if r.get(f"{key}_completion") is not None]
        if not ref:
            continue
        first = ref[0]["member"]  # the same numbers beside every member: drawn once
        ref = [r for r in ref if r["member"] == first]
        grey = _REFERENCE_GREYS[i % len(_REFERENCE_GREYS)]
        ax1.plot([r["stage"] for r in ref], [r[f"{key}_completion"] for r in ref], "s--", color=grey, label=legend)
        ax2.plot([r["stage"] for r in ref], [r[f"{key}_lap_vs_best_stage"] for r in ref], "s--", color=grey,
                 label=legend)  # fmt: skip
    ax1.set_ylim(0, 1.05)
    ax1.set_ylabel("completion (whole-track evaluation)")
    ax2.set_ylabel("mean lap / best stage's mean lap")
    for ax in (ax1, ax2):
        ax.set_xlabel("stage")
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def plot_report_transfer(rows: list[dict[str, Any]], out: Path, references: Mapping[str, str] | None = None) -> None:
    """Completion per car (the thesis's table 6 as bars), racekit's and, where the report has them, each reference's.

    Args:
        rows: the report's per-car rows.
        out: the PNG to write.
        references: column label (``thesis``: ``thesis_completion``) -> legend (``thesis (table 6)``).
    """
    labels = [f"{r['vehicle']}\n{r['model']}" + (f"\n{r['member']}" if r["member"] != "." else "") for r in rows]
    x = np.arange(len(rows))
    fig, ax = plt.subplots(figsize=(max(6, 0.8 * len(rows) + 3), 4))
    shown = {k: v for k, v in (references or {}).items() if any(r.get(f"{k}_completion") is not None for r in rows)}
    # One reference: racekit's bar and its side by side, 0.4 wide each; more share the same 0.8.
    width = 0.8 / (len(shown) + 1) if shown else 0.7
    ax.bar(x - (width * len(shown) / 2), [r["completion"] or 0.0 for r in rows], width, label="racekit")
    for i, (key, legend) in enumerate(shown.items()):
        values = [np.nan if r.get(f"{key}_completion") is None else r[f"{key}_completion"] for r in rows]
        grey = _REFERENCE_BAR_GREYS[i % len(_REFERENCE_BAR_GREYS)]
        ax.bar(x + width * (i + 1 - len(shown) / 2), values, width, color=grey, label=legend)
    ax.set_xticks(x, labels, fontsize=8)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("completion (share of a lap)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
