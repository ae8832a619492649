"""Figures: the driven path coloured by speed, and episode reward over training per stage."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from racekit.tracks import Track


def _draw_track(ax: Any, track: Track) -> None:
    for edge in (track.left_edge, track.right_edge):
        closed = np.vstack([edge, edge[:1]])
        ax.plot(closed[:, 0], closed[:, 1], color="0.35", lw=0.8)
    ax.plot(*track.centre[0], marker="|", color="k", ms=12)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def plot_path(track: Track, records: list[dict[str, Any]], out: Path, title: str = "") -> None:
    """The track's edges and each episode's path, coloured by speed (the thesis's figures 5.9-5.24)."""
    out.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(8, 7))
    _draw_track(ax, track)
    points = np.array([row for r in records for row in r["trajectory"]], dtype=float)
    if len(points):
        sc = ax.scatter(points[:, 2], points[:, 3], c=points[:, 5] * 3.6, s=4, cmap="viridis")
        fig.colorbar(sc, ax=ax, label="speed (km/h)", shrink=0.8)
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def plot_training(episodes_csv: Path, out: Path) -> None:
    """Episode reward against training step, one panel colour per stage (the thesis's figures 5.1-5.7)."""
    with open(episodes_csv) as handle:
        rows = list(csv.DictReader(handle))
    if not rows:
        return
    out.parent.mkdir(parents=True, exist_ok=True)
    stage = np.array([int(r["stage"]) for r in rows])
    step = np.array([int(r["step"]) for r in rows])
    reward = np.array([float(r["reward"]) for r in rows])
    fig, ax = plt.subplots(figsize=(9, 4))
    for s in np.unique(stage):
        m = stage == s
        (points,) = ax.plot(step[m], reward[m], ".", ms=3, alpha=0.5, label=f"stage {s}")
        if m.sum() >= 5:
            k = max(1, m.sum() // 20)
            smooth = np.convolve(reward[m], np.ones(k) / k, mode="valid")
            ax.plot(step[m][k - 1 :], smooth, lw=1.5, color=points.get_color())
    ax.set_xlabel("training step")
    ax.set_ylabel("episode reward")
    ax.legend(fontsize=8, ncol=4)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
