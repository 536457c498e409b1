"""The Robot seam: what the closed loop needs of a robot, simulated or real.

A robot is driven by end-effector pose commands (world frame, metres, unit quaternion
``(w, x, y, z)``); it moves the end effector toward the command within its own limits and
keeps the :class:`~phast.world.World` it is connected to up to date — the end effector's
measured pose (``world.set_ee_pose``), so that a grasped object follows it.

Lifecycle (docs/design.md §15): :meth:`Robot.connect` binds the robot to a trial's world (a
simulation puts its arm at the world's start state), :meth:`Robot.command` sets the target,
:meth:`Robot.state` reports what was measured last, :meth:`Robot.hold` stops where the robot
is, :meth:`Robot.close` releases it. A :class:`Simulation` advances by :meth:`Simulation.step`;
the simulated closed loop calls ``command`` then ``step(dt)`` once per tick. A robot that
cannot go on raises :class:`RobotFault` with the reason; the trial ends cleanly with it.

A :class:`RealRobot` lives outside the process (a ROS 2 arm): it moves in real time whatever
the loop does, so a trial with one is paced in real time, and its ``step(dt)`` waits for
nothing — it sends the command, takes the newest measured state into the world, and raises
:class:`RobotFault` when no state has come for ``state_timeout_s``.

Optional capabilities are protocols of their own: :class:`Renderable` (offscreen frames),
:class:`MujocoViewable` (a MuJoCo model and data a viewer window can show),
:class:`Articulated` (joint positions).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any, NamedTuple, Protocol, runtime_checkable

from phast.geometry import Pose, Vec3
from phast.world import World

Marker = tuple[Vec3, float, tuple[float, float, float, float]]
"""A sphere drawn into one rendered frame: (centre in metres, radius in metres, rgba)."""


class RobotFault(RuntimeError):
    """The robot (simulated or real) cannot go on: crashed, disconnected, unstable."""


class RobotState(NamedTuple):
    """What a robot measured last: its time (s since connect) and the end-effector pose."""

    time_s: float
    ee_pose: Pose


@runtime_checkable
class Robot(Protocol):
    """A robot the runtime can drive (see the module docstring)."""

    name: str

    def connect(self, world: World) -> None:
        """Bind to ``world`` and be ready for commands (a simulation starts at the world's
        end-effector pose). Raises :class:`RobotFault` when that is not possible."""

    def command(self, ee_pose: Pose) -> None:
        """Set the end-effector target for what follows."""

    def state(self) -> RobotState:
        """The last measured state."""

    def hold(self) -> None:
        """Stop where the robot is now (the target becomes the measured pose)."""

    def close(self) -> None:
        """Release resources (renderers, connections)."""


@runtime_checkable
class Simulation(Robot, Protocol):
    """A simulated robot: time advances when the loop says so."""

    def step(self, dt: float) -> None:
        """Advance by ``dt`` seconds and update the world's end-effector (and grasped) pose.

        Raises :class:`RobotFault` when the simulation cannot continue.
        """


@runtime_checkable
class MujocoViewable(Protocol):
    """A robot simulated in MuJoCo whose model and live data a viewer can show."""

    model: Any
    data: Any


@runtime_checkable
class RealRobot(Simulation, Protocol):
    """A robot outside this process, driven in real time (see the module docstring).

    ``state_timeout_s``: how old the newest measured state may be before :meth:`step` raises
    :class:`RobotFault`; the trial then ends with the reason and the robot is told to hold.
    """

    state_timeout_s: float


@runtime_checkable
class Articulated(Protocol):
    """A robot that reports its joints: names, and positions (rad, or m for prismatic joints)."""

    joint_names: tuple[str, ...]

    def joint_positions(self) -> Any:
        """The measured joint positions, in the order of ``joint_names``."""


@runtime_checkable
class Renderable(Protocol):
    """A robot that can draw its current state offscreen."""

    def render(self, width: int = 640, height: int = 480, markers: Iterable[Marker] = (),
               **options: Any) -> Any:
        """An RGB frame, a ``(height, width, 3)`` uint8 array; ``markers`` are extra spheres."""
