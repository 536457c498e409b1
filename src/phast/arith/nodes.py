"""The palette's arithmetic: every built-in Condition's feature and every SCAN's step.

The palette's node classes (:mod:`phast.palette`) declare the ports and state the maths
(their docstrings derive it); what they compute is here, once, for both engines: a node
compiled for the reference engine is a closure that reads the world and calls one of these,
and the batch kernels' tree interpreter (:mod:`phast.kernels.policy`) calls the same one for
the node's row of its tables.

Poses are ``((x, y, z), (w, x, y, z))``; ``u`` the input (``dims`` 3 or 6 components in
[-1, 1], world frame); ``dt`` the tick period (s); angles in radians, rates in rad/s at full
input. A SCAN returns the next pose; it leaves the pose as it is when its input is zero.
"""

from __future__ import annotations

import math
from typing import Any

from phast.arith import jitable
from phast.arith.clearance import SKIP_MARGIN_M, clearance, geom_centre, outward
from phast.arith.paths import path_at, path_closest
from phast.geometry import quat_from_axis_angle, quat_from_rotvec, quat_mul, quat_normalize

RAD_TO_DEG = 180.0 / math.pi
_EPS = 1e-9
KEEP_OUT_SLIDES = 3
"""Steps along the outward direction before ``KeepOut`` falls back to shortening."""
KEEP_OUT_BISECTIONS = 12
KEEP_OUT_PUSH_M = 1e-6
"""How far past the boundary a slide aims, so that the result is clear of it."""


# --- Conditions' features ----------------------------------------------------------------

@jitable
def distance_xy_m(a: Any, b: Any) -> float:
    """Horizontal distance between two points (m)."""
    dx = a[0] - b[0]
    dy = a[1] - b[1]
    return math.sqrt(dx * dx + dy * dy)


@jitable
def tilt_deg(q: Any) -> float:
    """Angle between the body z axis of orientation ``q`` and world vertical (deg)."""
    x = q[1]
    y = q[2]
    c = 1.0 - 2.0 * (x * x + y * y)
    return math.acos(1.0 if c > 1.0 else (-1.0 if c < -1.0 else c)) * RAD_TO_DEG


@jitable
def path_progress(table: Any, at: int, n: int, p: Any, hint: int) -> tuple[float, int]:
    """How far along the path (``n`` points from ``at``) its closest point to ``p`` is (0 …
    1), and the segment found (the next call's hint)."""
    cp = path_closest(table, at, n, p[0], p[1], p[2], hint)
    return cp[0] / table[at + 3 * n + n - 1], cp[8]


# --- SCANs --------------------------------------------------------------------------------

@jitable
def direct_step(pose: Any, u: Any, dims: int, dt: float, speed: float,
                rate: float) -> Any:
    """``Direct``: translate by ``speed·dt·u[0:3]`` (m), rotate by the rotation vector
    ``rate·dt·u[3:6]`` about the object's origin (world frame) if the input has it."""
    (p0, p1, p2), q = pose
    k = speed * dt
    pos = (p0 + k * u[0], p1 + k * u[1], p2 + k * u[2])
    if dims < 6 or (u[3] == 0.0 and u[4] == 0.0 and u[5] == 0.0):
        return (pos, q)
    a = rate * dt
    dq = quat_from_rotvec((a * u[3], a * u[4], a * u[5]))
    return (pos, quat_normalize(quat_mul(dq, q)))


@jitable
def project_step(pose: Any, u: Any, dt: float, target: Any, speed: float) -> Any:
    """``ProjectToLine``: the position moves by ``(δ·L̂) L̂``, ``δ = speed·dt·u[0:3]``, along
    the unit line ``L̂`` to ``target``; never past it; nothing when they coincide."""
    (p0, p1, p2), q = pose
    lx = target[0] - p0
    ly = target[1] - p1
    lz = target[2] - p2
    n = math.sqrt(lx * lx + ly * ly + lz * lz)
    if n < _EPS:
        return pose
    lx /= n
    ly /= n
    lz /= n
    s = speed * dt * (u[0] * lx + u[1] * ly + u[2] * lz)
    if s > n:
        s = n
    return ((p0 + s * lx, p1 + s * ly, p2 + s * lz), q)


