"""Signed distances between collision shapes: clearance, contact and the way out.

The **clearance** between two shapes at two poses is their signed distance: the length of the
shortest segment between them when they are apart, minus the depth of their overlap when they
intersect (the shortest translation that separates them), 0 when they touch. Every task that
counts collisions and every node that keeps an object out of an obstacle uses this one
definition (docs/design.md §7).

Shapes are convex (:mod:`phast.shapes`: cylinders, boxes, spheres), and the distance is
computed by MuJoCo's convex collision routine (``mj_geomDistance``: GJK for the distance, EPA
for the penetration depth, on the shapes' exact support functions — a cylinder is a cylinder,
not a capsule), on a two-geom model made once per pair of shapes. A query writes the two
shapes' poses and asks; it allocates nothing but its result.

A :class:`ClearanceQuery` also gives the **outward direction** ``n̂`` for the first shape: the
unit vector along which translating it increases the clearance fastest (world frame). With the
closest points ``from`` (on the first shape) and ``to`` (on the second) and the signed
distance ``d``, ``n̂ = (from − to) / d`` in both cases: apart, it points away from the second
shape; overlapping, along the shortest way out.
"""

from __future__ import annotations

import math
import os
import sys
from functools import lru_cache
from typing import Any

import numpy as np

from phast.geometry import Pose, Vec3
from phast.shapes import Cuboid, Cylinder, Shape, Sphere

MAX_DISTANCE_M = 100.0
"""Distances beyond this are reported as this (no scene is that large)."""


class CollisionError(ValueError):
    """A shape that cannot be measured (a non-positive size)."""


def _geom_xml(name: str, shape: Shape) -> str:
    if isinstance(shape, Sphere):
        if not shape.radius_m > 0.0:
            raise CollisionError(f"a sphere needs a positive radius, got {shape.radius_m}")
        return f'<geom name="{name}" type="sphere" size="{shape.radius_m!r}"/>'
    if isinstance(shape, Cuboid):
        if not all(s > 0.0 for s in shape.size_m):
            raise CollisionError(f"a box needs positive sizes, got {shape.size_m}")
        x, y, z = (0.5 * s for s in shape.size_m)
        return f'<geom name="{name}" type="box" size="{x!r} {y!r} {z!r}"/>'
    if not (shape.radius_m > 0.0 and shape.height_m > 0.0):
        raise CollisionError("a cylinder needs a positive radius and height")
    return (f'<geom name="{name}" type="cylinder" '
            f'size="{shape.radius_m!r} {0.5 * shape.height_m!r}"/>')


def _centre_offset_z(shape: Shape) -> float:
    """Where the geom's centre is on the body z axis (a cylinder's is not at the origin)."""
    return shape.centre_z_m if isinstance(shape, Cylinder) else 0.0


def _mujoco() -> Any:
    """MuJoCo, imported on first use; on a headless Linux machine with the EGL backend unless
    the user chose one (as :mod:`phast.sim.mujoco_scene` does: MuJoCo reads it once)."""
    if sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
        os.environ.setdefault("MUJOCO_GL", "egl")
    import mujoco

    return mujoco


@lru_cache(maxsize=128)
def _pair_model(a: Shape, b: Shape) -> Any:
    xml = ("<mujoco><worldbody>"
           f"<body mocap='true'>{_geom_xml('a', a)}</body>"
           f"<body mocap='true'>{_geom_xml('b', b)}</body>"
           "</worldbody></mujoco>")
    return _mujoco().MjModel.from_xml_string(xml)


class ClearanceQuery:
    """The clearance between a shape ``a`` and a shape ``b`` at any two poses.

    Made once (for a node's compile, a task's start); each call writes the poses into its own
    MuJoCo data and asks ``mj_geomDistance``. Not shared between threads.
    """

    __slots__ = ("_data", "_distance", "_fromto", "_mat", "_model", "_oa", "_ob", "_pos", "a",
                 "b")

    def __init__(self, a: Shape, b: Shape) -> None:
        self.a = a
        self.b = b
        mujoco = _mujoco()
        self._model = _pair_model(a, b)
        self._data = mujoco.MjData(self._model)
        self._distance = mujoco.mj_geomDistance
        self._pos = self._data.geom_xpos
        self._mat = self._data.geom_xmat
        self._fromto = np.zeros(6)
        self._oa = _centre_offset_z(a)
        self._ob = _centre_offset_z(b)

    def _place(self, i: int, pose: Pose, off: float) -> None:
        (px, py, pz), (w, x, y, z) = pose
        xx, yy, zz = x * x, y * y, z * z
        xy, xz, yz, wx, wy, wz = x * y, x * z, y * z, w * x, w * y, w * z
        # Rotation matrix of the unit quaternion (row-major), and the geom's centre.
        m02 = 2.0 * (xz + wy)
        m12 = 2.0 * (yz - wx)
        m22 = 1.0 - 2.0 * (xx + yy)
        self._mat[i] = (1.0 - 2.0 * (yy + zz), 2.0 * (xy - wz), m02,
                        2.0 * (xy + wz), 1.0 - 2.0 * (xx + zz), m12,
                        2.0 * (xz - wy), 2.0 * (yz + wx), m22)
        self._pos[i] = (px + off * m02, py + off * m12, pz + off * m22)

    def __call__(self, pose_a: Pose, pose_b: Pose) -> float:
        """The signed distance (m) between ``a`` at ``pose_a`` and ``b`` at ``pose_b``."""
        self._place(0, pose_a, self._oa)
        self._place(1, pose_b, self._ob)
        return float(self._distance(self._model, self._data, 0, 1, MAX_DISTANCE_M, None))

    def with_direction(self, pose_a: Pose, pose_b: Pose) -> tuple[float, Vec3]:
        """The signed distance and the outward unit direction ``n̂`` for ``a`` (see the module
        docstring); when the shapes just touch, the direction between their centres."""
        self._place(0, pose_a, self._oa)
        self._place(1, pose_b, self._ob)
        d = float(self._distance(self._model, self._data, 0, 1, MAX_DISTANCE_M, self._fromto))
        if abs(d) > 1e-9:
            fx, fy, fz, tx, ty, tz = self._fromto.tolist()
            nx, ny, nz = (fx - tx) / d, (fy - ty) / d, (fz - tz) / d
            n = math.sqrt(nx * nx + ny * ny + nz * nz)
            if n > 0.5:
                return d, (nx / n, ny / n, nz / n)
        ax, ay, az = self._pos[0].tolist()
        bx, by, bz = self._pos[1].tolist()
        dx, dy, dz = ax - bx, ay - by, az - bz
        n = math.sqrt(dx * dx + dy * dy + dz * dz)
        if n < 1e-12:
            return d, (0.0, 0.0, 1.0)
        return d, (dx / n, dy / n, dz / n)


def clearance_m(a: Shape, pose_a: Pose, b: Shape, pose_b: Pose) -> float:
    """The signed distance (m) between shape ``a`` at ``pose_a`` and ``b`` at ``pose_b``
    (negative: they overlap by that much). For repeated queries make a :class:`ClearanceQuery`."""
    return ClearanceQuery(a, b)(pose_a, pose_b)


__all__ = ["MAX_DISTANCE_M", "ClearanceQuery", "CollisionError", "clearance_m"]
