"""The reference line the solvers work on: the track's centre line as a periodic spline, resampled every ``ds``.

Everything downstream (the minimum-curvature QP, the speed profiles, the optimal-control problems) is written in
the arc length ``s`` of this line, with lateral offsets ``n`` along its left normals (left positive, as the Track's
``d``), so the bounds ``-w_right <= n <= w_left`` are exactly the env's off-road rule for the car's reference point.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline
from scipy.ndimage import gaussian_filter1d

from racekit.tracks import Track


@dataclass(frozen=True)
class Reference:
    """A closed line sampled every ``ds`` along its arc length (no repeated closing point).

    Args:
        s: (N,) arc length of the samples, ``s[0] = 0``, m.
        xy: (N, 2) points, m.
        heading: (N,) tangent heading, rad.
        kappa: (N,) signed curvature, left turn positive, 1/m.
        normal: (N, 2) unit left normals.
        w_left: (N,) distance to the left edge along the normal, m.
        w_right: (N,) distance to the right edge along the normal, m.
        length: arc length of the whole loop, m.
    """

    s: np.ndarray
    xy: np.ndarray
    heading: np.ndarray
    kappa: np.ndarray
    normal: np.ndarray
    w_left: np.ndarray
    w_right: np.ndarray
    length: float

    @property
    def ds(self) -> np.ndarray:
        """(N,) length of the step from each sample to the next (the last one closes the loop), m."""
        return np.diff(np.append(self.s, self.length))


def _periodic_spline(points: np.ndarray) -> tuple[CubicSpline, float]:
    """A periodic cubic spline through the closed polyline ``points`` (N, 2), parametrised by chord length."""
    closed = np.vstack([points, points[:1]])
    chord = np.linalg.norm(np.diff(closed, axis=0), axis=1)
    u = np.concatenate([[0.0], np.cumsum(chord)])
    return CubicSpline(u, closed, bc_type="periodic"), float(u[-1])


def resample_loop(points: np.ndarray, ds: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
    """Resample a closed polyline every ``ds`` of spline arc length.

    Returns:
        (xy (N, 2), heading (N,), kappa (N,), u (N,) spline parameter of each sample, length).
    """
    spline, u_end = _periodic_spline(points)
    # Arc length of the spline by dense quadrature, then invert it for equal steps.
    dense = np.linspace(0.0, u_end, max(20 * len(points), int(8 * u_end / ds)) + 1)
    speed = np.linalg.norm(spline(dense, 1), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(dense))])
    length = float(arc[-1])
    n = max(round(length / ds), 8)
    u = np.interp(np.arange(n) * length / n, arc, dense)
    d1, d2 = spline(u, 1), spline(u, 2)
    heading = np.arctan2(d1[:, 1], d1[:, 0])
    kappa = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.linalg.norm(d1, axis=1) ** 3
    return spline(u), heading, kappa, u, length


def reference_line(track: Track, ds: float, smooth_m: float | None = None) -> Reference:
    """The track's centre line, smoothed, as a :class:`Reference` sampled every ``ds`` metres.

    Measured centre lines carry kinks (a DeepRacer route has points with a 0.3 m radius on a 0.76 m wide road;
    TUM circuits a few 6 m ones on 11 m): where the radius is below the half width the curvilinear coordinates fold
    over and an optimiser finds bogus shortcuts. So the line is smoothed first (a periodic Gaussian along its arc
    length) and the widths are measured from the smoothed line to the track's own edges (its projection), so the
    road, and the env's off-road rule, are unchanged.

    Args:
        track: the track.
        ds: grid step, m.
        smooth_m: standard deviation of the smoothing, m of arc length (default: half the median road width;
            0 for none).
    """
    width = float(np.median(np.asarray(track.w_left) + np.asarray(track.w_right)))
    sigma = 0.5 * width if smooth_m is None else smooth_m
    xy, heading, kappa, _, length = resample_loop(np.asarray(track.centre), ds)
    if sigma > 0:
        step = length / len(xy)
        smooth = np.stack([gaussian_filter1d(xy[:, i], sigma / step, mode="wrap") for i in range(2)], axis=1)
        xy, heading, kappa, _, length = resample_loop(smooth, ds)
    return measured(track, xy, heading, kappa, length)


def measured(track: Track, xy: np.ndarray, heading: np.ndarray, kappa: np.ndarray, length: float) -> Reference:
    """A :class:`Reference` of an equally spaced closed line, its widths measured to the track's edges through the
    track's projection (the distance the env's off-road rule sees, to first order in the heading difference)."""
    proj = track.project(xy)
    w_left, w_right = track.widths_at(proj.s)
    n = len(xy)
    normal = np.stack([-np.sin(heading), np.cos(heading)], axis=1)
    return Reference(
        s=np.arange(n) * length / n, xy=xy, heading=heading, kappa=kappa, normal=normal,
        w_left=np.asarray(w_left) - proj.d, w_right=np.asarray(w_right) + proj.d, length=length,
    )  # fmt: skip


def resample(ref_from: Reference, ref_to: Reference, values: np.ndarray) -> np.ndarray:
    """Values on ``ref_from``'s grid at ``ref_to``'s points, linear and periodic, by share of the lap (the two lines
    are the same track's at different grid steps, so their lengths differ by the discretisation only)."""
    s = ref_to.s * ref_from.length / ref_to.length
    return np.interp(s, ref_from.s, values, period=ref_from.length)


def default_ds(track: Track, wheelbase_m: float) -> float:
    """The grid step for a track: ``min(2.5 m, R_min / 4)``, scaled down with the car (a tenth of the wheelbase
    at least 10 times over: 2.5 m for a 3 m saloon, ~0.03 m for a 1/18 car), never below 1 cm.

    Args:
        track: the track.
        wheelbase_m: the car's wheelbase, m.
    """
    probe = reference_line(track, min(1.0, track.length / 400))
    r_min = 1.0 / max(float(np.max(np.abs(probe.kappa))), 1e-6)
    return float(max(min(2.5, r_min / 4.0, 0.85 * wheelbase_m), 0.01))


def lateral_bounds(ref: Reference, margin_m: float) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) bounds (N,) of the lateral offset: the road minus ``margin_m`` on each side, and on the inside
    of a bend never past 80 % of the way to its centre of curvature (``n kappa <= 0.8``: the curvilinear
    coordinates stay one-to-one). A point narrower than twice the margin is pinned to its middle."""
    lo = -ref.w_right + margin_m
    hi = ref.w_left - margin_m
    k = ref.kappa
    with np.errstate(divide="ignore"):
        hi = np.where(k > 0, np.minimum(hi, 0.8 / np.maximum(k, 1e-12)), hi)
        lo = np.where(k < 0, np.maximum(lo, -0.8 / np.maximum(-k, 1e-12)), lo)
    mid = 0.5 * (lo + hi)
    return np.minimum(lo, mid), np.maximum(hi, mid)