@jitable
def rotate_step(pose: Any, u: Any, dt: float, target: Any, rim_radius: float, point: Any,
                rate: float, max_tilt: float) -> Any:
    """``RotateAbout``: rotate about the object's keypoint ``point`` (body frame) around the
    axis ``r = L1 × L2`` through the target's pouring point (normalised, oriented along
    ``ẑ × ĥ``; ``ẑ × ĥ`` itself when degenerate), by ``rate·dt·(u·ĥ)``, ``ĥ`` the horizontal
    unit vector to the target; pulling back stops at upright, pushing at ``max_tilt``."""
    (lo0, lo1, lo2), (w, x, y, z) = pose
    hx = target[0] - lo0
    hy = target[1] - lo1
    hn = math.sqrt(hx * hx + hy * hy)
    if hn < _EPS:
        return pose
    hx /= hn
    hy /= hn
    push = u[0] * hx + u[1] * hy
    if push == 0.0:
        return pose
    # The pouring point: the rim point facing the object.
    pcx = target[0] - rim_radius * hx
    pcy = target[1] - rim_radius * hy
    pcz = target[2]
    l1x, l1y, l1z = target[0] - pcx, target[1] - pcy, target[2] - pcz
    l2x, l2y, l2z = lo0 - pcx, lo1 - pcy, lo2 - pcz
    rx = l1y * l2z - l1z * l2y
    ry = l1z * l2x - l1x * l2z
    rz = l1x * l2y - l1y * l2x
    # The reference axis ẑ × ĥ = (−h_y, h_x, 0).
    fx, fy = -hy, hx
    rn = math.sqrt(rx * rx + ry * ry + rz * rz)
    if rn < 1e-6:
        rx, ry, rz = fx, fy, 0.0
    else:
        rx /= rn
        ry /= rn
        rz /= rn
        if rx * fx + ry * fy < 0.0:
            rx, ry, rz = -rx, -ry, -rz
    # The signed tilt of the up axis about r (positive: the top towards the target).
    ux = 2.0 * (x * z + w * y)
    uy = 2.0 * (y * z - w * x)
    uz = 1.0 - 2.0 * (x * x + y * y)
    signed = math.atan2(-uy * rx + ux * ry, uz)
    angle = rate * dt * push
    if angle < 0.0:
        lowest = -signed if signed > 0.0 else 0.0  # back to upright, no further
        if angle < lowest:
            angle = lowest
    else:
        room = max_tilt - signed
        if angle > room:
            angle = room if room > 0.0 else 0.0
    if angle == 0.0:
        return pose
    # The pivot: the keypoint in the world, for the composed pose.
    px, py, pz = point[0], point[1], point[2]
    tx = 2.0 * (y * pz - z * py)
    ty = 2.0 * (z * px - x * pz)
    tz = 2.0 * (x * py - y * px)
    v0 = lo0 + px + w * tx + (y * tz - z * ty)
    v1 = lo1 + py + w * ty + (z * tx - x * tz)
    v2 = lo2 + pz + w * tz + (x * ty - y * tx)
    r = quat_from_axis_angle((rx, ry, rz), angle)
    rw, qx, qy, qz = r
    ox, oy, oz = lo0 - v0, lo1 - v1, lo2 - v2
    cx = 2.0 * (qy * oz - qz * oy)
    cy = 2.0 * (qz * ox - qx * oz)
    cz = 2.0 * (qx * oy - qy * ox)
    return ((v0 + (ox + rw * cx + (qy * cz - qz * cy)),
             v1 + (oy + rw * cy + (qz * cx - qx * cz)),
             v2 + (oz + rw * cz + (qx * cy - qy * cx))),
            quat_normalize(quat_mul(r, (w, x, y, z))))


@jitable
def follow_path_step(pose: Any, u: Any, dt: float, table: Any, at: int, n: int, hint: int,
                     speed: float, tolerance: float) -> tuple[Any, int]:
    """``FollowPath``: the input's component along the path's tangent moves the object along
    it (never past its ends); its offset from the path is kept normal to it and within
    ``tolerance``; the segment found (the next call's hint)."""
    (q0, q1, q2), q = pose
    cp = path_closest(table, at, n, q0, q1, q2, hint)
    seg = cp[8]
    ux, uy, uz = u[0], u[1], u[2]
    if ux == 0.0 and uy == 0.0 and uz == 0.0 and cp[7] <= tolerance:
        return pose, seg
    k = speed * dt
    dx, dy, dz = k * ux, k * uy, k * uz
    t0x, t0y, t0z = cp[4], cp[5], cp[6]
    along = dx * t0x + dy * t0y + dz * t0z
    ex = q0 - cp[1] + dx - along * t0x
    ey = q1 - cp[2] + dy - along * t0y
    ez = q2 - cp[3] + dz - along * t0z
    p1x, p1y, p1z, t1x, t1y, t1z = path_at(table, at, n, cp[0] + along)
    d = ex * t1x + ey * t1y + ez * t1z
    ex -= d * t1x
    ey -= d * t1y
    ez -= d * t1z
    m = math.sqrt(ex * ex + ey * ey + ez * ez)
    if m > tolerance:
        f = tolerance / m
        ex *= f
        ey *= f
        ez *= f
    return ((p1x + ex, p1y + ey, p1z + ez), q), seg


