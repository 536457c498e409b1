"""World state read by conditions and SCANs.

A :class:`World` holds named rigid objects (each with a pose, named keypoints in its body
frame and its collision shape), the scene's named paths, the end-effector pose, and — when an
object is grasped — its name and the grasp offset (the object's pose in the end-effector
frame). The **controlled object** is the grasped object
if one is held, else the end effector (named ``ee``). A pose command for the controlled object
becomes an end-effector command through the grasp offset (docs/design.md §3.5).

Frames: world frame, x forward, y left, z up; metres; quaternions (w, x, y, z).
Each object's body z axis is its "up" axis: the tilt of an object is the angle between it and
world vertical.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

from phast.geometry import (
    IDENTITY_POSE,
    Pose,
    Vec3,
    distance,
    horizontal_unit,
    pose_compose,
    pose_inverse,
    pose_transform_point,
    tilt_rad,
)
from phast.paths import PathCurve
from phast.shapes import Shape

EE = "ee"
"""Name of the end effector as an object."""


class WorldError(ValueError):
    """A name (object, keypoint) that the world does not have."""


@dataclass(slots=True)
class WorldObject:
    """A rigid object.

    ``keypoints`` are points in the body frame (metres), e.g. a bottle's ``base`` and ``neck``.
    ``radius_m`` and ``height_m`` describe the object's cylinder where that matters (a cup's
    opening, :meth:`World.rim_point`). ``shape`` is its collision shape in the body frame
    (:mod:`phast.shapes`), if it has one.
    """

    name: str
    pose: Pose
    keypoints: dict[str, Vec3] = field(default_factory=dict)
    radius_m: float = 0.0
    height_m: float = 0.0
    shape: Shape | None = None

    def keypoint_world(self, keypoint: str, pose: Pose | None = None) -> Vec3:
        """World position of ``keypoint`` for the object at ``pose`` (default: its current pose)."""
        try:
            local = self.keypoints[keypoint]
        except KeyError:
            raise WorldError(
                f"object {self.name!r} has no keypoint {keypoint!r} "
                f"(it has: {', '.join(sorted(self.keypoints)) or 'none'})"
            ) from None
        return pose_transform_point(self.pose if pose is None else pose, local)


class World:
    """Objects, end effector and grasp: everything a tick reads.

    The world is mutable: simulations update poses in place between ticks. Conditions and SCANs
    only read it.
    """

    __slots__ = ("ee", "grasp_offset", "grasped", "objects", "paths", "time_s")

    def __init__(
        self,
        objects: Iterable[WorldObject] = (),
        ee_pose: Pose = IDENTITY_POSE,
        grasped: str | None = None,
        grasp_offset: Pose = IDENTITY_POSE,
        paths: Iterable[PathCurve] = (),
    ) -> None:
        self.ee = WorldObject(EE, ee_pose)
        self.objects: dict[str, WorldObject] = {EE: self.ee}
        for obj in objects:
            if obj.name in self.objects:
                raise WorldError(f"duplicate or reserved object name {obj.name!r}")
            self.objects[obj.name] = obj
        self.grasped = grasped
        self.grasp_offset = grasp_offset
        self.paths: dict[str, PathCurve] = {p.name: p for p in paths}
        self.time_s = 0.0
        if grasped is not None and grasped not in self.objects:
            raise WorldError(f"grasped object {grasped!r} is not in the world")

    # --- names ---------------------------------------------------------------------------
    @property
    def controlled(self) -> str:
        """Name of the controlled object: the grasped one, else ``ee``."""
        return self.grasped if self.grasped is not None else EE

    @property
    def ee_pose(self) -> Pose:
        return self.ee.pose

    def names(self) -> list[str]:
        return list(self.objects)

    def has(self, name: str) -> bool:
        return name in self.objects

    def get(self, name: str) -> WorldObject:
        try:
            return self.objects[name]
        except KeyError:
            raise WorldError(
                f"no object named {name!r} (objects: {', '.join(self.names())})"
            ) from None

    def path(self, name: str) -> PathCurve:
        """The named path (:mod:`phast.paths`)."""
        try:
            return self.paths[name]
        except KeyError:
            raise WorldError(
                f"no path named {name!r} (paths: {', '.join(self.paths) or 'none'})"
            ) from None

    # --- poses ---------------------------------------------------------------------------
    def pose_of(self, name: str) -> Pose:
        return self.get(name).pose

    def controlled_pose(self) -> Pose:
        return self.pose_of(self.controlled)

    def ee_command_for(self, controlled_pose: Pose) -> Pose:
        """End-effector pose that puts the controlled object at ``controlled_pose``."""
        if self.grasped is None:
            return controlled_pose
        return pose_compose(controlled_pose, pose_inverse(self.grasp_offset))

    def set_ee_pose(self, ee_pose: Pose) -> None:
        """Move the end effector; a grasped object moves with it."""
        self.ee.pose = ee_pose
        if self.grasped is not None:
            self.objects[self.grasped].pose = pose_compose(ee_pose, self.grasp_offset)

    # --- features ------------------------------------------------------------------------
    def distance_m(self, a: str, b: str) -> float:
        """Euclidean distance between the origins of objects ``a`` and ``b``, metres."""
        return distance(self.pose_of(a).position, self.pose_of(b).position)

    def tilt_deg(self, name: str) -> float:
        """Angle between the object's up axis and world vertical, degrees (0 upright)."""
        return math.degrees(tilt_rad(self.pose_of(name).quat))

    def rim_point(self, name: str, toward: Vec3) -> Vec3:
        """The point on the rim of object ``name`` facing ``toward`` (horizontally), world frame:
        a vessel's pouring point.

        The object's origin is the centre of its opening; the rim is a circle of ``radius_m``
        around it in its horizontal plane. Directly above the centre, the centre is used.
        """
        obj = self.get(name)
        centre = obj.pose.position
        h = horizontal_unit(centre, toward)
        if h is None or obj.radius_m <= 0.0:
            return centre
        r = obj.radius_m
        return (centre[0] + r * h[0], centre[1] + r * h[1], centre[2])

    def snapshot(self) -> dict[str, Pose]:
        """All poses by name (``ee`` included): a cheap copy for logs and tests."""
        return {name: obj.pose for name, obj in self.objects.items()}

    def restore(self, poses: Mapping[str, Pose]) -> None:
        for name, pose in poses.items():
            self.get(name).pose = pose
