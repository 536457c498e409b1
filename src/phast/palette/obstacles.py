"""Obstacles: the SCAN filter ``KeepOut`` and the Condition ``Clearance`` (docs/design.md §5).

Both measure the **clearance** ``c(s)`` between the controlled object's collision shape at a
pose ``s`` and an obstacle's shape: their signed distance (:mod:`phast.collision`; negative
when the shapes overlap). Their arithmetic is :mod:`phast.arith.nodes`' (the batch kernels'
too).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from phast.arith.clearance import doubles_at
from phast.arith.nodes import keep_out_step
from phast.collision import ClearanceQuery
from phast.geometry import Pose
from phast.palette.base import OP_PORT, NodeError, Scan, ScanFn, ThresholdCondition
from phast.palette.blackboard import Blackboard
from phast.palette.ports import Port
from phast.palette.registry import register
from phast.world import World

_new = tuple.__new__


def _shapes(node: Scan | ThresholdCondition, world: World, obj: str) -> ClearanceQuery:
    obstacle = str(node.params["obstacle"])
    a = world.get(obj).shape
    b = world.get(obstacle).shape
    if a is None:
        raise NodeError(f"{node.ID} {node.name!r}: {obj!r} has no collision shape in the scene")
    if b is None:
        raise NodeError(f"{node.ID} {node.name!r}: the obstacle {obstacle!r} has no collision "
                        "shape in the scene")
    return ClearanceQuery(a, b)


@register
class KeepOut(Scan):
    """Obstacle avoidance as a filter: keep ``object``'s shape ``margin`` clear of ``obstacle``.

    Placed after another SCAN, it changes the composed pose ``s`` as little as it can so that
    the clearance stays at least ``need = min(margin, c(s₀))``, where ``s₀`` is the object's
    pose at the start of the tick (where it is now). So an object outside the inflated
    obstacle (``c(s₀) ≥ margin``) never enters it, and an object already inside is never
    moved deeper (``c`` never falls below ``c(s₀)``); moving out is always allowed.

    - If ``c(s) ≥ need``: ``s`` unchanged.
    - Else *slide*: translate by ``(need − c) n̂`` (plus a micrometre), ``n̂`` the outward
      direction of the object at ``s`` (:class:`~phast.collision.ClearanceQuery`): the
      smallest translation that restores the clearance to first order, which keeps the part
      of the motion tangent to the inflated obstacle, so that pushing into it slides around
      it. Repeated up to three times (the surface may curve).
    - If that fails (a rotation brought the shape in), *shorten*: the largest fraction
      ``f`` of the step from ``s₀`` to ``s`` (positions interpolated, ``s₀``'s orientation)
      whose clearance is at least ``need``, by bisection; ``f = 0`` is ``s₀`` itself, which
      always qualifies.

    Every pose it returns has been measured to satisfy ``c ≥ need``. Placed first in a phase
    it receives ``s = s₀`` and filters nothing (``phast check`` says so).
    """

    ID = "KeepOut"
    FILTER = True
    PORTS = (
        Port("object", "object", "the controlled object (the grasped object, else ee)"),
        Port("obstacle", "object", "an object of the scene with a collision shape"),
        Port("margin", "float", "clearance to keep", unit="m", default=0.03, low=0.0, high=1.0),
    )

    def compile(self, world: World, board: Blackboard | None = None) -> ScanFn:
        name = self._object(world)
        query = _shapes(self, world, name)
        obj = world.get(name)
        obstacle = world.get(str(self.params["obstacle"]))
        margin = float(self.params["margin"])
        addr = query.addresses
        off_a, off_b = query.offset_a, query.offset_b
        bound = query.bound_a + query.bound_b
        fromto_at = query.fromto
        fromto = doubles_at(fromto_at, 6)

        def keep_out(pose: Pose, u: Sequence[float], dt: float) -> Pose:
            moved = keep_out_step(pose, obj.pose, obstacle.pose, margin, addr, off_a, off_b,
                                  bound, fromto, fromto_at)
            return moved if moved is pose else _new(Pose, moved)

        keep_out.query = query  # type: ignore[attr-defined]  # its pair model's memory, alive
        return keep_out


@register
class Clearance(ThresholdCondition):
    """The clearance between ``object``'s shape and ``obstacle``'s, compared with ``value``.

    Their signed distance in metres (negative: they overlap). SUCCESS when
    ``clearance <op> value``.
    """

    ID = "Clearance"
    FEATURE = "clearance"
    UNIT = "m"
    DOMAIN = (-math.inf, math.inf)
    PORTS = (
        Port("object", "object", "the object (e.g. the carried cup)"),
        Port("obstacle", "object", "an object of the scene with a collision shape"),
        OP_PORT,
        Port("value", "float", "threshold clearance", unit="m", low=-1.0, high=100.0),
    )

    def measure(self, world: World, board: Blackboard | None = None) -> Callable[[], float]:
        name = str(self.params["object"])
        query = _shapes(self, world, name)
        obj = world.get(name)
        obstacle = world.get(str(self.params["obstacle"]))

        def clearance_m() -> float:
            return query(obj.pose, obstacle.pose)

        return clearance_m
