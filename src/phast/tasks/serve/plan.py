"""What the simulated operator sees of serving and what it wants (docs/design.md §8).

It sees the cup and its spill (:func:`perceive`) and wants what :func:`decide` says: pursue a
point ``lookahead_m`` ahead on the path at ``speed`` (a fraction of full deflection), aiming
straight at the path's end once within ``lookahead_m`` of it and slowing down within
``slow_m`` of it; right the cup (``lean_gain``) whenever it sees it tilted more than a degree.

A person carrying a full cup walks a steady, unhurried pace and slows down to set it down;
pure pursuit is the usual model of steering along a path (Coulter, "Implementation of the
pure pursuit path tracking algorithm", CMU-RI-TR-92-01, 1992).
"""

from __future__ import annotations

import math
from typing import Any

from phast.arith import jitable
from phast.arith.paths import path_at, path_closest
from phast.arith.tasks import intend
from phast.tasks.serve.records import O_AXIS, O_SPILLED

PLAN_SETTINGS: dict[str, float] = {"speed": 0.8, "lookahead_m": 0.06, "slow_m": 0.08,
                                   "lean_gain": 2.0}
"""The serving plan's settings and their defaults (module docstring)."""


@jitable
def serve_perceive(tp: Any, ts: Any, pose: Any, ring: Any, r: int) -> None:
    """What the operator sees (the cup's position and axis, the spill), into ``ring[r]``."""
    (p0, p1, p2), (w, x, y, z) = pose
    row = ring[r]
    row[0] = p0
    row[1] = p1
    row[2] = p2
    row[O_AXIS] = 2.0 * (x * z + w * y)
    row[O_AXIS + 1] = 2.0 * (y * z - w * x)
    row[O_AXIS + 2] = 1.0 - 2.0 * (x * x + y * y)
    row[O_SPILLED] = ts.spilled_ml


@jitable
def serve_decide(tp: Any, ts: Any, s: Any, ring: Any, r: int, now: float, data: Any) -> float:
    """The plan's decision on the observation ``ring[r]`` (module docstring): the intent into
    the operator's record ``s``; how long a move-and-wait operator holds it (s)."""
    row = ring[r]
    p0, p1, p2 = row[0], row[1], row[2]
    cp = path_closest(data, tp.path_at, tp.path_n, p0, p1, p2, ts.plan_hint)
    ts.plan_hint = cp[8]
    end = tp.path_end
    dx, dy, dz = p0 - end[0], p1 - end[1], p2 - end[2]
    to_end = math.sqrt(dx * dx + dy * dy + dz * dz)
    if to_end <= tp.lookahead_m or cp[0] + tp.lookahead_m >= tp.path_length_m:
        t0, t1, t2 = end[0], end[1], end[2]
    else:
        t0, t1, t2, _, _, _ = path_at(data, tp.path_at, tp.path_n, cp[0] + tp.lookahead_m)
    ex, ey, ez = t0 - p0, t1 - p1, t2 - p2
    err = math.sqrt(ex * ex + ey * ey + ez * ez)
    q = to_end / tp.plan_slow_m
    speed = tp.plan_speed * tp.nominal_speed * (q if q < 1.0 else 1.0)
    k = speed / err if err > 1e-9 else 0.0
    v0, v1, v2 = ex * k, ey * k, ez * k
    a0, a1, a2 = row[O_AXIS], row[O_AXIS + 1], row[O_AXIS + 2]
    w0 = w1 = 0.0
    if a2 < tp.upright_cos:
        # a × ẑ turns the axis upright, its magnitude the sine of the tilt.
        w0 = tp.lean_gain * a1
        w1 = -tp.lean_gain * a0
    intend(s, v0, v1, v2, w0, w1, 0.0, 0.0, 0.0, 0.0)
    return 0.95 * err / (1e-9 if speed < 1e-9 else speed)
