"""PHAST: assistive robot teleoperation with phase-switching behavior trees.

A PHAST tree describes an activity as phases; each tick, the first phase whose Conditions hold
is active and its Shared Control Action Nodes (SCANs) reshape the user's input into the next
pose of the controlled object.
"""

from phast.bt.status import Status
from phast.diagnostics import Diagnostic, TreeFileError
from phast.formats.btcpp import dump_tree, load_tree, read_tree, write_tree
from phast.geometry import Pose
from phast.palette import (
    PALETTE,
    Blackboard,
    Condition,
    Node,
    NodeError,
    Port,
    Registry,
    Scan,
    ThresholdCondition,
    register,
)
from phast.tree import CompiledTree, Phase, PhastTree, Tick, TreeError
from phast.world import World, WorldObject

__version__ = "0.1.0"

__all__ = [
    "PALETTE",
    "Blackboard",
    "CompiledTree",
    "Condition",
    "Diagnostic",
    "Node",
    "NodeError",
    "Phase",
    "PhastTree",
    "Port",
    "Pose",
    "Registry",
    "Scan",
    "Status",
    "ThresholdCondition",
    "Tick",
    "TreeError",
    "TreeFileError",
    "World",
    "WorldObject",
    "__version__",
    "dump_tree",
    "load_tree",
    "read_tree",
    "register",
    "write_tree",
]
