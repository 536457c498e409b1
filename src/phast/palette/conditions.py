"""Built-in Conditions: ``Distance`` and ``Tilt`` (docs/design.md §5); their features are
:mod:`phast.arith.nodes`'.

Object ports may name a blackboard entry (``b="{goal}"``); an entry not yet written measures
as NaN, and every comparison with NaN fails: the Condition fails until the entry is written.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from phast.arith.nodes import tilt_deg
from phast.geometry import distance
from phast.palette.base import OP_PORT, ThresholdCondition
from phast.palette.blackboard import Blackboard, object_entry
from phast.palette.ports import Port, blackboard_key
from phast.palette.registry import register
from phast.world import World

_NAN = math.nan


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

    def measure(self, world: World, board: Blackboard | None = None) -> Callable[[], float]:
        a, b = str(self.params["a"]), str(self.params["b"])
        if blackboard_key(a) is not None or blackboard_key(b) is not None:
            board = board if board is not None else Blackboard()
            ea = object_entry(world, board, a)
            eb = object_entry(world, board, b)

            def distance_to_entry_m() -> float:
                ra = ea.value
                rb = eb.value
                if ra is None or rb is None:
                    return _NAN
                return distance(ra.pose.position, rb.pose.position)

            return distance_to_entry_m
        oa = world.get(a)
        ob = world.get(b)

        def distance_between_m() -> float:
            return distance(oa.pose.position, ob.pose.position)

        return distance_between_m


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

    def measure(self, world: World, board: Blackboard | None = None) -> Callable[[], float]:
        if blackboard_key(self.params["object"]) is not None:
            entry = object_entry(world, board if board is not None else Blackboard(),
                                 str(self.params["object"]))

            def tilt_of_entry_deg() -> float:
                o = entry.value
                if o is None:
                    return _NAN
                return tilt_deg(o.pose.quat)

            return tilt_of_entry_deg
        obj = world.get(self.params["object"])

        def tilt_now_deg() -> float:
            return tilt_deg(obj.pose.quat)

        return tilt_now_deg
