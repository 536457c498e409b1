"""Robots: the seam every simulation and robot bridge implements, and the registry of them."""

from phast.robots.base import (
    Articulated,
    Marker,
    MujocoViewable,
    RealRobot,
    Renderable,
    Robot,
    RobotFault,
    RobotState,
    Simulation,
)
from phast.robots.registry import (
    REAL_ROBOTS,
    ROBOTS,
    RobotFactory,
    RobotUnavailable,
    make_robot,
    simulation_names,
)

__all__ = [
    "REAL_ROBOTS",
    "ROBOTS",
    "Articulated",
    "Marker",
    "MujocoViewable",
    "RealRobot",
    "Renderable",
    "Robot",
    "RobotFactory",
    "RobotFault",
    "RobotState",
    "RobotUnavailable",
    "Simulation",
    "make_robot",
    "simulation_names",
]
