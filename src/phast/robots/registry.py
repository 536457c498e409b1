"""The robots PHAST can drive, by name (``phast run --robot NAME``, ``--sim NAME``).

Each entry is a factory ``(scene) -> Simulation`` (a :class:`~phast.robots.base.RealRobot` is
one too: the loop drives both alike). Built in: ``kinematic`` (the kinematic arm of
:mod:`phast.sim.kinematic`), ``mujoco`` (the Kinova JACO in MuJoCo,
:mod:`phast.sim.mujoco_robot`) and ``ros2`` (an arm on ROS 2, through Zenoh,
:mod:`phast.interop.ros2.robot`): they live in layers above this one, so they are entry points
of the group ``phast.robots`` (PHAST's ``pyproject.toml``), resolved lazily. Add your own with
``ROBOTS.add("myarm", factory)``, ``ROBOTS.add("myarm", "mypackage.arm:make")`` or an entry
point of your package.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from phast.catalog import Catalog, EntryUnavailable, UnknownName

if TYPE_CHECKING:
    from phast.robots.base import Simulation
    from phast.scene import Scene

RobotFactory = Callable[["Scene"], "Simulation"]

ROBOTS: Catalog[RobotFactory] = Catalog("robot", entry_points="phast.robots")
"""Robot name → factory making it for a scene."""

REAL_ROBOTS: set[str] = {"ros2"}
"""The names in :data:`ROBOTS` of robots outside the process (:class:`~phast.robots.base.
RealRobot`): the study, the studio and ``phast sim-node`` take simulations only. Add the name of
a real robot you register."""


def simulation_names() -> list[str]:
    """The names in :data:`ROBOTS` that are simulations, in order."""
    return [name for name in ROBOTS if name not in REAL_ROBOTS]


class RobotUnavailable(RuntimeError):
    """A robot that cannot be used here: an unknown name, or one whose software is missing."""


def make_robot(name: str, scene: Scene) -> Simulation:
    """The robot ``name`` for ``scene``; raises :class:`RobotUnavailable` with the reason."""
    try:
        factory = ROBOTS.get(name)
    except (UnknownName, EntryUnavailable) as exc:
        raise RobotUnavailable(str(exc)) from None
    return factory(scene)
