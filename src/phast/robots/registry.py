"""The robots PHAST can drive, by name (``phast run --sim NAME``).

Each entry is a factory ``(scene) -> Simulation``. Built in: ``kinematic`` (the kinematic arm
of :mod:`phast.sim.kinematic`) and ``mujoco`` (the Kinova JACO in MuJoCo,
:mod:`phast.sim.mujoco_robot`), named lazily so that this module imports neither. Add your own
with ``ROBOTS.add("myarm", factory)`` or ``ROBOTS.add("myarm", "mypackage.arm:make")``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from phast.catalog import Catalog, EntryUnavailable, UnknownName

if TYPE_CHECKING:
    from phast.robots.base import Simulation
    from phast.scene import Scene

RobotFactory = Callable[["Scene"], "Simulation"]

ROBOTS: Catalog[RobotFactory] = Catalog("simulation", {
    "kinematic": "phast.sim.kinematic:KinematicRobot.from_scene",
    "mujoco": "phast.sim.mujoco_robot:MujocoRobot",
})
"""Robot name → factory making it for a scene."""


class RobotUnavailable(RuntimeError):
    """A robot that cannot be used here: an unknown name, or one whose software is missing."""


def make_robot(name: str, scene: Scene) -> Simulation:
    """The robot ``name`` for ``scene``; raises :class:`RobotUnavailable` with the reason."""
    try:
        factory = ROBOTS.get(name)
    except (UnknownName, EntryUnavailable) as exc:
        raise RobotUnavailable(str(exc)) from None
    return factory(scene)
