"""Codecs: PHAST values to and from CDR payloads of ROS 2 Jazzy messages.

Serialisation is rosbags' (its Jazzy type store builds the message classes and the CDR
serialisers from the message definitions). rmw_zenoh's payload is plain CDR: a 4-byte
encapsulation header (little endian, ``00 01 00 00``) and the message.

Each codec checks what it sends and what it receives. Encoding refuses non-finite numbers,
non-unit quaternions and inconsistent lengths (:class:`Ros2EncodeError`): nothing invalid goes
on the wire. Decoding raises :class:`Ros2DecodeError` with the reason ``malformed CDR`` when
the bytes are not the type's CDR, ``invalid value`` when a value is unusable; quaternions
within :data:`QUAT_NORM_TOLERANCE` of unit length are normalised.

Codecs are registered by ROS type (:func:`register_codec`); :func:`codec_for` finds the
default codec of a type. ``TASK_STATE`` is a second codec over ``std_msgs/msg/String``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import Any, Generic, TypeVar

import numpy as np

from phast.geometry import Pose
from phast.interop.ros2.errors import (
    INVALID_VALUE,
    MALFORMED_CDR,
    Ros2DecodeError,
    Ros2EncodeError,
    UnknownMessageType,
)
from phast.interop.ros2.messages import (
    FrameTransform,
    JointStates,
    JoyInput,
    StampedPose,
    StampedTwist,
    TaskState,
    Transforms,
)
from phast.interop.ros2.names import dds_type_name
from phast.interop.ros2.typehash import jazzy_typestore, type_hash

T = TypeVar("T")

QUAT_NORM_TOLERANCE = 1e-2
"""How far from 1 a received quaternion's norm may be (it is then normalised)."""
_INT32 = 2**31
_FLOAT32_MAX = float(np.finfo(np.float32).max)
_NS = 1_000_000_000


@dataclass(frozen=True)
class MessageCodec(Generic[T]):
    """Converts values of one kind to and from the CDR of ``ros_type``."""

    ros_type: str
    to_message: Callable[[T], Any]
    """Value → rosbags message; raises :class:`Ros2EncodeError` for a value that must not be sent."""
    from_message: Callable[[Any], T]
    """rosbags message → value; raises :class:`Ros2DecodeError` (``invalid value``)."""
    name: str = ""

    @cached_property
    def dds_type(self) -> str:
        return dds_type_name(self.ros_type)

    @cached_property
    def type_hash(self) -> str:
        return type_hash(self.ros_type)

    def encode(self, value: T) -> bytes:
        """The CDR payload of ``value``."""
        return bytes(jazzy_typestore().serialize_cdr(self.to_message(value), self.ros_type))

    def decode(self, payload: bytes) -> T:
        """The value in a CDR payload; raises :class:`Ros2DecodeError` with the reason."""
        try:
            message = jazzy_typestore().deserialize_cdr(payload, self.ros_type)
        except Exception as exc:  # rosbags raises SerdeError, struct and unicode errors
            raise Ros2DecodeError(MALFORMED_CDR, f"not a {self.ros_type}: {exc}") from None
        return self.from_message(message)


# --- shared conversions -------------------------------------------------------------------


def _cls(ros_type: str) -> Any:
    return jazzy_typestore().types[ros_type]


def _finite(*values: float) -> bool:
    return all(math.isfinite(v) for v in values)


def _stamp_to_ros(stamp_ns: int) -> Any:
    sec, nanosec = divmod(int(stamp_ns), _NS)
    if not -_INT32 <= sec < _INT32:
        raise Ros2EncodeError(f"time stamp {stamp_ns} ns is outside ROS's int32 seconds")
    return _cls("builtin_interfaces/msg/Time")(sec=sec, nanosec=nanosec)


def _stamp_from_ros(stamp: Any) -> int:
    return int(stamp.sec) * _NS + int(stamp.nanosec)


def _header(frame_id: str, stamp_ns: int) -> Any:
    return _cls("std_msgs/msg/Header")(stamp=_stamp_to_ros(stamp_ns), frame_id=frame_id)


def _checked_pose(pose: Pose, what: str) -> Pose:
    """``pose`` if finite with a (near) unit quaternion, normalised; else ``ValueError``."""
    p, q = pose.position, pose.quat
    if len(p) != 3 or len(q) != 4 or not _finite(*p, *q):
        raise ValueError(f"{what} has a non-finite value: {tuple(p)}, {tuple(q)}")
    norm = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if abs(norm - 1.0) > QUAT_NORM_TOLERANCE:
        raise ValueError(f"{what}'s quaternion has norm {norm:.4g}, not 1")
    return Pose((float(p[0]), float(p[1]), float(p[2])),
                (q[0] / norm, q[1] / norm, q[2] / norm, q[3] / norm))


def _pose_to_ros(pose: Pose, what: str) -> Any:
    try:
        pose = _checked_pose(pose, what)
    except ValueError as exc:
        raise Ros2EncodeError(str(exc)) from None
    (x, y, z), (qw, qx, qy, qz) = pose
    return _cls("geometry_msgs/msg/Pose")(
        position=_cls("geometry_msgs/msg/Point")(x=x, y=y, z=z),
        orientation=_cls("geometry_msgs/msg/Quaternion")(x=qx, y=qy, z=qz, w=qw))


