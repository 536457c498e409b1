"""The input and safety stages' arithmetic (docs/design.md §2 and docs/design.md §17).

:class:`~phast.runtime.input_stage.InputStage` and :class:`~phast.runtime.safety.SafetyStage`
state the rules (their docstrings); this is what both engines compute with them:

* a sample's components are valid when each lies in [-1, 1] (NaN does not);
* the **radial deadband** of a 3-vector: magnitudes up to ``deadband`` become zero, between
  it and 1 are rescaled linearly onto (0, 1), from 1 on pass unchanged;
* the **watchdog**: the newest valid sample is used until it is older than ``timeout_s``;
* the **safety bound** of a pose command against the current pose: refused if not finite
  or degenerate, clamped into the workspace box, its step cut back along the same line and
  its rotation along the same great circle.
"""

from __future__ import annotations

import math
from typing import Any

from phast.arith import jitable
from phast.geometry import Vec3


@jitable
def components_valid(values: Any, at: int, n: int) -> bool:
    """Whether ``values[at:at + n]`` all lie in [-1, 1] (false for NaN)."""
    for j in range(at, at + n):
        v = values[j]
        if not (-1.0 <= v <= 1.0):
            return False
    return True


@jitable
def radial_deadband(x: float, y: float, z: float, deadband: float) -> Vec3:
    """The radial deadband of one 3-vector (module docstring)."""
    n = math.sqrt(x * x + y * y + z * z)
    if n <= deadband:
        return (0.0, 0.0, 0.0)
    if deadband == 0.0 or n >= 1.0:
        return (float(x), float(y), float(z))
    k = (n - deadband) / ((1.0 - deadband) * n)  # ≤ 1, so components stay within [-1, 1]
    return (x * k, y * k, z * k)


@jitable
def stale(t: float, t_sample: float, timeout_s: float) -> bool:
    """Whether a sample taken at ``t_sample`` is too old at ``t`` for the watchdog."""
    return t - t_sample > timeout_s + 1e-9


@jitable
def bound_command(command: Any, current: Any, lo: Any, hi: Any, max_step_m: float,
                  max_half_rad: float) -> tuple[Any, bool, bool]:
    """The command ``command`` bounded for a robot at ``current`` (poses), the workspace box
    ``lo``–``hi`` (m), at most ``max_step_m`` of travel and ``2 · max_half_rad`` of rotation:
    the bounded pose, whether the command was refused (the current pose is returned) and
    whether it was limited."""
    (px, py, pz), (qw, qx, qy, qz) = command
    n2 = qw * qw + qx * qx + qy * qy + qz * qz
    if not (math.isfinite(px + py + pz) and math.isfinite(n2)) or n2 < 1e-12:
        return current, True, False
    n = math.sqrt(n2)
    qw, qx, qy, qz = qw / n, qx / n, qy / n, qz / n
    limited = False
    if px < lo[0] or px > hi[0] or py < lo[1] or py > hi[1] or pz < lo[2] or pz > hi[2]:
        px = lo[0] if px < lo[0] else (hi[0] if px > hi[0] else px)
        py = lo[1] if py < lo[1] else (hi[1] if py > hi[1] else py)
        pz = lo[2] if pz < lo[2] else (hi[2] if pz > hi[2] else pz)
        limited = True
    (c0, c1, c2), (cw, cx, cy, cz) = current
    dx = px - c0
    dy = py - c1
    dz = pz - c2
    d = math.sqrt(dx * dx + dy * dy + dz * dz)
    if d > max_step_m:
        k = max_step_m / d
        # Rounding could leave the step a hair above the bound; shrink by one part in 1e12.
        k *= 1.0 - 1e-12
        px = c0 + dx * k
        py = c1 + dy * k
        pz = c2 + dz * k
        limited = True
    dot = cw * qw + cx * qx + cy * qy + cz * qz
    if dot < 0.0:
        qw, qx, qy, qz, dot = -qw, -qx, -qy, -qz, -dot
    half = math.acos(dot if dot < 1.0 else 1.0)  # half the rotation angle
    if half > max_half_rad:
        # Slerp from the current orientation by the allowed fraction of the way.
        sh = math.sin(half)
        a = math.sin(half - max_half_rad) / sh
        b = math.sin(max_half_rad) / sh
        qw, qx, qy, qz = (a * cw + b * qw, a * cx + b * qx, a * cy + b * qy, a * cz + b * qz)
        n = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
        qw, qx, qy, qz = qw / n, qx / n, qy / n, qz / n
        limited = True
    return ((px, py, pz), (qw, qx, qy, qz)), False, limited
