"""Approaching a goal past obstacles: the rule a simulated operator and the shared-autonomy
baselines use to bring a carried object to a stance beside its goal (docs/design.md §8 and
docs/design.md §16).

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


STANCE_UP_M = 0.05
"""How far above the goal's rim the robot's stance puts the object's origin (m)."""
STANCE_MARGIN_M = 0.01
"""How far beyond half the object's height short of the goal's axis the stance is (m)."""
SLOW_M = 0.05
"""Within this of the stance the robot slows down, proportionally (m)."""
LIFT_MARGIN_M = 0.04
"""The clearance the robot keeps over an obstacle's top (m)."""


@jitable
def stance_command(p: Any, c: Any, height: float, radius: float, table: Any, at: int,
                   n_boxes: int) -> tuple[float, float, float, float]:
    """The robot's linear command (normalised: full deflection = nominal speed) towards the
    pouring stance beside the goal at ``c`` for the object at ``p`` (``height`` and
    ``radius`` its cylinder's), lifting over the ``n_boxes`` obstacles from ``at`` in the
    way; and the distance (m) still to go to the stance. The stance: the object's origin
    half its height plus :data:`STANCE_MARGIN_M` short of the goal's axis, on the side it
    comes from, :data:`STANCE_UP_M` above the rim; full speed until :data:`SLOW_M` away."""
    hx = c[0] - p[0]
    hy = c[1] - p[1]
    n = math.sqrt(hx * hx + hy * hy)
    if n > 1e-6:
        hx = hx / n
        hy = hy / n
    else:
        hx = 1.0
        hy = 0.0
    back = 0.5 * height + STANCE_MARGIN_M
    g0 = c[0] - back * hx
    g1 = c[1] - back * hy
    g2 = c[2] + STANCE_UP_M
    e0 = g0 - p[0]
    e1 = g1 - p[1]
    e2 = g2 - p[2]
    err = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
    if n_boxes > 0:
        lifted, l0, l1, l2 = lift_over(table, at, n_boxes, p[0], p[1], p[2], g0, g1, g2,
                                       0.5 * height, radius + 0.03, LIFT_MARGIN_M)
        if lifted:
            d = math.sqrt(l0 * l0 + l1 * l1 + l2 * l2)
            if d < 1e-9:
                return 0.0, 0.0, 0.0, err
            q = d / SLOW_M
            f = (q if q < 1.0 else 1.0) / d
            return l0 * f, l1 * f, l2 * f, err
    if err < 1e-9:
        return 0.0, 0.0, 0.0, 0.0
    q = err / SLOW_M
    f = (q if q < 1.0 else 1.0) / err
    return e0 * f, e1 * f, e2 * f, err


@jitable
def blend_share(p: float, alpha_max: float, p0: float) -> float:
    """``blend``'s arbitration: the robot's share ``α = α_max · clip((p − p₀)/(1 − p₀), 0,
    1)`` of the linear command for the most likely goal's probability ``p``."""
    q = (p - p0) / (1.0 - p0)
    q = q if q > 0.0 else 0.0
    return alpha_max * (q if q < 1.0 else 1.0)


@jitable
def tip_gate(p: Any, c: Any, w0: float, w1: float, gate: float,
             rate: float) -> tuple[float, float]:
    """``auto``'s pour/stop gate: the tipping the user's angular input ``w`` asks for, as
    ``±rate`` about ``ẑ × ĥ`` (``ĥ`` horizontal to the goal at ``c``) when its component
    there is beyond ``gate``, else nothing."""
    hx = c[0] - p[0]
    hy = c[1] - p[1]
    n = math.sqrt(hx * hx + hy * hy)
    if n == 0.0:
        n = 1.0
    ax = -hy / n
    ay = hx / n
    ask = w0 * ax + w1 * ay
    k = rate if ask > gate else (-rate if ask < -gate else 0.0)
    return k * ax, k * ay
