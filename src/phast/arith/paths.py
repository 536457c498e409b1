"""Paths' arithmetic: the closest point of a polyline and the point at an arc length.

A path (:class:`phast.paths.PathCurve`) is kept as a dense polyline with its cumulative arc
length; in a flat table from offset ``at``: the ``n`` points' ``x, y, z`` (``3 n`` numbers),
then the ``n`` arc lengths (m from the start). :func:`path_closest` searches the segments
near a hint (the segment found last tick) first and the whole polyline when the local
result is not clearly the closest; :func:`path_at` interpolates between samples. Both
engines call them: the reference's path objects, ``FollowPath``, ``PathProgress``, the
serving task and its operator.
"""

from __future__ import annotations

import math
from typing import Any

from phast.arith import jitable

WINDOW = 3
"""Segments searched on either side of a hint before the whole path is."""

ClosestPoint = tuple[float, float, float, float, float, float, float, float, int]
"""``(s, x, y, z, tx, ty, tz, distance, segment)``: arc length, point, unit tangent, the
distance from the query point, the segment's index."""


@jitable
def _search(table: Any, at: int, n: int, px: float, py: float, pz: float, lo: int,
            hi: int) -> ClosestPoint:
    """The closest point among segments ``lo .. hi - 1``."""
    cum = at + 3 * n
    best = math.inf
    best_i = lo
    best_f = 0.0
    for i in range(lo, hi):
        a = at + 3 * i
        ax, ay, az = table[a], table[a + 1], table[a + 2]
        dx, dy, dz = table[a + 3] - ax, table[a + 4] - ay, table[a + 5] - az
        ex, ey, ez = px - ax, py - ay, pz - az
        ll = dx * dx + dy * dy + dz * dz
        f = (ex * dx + ey * dy + ez * dz) / ll if ll > 0.0 else 0.0
        f = 0.0 if f < 0.0 else (1.0 if f > 1.0 else f)
        rx, ry, rz = ex - f * dx, ey - f * dy, ez - f * dz
        d2 = rx * rx + ry * ry + rz * rz
        if d2 < best:
            best = d2
            best_i = i
            best_f = f
    a = at + 3 * best_i
    ax, ay, az = table[a], table[a + 1], table[a + 2]
    dx, dy, dz = table[a + 3] - ax, table[a + 4] - ay, table[a + 5] - az
    seg = table[cum + best_i + 1] - table[cum + best_i]
    inv = 1.0 / seg if seg > 0.0 else 0.0
    return (table[cum + best_i] + best_f * seg, ax + best_f * dx, ay + best_f * dy,
            az + best_f * dz, dx * inv, dy * inv, dz * inv, math.sqrt(best), best_i)


@jitable
def path_closest(table: Any, at: int, n: int, px: float, py: float, pz: float,
                 hint: int) -> ClosestPoint:
    """The closest point of the path (``n`` points from ``at``) to ``p`` (module docstring)."""
    segments = n - 1
    if 0 <= hint < segments:
        lo = hint - WINDOW
        lo = 0 if lo < 0 else lo
        hi = hint + WINDOW + 1
        hi = segments if hi > segments else hi
        local = _search(table, at, n, px, py, pz, lo, hi)
        k = local[8]
        inner = (k > lo or lo == 0) and (k < hi - 1 or hi == segments)
        cum = at + 3 * n
        if inner and local[7] < 0.5 * (table[cum + hi] - table[cum + lo]):
            return local
    return _search(table, at, n, px, py, pz, 0, segments)


@jitable
def path_at(table: Any, at: int, n: int, s_m: float) -> tuple[float, float, float, float,
                                                             float, float]:
    """The point and unit tangent at arc length ``s_m`` (clamped to the path)."""
    cum = at + 3 * n
    length = table[cum + n - 1]
    s = 0.0 if s_m < 0.0 else (length if s_m > length else s_m)
    # the last sample at or before s (bisect_right − 1), within the segments
    lo, hi = 0, n
    while lo < hi:
        mid = (lo + hi) // 2
        if s < table[cum + mid]:
            hi = mid
        else:
            lo = mid + 1
    i = lo - 1
    i = 0 if i < 0 else (n - 2 if i > n - 2 else i)
    a = at + 3 * i
    ax, ay, az = table[a], table[a + 1], table[a + 2]
    tx, ty, tz = table[a + 3] - ax, table[a + 4] - ay, table[a + 5] - az
    seg = table[cum + i + 1] - table[cum + i]
    f = (s - table[cum + i]) / seg if seg > 0.0 else 0.0
    inv = 1.0 / seg if seg > 0.0 else 0.0
    return (ax + f * tx, ay + f * ty, az + f * tz, tx * inv, ty * inv, tz * inv)
