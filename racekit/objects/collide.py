"""Contact between a car's footprint and the objects' rectangles, compiled.

Objects are packed per car as ``(N, M, 6)`` rows ``[x, y, cos(yaw), sin(yaw), half_length, half_width]``
(:attr:`racekit.objects.world.ObjectWorld.packed`); a car's footprint is the rectangle of its length and width
around its reference point. Two rectangles touch when no axis of either separates them (the separating-axis
test), so a thin object cannot slip between a car's corners. The simple2d backend calls :func:`first_contact`
inside its integration loop (every internal step); other backends get :func:`contacts` once per env step.
"""

from __future__ import annotations

import math

import numba
import numpy as np

# Columns of the packed object rows.
OBJ_X, OBJ_Y, OBJ_COS, OBJ_SIN, OBJ_HALF_LENGTH, OBJ_HALF_WIDTH = 0, 1, 2, 3, 4, 5
OBJ_COLUMNS = 6


@numba.njit(cache=True, inline="always")
def _separated(
    ax: float, ay: float, ac: float, as_: float, al: float, aw: float,
    bx: float, by: float, bc: float, bs: float, bl: float, bw: float,
) -> bool:  # fmt: skip  # pragma: no cover - compiled
    """Whether one of rectangle a's two axes separates it from rectangle b."""
    dx, dy = bx - ax, by - ay
    # a's long axis (c, s), then its short axis (-s, c): b's half extent on each against the centres' gap.
    for k in range(2):
        ux, uy = (ac, as_) if k == 0 else (-as_, ac)
        half_a = al if k == 0 else aw
        half_b = bl * abs(bc * ux + bs * uy) + bw * abs(-bs * ux + bc * uy)
        if abs(dx * ux + dy * uy) > half_a + half_b:
            return True
    return False


@numba.njit(cache=True)
def first_contact(
    i: int, x: float, y: float, yaw: float, half_length: float, half_width: float, objs: np.ndarray
) -> int:  # pragma: no cover - compiled
    """The first of car ``i``'s objects its footprint at ``(x, y, yaw)`` touches, -1 for none.

    Args:
        i: the car (its row of ``objs``).
        x, y, yaw: the footprint's centre and heading, m and rad.
        half_length, half_width: half the car's length and width, m.
        objs: ``(N, M, 6)`` packed objects.
    """
    c, s = math.cos(yaw), math.sin(yaw)
    for j in range(objs.shape[1]):
        o = objs[i, j]
        ox, oy, oc, os_, ol, ow = o[0], o[1], o[2], o[3], o[4], o[5]
        # A quick reject on the distance first: most objects are far away.
        reach = half_length + half_width + ol + ow
        if abs(ox - x) > reach or abs(oy - y) > reach:
            continue
        if _separated(x, y, c, s, half_length, half_width, ox, oy, oc, os_, ol, ow):
            continue
        if _separated(ox, oy, oc, os_, ol, ow, x, y, c, s, half_length, half_width):
            continue
        return j
    return -1


@numba.njit(cache=True)
def contacts(
    x: np.ndarray, y: np.ndarray, yaw: np.ndarray, half_length: float, half_width: float, objs: np.ndarray,
    out: np.ndarray,
) -> None:  # fmt: skip  # pragma: no cover - compiled
    """:func:`first_contact` of every car into ``out`` ``(N,)`` where it is -1 (a contact already recorded this step
    stands)."""
    for i in range(x.shape[0]):
        if out[i] < 0:
            out[i] = first_contact(i, x[i], y[i], yaw[i], half_length, half_width, objs)


def corners(objs: np.ndarray) -> np.ndarray:
    """``(N, M, 4, 2)`` corners of the packed objects' rectangles, counter-clockwise from front left."""
    x, y, c, s = objs[..., OBJ_X], objs[..., OBJ_Y], objs[..., OBJ_COS], objs[..., OBJ_SIN]
    hl, hw = objs[..., OBJ_HALF_LENGTH], objs[..., OBJ_HALF_WIDTH]
    local = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
    lx = local[:, 0] * hl[..., None]
    ly = local[:, 1] * hw[..., None]
    out = np.empty((*x.shape, 4, 2))
    out[..., 0] = x[..., None] + c[..., None] * lx - s[..., None] * ly
    out[..., 1] = y[..., None] + s[..., None] * lx + c[..., None] * ly
    return out
