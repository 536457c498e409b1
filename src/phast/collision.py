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

from phast.arith.clearance import MAX_DISTANCE_M, clearance, outward, place_geom
from phast.geometry import Pose, Vec3
from phast.shapes import Cuboid, Cylinder, Shape, Sphere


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

    Made once (for a node's compile, a task's start); each call places the two geoms in its
    own MuJoCo data (:func:`~phast.arith.clearance.place_geom`) and asks ``mj_geomDistance``
    (:func:`~phast.arith.clearance.pair_distance`, the call the batch kernels compile too).
    Not shared between threads.
    """

    __slots__ = ("_data", "_fromto", "_model", "a", "addresses", "b", "bound_a", "bound_b",
                 "offset_a", "offset_b")

    def __init__(self, a: Shape, b: Shape) -> None:
        self.a = a
        self.b = b
        mujoco = _mujoco()
        self._model = _pair_model(a, b)
        self._data = mujoco.MjData(self._model)
        self._fromto = np.zeros(6)
        self.offset_a = _centre_offset_z(a)
        """Where ``a``'s geom centre is on its body z axis (m)."""
        self.offset_b = _centre_offset_z(b)
        self.bound_a = bounding_radius(a)
        """The radius (m) of the smallest ball about ``a``'s geom centre that holds it."""
        self.bound_b = bounding_radius(b)
        data = self._data
        self.addresses = (int(self._model._address), int(data._address),
                          int(data.geom_xpos.ctypes.data), int(data.geom_xmat.ctypes.data))
        """The pair model's model, data, ``geom_xpos`` and ``geom_xmat`` addresses (for
        :func:`~phast.arith.clearance.pair_distance`)."""

    def place_b(self, pose_b: Pose) -> tuple[float, float, float]:
        """Place ``b`` at ``pose_b`` (it stays there for :func:`pair_distance` calls that
        move ``a`` only); returns its geom centre."""
        pos, mat = place_geom(pose_b, self.offset_b)
        self._data.geom_xpos[1] = pos
        self._data.geom_xmat[1] = mat
        return pos

    def __call__(self, pose_a: Pose, pose_b: Pose) -> float:
        """The signed distance (m) between ``a`` at ``pose_a`` and ``b`` at ``pose_b``."""
        return clearance(self.addresses, self.offset_a, self.offset_b, pose_a, pose_b, 0)[0]

    def with_direction(self, pose_a: Pose, pose_b: Pose) -> tuple[float, Vec3]:
        """The signed distance and the outward unit direction ``n̂`` for ``a`` (see the module
        docstring); when the shapes just touch, the direction between their centres."""
        d, pa, pb = clearance(self.addresses, self.offset_a, self.offset_b, pose_a, pose_b,
                              self.fromto)
        return d, outward(d, self._fromto.tolist(), pa, pb)

    @property
    def fromto(self) -> int:
        """The address of the 6 doubles the closest points go to."""
        return int(self._fromto.ctypes.data)


def bounding_radius(shape: Shape) -> float:
    """The radius (m) of the smallest ball about a shape's geom centre that holds it."""
    if isinstance(shape, Cuboid):
        x, y, z = shape.size_m
        return 0.5 * math.sqrt(x * x + y * y + z * z)
    if isinstance(shape, Cylinder):
        r, h = shape.radius_m, 0.5 * shape.height_m
        return math.sqrt(r * r + h * h)
    return shape.radius_m


def clearance_m(a: Shape, pose_a: Pose, b: Shape, pose_b: Pose) -> float:
    """The signed distance (m) between shape ``a`` at ``pose_a`` and ``b`` at ``pose_b``
    (negative: they overlap by that much). For repeated queries make a :class:`ClearanceQuery`."""
    return ClearanceQuery(a, b)(pose_a, pose_b)


__all__ = ["MAX_DISTANCE_M", "ClearanceQuery", "CollisionError", "bounding_radius", "clearance_m"]
