"""Foxglove recordings and live views with Foxglove's own schemas (foxglove-sdk)."""

from phast.interop.foxglove.finite import all_finite, array_finite, json_safe
from phast.interop.foxglove.messages import (
    WORLD_FRAME,
    foxglove_pose,
    joint_states,
    log_message,
    pose_in_frame,
    timestamp,
)
from phast.interop.foxglove.mujoco_view import MujocoView, body_frame
from phast.interop.foxglove.output import (
    DEFAULT_PORT,
    JOINT_STATES,
    LOG,
    SCENE,
    TF,
    FoxgloveError,
    FoxgloveOutput,
    RecordingWriteError,
)
from phast.interop.foxglove.world_view import Primitive, WorldView, scene_primitives

__all__ = [
    "DEFAULT_PORT",
    "JOINT_STATES",
    "LOG",
    "SCENE",
    "TF",
    "WORLD_FRAME",
    "FoxgloveError",
    "FoxgloveOutput",
    "MujocoView",
    "Primitive",
    "RecordingWriteError",
    "WorldView",
    "all_finite",
    "array_finite",
    "body_frame",
    "foxglove_pose",
    "joint_states",
    "json_safe",
    "log_message",
    "pose_in_frame",
    "scene_primitives",
    "timestamp",
]
