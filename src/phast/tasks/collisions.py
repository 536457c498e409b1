"""Collisions of the controlled object with the scene's obstacles, for any task.

:class:`ObstacleWatch` measures, every tick, the clearance (:mod:`phast.collision`: the signed
distance between shapes) between the controlled object's collision shape and every obstacle
of the scene (:meth:`~phast.scene.Scene.obstacles`), and keeps the smallest: a **collision**
is a clearance below zero. ``skip`` leaves out obstacles the task treats otherwise. With
``table=True`` the table top counts as an obstacle too: its clearance is the height of the
object's lowest point above the top (a cylinder's lowest rim point, :func:`lowest_z_m`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from phast.collision import ClearanceQuery
from phast.geometry import Pose
from phast.scene.model import Cylinder, Scene
from phast.world import World, WorldObject

TABLE = "table"
"""The name a collision with the table top is reported under."""


def lowest_z_m(pose: Pose, shape: Cylinder) -> float:
    """The height (m, world z) of the lowest point of ``shape`` at ``pose``: of the two end
    discs, the lower one's lowest rim point."""
    _w, x, y, _z = pose.quat
    az = 1.0 - 2.0 * (x * x + y * y)  # the body z axis's world z
    side = math.sqrt(max(0.0, 1.0 - az * az)) * shape.radius_m
    pz = pose.position[2]
    return min(pz + shape.bottom_z_m * az, pz + shape.top_z_m * az) - side


class ObstacleWatch:
    """The smallest clearance so far to each obstacle, and the first one hit."""

    __slots__ = ("_cyl", "_obj", "_queries", "_top_z", "closest", "hit", "min_clearance_m",
                 "names", "now_m")

    def __init__(self, scene: Scene, world: World, skip: Iterable[str] = (),
                 table: bool = False) -> None:
        skipped = set(skip)
        self._obj = world.get(world.controlled)
        shape = scene.object(world.controlled).shape if scene.has(world.controlled) else None
        self._queries: list[tuple[WorldObject, ClearanceQuery]] = []
        if shape is not None:
            for o in scene.obstacles():
                if o.name in skipped or o.shape is None:
                    continue
                self._queries.append((world.get(o.name), ClearanceQuery(shape, o.shape)))
        self._cyl = shape if table and isinstance(shape, Cylinder) else None
        self._top_z = scene.table.top_z_m
        self.names = tuple(o.name for o, _ in self._queries) + ((TABLE,) if self._cyl else ())
        self.min_clearance_m = math.inf
        self.now_m = math.inf
        self.closest = ""
        self.hit = ""

    def step(self) -> bool:
        """Measure now; ``True`` when the object touches or overlaps an obstacle."""
        pose = self._obj.pose
        now = math.inf
        which = ""
        for obstacle, query in self._queries:
            c = query(pose, obstacle.pose)
            if c < now:
                now, which = c, obstacle.name
        if self._cyl is not None:
            c = lowest_z_m(pose, self._cyl) - self._top_z
            if c < now:
                now, which = c, TABLE
        self.now_m = now
        if now < self.min_clearance_m:
            self.min_clearance_m = now
            self.closest = which
        if now < 0.0 and not self.hit:
            self.hit = which
        return now < 0.0

    @property
    def collided(self) -> bool:
        return bool(self.hit)

    def min_clearance(self) -> float | None:
        """The smallest clearance (m, rounded), ``None`` when there are no obstacles."""
        return None if self.min_clearance_m == math.inf else round(self.min_clearance_m, 4)


def collision_summary(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The share of trials with a collision and the median smallest clearance."""
    hits = [int(r["collision"]) for r in rows if r.get("collision") not in (None, "")]
    clear = sorted(float(r["min_clearance_m"]) for r in rows
                   if r.get("min_clearance_m") not in (None, ""))
    median = None
    if clear:
        mid = len(clear) // 2
        median = clear[mid] if len(clear) % 2 else 0.5 * (clear[mid - 1] + clear[mid])
    return {"collision_rate": round(sum(hits) / len(hits), 4) if hits else None,
            "median_min_clearance_m": None if median is None else round(median, 4)}
