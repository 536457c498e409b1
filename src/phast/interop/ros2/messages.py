"""The values PHAST sends and receives over ROS 2, independent of the wire.

Units and frames: positions in metres, orientations as unit quaternions ``(w, x, y, z)`` in
PHAST's order (ROS messages carry ``x, y, z, w``; the codecs convert), linear speeds in m/s,
angular speeds in rad/s, joint positions in rad (or m for prismatic joints), times as integer
nanoseconds (``stamp_ns``; the ROS ``builtin_interfaces/Time`` of the header). A pose or
transform is expressed in its ``frame_id`` (parent frame).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

from phast.geometry import Pose, Vec3


@dataclass(frozen=True)
class StampedPose:
    """``geometry_msgs/msg/PoseStamped``: ``pose`` in ``frame_id`` at ``stamp_ns``."""

    frame_id: str
    stamp_ns: int
    pose: Pose


@dataclass(frozen=True)
class StampedTwist:
    """``geometry_msgs/msg/TwistStamped``: linear (m/s) and angular (rad/s) velocity in ``frame_id``."""

    frame_id: str
    stamp_ns: int
    linear_m_s: Vec3
    angular_rad_s: Vec3


@dataclass(frozen=True)
class FrameTransform:
    """``geometry_msgs/msg/TransformStamped``: the pose of ``child_frame`` in ``parent_frame``."""

    parent_frame: str
    child_frame: str
    stamp_ns: int
    pose: Pose


@dataclass(frozen=True)
class Transforms:
    """``tf2_msgs/msg/TFMessage``: a batch of transforms."""

    transforms: tuple[FrameTransform, ...]

    def find(self, child_frame: str) -> FrameTransform | None:
        """The transform whose child is ``child_frame`` (the last one if several)."""
        found = None
        for t in self.transforms:
            if t.child_frame == child_frame:
                found = t
        return found


@dataclass(frozen=True)
class JointStates:
    """``sensor_msgs/msg/JointState``: per joint name, position (rad or m), velocity, effort.

    As in ROS, ``velocity`` and ``effort`` (and ``position``) may be empty; when not, each has
    one value per name.
    """

    stamp_ns: int
    names: tuple[str, ...]
    position: tuple[float, ...] = ()
    velocity: tuple[float, ...] = ()
    effort: tuple[float, ...] = ()
    frame_id: str = ""


@dataclass(frozen=True)
class JoyInput:
    """``sensor_msgs/msg/Joy``: axes (nominally in [-1, 1]) and buttons (0 or 1)."""

    stamp_ns: int
    axes: tuple[float, ...]
    buttons: tuple[int, ...]
    frame_id: str = ""


JsonValue = float | int | str | bool | list[float] | None


@dataclass(frozen=True)
class TaskState:
    """The task's state as a flat JSON object in a ``std_msgs/msg/String`` (``ros2 topic echo``
    shows it as is): names to finite numbers, strings, booleans, lists of finite numbers (a
    point) or null."""

    fields: Mapping[str, JsonValue] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "fields", MappingProxyType(dict(self.fields)))

    def to_json(self) -> str:
        return json.dumps(dict(self.fields), allow_nan=False, separators=(",", ":"))

    @staticmethod
    def check(data: Any) -> str | None:
        """What is wrong with ``data`` as a task state, or ``None``."""
        if not isinstance(data, dict):
            return "is not a JSON object"
        for key, value in data.items():
            items = value if isinstance(value, list) else [value]
            if isinstance(value, list) and not all(
                    isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
                return f"field {key!r} is a list of something else than numbers"
            if value is not None and not isinstance(value, (bool, int, float, str, list)):
                return f"field {key!r} is not a number, string, boolean, list of numbers or null"
            if any(isinstance(v, float) and not math.isfinite(v) for v in items):
                return f"field {key!r} is not finite"
        return None
