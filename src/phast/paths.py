"""Named paths: waypoints in metres, interpolated into a curve parametrised by arc length.

A scene names paths (docs/design.md §7): a route around an obstacle, the way to a tray. A
:class:`PathCurve` is the curve through a path's waypoints (world frame, metres): with
``smooth`` the centripetal Catmull–Rom spline through them (Barry–Goldman form; it passes
through every waypoint, makes no cusps or loops between them, and only neighbouring waypoints
shape each piece), sampled every ``step_m`` at most; without, the straight segments between
them. Either way the curve is kept as a dense polyline with its cumulative arc length (the arithmetic on it is
:mod:`phast.arith.paths`, which the batch kernels compile too), so that

- :meth:`PathCurve.at` gives the point and unit tangent at arc length ``σ`` (m from the
  start, clamped to ``[0, L]``), linearly between samples;
- :meth:`PathCurve.closest` gives the closest point of the curve to a point ``p``: its arc
  length, the point, the tangent and the distance. With a ``hint`` (the segment found last
  time) only the segments near it are searched first, which is what a tick needs: the object
  moves a few millimetres per tick. The result is the global closest point whenever the local
  one is not clearly it.

``progress(p) = σ(p) / L`` (0 at the start, 1 at the end) is what ``PathProgress`` compares.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from itertools import pairwise
from typing import NamedTuple

from phast.arith.paths import path_at, path_closest
from phast.geometry import Vec3


class PathError(ValueError):
    """Waypoints that make no path (fewer than two, not finite, or all at one point)."""


class PathPoint(NamedTuple):
    """A point of a path: arc length ``s_m`` from the start, the ``point``, the unit
    ``tangent`` (direction of travel), the ``distance_m`` from the query point to it, and
    the index of its ``segment`` in the polyline."""

    s_m: float
    point: Vec3
    tangent: Vec3
    distance_m: float
    segment: int


def _catmull_rom(p0: Vec3, p1: Vec3, p2: Vec3, p3: Vec3, n: int) -> list[Vec3]:
    """``n`` points of the centripetal Catmull–Rom piece from ``p1`` (included) to ``p2``
    (excluded), Barry–Goldman's pyramidal form with knot spacing ``|Δp|^½``."""

    def knot(t: float, a: Vec3, b: Vec3) -> float:
        return t + max(math.dist(a, b), 1e-9) ** 0.5

    t0 = 0.0
    t1 = knot(t0, p0, p1)
    t2 = knot(t1, p1, p2)
    t3 = knot(t2, p2, p3)

    def lerp(a: Vec3, b: Vec3, ta: float, tb: float, t: float) -> Vec3:
        wa = (tb - t) / (tb - ta)
        wb = (t - ta) / (tb - ta)
        return (wa * a[0] + wb * b[0], wa * a[1] + wb * b[1], wa * a[2] + wb * b[2])

    out = []
    for k in range(n):
        t = t1 + (t2 - t1) * k / n
        a1 = lerp(p0, p1, t0, t1, t)
        a2 = lerp(p1, p2, t1, t2, t)
        a3 = lerp(p2, p3, t2, t3, t)
        b1 = lerp(a1, a2, t0, t2, t)
        b2 = lerp(a2, a3, t1, t3, t)
        out.append(lerp(b1, b2, t1, t2, t))
    return out


@dataclass(frozen=True)
class PathCurve:
    """A named path as a dense polyline with arc lengths (see the module docstring).

    ``waypoints`` are as given; ``points`` the polyline (it starts at the first waypoint and
    ends at the last); ``cumulative_m[i]`` the arc length at ``points[i]``.
    """

    name: str
    waypoints: tuple[Vec3, ...]
    points: tuple[Vec3, ...]
    cumulative_m: tuple[float, ...]
    smooth: bool = True

    @classmethod
    def from_waypoints(cls, name: str, waypoints: Sequence[Sequence[float]], *,
                       smooth: bool = True, step_m: float = 0.01) -> PathCurve:
        """The path through ``waypoints`` (metres, world frame); raises :class:`PathError`."""
        pts: list[Vec3] = []
        for w in waypoints:
            if len(w) != 3 or not all(math.isfinite(float(c)) for c in w):
                raise PathError(f"path {name!r}: a waypoint must be 3 finite numbers, got {w!r}")
            p = (float(w[0]), float(w[1]), float(w[2]))
            if not pts or math.dist(p, pts[-1]) > 1e-9:
                pts.append(p)
        if len(pts) < 2:
            raise PathError(f"path {name!r} needs at least two distinct waypoints")
        if not step_m > 0.0:
            raise PathError(f"path {name!r}: the sampling step must be positive")
        dense: list[Vec3] = []
        if smooth and len(pts) > 2:
            ext = [_reflect(pts[1], pts[0]), *pts, _reflect(pts[-2], pts[-1])]
            for i in range(1, len(ext) - 2):
                n = max(2, math.ceil(math.dist(ext[i], ext[i + 1]) / step_m))
                dense.extend(_catmull_rom(ext[i - 1], ext[i], ext[i + 1], ext[i + 2], n))
        else:
            for a, b in pairwise(pts):
                n = max(1, math.ceil(math.dist(a, b) / step_m))
                dense.extend(_lerp_points(a, b, n))
        dense.append(pts[-1])
        cum = [0.0]
        for a, b in pairwise(dense):
            cum.append(cum[-1] + math.dist(a, b))
        return cls(name, tuple(pts), tuple(dense), tuple(cum), smooth)

    @property
    def length_m(self) -> float:
        return self.cumulative_m[-1]

    @property
    def start(self) -> Vec3:
        return self.points[0]

    @property
    def end(self) -> Vec3:
        return self.points[-1]

    @cached_property
    def table(self) -> list[float]:
        """The polyline as :mod:`phast.arith.paths` reads it: the points' coordinates, then
        the arc lengths."""
        return [c for p in self.points for c in p] + list(self.cumulative_m)

    def at(self, s_m: float) -> tuple[Vec3, Vec3]:
        """The point and unit tangent at arc length ``s_m`` (clamped to ``[0, L]``)."""
        x, y, z, tx, ty, tz = path_at(self.table, 0, len(self.points), s_m)
        return (x, y, z), (tx, ty, tz)

    def closest(self, p: Vec3, hint: int = -1) -> PathPoint:
        """The closest point of the path to ``p`` (see the module docstring)."""
        s, x, y, z, tx, ty, tz, d, seg = path_closest(self.table, 0, len(self.points), p[0],
                                                      p[1], p[2], hint)
        return PathPoint(s, (x, y, z), (tx, ty, tz), d, seg)

    def progress(self, p: Vec3, hint: int = -1) -> float:
        """How far along the path the closest point to ``p`` is, 0 … 1."""
        return self.closest(p, hint).s_m / self.length_m

    def distance_m(self, p: Vec3) -> float:
        """The distance from ``p`` to the path (m)."""
        return self.closest(p).distance_m


def _reflect(p: Vec3, about: Vec3) -> Vec3:
    return (2.0 * about[0] - p[0], 2.0 * about[1] - p[1], 2.0 * about[2] - p[2])


def _lerp_points(a: Vec3, b: Vec3, n: int) -> list[Vec3]:
    return [(a[0] + (b[0] - a[0]) * k / n, a[1] + (b[1] - a[1]) * k / n,
             a[2] + (b[2] - a[2]) * k / n) for k in range(n)]


__all__ = ["PathCurve", "PathError", "PathPoint"]
