"""The kinematic arm's arithmetic: one step of its tracking law (docs/design.md §17).

:class:`~phast.sim.kinematic.KinematicRobot` derives the law (its docstring); per step of
``dt``, for the position and, with the rotation vector of the remaining rotation in the world
frame, for the orientation: the velocity moves towards the one that reaches the setpoint —
in this step for a moving setpoint (``streaming``), braking in time for a resting one — by
at most the acceleration limit times ``dt``, and the pose advances by it. The robot and the
batch kernels both call :func:`arm_step`.
"""

from __future__ import annotations

import math
from typing import Any

from phast.arith import jitable
from phast.geometry import Vec3


@jitable
def track(ex: float, ey: float, ez: float, d: float, v: Any, v_max: float, a_max: float,
          dt: float, streaming: bool) -> Vec3:
    """The next velocity towards an error vector ``e`` of length ``d`` from velocity ``v``."""
    if d > 0.0:
        reach = d / dt if streaming else a_max * (math.sqrt(dt * dt + 2.0 * d / a_max) - dt)
        s = (v_max if v_max < reach else reach) / d
        wx = ex * s
        wy = ey * s
        wz = ez * s
    else:
        wx = 0.0
        wy = 0.0
        wz = 0.0
    dx = wx - v[0]
    dy = wy - v[1]
    dz = wz - v[2]
    dv = math.sqrt(dx * dx + dy * dy + dz * dz)
    lim = a_max * dt
    if dv > lim:
        k = lim / dv
        dx = dx * k
        dy = dy * k
        dz = dz * k
    return (v[0] + dx, v[1] + dy, v[2] + dz)


@jitable
def arm_step(pose: Any, target: Any, streaming: bool, velocity: Any, omega: Any,
             max_speed: float, max_accel: float, max_rate: float, max_ang_accel: float,
             dt: float) -> tuple[Any, Vec3, Vec3, bool]:
    """The arm at ``pose`` with ``velocity`` and angular velocity ``omega`` (world frame, m/s
    and rad/s) tracking ``target`` for ``dt``: the new pose, velocities and whether they are
    finite (a robot fault otherwise)."""
    (p0, p1, p2), (w, x, y, z) = pose
    (t0, t1, t2), (tw, tx, ty, tz) = target
    ex = t0 - p0
    ey = t1 - p1
    ez = t2 - p2
    v = track(ex, ey, ez, math.sqrt(ex * ex + ey * ey + ez * ez), velocity, max_speed,
              max_accel, dt, streaming)
    n0 = p0 + v[0] * dt
    n1 = p1 + v[1] * dt
    n2 = p2 + v[2] * dt
    # The remaining rotation r = q_t ⊗ q⁻¹ as a world-frame rotation vector.
    rw = tw * w + tx * x + ty * y + tz * z
    rx = -tw * x + tx * w - ty * z + tz * y
    ry = -tw * y + tx * z + ty * w - tz * x
    rz = -tw * z - tx * y + ty * x + tz * w
    if rw < 0.0:
        rw, rx, ry, rz = -rw, -rx, -ry, -rz
    sn = math.sqrt(rx * rx + ry * ry + rz * rz)
    angle = 2.0 * math.atan2(sn, rw) if sn > 1e-12 else 0.0
    k = angle / sn if sn > 1e-12 else 0.0
    om = track(rx * k, ry * k, rz * k, angle, omega, max_rate, max_ang_accel, dt, streaming)
    wn = math.sqrt(om[0] * om[0] + om[1] * om[1] + om[2] * om[2])
    if wn > 0.0:
        half = 0.5 * wn * dt
        sh = math.sin(half) / wn
        aw, ax, ay, az = math.cos(half), om[0] * sh, om[1] * sh, om[2] * sh
        nw = aw * w - ax * x - ay * y - az * z
        nx = aw * x + ax * w + ay * z - az * y
        ny = aw * y - ax * z + ay * w + az * x
        nz = aw * z + ax * y - ay * x + az * w
        n = math.sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
        quat = (nw / n, nx / n, ny / n, nz / n)
    else:
        quat = (w, x, y, z)
    finite = math.isfinite(n0 + n1 + n2 + quat[0])
    return ((n0, n1, n2), quat), v, om, finite
