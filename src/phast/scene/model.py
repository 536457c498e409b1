"""The scene model: objects with shapes and keypoints, the grasped one, the arm's limits.

A :class:`Scene` is everything a trial starts from (docs/design.md §7): the support surface
(:class:`Table`), the objects (:class:`SceneObject`: a start pose, a collision shape — a
:class:`Cylinder`, :class:`Cuboid` or :class:`Sphere` of :mod:`phast.shapes` — named
keypoints, the liquid it holds, whether it is an obstacle), the named paths
(:class:`~phast.paths.PathCurve`), the candidate goals (objects a user may mean, in order),
which object the gripper holds and
how (``grasped``, ``grasp_offset``: the object's pose in the end-effector frame), the time
limit, and the limits every trial obeys: the kinematic arm's (:class:`RobotLimits`), the
safety stage's (:class:`SafetyLimits`) and the input stage's (:class:`InputSettings`). It names
its **task** (``"pour"`` by default, :mod:`phast.tasks`) and carries the task's own numbers in
``task_settings`` (for pouring: ``target_ml``, ``max_spill_fraction``,
``discharge_coefficient``), which the task reads and checks.

Frames: world frame, x forward, y left, z up; metres; quaternions (w, x, y, z). An object's
body z axis is its "up" axis. Shapes are given in the object's body frame.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from phast.geometry import Pose, Vec3, pose_compose, pose_inverse
from phast.paths import PathCurve
from phast.shapes import Cuboid, Cylinder, Shape, Sphere
from phast.world import World, WorldObject

__all__ = ["Cuboid", "Cylinder", "InputSettings", "RobotLimits", "SafetyLimits", "Scene",
           "SceneObject", "Shape", "Sphere", "Table"]


@dataclass(frozen=True)
class SceneObject:
    """One object at the start of a trial: where it is, its shape, its named points.

    ``keypoints`` are body-frame points (metres), e.g. a bottle's ``base`` and ``neck``;
    ``contents_ml`` is the volume it holds at the start (a scene file's ``fill_ml``).
    ``obstacle``: whether the controlled object must keep out of its shape (a vase, the cup a
    bottle pours into); obstacles count for the tasks' collisions.
    """

    name: str
    pose: Pose
    shape: Shape | None = None
    keypoints: Mapping[str, Vec3] = field(default_factory=dict)
    contents_ml: float = 0.0
    obstacle: bool = False

    def cylinder(self) -> Cylinder:
        """The object's cylinder; a :class:`ValueError` if it has another shape."""
        if not isinstance(self.shape, Cylinder):
            raise ValueError(f"object {self.name!r} is not a cylinder")
        return self.shape

    def world_object(self) -> WorldObject:
        radius = height = 0.0
        if isinstance(self.shape, Cylinder):
            radius, height = self.shape.radius_m, self.shape.height_m
        return WorldObject(self.name, self.pose, keypoints=dict(self.keypoints),
                           radius_m=radius, height_m=height, shape=self.shape)


@dataclass(frozen=True)
class Table:
    """The support surface: an axis-aligned table top at height ``top_z_m``."""

    center_m: tuple[float, float]
    size_m: tuple[float, float]
    top_z_m: float


@dataclass(frozen=True)
class RobotLimits:
    """How fast the (kinematic) arm's end effector can move: the robot is not a teleporter."""

    max_speed_m_s: float = 0.5
    max_accel_m_s2: float = 2.0
    max_rate_deg_s: float = 180.0
    max_ang_accel_deg_s2: float = 720.0


@dataclass(frozen=True)
class SafetyLimits:
    """Bounds the safety stage puts on every command, whatever the tree produced.

    Speeds bound the step between the current end-effector pose and the command (per tick:
    ``max_speed_m_s · dt`` and ``max_rate_deg_s · dt``); the end-effector position stays in
    the axis-aligned box ``[workspace_min_m, workspace_max_m]`` (world frame).
    """

    max_speed_m_s: float = 0.25
    max_rate_deg_s: float = 90.0
    workspace_min_m: Vec3 = (-0.2, -0.8, 0.12)
    workspace_max_m: Vec3 = (1.0, 0.8, 0.9)


@dataclass(frozen=True)
class InputSettings:
    """The input stage: radial deadband (fraction of full deflection) and the watchdog."""

    deadband: float = 0.05
    timeout_s: float = 0.25


@dataclass(frozen=True)
class Scene:
    """A trial's start: objects, grasp, limits and the task (see the module docstring)."""

    name: str
    time_limit_s: float
    table: Table
    objects: tuple[SceneObject, ...]
    grasped: str | None
    grasp_offset: Pose
    task: str = "pour"
    task_settings: Mapping[str, float] = field(default_factory=dict)
    source: str = ""
    robot: RobotLimits = RobotLimits()
    safety: SafetyLimits = SafetyLimits()
    input: InputSettings = InputSettings()
    paths: tuple[PathCurve, ...] = ()
    goals: tuple[str, ...] = ()
    robot_settings: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    """The ``[robot.NAME]`` tables of the scene file, as they are: each robot checks its own."""

    def object(self, name: str) -> SceneObject:
        for obj in self.objects:
            if obj.name == name:
                return obj
        raise KeyError(f"the scene has no object {name!r} "
                       f"(objects: {', '.join(o.name for o in self.objects)})")

    def has(self, name: str) -> bool:
        return any(o.name == name for o in self.objects)

    def path(self, name: str) -> PathCurve:
        for path in self.paths:
            if path.name == name:
                return path
        raise KeyError(f"the scene has no path {name!r} "
                       f"(paths: {', '.join(p.name for p in self.paths) or 'none'})")

    def obstacles(self) -> tuple[SceneObject, ...]:
        """The objects with a collision shape that the controlled object must keep out of."""
        return tuple(o for o in self.objects if o.obstacle and o.shape is not None
                     and o.name != self.grasped)

    def ee_start(self) -> Pose:
        """End-effector pose at the start: holding the grasped object at its start pose."""
        if self.grasped is None:
            raise ValueError("the scene grasps no object; its end effector has no start pose")
        return pose_compose(self.object(self.grasped).pose, pose_inverse(self.grasp_offset))

    def build_world(self) -> World:
        """A fresh :class:`World` at the scene's start state, the grasped object held."""
        return World([o.world_object() for o in self.objects], ee_pose=self.ee_start(),
                     grasped=self.grasped, grasp_offset=self.grasp_offset, paths=self.paths)
