"""Approaching a goal past obstacles: the rule a simulated operator and the shared-autonomy
baselines use to bring a carried object to a stance beside its goal (docs/design.md §8, §16).

Obstacles are rows ``(x, y, horizontal radius, top z)`` (m) in a flat table. Moving the
object's origin from ``c`` towards ``g``, an obstacle is in the way when it lies ahead
within the object's reach of the straight line; then :func:`lift_over` aims straight up
while the object is close and too low to clear it, and on towards ``g`` at a height that
clears it until past it.
"""

from __future__ import annotations

import math
from typing import Any

from phast.arith import jitable


@jitable
def lift_over(table: Any, at: int, n: int, c0: float, c1: float, c2: float, g0: float,
              g1: float, g2: float, half_h: float, reach: float,
              margin: float) -> tuple[bool, float, float, float]:
    """The displacement (m) to aim for instead of ``g − c`` while one of the ``n`` obstacles
    from ``at`` is in the way and too high to pass, flagged ``True``; ``False`` when none is.
    ``half_h`` is how far the object reaches below its origin, ``reach`` how far sideways,
    ``margin`` the clearance kept over an obstacle's top."""
    dx = g0 - c0
    dy = g1 - c1
    length = math.sqrt(dx * dx + dy * dy)
    if length < 1e-6:
        return (False, 0.0, 0.0, 0.0)
    for k in range(n):
        b = at + 4 * k
        ox, oy, radius, top = table[b], table[b + 1], table[b + 2], table[b + 3]
        s = ((ox - c0) * dx + (oy - c1) * dy) / length
        if s < -radius - reach or s > length + radius:
            continue  # behind the object or beyond the goal
        px = c0 + s * dx / length
        py = c1 + s * dy / length
        ex = ox - px
        ey = oy - py
        if math.sqrt(ex * ex + ey * ey) > radius + reach:
            continue
        need = top + half_h + margin
        if c2 < need - 0.005 and s - radius - reach < 0.05:
            return (True, 0.0, 0.0, need - c2 + 0.01)  # close and too low: straight up
        up = need - c2
        rise = g2 - c2
        return (True, dx, dy, rise if rise > up else up)  # keep above it until past
    return (False, 0.0, 0.0, 0.0)
