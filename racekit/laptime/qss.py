"""The quasi-steady-state speed profile on a fixed line: lateral limit, forward and backward passes."""

from __future__ import annotations

import numpy as np

from racekit.laptime.envelope import Envelope


def _forward(
    v: np.ndarray, v_cap: np.ndarray, kappa: np.ndarray, ds: np.ndarray, env: Envelope, laps: int, drag: bool
) -> None:
    """Accelerate as hard as the ellipse allows, less the cornering drag (with ``drag``), in place, ``laps`` times
    round (wrapping)."""
    n = len(v)
    for j in range(laps * n):
        i, k = j % n, (j + 1) % n
        if laps == 1 and k == 0:
            break
        ay = v[i] ** 2 * kappa[i]
        _, a_hi = env.ax_range(v[i], ay)
        if drag:
            a_hi = a_hi - env.cornering_drag(v[i], ay)
        v[k] = min(v_cap[k], v[k], float(np.sqrt(max(v[i] ** 2 + 2.0 * float(a_hi) * ds[i], 0.0))))


def _backward(v: np.ndarray, kappa: np.ndarray, ds: np.ndarray, env: Envelope, laps: int, drag: bool) -> None:
    """Brake as hard as the ellipse allows, plus the cornering drag (with ``drag``), backwards in place, ``laps``
    times round (wrapping)."""
    n = len(v)
    for j in range(laps * n):
        k = (-j - 1) % n
        i = (k + 1) % n
        if laps == 1 and i == 0:
            continue
        ay = v[i] ** 2 * kappa[i]
        a_lo, _ = env.ax_range(v[i], ay)
        if drag:
            a_lo = a_lo - env.cornering_drag(v[i], ay)
        v[k] = min(v[k], float(np.sqrt(max(v[i] ** 2 - 2.0 * float(a_lo) * ds[k], 0.0))))


def speed_profile(
    kappa: np.ndarray,
    ds: np.ndarray,
    env: Envelope,
    standing_start: bool = False,
    cornering_drag: bool = True,
) -> np.ndarray:
    """The fastest speeds (N,) at the samples of a closed line, m/s.

    Args:
        kappa: (N,) curvature of the line, 1/m.
        ds: (N,) step from each sample to the next (the last closes the loop), m.
        env: the car's envelope.
        standing_start: from rest at sample 0 to the end of one lap (the env's evaluation lap); otherwise a flying
            lap (periodic: two laps round so the start speed settles).
        cornering_drag: take the tyres' cornering drag (:meth:`Envelope.cornering_drag`) off the longitudinal
            acceleration, accelerating and braking; False: the friction ellipse alone (the envelope the point-mass
            problem sees).
    """
    v_cap = env.v_lateral(kappa)
    v = v_cap.copy()
    if standing_start:
        v[0] = 0.0
        _forward(v, v_cap, kappa, ds, env, laps=1, drag=cornering_drag)
        _backward(v, kappa, ds, env, laps=1, drag=cornering_drag)
    else:
        _forward(v, v_cap, kappa, ds, env, laps=2, drag=cornering_drag)
        _backward(v, kappa, ds, env, laps=2, drag=cornering_drag)
    return v


def lap_time(v: np.ndarray, ds: np.ndarray, closed: bool = True) -> float:
    """Lap time of a speed profile, s: ``2 ds / (v_i + v_{i+1})`` per segment (constant acceleration)."""
    nxt = np.roll(v, -1)
    seg = 2.0 * ds / np.maximum(v + nxt, 1e-9)
    return float(np.sum(seg if closed else seg[:-1]))
