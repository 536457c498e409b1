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
from phast.palette.conditions import Distance, Tilt
from phast.palette.ports import REQUIRED, Port, PortValueError
from phast.palette.registry import PALETTE, Registry, RegistryError, register
from phast.palette.scans import (
    NOMINAL_RATE_DEG_S,
    NOMINAL_SPEED_M_S,
    Direct,
    ProjectToLine,
    RotateAbout,
)

__all__ = [
    "NOMINAL_RATE_DEG_S",
    "NOMINAL_SPEED_M_S",
    "PALETTE",
    "REQUIRED",
    "Condition",
    "ConditionFn",
    "Direct",
    "Distance",
    "Node",
    "NodeError",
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
    "register",
]
