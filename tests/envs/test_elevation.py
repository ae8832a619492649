"""Elevation: the elevation-angle observation reads the road grade under the car, signed by the driving direction,
and gravity along the grade slows a car climbing and speeds one descending, by g sin(grade)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from racekit.backends.base import Controls
from racekit.core.config import load_spec
from racekit.envs import RaceCore

HILLY = [
    "experiment=thesis_formulation",  # its elevation_angle observation
    "track=generated",
    "track.elevation_amplitude=15.0",
    "track.seed=3",
    "+observation.elevation_angle.normalize=false",
]


def _core(n: int) -> RaceCore:
    core = RaceCore(load_spec(HILLY), n=n, seed=0)
    core.set_stage(1.0, random_start=None)
    core.reset()
    return core


def test_elevation_angle_is_the_grade_under_the_car() -> None:
    core = _core(1)
    track = core.track
    assert track.has_elevation and np.abs(track.grade).max() > 0.01
    column = list(core.spec.observation).index("elevation_angle")
    offsets = np.cumsum([0] + [c.size for c in core.observers])
    for _ in range(40):
        result = core.step(np.array([[0.6, 0.0]]))
        if result.terminated[0] or result.truncated[0]:
            break
        expected = track.grade_at(core.snap.s) * np.cos(core.snap.heading_error)
        assert result.obs[0, offsets[column]] == pytest.approx(float(expected[0]), abs=1e-6)
        assert core.backend.state.z[0] == pytest.approx(float(track.elevation_at(core.snap.s)[0]), abs=1e-9)


def test_gravity_along_the_grade() -> None:
    """Two cars coasting at the same speed on the steepest segment, one climbing, one descending (placed against the
    direction of travel): their accelerations differ by 2 g sin(grade), resistances being the same."""
    core = _core(2)
    track = core.track
    j = int(np.argmax(np.abs(track.grade)))
    s = float(track.s[j] + 0.5 * track.seg_len[j])
    (point,), (heading,), _, _, _ = track.frame_at(np.array([s]))
    up = heading if track.grade[j] > 0 else heading + math.pi
    backend = core.backend
    backend.place(
        np.arange(2), np.full(2, point[0]), np.full(2, point[1]), np.array([up, up + math.pi]), np.full(2, 20.0)
    )
    grade = abs(float(track.grade[j]))
    backend.state.pitch[:] = [grade, -grade]
    zero = np.zeros(2)
    backend.advance(Controls(throttle=zero, brake=zero, steer=zero), 0.1)
    accel = (backend.state.vx - 20.0) / 0.1
    assert accel[1] - accel[0] == pytest.approx(2 * 9.81 * math.sin(grade), rel=0.02)