def _pose_from_parts(position: Any, orientation: Any, what: str) -> Pose:
    raw = Pose((float(position.x), float(position.y), float(position.z)),
               (float(orientation.w), float(orientation.x), float(orientation.y), float(orientation.z)))
    try:
        return _checked_pose(raw, what)
    except ValueError as exc:
        raise Ros2DecodeError(INVALID_VALUE, str(exc)) from None


def _vec_to_ros(v: tuple[float, ...], what: str) -> Any:
    if len(v) != 3 or not _finite(*v):
        raise Ros2EncodeError(f"{what} must be 3 finite numbers, got {tuple(v)}")
    return _cls("geometry_msgs/msg/Vector3")(x=float(v[0]), y=float(v[1]), z=float(v[2]))


def _vec_from_ros(v: Any, what: str) -> tuple[float, float, float]:
    out = (float(v.x), float(v.y), float(v.z))
    if not _finite(*out):
        raise Ros2DecodeError(INVALID_VALUE, f"{what} has a non-finite value: {out}")
    return out


def _encodable(values: Any, what: str) -> tuple[float, ...]:
    out = tuple(float(v) for v in values)
    if not _finite(*out):
        raise Ros2EncodeError(f"{what} has a non-finite value")
    return out


def _decoded(values: Any, what: str) -> tuple[float, ...]:
    out = tuple(float(v) for v in values)
    if not _finite(*out):
        raise Ros2DecodeError(INVALID_VALUE, f"{what} has a non-finite value")
    return out


# --- geometry_msgs/msg/PoseStamped ------------------------------------------------------------


def _pose_stamped_to(value: StampedPose) -> Any:
    return _cls("geometry_msgs/msg/PoseStamped")(
        header=_header(value.frame_id, value.stamp_ns), pose=_pose_to_ros(value.pose, "pose"))


def _pose_stamped_from(msg: Any) -> StampedPose:
    return StampedPose(msg.header.frame_id, _stamp_from_ros(msg.header.stamp),
                       _pose_from_parts(msg.pose.position, msg.pose.orientation, "pose"))


POSE_STAMPED: MessageCodec[StampedPose] = MessageCodec(
    "geometry_msgs/msg/PoseStamped", _pose_stamped_to, _pose_stamped_from, "pose")


# --- geometry_msgs/msg/TwistStamped -----------------------------------------------------------


def _twist_stamped_to(value: StampedTwist) -> Any:
    twist = _cls("geometry_msgs/msg/Twist")(linear=_vec_to_ros(value.linear_m_s, "linear velocity"),
                                            angular=_vec_to_ros(value.angular_rad_s, "angular velocity"))
    return _cls("geometry_msgs/msg/TwistStamped")(header=_header(value.frame_id, value.stamp_ns), twist=twist)


def _twist_stamped_from(msg: Any) -> StampedTwist:
    return StampedTwist(msg.header.frame_id, _stamp_from_ros(msg.header.stamp),
                        _vec_from_ros(msg.twist.linear, "linear velocity"),
                        _vec_from_ros(msg.twist.angular, "angular velocity"))


TWIST_STAMPED: MessageCodec[StampedTwist] = MessageCodec(
    "geometry_msgs/msg/TwistStamped", _twist_stamped_to, _twist_stamped_from, "twist")


# --- tf2_msgs/msg/TFMessage -------------------------------------------------------------------


def _transform_to_ros(t: FrameTransform) -> Any:
    pose = _pose_to_ros(t.pose, f"transform {t.parent_frame!r} → {t.child_frame!r}")
    transform = _cls("geometry_msgs/msg/Transform")(
        translation=_cls("geometry_msgs/msg/Vector3")(
            x=pose.position.x, y=pose.position.y, z=pose.position.z),
        rotation=pose.orientation)
    return _cls("geometry_msgs/msg/TransformStamped")(
        header=_header(t.parent_frame, t.stamp_ns), child_frame_id=t.child_frame, transform=transform)


def _tf_to(value: Transforms) -> Any:
    return _cls("tf2_msgs/msg/TFMessage")(transforms=[_transform_to_ros(t) for t in value.transforms])


def _tf_from(msg: Any) -> Transforms:
    out = []
    for t in msg.transforms:
        what = f"transform {t.header.frame_id!r} → {t.child_frame_id!r}"
        pose = _pose_from_parts(t.transform.translation, t.transform.rotation, what)
        out.append(FrameTransform(t.header.frame_id, t.child_frame_id, _stamp_from_ros(t.header.stamp), pose))
    return Transforms(tuple(out))


TF_MESSAGE: MessageCodec[Transforms] = MessageCodec("tf2_msgs/msg/TFMessage", _tf_to, _tf_from, "tf")


# --- sensor_msgs/msg/JointState ---------------------------------------------------------------


