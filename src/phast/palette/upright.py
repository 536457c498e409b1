"""Carrying upright: the SCAN filter ``HoldUpright`` (docs/design.md §5)."""

from __future__ import annotations

import math
from collections.abc import Sequence

from phast.arith.nodes import hold_upright_step
from phast.geometry import Pose
from phast.palette.base import Scan, ScanFn
from phast.palette.blackboard import Blackboard
from phast.palette.ports import Port
from phast.palette.registry import register
from phast.world import World

_new = tuple.__new__


@register
class HoldUpright(Scan):
    """A filter that removes the rotation that would tilt ``object`` past ``max_tilt``.

    With ``â`` the object's up axis in the composed pose ``s`` and ``θ = acos(â·ẑ)`` its
    tilt, and ``θ₀`` the tilt of the object where it is now (``s₀``), the allowed tilt is
    ``θ_max' = max(max_tilt, θ₀)``: an object within ``max_tilt`` stays within it, one
    already tilted further is never tilted more. If ``θ > θ_max'``, the orientation is turned
    back towards upright by ``θ − θ_max'`` about the horizontal axis ``â × ẑ / |â × ẑ|``
    (the object's origin fixed): the smallest rotation that brings the tilt to the limit, so
    the heading and the rest of the motion are kept. Upside down (``â = −ẑ``) the axis is the
    world x axis.
    """

    ID = "HoldUpright"
    FILTER = True
    PORTS = (
        Port("object", "object", "the controlled object (the grasped object, else ee)"),
        Port("max_tilt", "float", "largest tilt allowed", unit="deg", default=5.0, low=0.0,
             high=180.0),
    )

    def compile(self, world: World, board: Blackboard | None = None) -> ScanFn:
        name = self._object(world)
        obj = world.get(name)
        max_cos = math.cos(math.radians(float(self.params["max_tilt"])))

        def hold_upright(pose: Pose, u: Sequence[float], dt: float) -> Pose:
            moved = hold_upright_step(pose, obj.pose, max_cos)
            return moved if moved is pose else _new(Pose, moved)

        return hold_upright