@jitable
def keep_out_step(pose: Any, now: Any, obstacle: Any, margin: float, addr: Any,
                  off_a: float, off_b: float, bound: float, fromto: Any,
                  fromto_at: int) -> Any:
    """``KeepOut``: the composed pose changed as little as it can so that the clearance to
    the obstacle stays at least ``min(margin, c(now))``: unchanged if it does; else slid out
    along the outward direction (up to three times); else the largest fraction of the step
    from ``now`` that does (bisection; ``now`` itself always does). ``addr`` is the pair's
    (:func:`~phast.arith.clearance.clearance`); the closest points go to ``fromto_at`` (the
    address of the 6 doubles ``fromto``).

    ``bound`` is the sum of the two geoms' bounding radii: when their centres are further
    apart than it and ``margin`` by :data:`~phast.arith.clearance.SKIP_MARGIN_M`, the clearance
    is more than ``margin`` whatever the shapes, and the pose is returned without asking it
    (what asking would return; ``math.inf`` asks always)."""
    ca = geom_centre(pose, off_a)
    cb = geom_centre(obstacle, off_b)
    dx, dy, dz = ca[0] - cb[0], ca[1] - cb[1], ca[2] - cb[2]
    if math.sqrt(dx * dx + dy * dy + dz * dz) - bound > margin + SKIP_MARGIN_M:
        return pose
    c = clearance(addr, off_a, off_b, pose, obstacle, 0)[0]
    if c >= margin:
        return pose
    c0 = clearance(addr, off_a, off_b, now, obstacle, 0)[0]
    need = margin if c0 >= margin else c0
    if c >= need:
        return pose
    p = pose
    for _ in range(KEEP_OUT_SLIDES):
        c, pa, pb = clearance(addr, off_a, off_b, p, obstacle, fromto_at)
        if c >= need:
            return p
        n0, n1, n2 = outward(c, fromto, pa, pb)
        k = need - c + KEEP_OUT_PUSH_M
        (x, y, z), q = p
        p = ((x + k * n0, y + k * n1, z + k * n2), q)
    if clearance(addr, off_a, off_b, p, obstacle, 0)[0] >= need:
        return p
    (a0, a1, a2), nq = now
    (b0, b1, b2), _ = pose
    best = now
    lo = 0.0
    hi = 1.0
    for _ in range(KEEP_OUT_BISECTIONS):
        f = 0.5 * (lo + hi)
        cand = ((a0 + f * (b0 - a0), a1 + f * (b1 - a1), a2 + f * (b2 - a2)), nq)
        if clearance(addr, off_a, off_b, cand, obstacle, 0)[0] >= need:
            lo = f
            best = cand
        else:
            hi = f
    return best


@jitable
def hold_upright_step(pose: Any, now: Any, max_cos: float) -> Any:
    """``HoldUpright``: the composed orientation turned back towards upright, about the
    horizontal axis ``â × ẑ``, by what its tilt exceeds ``max(max_tilt, tilt(now))``
    (``max_cos`` the cosine of ``max_tilt``)."""
    p, (w, x, y, z) = pose
    c = 1.0 - 2.0 * (x * x + y * y)
    if c >= max_cos:
        return pose
    x0 = now[1][1]
    y0 = now[1][2]
    c0 = 1.0 - 2.0 * (x0 * x0 + y0 * y0)
    limit = max_cos if c0 >= max_cos else c0
    if c >= limit:
        return pose
    ax = 2.0 * (x * z + w * y)
    ay = 2.0 * (y * z - w * x)
    # â × ẑ = (a_y, −a_x, 0) turns â towards ẑ.
    n = math.sqrt(ax * ax + ay * ay)
    axis = (1.0, 0.0, 0.0) if n < 1e-12 else (ay / n, -ax / n, 0.0)
    c = 1.0 if c > 1.0 else (-1.0 if c < -1.0 else c)
    limit = 1.0 if limit > 1.0 else (-1.0 if limit < -1.0 else limit)
    turn = math.acos(c) - math.acos(limit)
    return (p, quat_normalize(quat_mul(quat_from_axis_angle(axis, turn), (w, x, y, z))))
