"""Collisions of the controlled object with the scene's obstacles, for any task.

:class:`ObstacleWatch` measures, every tick, the clearance (:mod:`phast.collision`: the signed
distance between shapes) between the controlled object's collision shape and every obstacle
of the scene (:meth:`~phast.scene.Scene.obstacles`), and keeps the smallest: a **collision**
is a clearance below zero. ``skip`` leaves out obstacles the task treats otherwise (the cup a
bottle pours into, whose rim it may come close to).
"""

from __future__ import annotations

import math
from collections.abc import Iterable

from phast.collision import ClearanceQuery
from phast.scene.model import Scene
from phast.world import World, WorldObject


class ObstacleWatch:
    """The smallest clearance so far to each obstacle, and the first one hit."""

    __slots__ = ("_obj", "_queries", "closest", "hit", "min_clearance_m", "names", "now_m")

    def __init__(self, scene: Scene, world: World, skip: Iterable[str] = ()) -> None:
        skipped = set(skip)
        self._obj = world.get(world.controlled)
        shape = scene.object(world.controlled).shape if scene.has(world.controlled) else None
        self._queries: list[tuple[WorldObject, ClearanceQuery]] = []
        if shape is not None:
            for o in scene.obstacles():
                if o.name in skipped or o.shape is None:
                    continue
                self._queries.append((world.get(o.name), ClearanceQuery(shape, o.shape)))
        self.names = tuple(o.name for o, _ in self._queries)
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
