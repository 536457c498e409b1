"""Codecs: every message type round-trips, decodes with rosbags' Jazzy store, rejects bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from rosbags.typesys import Stores, get_typestore

from phast.geometry import Pose
from phast.interop.ros2 import (
    INVALID_VALUE,
    JOINT_STATE,
    JOY,
    MALFORMED_CDR,
    POSE_STAMPED,
    TASK_STATE,
    TEXT,
    TF_MESSAGE,
    TWIST_STAMPED,
    FrameTransform,
    JointStates,
    JoyInput,
    MessageCodec,
    Ros2DecodeError,
    Ros2EncodeError,
    StampedPose,
    StampedTwist,
    TaskState,
    Transforms,
    UnknownMessageType,
    codec_for,
)

STORE = get_typestore(Stores.ROS2_JAZZY)
Q = (math.cos(0.3), 0.0, math.sin(0.3), 0.0)  # 0.6 rad about y, (w, x, y, z)
STAMP = 1_700_000_123_456_789_012

SAMPLES: list[tuple[MessageCodec, object]] = [
    (POSE_STAMPED, StampedPose("world", STAMP, Pose((0.5, -0.25, 0.3), Q))),
    (TWIST_STAMPED, StampedTwist("world", STAMP, (0.1, 0.0, -0.2), (0.0, 0.5, 0.0))),
    (TF_MESSAGE, Transforms((FrameTransform("world", "phast_ee", STAMP, Pose((0.4, 0.1, 0.3), Q)),
                             FrameTransform("world", "cup", STAMP, Pose((0.55, -0.25, 0.1), (1, 0, 0, 0)))))),
    (JOINT_STATE, JointStates(STAMP, ("j1", "j2", "j3"), (0.1, -0.2, 0.3), (0.0, 0.0, 1.0), ())),
    (JOY, JoyInput(STAMP, (0.5, -1.0, 0.0, 0.25), (0, 1, 0), "joy")),
    (TEXT, "hello"),
    (TASK_STATE, TaskState({"phase": "pour", "poured_ml": 42.5, "success": False, "t": 3, "note": None,
                            "landing": [0.5, -0.2, 0.1]})),
]


@pytest.mark.parametrize(("codec", "value"), SAMPLES, ids=[c.name for c, _ in SAMPLES])
def test_round_trip_and_rosbags_decodes_it(codec: MessageCodec, value: object) -> None:
    payload = codec.encode(value)
    assert payload[:4] == b"\x00\x01\x00\x00"  # CDR, little endian
    assert codec.decode(payload) == value
    msg = STORE.deserialize_cdr(payload, codec.ros_type)  # an independent decode
    assert msg.__msgtype__ == codec.ros_type


def test_rosbags_sees_ros_conventions() -> None:
    pose = STORE.deserialize_cdr(SAMPLES[0][0].encode(SAMPLES[0][1]), "geometry_msgs/msg/PoseStamped")
    assert (pose.header.stamp.sec, pose.header.stamp.nanosec) == (1_700_000_123, 456_789_012)
    assert pose.header.frame_id == "world"
    o = pose.pose.orientation  # ROS order x, y, z, w
    assert (o.x, o.y, o.z, o.w) == pytest.approx((0.0, math.sin(0.3), 0.0, math.cos(0.3)))
    tf = STORE.deserialize_cdr(SAMPLES[2][0].encode(SAMPLES[2][1]), "tf2_msgs/msg/TFMessage")
    assert [t.child_frame_id for t in tf.transforms] == ["phast_ee", "cup"]
    assert tf.transforms[0].transform.translation.x == 0.4
    joy = STORE.deserialize_cdr(JOY.encode(SAMPLES[4][1]), "sensor_msgs/msg/Joy")
    assert joy.axes.dtype == np.float32 and joy.buttons.dtype == np.int32
    assert STORE.deserialize_cdr(TASK_STATE.encode(SAMPLES[6][1]), "std_msgs/msg/String").data.startswith("{")


def test_negative_stamps_follow_ros() -> None:
    # ROS: -1.7 s is {sec: -2, nanosec: 3e8}.
    value = StampedPose("world", -1_700_000_000, Pose((0, 0, 0), (1, 0, 0, 0)))
    msg = STORE.deserialize_cdr(POSE_STAMPED.encode(value), "geometry_msgs/msg/PoseStamped")
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (-2, 300_000_000)
    assert POSE_STAMPED.decode(POSE_STAMPED.encode(value)).stamp_ns == -1_700_000_000


def _ros_pose(x: float, qw: float, qx: float = 0.0) -> bytes:
    cls = STORE.types
    msg = cls["geometry_msgs/msg/PoseStamped"](
        header=cls["std_msgs/msg/Header"](stamp=cls["builtin_interfaces/msg/Time"](sec=0, nanosec=0),
                                          frame_id="world"),
        pose=cls["geometry_msgs/msg/Pose"](
            position=cls["geometry_msgs/msg/Point"](x=x, y=0.0, z=0.0),
            orientation=cls["geometry_msgs/msg/Quaternion"](x=qx, y=0.0, z=0.0, w=qw)))
    return bytes(STORE.serialize_cdr(msg, "geometry_msgs/msg/PoseStamped"))


@pytest.mark.parametrize(("payload", "why"), [
    (_ros_pose(math.nan, 1.0), "non-finite"),
    (_ros_pose(0.0, math.inf), "non-finite"),
    (_ros_pose(0.0, 0.0), "norm 0"),
    (_ros_pose(0.0, 0.5), "norm 0.5"),
])
def test_received_invalid_poses_are_rejected(payload: bytes, why: str) -> None:
    with pytest.raises(Ros2DecodeError, match=why) as info:
        POSE_STAMPED.decode(payload)
    assert info.value.reason == INVALID_VALUE


def test_nearly_unit_quaternions_are_normalised() -> None:
    pose = POSE_STAMPED.decode(_ros_pose(0.0, 1.005)).pose
    assert pose.quat == (1.0, 0.0, 0.0, 0.0)


@pytest.mark.parametrize(("codec", "value", "why"), [
    (POSE_STAMPED, StampedPose("world", 0, Pose((math.nan, 0, 0), (1, 0, 0, 0))), "non-finite"),
    (POSE_STAMPED, StampedPose("world", 0, Pose((0, 0, 0), (2, 0, 0, 0))), "norm 2"),
    (POSE_STAMPED, StampedPose("world", 2**80, Pose((0, 0, 0), (1, 0, 0, 0))), "int32"),
    (TWIST_STAMPED, StampedTwist("world", 0, (0, math.inf, 0), (0, 0, 0)), "3 finite"),
    (TF_MESSAGE, Transforms((FrameTransform("world", "ee", 0, Pose((0, 0, 0), (0, 0, 0, 0))),)), "norm 0"),
    (JOINT_STATE, JointStates(0, ("a", "b"), (0.1,)), "1 values for 2 names"),
    (JOINT_STATE, JointStates(0, ("a",), (math.nan,)), "non-finite"),
    (JOY, JoyInput(0, (math.nan,), ()), "non-finite"),
    (JOY, JoyInput(0, (1e300,), ()), "float32"),
    (JOY, JoyInput(0, (), (2**40,)), "int32"),
    (TASK_STATE, TaskState({"x": math.nan}), "not finite"),
    (TASK_STATE, TaskState({"x": ["a"]}), "something else"),  # type: ignore[list-item]
    (TASK_STATE, TaskState({"x": [1.0, math.inf]}), "not finite"),
    (TASK_STATE, TaskState({"x": {"y": 1}}), "not a number"),  # type: ignore[dict-item]
    (TEXT, 42, "carries text"),
])
def test_invalid_values_never_go_on_the_wire(codec: MessageCodec, value: object, why: str) -> None:
    with pytest.raises(Ros2EncodeError, match=why):
        codec.encode(value)


def test_decoded_joint_states_and_task_states_are_checked() -> None:
    types = STORE.types
    js = types["sensor_msgs/msg/JointState"](
        header=types["std_msgs/msg/Header"](stamp=types["builtin_interfaces/msg/Time"](sec=0, nanosec=0),
                                            frame_id=""),
        name=["a", "b"], position=np.array([0.1]), velocity=np.array([]), effort=np.array([]))
    with pytest.raises(Ros2DecodeError, match="1 values for 2 names"):
        JOINT_STATE.decode(bytes(STORE.serialize_cdr(js, "sensor_msgs/msg/JointState")))
    for text, why in [("not json", "not JSON"), ("[1, 2]", "not a JSON object"), ('{"x": NaN}', "not JSON"),
                      ('{"x": {"y": 1}}', "not a number")]:
        with pytest.raises(Ros2DecodeError, match=why):
            TASK_STATE.decode(TEXT.encode(text))


def test_malformed_cdr_is_rejected_with_the_reason() -> None:
    good = POSE_STAMPED.encode(SAMPLES[0][1])  # type: ignore[arg-type]
    junk = b"\x00\x01\x00\x00" + b"\xff" * 64
    for bad in [b"", b"\x00\x01", good[:20], good[:-8], good + b"\x00" * 8, junk,
                JOY.encode(SAMPLES[4][1])]:  # type: ignore[arg-type]
        with pytest.raises(Ros2DecodeError) as info:
            POSE_STAMPED.decode(bad)
        assert info.value.reason == MALFORMED_CDR


@settings(max_examples=300, deadline=None)
@given(st.binary(max_size=200), st.sampled_from([c for c, _ in SAMPLES]))
def test_arbitrary_bytes_never_escape_as_anything_but_a_rejection(data: bytes, codec: MessageCodec) -> None:
    try:
        codec.decode(data)
    except Ros2DecodeError as exc:
        assert exc.reason in (MALFORMED_CDR, INVALID_VALUE)


@settings(max_examples=100, deadline=None)
@given(st.binary(min_size=1, max_size=84), st.integers(0, 83))
def test_corrupted_pose_payloads_are_either_valid_or_rejected(junk: bytes, at: int) -> None:
    good = bytearray(POSE_STAMPED.encode(SAMPLES[0][1]))  # type: ignore[arg-type]
    good[at:at + len(junk)] = junk
    try:
        value = POSE_STAMPED.decode(bytes(good))
    except Ros2DecodeError:
        return
    assert all(math.isfinite(v) for v in (*value.pose.position, *value.pose.quat))


def test_registry() -> None:
    assert codec_for("geometry_msgs/msg/PoseStamped") is POSE_STAMPED
    assert codec_for(TASK_STATE) is TASK_STATE
    assert codec_for("std_msgs/msg/String") is TEXT
    with pytest.raises(UnknownMessageType, match="no codec"):
        codec_for("sensor_msgs/msg/Image")
    assert POSE_STAMPED.dds_type == "geometry_msgs::msg::dds_::PoseStamped_"