def _joint_lengths_problem(value: JointStates) -> str | None:
    n = len(value.names)
    for label, seq in (("position", value.position), ("velocity", value.velocity), ("effort", value.effort)):
        if seq and len(seq) != n:
            return f"joint {label} has {len(seq)} values for {n} names"
    return None


def _joint_state_to(value: JointStates) -> Any:
    problem = _joint_lengths_problem(value)
    if problem:
        raise Ros2EncodeError(problem)
    arrays = {label: np.asarray(_encodable(seq, f"joint {label}"), dtype=np.float64)
              for label, seq in (("position", value.position), ("velocity", value.velocity),
                                 ("effort", value.effort))}
    return _cls("sensor_msgs/msg/JointState")(
        header=_header(value.frame_id, value.stamp_ns), name=list(value.names), **arrays)


def _joint_state_from(msg: Any) -> JointStates:
    value = JointStates(
        _stamp_from_ros(msg.header.stamp), tuple(msg.name),
        _decoded(msg.position, "joint position"),
        _decoded(msg.velocity, "joint velocity"),
        _decoded(msg.effort, "joint effort"), msg.header.frame_id)
    problem = _joint_lengths_problem(value)
    if problem:
        raise Ros2DecodeError(INVALID_VALUE, problem)
    return value


JOINT_STATE: MessageCodec[JointStates] = MessageCodec(
    "sensor_msgs/msg/JointState", _joint_state_to, _joint_state_from, "joint_states")


# --- sensor_msgs/msg/Joy ----------------------------------------------------------------------


def _joy_to(value: JoyInput) -> Any:
    finite = _encodable(value.axes, "joystick axes")
    if any(abs(a) > _FLOAT32_MAX for a in finite):
        raise Ros2EncodeError("joystick axes do not fit a float32")
    axes = np.asarray(finite, dtype=np.float32)
    buttons = np.asarray([int(b) for b in value.buttons], dtype=np.int64)
    if buttons.size and (buttons.min() < -_INT32 or buttons.max() >= _INT32):
        raise Ros2EncodeError("joystick buttons do not fit an int32")
    return _cls("sensor_msgs/msg/Joy")(header=_header(value.frame_id, value.stamp_ns), axes=axes,
                                       buttons=buttons.astype(np.int32))


def _joy_from(msg: Any) -> JoyInput:
    return JoyInput(_stamp_from_ros(msg.header.stamp), _decoded(msg.axes, "joystick axes"),
                    tuple(int(b) for b in msg.buttons), msg.header.frame_id)


JOY: MessageCodec[JoyInput] = MessageCodec("sensor_msgs/msg/Joy", _joy_to, _joy_from, "joy")


# --- std_msgs/msg/String: text, and the task state as JSON ------------------------------------


def _text_to(value: str) -> Any:
    if not isinstance(value, str):
        raise Ros2EncodeError(f"a std_msgs/msg/String carries text, not {type(value).__name__}")
    return _cls("std_msgs/msg/String")(data=value)


def _text_from(msg: Any) -> str:
    data: str = msg.data
    return data


TEXT: MessageCodec[str] = MessageCodec("std_msgs/msg/String", _text_to, _text_from, "text")


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a finite number")


def _task_state_to(value: TaskState) -> Any:
    problem = TaskState.check(dict(value.fields))
    if problem:
        raise Ros2EncodeError(f"task state {problem}")
    return _cls("std_msgs/msg/String")(data=value.to_json())


def _task_state_from(msg: Any) -> TaskState:
    try:
        data = json.loads(msg.data, parse_constant=_reject_constant)
    except ValueError as exc:
        raise Ros2DecodeError(INVALID_VALUE, f"task state is not JSON: {exc}") from None
    problem = TaskState.check(data)
    if problem:
        raise Ros2DecodeError(INVALID_VALUE, f"task state {problem}")
    return TaskState(data)


TASK_STATE: MessageCodec[TaskState] = MessageCodec(
    "std_msgs/msg/String", _task_state_to, _task_state_from, "task_state")


# --- registry ---------------------------------------------------------------------------------

_DEFAULTS: dict[str, MessageCodec[Any]] = {}


def register_codec(codec: MessageCodec[Any]) -> MessageCodec[Any]:
    """Make ``codec`` the default for its ROS type (checks that Jazzy defines the type)."""
    type_hash(codec.ros_type)
    _DEFAULTS[codec.ros_type] = codec
    return codec


def codec_for(message_type: str | MessageCodec[Any]) -> MessageCodec[Any]:
    """The codec itself, or the default codec registered for a ROS type name."""
    if isinstance(message_type, MessageCodec):
        return message_type
    try:
        return _DEFAULTS[message_type]
    except KeyError:
        known = ", ".join(sorted(_DEFAULTS))
        raise UnknownMessageType(f"no codec for message type {message_type!r} (known: {known})") from None


def registered_types() -> tuple[str, ...]:
    return tuple(sorted(_DEFAULTS))


for _codec in (POSE_STAMPED, TWIST_STAMPED, TF_MESSAGE, JOINT_STATE, JOY, TEXT):
    _DEFAULTS[_codec.ros_type] = _codec
