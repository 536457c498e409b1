"""ROS 2 over Zenoh in rmw_zenoh's wire format (ROS 2 Jazzy), with no ROS install.

A PHAST process talks to ROS 2 nodes that run ``RMW_IMPLEMENTATION=rmw_zenoh_cpp`` through a
Zenoh router, exactly as those nodes talk to each other: the same key expressions
(:mod:`~phast.interop.ros2.names`), type hashes (:mod:`~phast.interop.ros2.typehash`),
liveliness tokens (:mod:`~phast.interop.ros2.liveliness`), QoS encoding
(:mod:`~phast.interop.ros2.qos`), per-sample attachment (:mod:`~phast.interop.ros2.attachment`)
and CDR payloads (:mod:`~phast.interop.ros2.codecs`, through rosbags' Jazzy type store).

    from phast.interop.ros2 import Ros2Node, StampedPose
    with Ros2Node("phast", domain=0, endpoint="tcp/localhost:7447") as node:
        targets = node.publisher("/phast/ee_target", "geometry_msgs/msg/PoseStamped")
        poses = node.subscription("/phast/ee_pose", "geometry_msgs/msg/PoseStamped")
        targets.publish(StampedPose("world", stamp_ns, pose))
        newest = poses.latest()

``[robot.ros2]`` in a scene file configures it (:mod:`~phast.interop.ros2.config`);
:class:`ZenohRouter` stands in for ``rmw_zenohd`` where there is no ROS.

What the wire format follows, and what it was checked against (no ROS 2 installation was
available, so nothing here was exchanged with a real ``rmw_zenoh_cpp`` process):

- Key expressions, liveliness tokens, QoS strings, attachment and GIDs follow rmw_zenoh's
  design document and sources of its Jazzy line (``liveliness_utils.cpp``, ``qos.cpp``,
  ``attachment_helpers.cpp``, ``rmw_publisher_data.cpp``, ``rmw_subscription_data.cpp``).
  The tests reproduce that document's examples character for character (the ``chatter``
  key expression, the ``listener``/``talker`` node, publisher and subscription tokens with
  their QoS strings) and QoS strings seen from ros2cli and a ``/tf_static`` publisher.
- RIHS01 hashes come from rosbags (``Typestore.hash_rihs01``) over its Jazzy definitions;
  the tests compare them with a second implementation written from
  ``rosidl_generator_type_description`` and with the hashes ``ros2 topic info --verbose``
  reports on Jazzy for every type PHAST sends.
- The attachment's bytes are compared with ``zenoh.ext.z_serialize`` of the same values (the
  Python binding of the serializer rmw_zenoh uses); payloads are decoded in the tests with
  rosbags' Jazzy type store, independently of the codecs.
"""

from phast.interop.ros2.attachment import Attachment, decode_attachment
from phast.interop.ros2.codecs import (
    JOINT_STATE,
    JOY,
    POSE_STAMPED,
    TASK_STATE,
    TEXT,
    TF_MESSAGE,
    TWIST_STAMPED,
    MessageCodec,
    codec_for,
    register_codec,
    registered_types,
)
from phast.interop.ros2.config import (
    Ros2Frames,
    Ros2Settings,
    Ros2Topics,
    load_ros2_settings,
    ros2_settings_from_dict,
)
from phast.interop.ros2.errors import (
    BAD_ATTACHMENT,
    INVALID_VALUE,
    MALFORMED_CDR,
    REJECT_REASONS,
    WRONG_FRAME,
    WRONG_TYPE,
    ConfigProblem,
    Ros2ConfigError,
    Ros2ConnectionError,
    Ros2DecodeError,
    Ros2EncodeError,
    Ros2Error,
    Ros2NameError,
    UnknownMessageType,
)
from phast.interop.ros2.liveliness import Entity, EntityKind, TopicInfo
from phast.interop.ros2.messages import (
    FrameTransform,
    JointStates,
    JoyInput,
    StampedPose,
    StampedTwist,
    TaskState,
    Transforms,
)
from phast.interop.ros2.names import dds_type_name, fully_qualified_topic, topic_key_expr
from phast.interop.ros2.node import (
    ConnectionStats,
    Publisher,
    Received,
    Ros2Node,
    Subscription,
    SubscriptionStats,
)
from phast.interop.ros2.qos import DEFAULT, LATCHED, SENSOR_DATA, QosProfile
from phast.interop.ros2.router import ZenohRouter, free_loopback_endpoint
from phast.interop.ros2.typehash import type_hash

__all__ = [
    "BAD_ATTACHMENT",
    "DEFAULT",
    "INVALID_VALUE",
    "JOINT_STATE",
    "JOY",
    "LATCHED",
    "MALFORMED_CDR",
    "POSE_STAMPED",
    "REJECT_REASONS",
    "SENSOR_DATA",
    "TASK_STATE",
    "TEXT",
    "TF_MESSAGE",
    "TWIST_STAMPED",
    "WRONG_FRAME",
    "WRONG_TYPE",
    "Attachment",
    "ConfigProblem",
    "ConnectionStats",
    "Entity",
    "EntityKind",
    "FrameTransform",
    "JointStates",
    "JoyInput",
    "MessageCodec",
    "Publisher",
    "QosProfile",
    "Received",
    "Ros2ConfigError",
    "Ros2ConnectionError",
    "Ros2DecodeError",
    "Ros2EncodeError",
    "Ros2Error",
    "Ros2Frames",
    "Ros2NameError",
    "Ros2Node",
    "Ros2Settings",
    "Ros2Topics",
    "StampedPose",
    "StampedTwist",
    "Subscription",
    "SubscriptionStats",
    "TaskState",
    "TopicInfo",
    "Transforms",
    "UnknownMessageType",
    "ZenohRouter",
    "codec_for",
    "dds_type_name",
    "decode_attachment",
    "free_loopback_endpoint",
    "fully_qualified_topic",
    "load_ros2_settings",
    "register_codec",
    "registered_types",
    "ros2_settings_from_dict",
    "topic_key_expr",
    "type_hash",
]
