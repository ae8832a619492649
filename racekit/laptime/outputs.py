"""``racekit optimal``: solve, print, and write ``limit.json``, ``line.csv`` and ``line.png``."""

from __future__ import annotations

import csv
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any, cast

import numpy as np

from racekit.laptime.entry import LimitEntry, check_items
from racekit.tracks import Track


def write_outputs(entry: LimitEntry, track: Track, out: Path) -> None:
    """Write the entry (without the bulky line, envelope and replay-plan tables), the line as CSV and a figure of the
    line coloured by speed into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    small: dict[str, Any] = {k: v for k, v in entry.items() if k not in ("line", "envelope", "replay_plan")}
    if "replay_plan" in entry:  # its setup and statistics; the plan's arrays stay in the cache
        small["replay_plan"] = {k: v for k, v in entry["replay_plan"].items() if k != "plan"}
    (out / "limit.json").write_text(json.dumps(small, indent=2))
    line: Mapping[str, Any] = entry["line"]  # read by column name
    cols = [c for c in ("s", "x", "y", "n", "speed", "t", "steer", "yaw") if c in line]
    with open(out / "line.csv", "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow([f"{c}" for c in cols])
        writer.writerows(zip(*(line[c] for c in cols), strict=True))
    _plot(entry, track, out / "line.png")


def _plot(entry: LimitEntry, track: Track, path: Path) -> None:
    # Imported on call: matplotlib costs start-up time that only the figure needs.
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(13, 5.5), gridspec_kw={"width_ratios": [1.2, 1]})
    for edge in (track.left_edge, track.right_edge):
        closed = np.vstack([edge, edge[:1]])
        ax.plot(closed[:, 0], closed[:, 1], color="0.3", lw=0.8)
    line = entry["line"]
    sc = ax.scatter(line["x"], line["y"], c=np.asarray(line["speed"]) * 3.6, s=3, cmap="viridis")
    fig.colorbar(sc, ax=ax, label="speed (km/h)", shrink=0.8)
    ax.set_aspect("equal")
    ax.set_title(f"{entry['vehicle']} on {entry['track']}: racing line ({line['source']})", fontsize=10)
    ax2.plot(line["s"], np.asarray(line["speed"]) * 3.6, lw=1)
    ax2.set_xlabel("s (m)")
    ax2.set_ylabel("speed (km/h)")
    t_ref = entry.get("t_ref_s")
    ax2.set_title(f"T_qss {entry['t_qss_s']:.2f} s, T_pm {_fmt(entry['t_pm_s'])}, T_ref {_fmt(t_ref)}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fmt(value: float | None) -> str:
    return f"{value:.2f} s" if value is not None else "not converged"


def _origin(stats: Mapping[str, object]) -> str:
    if stats.get("shipped"):
        return " (shipped with racekit: solved once, for everyone)"
    return " (cached)" if stats.get("cache_hit") else ""


def format_entry(entry: LimitEntry) -> str:
    """The lines ``racekit optimal`` prints."""
    stats = entry["stats"]

    def wall(name: str) -> str:
        s: Mapping[str, Any] = cast("Mapping[str, Any]", stats).get(name) or {}  # a solve's statistics, by name
        return f"{s['wall_s']:.1f} s" if "wall_s" in s else "-"

    lines = [
        f"track {entry['track']} ({entry['track_length_m']} m), vehicle {entry['vehicle']}, ds {entry['ds_m']:.3g} m, "
        f"edge margin {entry['margin_m']:.3g} m" + _origin(stats),
        f"centre line at the limit (QSS): {entry['t_centre_qss_s']:.2f} s",
        f"T_qss  {entry['t_qss_s']:.2f} s   (minimum-curvature line, quasi-steady speeds; {wall('qss')})",
        f"T_pm   {_fmt(entry['t_pm_s'])}   (point mass, IPOPT {stats['pm']['status']}; {wall('pm')})",
        f"T_ref  {_fmt(entry['t_ref_s'])}   (single-track model, IPOPT {stats['ref']['status']}; {wall('ref')})",
    ]
    if entry.get("estimated"):
        lines[-1] = f"T_ref  - (no single-track model of this physics; envelope {entry.get('envelope_source')})"
        if entry.get("t_est_s") is not None:
            lines.append(
                f"estimated limit T_pm {entry['t_est_s']:.2f} s flying, {entry['t_est_standing_s']:.2f} s from rest "
                "(what evaluations compare with; an estimate, not a bound)"
            )
        else:
            lines.append("IPOPT did not converge: no estimated limit is reported")
        return "\n".join(lines)
    if entry.get("t_ref_standing_s") is not None:
        lines.append(
            f"T_ref from rest at the start line (what evaluations compare with): {entry['t_ref_standing_s']:.2f} s"
        )
    if entry.get("t_replay_flying_s") is not None:
        lines.append(
            f"T_replay {entry['t_replay_flying_s']:.2f} s (T_ref's solution replayed in the simulator, flying): "
            f"{entry['t_replay_flying_ratio']:.3f} x T_ref"
        )
    if entry.get("t_replay_s") is not None:
        lines.append(
            f"T_replay {entry['t_replay_s']:.2f} s (baseline tracking controller in the simulator, from rest): "
            f"{entry['t_replay_ratio']:.3f} x T_ref from rest"
        )
    elif entry.get("t_replay_flying_s") is None:
        lines.append("T_replay: none yet (racekit evaluate controller=baseline has not completed a lap)")
    for name, check in check_items(entry["checks"]):
        value = check.get("value")
        text = f"{value:+.4%}" if name != "pm_below_ref" and value is not None else f"{value}"
        lines.append(f"check {name}: {'ok' if check['ok'] else 'FAILED'} ({text})")
    if entry["t_ref_s"] is None:
        lines.append("IPOPT did not converge: no T_ref is reported")
    return "\n".join(lines)
