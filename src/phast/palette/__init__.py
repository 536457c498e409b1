"""The node palette: port declarations, the registry and the built-in nodes."""

from phast.palette.base import (
    Condition,
    ConditionFn,
    Node,
    NodeError,
    Scan,
    ScanFn,
    ThresholdCondition,
)
from phast.palette.blackboard import Blackboard, Entry
from phast.palette.conditions import Distance, Tilt
from phast.palette.following import FollowPath, PathProgress
from phast.palette.goals import InferGoal, time_to_confidence_s
from phast.palette.obstacles import Clearance, KeepOut
from phast.palette.ports import REQUIRED, Port, PortValueError, blackboard_key
from phast.palette.registry import PALETTE, Registry, RegistryError, register
from phast.palette.scans import (
    NOMINAL_RATE_DEG_S,
    NOMINAL_SPEED_M_S,
    Direct,
    ProjectToLine,
    RotateAbout,
)
from phast.palette.upright import HoldUpright

__all__ = [
    "NOMINAL_RATE_DEG_S",
    "NOMINAL_SPEED_M_S",
    "PALETTE",
    "REQUIRED",
    "Blackboard",
    "Clearance",
    "Condition",
    "ConditionFn",
    "Direct",
    "Distance",
    "Entry",
    "FollowPath",
    "HoldUpright",
    "InferGoal",
    "KeepOut",
    "Node",
    "NodeError",
    "PathProgress",
    "Port",
    "PortValueError",
    "ProjectToLine",
    "Registry",
    "RegistryError",
    "RotateAbout",
    "Scan",
    "ScanFn",
    "ThresholdCondition",
    "Tilt",
    "blackboard_key",
    "register",
    "time_to_confidence_s",
]
