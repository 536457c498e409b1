"""Foxglove's typed messages built from PHAST values (units and frames as Foxglove's schemas).

Positions are metres, quaternions PHAST's ``(w, x, y, z)`` turned into Foxglove's
``x, y, z, w``, times wall-clock nanoseconds since the epoch. Every builder of a message that
carries numbers returns ``None`` when one of them is not finite (:mod:`.finite`).
"""

from __future__ import annotations

from collections.abc import Sequence

from foxglove.messages import (
    JointState,
    JointStates,
    Log,
    LogLevel,
    PoseInFrame,
    Quaternion,
    Timestamp,
    Vector3,
)
from foxglove.messages import Pose as FoxglovePose

from phast.geometry import Pose
from phast.interop.foxglove.finite import all_finite

WORLD_FRAME = "world"
"""The fixed frame of every recording: PHAST's world (x forward, y left, z up, metres)."""

LEVELS = {"debug": LogLevel.Debug, "info": LogLevel.Info, "warning": LogLevel.Warning,
          "error": LogLevel.Error}


def timestamp(t_ns: int) -> Timestamp:
    """A Foxglove timestamp from nanoseconds since the epoch."""
    sec, nsec = divmod(int(t_ns), 1_000_000_000)
    return Timestamp(sec=sec, nsec=nsec)


def foxglove_pose(pose: Pose) -> FoxglovePose | None:
    """A Foxglove pose (``None`` if not finite)."""
    (x, y, z), (qw, qx, qy, qz) = pose
    if not all_finite((x, y, z, qw, qx, qy, qz)):
        return None
    return FoxglovePose(position=Vector3(x=x, y=y, z=z),
                        orientation=Quaternion(x=qx, y=qy, z=qz, w=qw))


def pose_in_frame(pose: Pose, t_ns: int, frame_id: str = WORLD_FRAME) -> PoseInFrame | None:
    """``pose`` (in ``frame_id``) stamped at ``t_ns`` (``None`` if not finite)."""
    fp = foxglove_pose(pose)
    if fp is None:
        return None
    return PoseInFrame(timestamp=timestamp(t_ns), frame_id=frame_id, pose=fp)


def log_message(message: str, t_ns: int, *, level: str = "info", name: str = "phast") -> Log:
    """A ``foxglove.Log`` line; ``level`` is debug, info, warning or error."""
    return Log(timestamp=timestamp(t_ns), level=LEVELS.get(level, LogLevel.Info),
               message=message, name=name)


def joint_states(names: Sequence[str], positions_rad: Sequence[float],
                 velocities_rad_s: Sequence[float] | None, t_ns: int) -> JointStates | None:
    """Joint angles (rad) and speeds (rad/s) of the named joints (``None`` if not finite)."""
    if not all_finite(positions_rad) or (
            velocities_rad_s is not None and not all_finite(velocities_rad_s)):
        return None
    vel = velocities_rad_s if velocities_rad_s is not None else [None] * len(names)
    return JointStates(timestamp=timestamp(t_ns), joints=[
        JointState(name=n, position=float(p), velocity=None if v is None else float(v))
        for n, p, v in zip(names, positions_rad, vel, strict=True)])
