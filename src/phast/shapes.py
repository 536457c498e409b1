"""Collision shapes of objects: cylinders, boxes and spheres in an object's body frame.

A shape is a frozen value, given in its object's body frame (metres; the body z axis is the
object's "up" axis). :mod:`phast.collision` measures the signed distance between two shapes
at two poses; the scene (:mod:`phast.scene`) gives every object its shape, and the world
(:mod:`phast.world`) keeps it for the nodes that need it (``KeepOut``) and for the tasks'
collision metrics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from phast.geometry import Vec3


@dataclass(frozen=True, slots=True)
class Cylinder:
    """An upright cylinder along the body z axis, from ``bottom_z_m`` up by ``height_m``.

    ``opening_radius_m`` is the radius of a hole centred in its top face: 0 for a closed
    cylinder, the full ``radius_m`` for a vessel open at the top (a cup), in between for a
    bottle's neck. As a collision shape it is solid: a cup's opening is no way in.
    """

    radius_m: float
    height_m: float
    bottom_z_m: float = 0.0
    opening_radius_m: float = 0.0

    @property
    def top_z_m(self) -> float:
        return self.bottom_z_m + self.height_m

    @property
    def open_top(self) -> bool:
        return self.opening_radius_m >= self.radius_m

    @property
    def capacity_ml(self) -> float:
        return math.pi * self.radius_m**2 * self.height_m * 1e6

    @property
    def centre_z_m(self) -> float:
        """Height of the cylinder's centre on the body z axis."""
        return self.bottom_z_m + 0.5 * self.height_m


@dataclass(frozen=True, slots=True)
class Cuboid:
    """A box of ``size_m`` (x, y, z extent) centred on the body origin."""

    size_m: Vec3


@dataclass(frozen=True, slots=True)
class Sphere:
    """A ball of ``radius_m`` centred on the body origin."""

    radius_m: float


Shape = Cylinder | Cuboid | Sphere
"""Any collision shape."""


def shape_extent_m(shape: Shape) -> float:
    """The radius of a ball about the body origin that holds the whole shape (m)."""
    if isinstance(shape, Sphere):
        return shape.radius_m
    if isinstance(shape, Cuboid):
        return 0.5 * math.sqrt(sum(s * s for s in shape.size_m))
    far_z = max(abs(shape.bottom_z_m), abs(shape.top_z_m))
    return math.hypot(shape.radius_m, far_z)


def footprint(shape: Shape, position: Vec3) -> tuple[float, float, float, float]:
    """What a person sees standing in the way of a shape at ``position`` (its body upright):
    ``(x, y, horizontal radius, top z)``, m. A box's radius is half its footprint's
    diagonal."""
    if isinstance(shape, Cylinder):
        return (position[0], position[1], shape.radius_m, position[2] + shape.top_z_m)
    if isinstance(shape, Cuboid):
        sx, sy, sz = shape.size_m
        return (position[0], position[1], 0.5 * math.sqrt(sx * sx + sy * sy),
                position[2] + 0.5 * sz)
    return (position[0], position[1], shape.radius_m, position[2] + shape.radius_m)


def shape_text(shape: Shape) -> str:
    """``cylinder r 0.04 m × h 0.10 m``: a shape in words."""
    if isinstance(shape, Sphere):
        return f"sphere r {shape.radius_m:g} m"
    if isinstance(shape, Cuboid):
        x, y, z = shape.size_m
        return f"box {x:g} × {y:g} × {z:g} m"
    return f"cylinder r {shape.radius_m:g} m × h {shape.height_m:g} m"
