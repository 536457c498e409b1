"""Rigid-body geometry on plain float tuples.

Positions are metres in the world frame (x forward, y left, z up). Orientations are unit
quaternions ``(w, x, y, z)``. A :class:`Pose` is a position plus a quaternion; at the edges of
the system (files, recordings) a pose may be given as ``R^6`` (position + rotation vector in
radians), see :func:`pose_from_vec6` and :func:`pose_to_vec6`.

The maths is written by hand on tuples rather than with numpy or ``scipy.spatial.transform``:
for single 3-vectors a numpy call costs about a microsecond while a tuple expression costs tens
of nanoseconds, and this module sits on the tick's hot path. ``tests/test_geometry.py`` checks
every function against scipy's ``Rotation`` with property tests.

The functions are arithmetic of the arithmetic layer (:mod:`phast.arith`): marked
:func:`~phast.jit.jitable`,
they are what the batch kernels compile too (a :class:`Pose` is a tuple ``((x, y, z), (w, x,
y, z))`` there).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from phast.jit import jitable

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]

ZERO: Vec3 = (0.0, 0.0, 0.0)
UP: Vec3 = (0.0, 0.0, 1.0)
IDENTITY_QUAT: Quat = (1.0, 0.0, 0.0, 0.0)

_EPS = 1e-12


class Pose(NamedTuple):
    """A rigid transform: ``position`` in metres and unit quaternion ``quat`` = (w, x, y, z)."""

    position: Vec3
    quat: Quat


IDENTITY_POSE = Pose(ZERO, IDENTITY_QUAT)

PoseLike = tuple[Vec3, Quat]
"""A :class:`Pose` or a plain tuple of the two (what the compiled kernels pass)."""


# --- vectors -------------------------------------------------------------------------------


@jitable
def add(a: Vec3, b: Vec3) -> Vec3:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@jitable
def sub(a: Vec3, b: Vec3) -> Vec3:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@jitable
def scale(a: Vec3, s: float) -> Vec3:
    return (a[0] * s, a[1] * s, a[2] * s)


@jitable
def dot(a: Vec3, b: Vec3) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@jitable
def cross(a: Vec3, b: Vec3) -> Vec3:
    return (
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    )


@jitable
def norm(a: Vec3) -> float:
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


@jitable
def distance(a: Vec3, b: Vec3) -> float:
    dx = a[0] - b[0]
    dy = a[1] - b[1]
    dz = a[2] - b[2]
    return math.sqrt(dx * dx + dy * dy + dz * dz)


def normalize(a: Vec3) -> Vec3 | None:
    """``a / |a|``, or ``None`` when ``a`` is (numerically) zero."""
    n = math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
    if n < _EPS:
        return None
    return (a[0] / n, a[1] / n, a[2] / n)


def horizontal_unit(frm: Vec3, to: Vec3) -> Vec3 | None:
    """Unit vector from ``frm`` towards ``to`` projected on the horizontal plane, or ``None``."""
    dx = to[0] - frm[0]
    dy = to[1] - frm[1]
    n = math.sqrt(dx * dx + dy * dy)
    if n < _EPS:
        return None
    return (dx / n, dy / n, 0.0)


def is_finite_vec(values: tuple[float, ...] | list[float]) -> bool:
    return all(math.isfinite(v) for v in values)


# --- quaternions ---------------------------------------------------------------------------


@jitable
def quat_mul(a: Quat, b: Quat) -> Quat:
    """Hamilton product ``a ⊗ b`` (apply ``b`` first, then ``a``)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


@jitable
def quat_conj(q: Quat) -> Quat:
    return (q[0], -q[1], -q[2], -q[3])


@jitable
def quat_normalize(q: Quat) -> Quat:
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if n < _EPS:
        raise ValueError("cannot normalize a zero quaternion")
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


@jitable
def quat_from_axis_angle(axis: Vec3, angle_rad: float) -> Quat:
    """Rotation of ``angle_rad`` about the **unit** vector ``axis`` (right-hand rule)."""
    half = 0.5 * angle_rad
    s = math.sin(half)
    return (math.cos(half), axis[0] * s, axis[1] * s, axis[2] * s)


@jitable
def quat_rotate(q: Quat, v: Vec3) -> Vec3:
    """Rotate vector ``v`` by unit quaternion ``q`` (``q v q*``, expanded)."""
    w, x, y, z = q
    vx, vy, vz = v
    # t = 2 * (q_vec × v)
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    return (
        vx + w * tx + (y * tz - z * ty),
        vy + w * ty + (z * tx - x * tz),
        vz + w * tz + (x * ty - y * tx),
    )


