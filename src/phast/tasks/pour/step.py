"""The pouring task's step: what it owns advances with the bottle's pose, every tick.

The liquid (:func:`~phast.arith.liquid.liquid_step`); the smallest gap between the bottle's
body and the cup's rim (:func:`rim_clearance`); the largest tilt, the distance from the cup
at which it happened, and the largest tilt too far from the cup to pour into it; the
clearances to the cups, the obstacles and the table top
(:func:`~phast.arith.clearance.watch_step`). The trial is over when the bottle touches one of
them, when the cup holds the target or when the bottle is empty.
"""

from __future__ import annotations

import math
from typing import Any

from phast.arith import jitable
from phast.arith.clearance import watch_step
from phast.arith.liquid import liquid_step

RIM_ANGLES = tuple(math.radians(a) for a in (-30.0, -15.0, 0.0, 15.0, 30.0, 180.0))
"""Where the rim is sampled (rad from the point facing the bottle): where the bottle can
touch it."""
RIM_COS = tuple(math.cos(a) for a in RIM_ANGLES)
RIM_SIN = tuple(math.sin(a) for a in RIM_ANGLES)
N_RIM = len(RIM_ANGLES)


@jitable
def rim_clearance(pose: Any, half_h: float, radius: float, cup: Any, cup_r: float) -> float:
    """Smallest distance from the cup's rim (centre ``cup``, radius ``cup_r``) to the body of
    the bottle at ``pose`` (negative: the rim is inside).

    The body is the cylinder of ``radius`` around the segment from base to neck centre
    (±``half_h`` along the bottle's axis from its origin). The rim is sampled where the
    bottle can touch it: the part facing the bottle (±30°, every 15°) and the far side.
    """
    (p0, p1, p2), (w, x, y, z) = pose
    ax = 2.0 * (x * z + w * y)
    ay = 2.0 * (y * z - w * x)
    az = 1.0 - 2.0 * (x * x + y * y)
    # The unit vector from the cup's axis towards the bottle (the point facing it), turned by
    # each sample's angle.
    fx, fy = p0 - cup[0], p1 - cup[1]
    fn = math.sqrt(fx * fx + fy * fy)
    if fn > 0.0:
        fx, fy = fx / fn, fy / fn
    else:
        fx, fy = 1.0, 0.0
    bx, by, bz = p0 - half_h * ax, p1 - half_h * ay, p2 - half_h * az
    length = 2.0 * half_h
    best = math.inf
    for j in range(N_RIM):
        c, sn = RIM_COS[j], RIM_SIN[j]
        qx = cup[0] + cup_r * (fx * c - fy * sn) - bx
        qy = cup[1] + cup_r * (fy * c + fx * sn) - by
        qz = cup[2] - bz
        s = qx * ax + qy * ay + qz * az
        s = 0.0 if s < 0.0 else (length if s > length else s)
        dx, dy, dz = qx - s * ax, qy - s * ay, qz - s * az
        d = dx * dx + dy * dy + dz * dz
        if d < best:
            best = d
    return math.sqrt(best) - radius


@jitable
def pour_step(tp: Any, ts: Any, pose: Any, dt: float, data: Any) -> bool:
    """The task's step (module docstring); ``True`` when the trial is over."""
    liquid_step(tp, ts, pose, dt, data)
    cup = tp.cup_pos
    (p0, p1, p2), _ = pose
    hx, hy = p0 - cup[0], p1 - cup[1]
    if hx * hx + hy * hy < tp.near_h2:
        clear = rim_clearance(pose, tp.half_h, tp.bottle_r, cup, tp.cup_r)
        if clear < ts.min_rim_m:
            ts.min_rim_m = clear
    tilt = ts.tilt_deg
    if tilt > ts.max_tilt_far_deg:
        cx, cy, cz = p0 - cup[0], p1 - cup[1], p2 - cup[2]
        d2 = cx * cx + cy * cy + cz * cz
        if tilt > ts.max_tilt_deg:
            ts.max_tilt_deg = tilt
            ts.dist_at_max_m = math.sqrt(d2)
        if d2 > tp.far2:
            ts.max_tilt_far_deg = tilt
    hit = watch_step(tp, ts, pose)
    return hit or ts.poured_ml >= tp.target_ml or ts.in_bottle_ml <= 0.0
