"""Built-in Conditions: ``Distance`` and ``Tilt`` (docs/design.md §5)."""

from __future__ import annotations

import math
from collections.abc import Callable

from phast.palette.base import OP_PORT, ThresholdCondition
from phast.palette.ports import Port
from phast.palette.registry import register
from phast.world import World


@register
class Distance(ThresholdCondition):
    """Euclidean distance between the origins of objects ``a`` and ``b``, compared with ``value``.

    SUCCESS when ``distance(a, b) <op> value`` (metres).
    """

    ID = "Distance"
    FEATURE = "distance"
    UNIT = "m"
    DOMAIN = (0.0, math.inf)
    PORTS = (
        Port("a", "object", "first object (e.g. the bottle)"),
        Port("b", "object", "second object (e.g. the cup)"),
        OP_PORT,
        Port("value", "float", "threshold distance", unit="m", low=0.0, high=100.0),
    )

    def measure(self, world: World) -> Callable[[], float]:
        oa = world.get(self.params["a"])
        ob = world.get(self.params["b"])
        sqrt = math.sqrt

        def distance_m() -> float:
            p = oa.pose.position
            q = ob.pose.position
            dx = p[0] - q[0]
            dy = p[1] - q[1]
            dz = p[2] - q[2]
            return sqrt(dx * dx + dy * dy + dz * dz)

        return distance_m


@register
class Tilt(ThresholdCondition):
    """Angle between ``object``'s up axis and world vertical, compared with ``value``.

    0° is upright, 90° lying on its side, 180° upside down. SUCCESS when ``tilt <op> value``
    (degrees).
    """

    ID = "Tilt"
    FEATURE = "tilt"
    UNIT = "deg"
    DOMAIN = (0.0, 180.0)
    PORTS = (
        Port("object", "object", "the object whose tilt is measured"),
        OP_PORT,
        Port("value", "float", "threshold angle", unit="deg", low=0.0, high=180.0),
    )

    def measure(self, world: World) -> Callable[[], float]:
        obj = world.get(self.params["object"])
        acos = math.acos
        deg = 180.0 / math.pi

        def tilt_deg() -> float:
            _, x, y, _ = obj.pose.quat
            c = 1.0 - 2.0 * (x * x + y * y)
            return acos(1.0 if c > 1.0 else (-1.0 if c < -1.0 else c)) * deg

        return tilt_deg
