"""What a Groot2 client reads as the blackboard of a PHAST tree.

PHAST nodes read the world, not a blackboard, so next to the blackboard entries a tree has,
the blackboard served to Groot2 holds what a person watching wants to see of each Condition:
the feature it measures right now, under ``<node name>.<feature>_<unit>`` (for example
``near_cup.distance_m``, ``tilted.tilt_deg``), next to its threshold in the node's ports.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from phast.interop.groot2.server import BlackboardSource
from phast.palette.base import ThresholdCondition
from phast.tree import PhastTree
from phast.world import World


def feature_blackboard(tree: PhastTree, world: World,
                       entries: Callable[[], Mapping[str, Any]] | None = None
                       ) -> BlackboardSource:
    """A blackboard source: every threshold Condition's current feature value (in its unit),
    plus ``entries()`` if given. Reads only the world's poses (safe from the server thread)."""
    measures: list[tuple[str, Callable[[], float]]] = []
    for phase in tree.phases:
        for cond in phase.conditions:
            if isinstance(cond, ThresholdCondition):
                unit = f"_{cond.UNIT}" if cond.UNIT else ""
                measures.append((f"{cond.name}.{cond.FEATURE}{unit}", cond.measure(world)))

    def blackboard() -> dict[str, Any]:
        out: dict[str, Any] = dict(entries()) if entries is not None else {}
        for key, measure in measures:
            out[key] = float(measure())
        return out

    return blackboard
