"""The serving task's step: the liquid (whatever leaves the cup is spilled), the clearances,
and where the cup is on the path (its progress, its distance from the path and from the
set-down point). The trial is over when the cup touches an obstacle or comes within the
set-down tolerance of the path's end."""

from __future__ import annotations

import math
from typing import Any

from phast.arith import jitable
from phast.arith.clearance import watch_step
from phast.arith.liquid import liquid_step
from phast.arith.paths import path_closest


@jitable
def measure(tp: Any, ts: Any, pose: Any, data: Any) -> None:
    """Where the cup at ``pose`` is on the path: progress, distance from the path (its
    largest so far) and from the set-down point."""
    (p0, p1, p2), _ = pose
    cp = path_closest(data, tp.path_at, tp.path_n, p0, p1, p2, ts.hint)
    ts.hint = cp[8]
    if cp[7] > ts.max_path_error_m:
        ts.max_path_error_m = cp[7]
    ts.progress = cp[0] / tp.path_length_m
    e = tp.path_end
    dx, dy, dz = p0 - e[0], p1 - e[1], p2 - e[2]
    ts.place_d = math.sqrt(dx * dx + dy * dy + dz * dz)


@jitable
def serve_step(tp: Any, ts: Any, pose: Any, dt: float, data: Any) -> bool:
    """The task's step (module docstring); ``True`` when the trial is over."""
    liquid_step(tp, ts, pose, dt, data)
    if ts.tilt_deg > ts.max_tilt_deg:
        ts.max_tilt_deg = ts.tilt_deg
    hit = watch_step(tp, ts, pose)
    measure(tp, ts, pose, data)
    return hit or ts.place_d <= tp.place_tolerance_m
