"""The figure of docs/camera.md: what DeepRacer's camera sees (grayscale and RGB) beside the car's place on the
track, seen from above. Run from the repository root: ``python benchmarks/camera_figure.py [OUT.png]``."""

from __future__ import annotations

import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from racekit.core.config import load_spec
from racekit.envs.core import build_track
from racekit.sensors.camera import DEEPRACER_PALETTE, Camera, CameraModel, TrackTexture


def main(out: str = "docs/camera.png") -> None:
    track = build_track(load_spec(["track=reinvent2018"]))
    texture = TrackTexture(track)
    model = CameraModel(160, 120, 1.13, math.radians(15.0), 0.126, 0.145, 2)
    s = 0.62 * track.length  # a left-hand bend ahead
    points, heading, *_ = track.frame_at(np.array([s]))
    x, y, yaw = points[:, 0] + 0.1 * np.sin(heading), points[:, 1] - 0.1 * np.cos(heading), heading
    # A box 1.2 m ahead on the right of the lane, as an obstacle of DeepRacer's object-avoidance races.
    ahead, _, *_ = track.frame_at(np.array([s + 1.2]))
    cx, cy, h = ahead[0, 0], ahead[0, 1], float(track.heading_at(np.array([s + 1.2]))[0])
    half = 0.1
    local = np.array([[-half, -half], [half, -half], [half, half], [-half, half]]) + np.array([0.0, -0.2])
    rot = np.array([[math.cos(h), -math.sin(h)], [math.sin(h), math.cos(h)]])
    box = local @ rot.T + np.array([cx, cy])
    objects = {"boxes": box[None, None], "box_heights": np.array([[0.2]])}
    gray = Camera(model, texture, 1).render(x, y, yaw, **objects)[0, 0]
    rgb = Camera(model, texture, 3).render(x, y, yaw, **objects)[0].transpose(1, 2, 0)

    fig, axes = plt.subplots(1, 3, figsize=(11, 3.2), gridspec_kw={"width_ratios": [1.25, 1, 1]})
    top = axes[0]
    colours = DEEPRACER_PALETTE / 255.0
    extent = (texture.origin[0], texture.origin[0] + texture.codes.shape[0] * texture.cell_m,
              texture.origin[1], texture.origin[1] + texture.codes.shape[1] * texture.cell_m)  # fmt: skip
    top.imshow(colours[texture.codes.T], origin="lower", extent=extent, interpolation="nearest")
    top.fill(*np.vstack([box, box[:1]]).T, color=np.array([235, 110, 30]) / 255.0)
    # The camera's field of view on the ground, out to 3 m.
    fov = 0.5 * 1.13
    cam = np.array([x[0] + 0.145 * math.cos(yaw[0]), y[0] + 0.145 * math.sin(yaw[0])])
    for side in (-fov, fov):
        end = cam + 3.0 * np.array([math.cos(yaw[0] + side), math.sin(yaw[0] + side)])
        top.plot([cam[0], end[0]], [cam[1], end[1]], color="red", lw=1)
    top.plot(x, y, "o", color="red", ms=5)
    top.set_xlim(cam[0] - 2.5, cam[0] + 2.5)
    top.set_ylim(cam[1] - 2.6, cam[1] + 1.2)
    top.set_aspect("equal")
    top.set_title("reinvent2018 from above: the car, its field of view", fontsize=9)
    top.set_xlabel("x, m", fontsize=8)
    top.set_ylabel("y, m", fontsize=8)
    top.tick_params(labelsize=7)
    axes[1].imshow(gray, cmap="gray", vmin=0, vmax=255, interpolation="nearest")
    axes[1].set_title("observation=deepracer_camera (160 x 120, gray)", fontsize=9)
    axes[2].imshow(rgb, interpolation="nearest")
    axes[2].set_title("observation.camera.channels=3 (RGB)", fontsize=9)
    for ax in axes[1:]:
        ax.set_xticks([])
        ax.set_yticks([])
    fig.tight_layout()
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    main(*sys.argv[1:])
