"""Robots: the seam every simulation and robot bridge implements, and the registry of them."""

from phast.robots.base import (
    Marker,
    MujocoViewable,
    Renderable,
    Robot,
    RobotFault,
    RobotState,
    Simulation,
)
from phast.robots.registry import ROBOTS, RobotFactory, RobotUnavailable, make_robot

__all__ = [
    "ROBOTS",
    "Marker",
    "MujocoViewable",
    "Renderable",
    "Robot",
    "RobotFactory",
    "RobotFault",
    "RobotState",
    "RobotUnavailable",
    "Simulation",
    "make_robot",
]