@jitable
def quat_up(q: Quat) -> Vec3:
    """The body z axis (``q`` applied to (0, 0, 1)) in world coordinates."""
    w, x, y, z = q
    return (2.0 * (x * z + w * y), 2.0 * (y * z - w * x), 1.0 - 2.0 * (x * x + y * y))


@jitable
def quat_from_rotvec(rv: Vec3) -> Quat:
    angle = norm(rv)
    if angle < 1e-12:
        return (1.0, 0.5 * rv[0], 0.5 * rv[1], 0.5 * rv[2])
    return quat_from_axis_angle(scale(rv, 1.0 / angle), angle)


@jitable
def quat_to_rotvec(q: Quat) -> Vec3:
    w, x, y, z = q
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    s = math.sqrt(x * x + y * y + z * z)
    if s < 1e-12:
        return (2.0 * x, 2.0 * y, 2.0 * z)
    angle = 2.0 * math.atan2(s, w)
    k = angle / s
    return (x * k, y * k, z * k)


@jitable
def quat_angle(a: Quat, b: Quat) -> float:
    """Angle in radians of the rotation taking ``a`` to ``b`` (0 … π)."""
    d = abs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3])
    return 2.0 * math.acos(min(1.0, d))


@jitable
def tilt_rad(q: Quat) -> float:
    """Angle between the body z axis and world vertical, radians (0 upright, π/2 lying)."""
    x, y = q[1], q[2]
    c = 1.0 - 2.0 * (x * x + y * y)
    if c > 1.0:
        c = 1.0
    elif c < -1.0:
        c = -1.0
    return math.acos(c)


# --- poses ---------------------------------------------------------------------------------
# (read by index, ``p[0]`` the position and ``p[1]`` the quaternion, so that a plain tuple of
# the two is a pose too: what the compiled kernels pass)


@jitable
def pose_compose(a: PoseLike, b: PoseLike) -> Pose:
    """``a ∘ b``: the pose ``b`` expressed in ``a``'s frame, mapped to the world."""
    return Pose(add(a[0], quat_rotate(a[1], b[0])), quat_mul(a[1], b[1]))


@jitable
def pose_inverse(p: PoseLike) -> Pose:
    qi = quat_conj(p[1])
    return Pose(scale(quat_rotate(qi, p[0]), -1.0), qi)


@jitable
def pose_transform_point(p: PoseLike, local: Vec3) -> Vec3:
    """A point given in the pose's body frame, in world coordinates."""
    return add(p[0], quat_rotate(p[1], local))


@jitable
def rotate_pose_about(p: PoseLike, pivot: Vec3, axis: Vec3, angle_rad: float) -> Pose:
    """Rotate pose ``p`` by ``angle_rad`` about the world line through ``pivot`` along unit ``axis``.

    The pivot keeps its world position; every body point moves on a circle around the line.
    """
    r = quat_from_axis_angle(axis, angle_rad)
    offset = quat_rotate(r, sub(p[0], pivot))
    return Pose(add(pivot, offset), quat_normalize(quat_mul(r, p[1])))


@jitable
def pose_step_toward(current: PoseLike, goal: PoseLike, max_m: float, max_rad: float) -> Pose:
    """``current`` moved toward ``goal`` by at most ``max_m`` metres and ``max_rad`` radians
    (a straight line in position, the shortest rotation in orientation)."""
    d = sub(goal[0], current[0])
    n = norm(d)
    k = 1.0 if n <= max_m else max_m / n
    rv = quat_to_rotvec(quat_mul(goal[1], quat_conj(current[1])))
    a = norm(rv)
    kr = 1.0 if a <= max_rad else max_rad / a
    return Pose(add(current[0], scale(d, k)),
                quat_normalize(quat_mul(quat_from_rotvec(scale(rv, kr)), current[1])))


def pose_from_vec6(v: tuple[float, ...] | list[float]) -> Pose:
    """``(x, y, z, rx, ry, rz)`` — metres and a rotation vector in radians — as a :class:`Pose`."""
    if len(v) != 6:
        raise ValueError(f"a pose vector has 6 components, got {len(v)}")
    return Pose((float(v[0]), float(v[1]), float(v[2])), quat_from_rotvec((v[3], v[4], v[5])))


def pose_to_vec6(p: Pose) -> tuple[float, float, float, float, float, float]:
    rv = quat_to_rotvec(p.quat)
    return (p.position[0], p.position[1], p.position[2], rv[0], rv[1], rv[2])


def pose_is_finite(p: Pose) -> bool:
    return is_finite_vec(p.position) and is_finite_vec(p.quat)
