"""The kinematic arm (:mod:`phast.sim.kinematic`) for one trial of a batch.

The same tracking law, operation for operation: per step of ``dt`` the end effector's
velocity (and angular velocity) moves towards the one that reaches the setpoint — in this
step for a moving setpoint, braking in time for a resting one — by at most the acceleration
limit times ``dt``; the pose advances; the grasped object follows through the grasp offset.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from phast.kernels.mathlib import composed
from phast.kernels.records import Record


@njit(cache=True)
def track(ex: float, ey: float, ez: float, d: float, vx: float, vy: float, vz: float,
          v_max: float, a_max: float, dt: float,
          streaming: bool) -> tuple[float, float, float]:
    """The next velocity towards an error ``e`` of length ``d`` (``phast.sim.kinematic._track``)."""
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
    dx = wx - vx
    dy = wy - vy
    dz = wz - vz
    dv = math.sqrt(dx * dx + dy * dy + dz * dz)
    lim = a_max * dt
    if dv > lim:
        k = lim / dv
        dx = dx * k
        dy = dy * k
        dz = dz * k
    return (vx + dx, vy + dy, vz + dz)


@njit(cache=True)
def robot_step(s: Record, sc: Record, obj: np.ndarray) -> bool:
    """Advance the arm of state ``s`` by one period towards ``s.target``; ``False`` when the
    state became non-finite (the reference raises a robot fault there)."""
    dt = sc.dt
    ee = s.ee
    t = s.target
    prev = s.previous
    streaming = False
    for j in range(7):
        if t[j] != prev[j]:
            streaming = True
        prev[j] = t[j]
    p0, p1, p2 = ee[0], ee[1], ee[2]
    w, x, y, z = ee[3], ee[4], ee[5], ee[6]
    ex = t[0] - p0
    ey = t[1] - p1
    ez = t[2] - p2
    vel = s.velocity
    vx, vy, vz = track(ex, ey, ez, math.sqrt(ex * ex + ey * ey + ez * ez), vel[0], vel[1],
                       vel[2], sc.max_speed, sc.max_accel, dt, streaming)
    n0 = p0 + vx * dt
    n1 = p1 + vy * dt
    n2 = p2 + vz * dt
    tw, tx, ty, tz = t[3], t[4], t[5], t[6]
    rw = tw * w + tx * x + ty * y + tz * z
    rx = -tw * x + tx * w - ty * z + tz * y
    ry = -tw * y + tx * z + ty * w - tz * x
    rz = -tw * z - tx * y + ty * x + tz * w
    if rw < 0.0:
        rw, rx, ry, rz = -rw, -rx, -ry, -rz
    sn = math.sqrt(rx * rx + ry * ry + rz * rz)
    angle = 2.0 * math.atan2(sn, rw) if sn > 1e-12 else 0.0
    k = angle / sn if sn > 1e-12 else 0.0
    om = s.omega
    ox, oy, oz = track(rx * k, ry * k, rz * k, angle, om[0], om[1], om[2], sc.max_rate,
                       sc.max_ang_accel, dt, streaming)
    wn = math.sqrt(ox * ox + oy * oy + oz * oz)
    if wn > 0.0:
        half = 0.5 * wn * dt
        sh = math.sin(half) / wn
        aw, ax, ay, az = math.cos(half), ox * sh, oy * sh, oz * sh
        nw = aw * w - ax * x - ay * y - az * z
        nx = aw * x + ax * w + ay * z - az * y
        ny = aw * y - ax * z + ay * w + az * x
        nz = aw * z + ax * y - ay * x + az * w
        n = math.sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
        qw, qx, qy, qz = nw / n, nx / n, ny / n, nz / n
    else:
        qw, qx, qy, qz = w, x, y, z
    if not math.isfinite(n0 + n1 + n2 + qw):
        return False
    vel[0] = vx
    vel[1] = vy
    vel[2] = vz
    om[0] = ox
    om[1] = oy
    om[2] = oz
    ee[0] = n0
    ee[1] = n1
    ee[2] = n2
    ee[3] = qw
    ee[4] = qx
    ee[5] = qy
    ee[6] = qz
    place_ee(s, sc, obj)
    return True


@njit(cache=True)
def place_ee(s: Record, sc: Record, obj: np.ndarray) -> None:
    """Write the end effector (object 0) and the grasped object into ``obj`` (``World.set_ee_pose``)."""
    ee = s.ee
    for j in range(7):
        obj[0, j] = ee[j]
    if sc.grasped:
        pose = composed(ee[0], ee[1], ee[2], ee[3], ee[4], ee[5], ee[6], sc.grasp)
        c = sc.controlled
        for j in range(7):
            obj[c, j] = pose[j]
