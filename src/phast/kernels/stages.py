"""The input stage and the safety stage (:mod:`phast.runtime.input_stage`,
:mod:`phast.runtime.safety`) for one trial of a batch."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from phast.kernels.records import Record


@njit(cache=True)
def _radial(u: np.ndarray, at: int, x: float, y: float, z: float, db: float) -> None:
    """The radial deadband of one 3-vector, written to ``u[at:at + 3]``."""
    n = math.sqrt(x * x + y * y + z * z)
    if n <= db:
        u[at] = 0.0
        u[at + 1] = 0.0
        u[at + 2] = 0.0
        return
    if db == 0.0 or n >= 1.0:
        u[at] = x
        u[at + 1] = y
        u[at + 2] = z
        return
    k = (n - db) / ((1.0 - db) * n)
    u[at] = x * k
    u[at + 1] = y * k
    u[at + 2] = z * k


@njit(cache=True)
def input_update(s: Record, sc: Record, t: float, present: bool, dims: int,
                 values: np.ndarray, ts: float) -> bool:
    """Take the tick's sample (if ``present``: ``dims`` components at ``values[2:]``);
    ``True`` when the stage passes ``s.u`` on, ``False`` for hold (``InputStage.update``)."""
    if present:
        good = dims == 3 or dims == 6
        if good:
            for j in range(2, 2 + dims):
                v = values[j]
                if not (-1.0 <= v <= 1.0):
                    good = False
                    break
        if good:
            db = sc.deadband
            u = s.u
            _radial(u, 0, values[2], values[3], values[4], db)
            if dims == 6:
                _radial(u, 3, values[5], values[6], values[7], db)
            s.u_dims = dims
            s.has_u = 1
            s.t_u = ts
            s.accepted += 1
        else:
            s.rejected += 1
            s.has_u = 0
    if not s.has_u:
        return False
    if t - s.t_u > sc.timeout_s + 1e-9:
        s.stale_ticks += 1
        return False
    return True


@njit(cache=True)
def safety_apply(s: Record, sc: Record,
                 cmd: tuple[float, float, float, float, float, float, float]
                 ) -> tuple[float, float, float, float, float, float, float]:
    """The bounded command for the arm now at ``s.ee`` (``SafetyStage.apply``)."""
    cur = s.ee
    px, py, pz, qw, qx, qy, qz = cmd
    n2 = qw * qw + qx * qx + qy * qy + qz * qz
    if not (math.isfinite(px + py + pz) and math.isfinite(n2)) or n2 < 1e-12:
        s.rejected_commands += 1
        return (cur[0], cur[1], cur[2], cur[3], cur[4], cur[5], cur[6])
    n = math.sqrt(n2)
    qw, qx, qy, qz = qw / n, qx / n, qy / n, qz / n
    limited = False
    lo = sc.ws_lo
    hi = sc.ws_hi
    if px < lo[0] or px > hi[0] or py < lo[1] or py > hi[1] or pz < lo[2] or pz > hi[2]:
        px = lo[0] if px < lo[0] else (hi[0] if px > hi[0] else px)
        py = lo[1] if py < lo[1] else (hi[1] if py > hi[1] else py)
        pz = lo[2] if pz < lo[2] else (hi[2] if pz > hi[2] else pz)
        limited = True
    dx = px - cur[0]
    dy = py - cur[1]
    dz = pz - cur[2]
    d = math.sqrt(dx * dx + dy * dy + dz * dz)
    if d > sc.max_step_m:
        k = sc.max_step_m / d
        k *= 1.0 - 1e-12
        px = cur[0] + dx * k
        py = cur[1] + dy * k
        pz = cur[2] + dz * k
        limited = True
    cw, cx, cy, cz = cur[3], cur[4], cur[5], cur[6]
    dot = cw * qw + cx * qx + cy * qy + cz * qz
    if dot < 0.0:
        qw, qx, qy, qz, dot = -qw, -qx, -qy, -qz, -dot
    half = math.acos(dot if dot < 1.0 else 1.0)
    max_half = sc.max_half_rad
    if half > max_half:
        sh = math.sin(half)
        a = math.sin(half - max_half) / sh
        b = math.sin(max_half) / sh
        qw, qx, qy, qz = (a * cw + b * qw, a * cx + b * qx, a * cy + b * qy, a * cz + b * qz)
        n = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
        qw, qx, qy, qz = qw / n, qx / n, qy / n, qz / n
        limited = True
    if limited:
        s.limited += 1
    return (px, py, pz, qw, qx, qy, qz)
