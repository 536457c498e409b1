"""Carrying upright: the SCAN filter ``HoldUpright`` (docs/design.md §5)."""

from __future__ import annotations

import math
from collections.abc import Sequence

from phast.geometry import Pose, quat_from_axis_angle, quat_mul, quat_normalize
from phast.palette.base import Scan, ScanFn
from phast.palette.blackboard import Blackboard
from phast.palette.ports import Port
from phast.palette.registry import register
from phast.world import World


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
        acos = math.acos
        sqrt = math.sqrt

        def hold_upright(pose: Pose, u: Sequence[float], dt: float) -> Pose:
            _, x, y, _ = pose.quat
            c = 1.0 - 2.0 * (x * x + y * y)
            if c >= max_cos:
                return pose
            _, x0, y0, _ = obj.pose.quat
            c0 = 1.0 - 2.0 * (x0 * x0 + y0 * y0)
            limit = max_cos if c0 >= max_cos else c0
            if c >= limit:
                return pose
            w, x, y, z = pose.quat
            ax = 2.0 * (x * z + w * y)
            ay = 2.0 * (y * z - w * x)
            # â × ẑ = (a_y, −a_x, 0) turns â towards ẑ.
            n = sqrt(ax * ax + ay * ay)
            axis = (1.0, 0.0, 0.0) if n < 1e-12 else (ay / n, -ax / n, 0.0)
            c = 1.0 if c > 1.0 else (-1.0 if c < -1.0 else c)
            limit = 1.0 if limit > 1.0 else (-1.0 if limit < -1.0 else limit)
            turn = acos(c) - acos(limit)
            q = quat_normalize(quat_mul(quat_from_axis_angle(axis, turn), pose.quat))
            return Pose(pose.position, q)

        return hold_upright
