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

from phast.arith.clearance import (
    MAX_OBSTACLES,
    TABLE_HIT,
    WATCH,
    WATCH_STATE,
    lowest_above,
    watch_step,
)
from phast.collision import ClearanceQuery
from phast.geometry import Pose
from phast.scene.model import Cylinder, Scene
from phast.tasks.base import TaskError
from phast.world import World, WorldObject

TABLE = "table"
"""The name a collision with the table top is reported under."""


def lowest_z_m(pose: Pose, shape: Cylinder) -> float:
    """The height (m, world z) of the lowest point of ``shape`` at ``pose``: of the two end
    discs, the lower one's lowest rim point."""
    return lowest_above(pose, shape.radius_m, shape.bottom_z_m, shape.top_z_m, 0.0)


class ObstacleWatch:
    """The smallest clearance so far to each obstacle, and the first one hit.

    It owns a :data:`~phast.arith.clearance.WATCH` record (the obstacles' pair models, each
    obstacle placed where it stands) and a :data:`~phast.arith.clearance.WATCH_STATE`;
    :meth:`step` is :func:`~phast.arith.clearance.watch_step`. An obstacle whose pose the
    robot changes (an object tracked by a real robot's sensors) is placed anew before the
    step. ``report_now``: measure every obstacle every tick, so that :attr:`now_m` is the
    clearance now (else obstacles far out of reach are not asked).
    """

    __slots__ = ("_obj", "_obstacles", "_placed", "_queries", "names", "params", "state")

    def __init__(self, scene: Scene, world: World, skip: Iterable[str] = (),
                 table: bool = False, report_now: bool = False) -> None:
        skipped = set(skip)
        self._obj = world.get(world.controlled)
        shape = scene.object(world.controlled).shape if scene.has(world.controlled) else None
        self._queries: list[ClearanceQuery] = []
        self._obstacles: list[WorldObject] = []
        if shape is not None:
            for o in scene.obstacles():
                if o.name in skipped or o.shape is None:
                    continue
                self._queries.append(ClearanceQuery(shape, o.shape))
                self._obstacles.append(world.get(o.name))
        if len(self._queries) > MAX_OBSTACLES:
            raise TaskError(f"a task measures the clearance to {MAX_OBSTACLES} obstacles at "
                            f"most, the scene has {len(self._queries)}")
        cyl = shape if table and isinstance(shape, Cylinder) else None
        p = WATCH.new(n_obst=len(self._queries), report_now=int(report_now),
                      table=int(cyl is not None), table_z=scene.table.top_z_m)
        for j, query in enumerate(self._queries):
            p.obst_addr[j] = list(query.addresses)
            p.obst_bound[j] = query.bound_b
            p.geom_off = query.offset_a
            p.geom_bound = query.bound_a
        if cyl is not None:
            p.cyl_r = cyl.radius_m
            p.cyl_bottom = cyl.bottom_z_m
            p.cyl_top = cyl.top_z_m
        self.params = p
        self.state = WATCH_STATE.new()
        self._placed: list[Pose | None] = [None] * len(self._queries)
        self._place()
        self.names = tuple(o.name for o in self._obstacles) + ((TABLE,) if cyl else ())

    def _place(self) -> None:
        for j, obstacle in enumerate(self._obstacles):
            pose = obstacle.pose
            if pose is not self._placed[j]:
                self.params.obst_centre[j] = list(self._queries[j].place_b(pose))
                self._placed[j] = pose

    def step(self) -> bool:
        """Measure now; ``True`` when the object touches or overlaps an obstacle."""
        self._place()
        return watch_step(self.params, self.state, self._obj.pose)

    def _name(self, index: int) -> str:
        if index < 0:
            return ""
        return TABLE if index == TABLE_HIT else self.names[index]

    @property
    def closest(self) -> str:
        """The obstacle the object came closest to (``""``: none yet)."""
        return self._name(int(self.state.closest))

    @property
    def hit(self) -> str:
        """The first obstacle the object touched (``""``: none)."""
        return self._name(int(self.state.hit))

    @property
    def now_m(self) -> float:
        return float(self.state.now_m)

    @property
    def min_clearance_m(self) -> float:
        return float(self.state.min_clearance_m)

    @property
    def collided(self) -> bool:
        return self.state.hit >= 0

    def min_clearance(self) -> float | None:
        """The smallest clearance (m, rounded), ``None`` when there are no obstacles."""
        m = self.min_clearance_m
        return None if m == math.inf else round(m, 4)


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
