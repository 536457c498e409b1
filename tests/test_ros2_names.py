"""ROS 2 names and rmw_zenoh's topic key expressions."""

from __future__ import annotations

import pytest

from phast.interop.ros2 import Ros2NameError, dds_type_name, fully_qualified_topic, topic_key_expr
from phast.interop.ros2.names import (
    demangle,
    mangle,
    ros_type_name,
    topic_wildcard_key_expr,
    validate_domain_id,
    validate_namespace,
    validate_node_name,
)

STRING_HASH = "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"


def test_key_expressions_of_rmw_zenohs_design_document() -> None:
    # The examples of rmw_zenoh's docs/design.md (demo_nodes_cpp's talker).
    assert topic_key_expr(0, "/chatter", "std_msgs/msg/String", STRING_HASH) == (
        "0/chatter/std_msgs::msg::dds_::String_/" + STRING_HASH)
    assert topic_key_expr(0, fully_qualified_topic("chatter", "/robot1"), "std_msgs/msg/String",
                          STRING_HASH) == "0/robot1/chatter/std_msgs::msg::dds_::String_/" + STRING_HASH


@pytest.mark.parametrize(("ros", "dds"), [
    ("geometry_msgs/msg/PoseStamped", "geometry_msgs::msg::dds_::PoseStamped_"),
    ("tf2_msgs/msg/TFMessage", "tf2_msgs::msg::dds_::TFMessage_"),
    ("example_interfaces/srv/AddTwoInts", "example_interfaces::srv::dds_::AddTwoInts_"),
])
def test_dds_type_names(ros: str, dds: str) -> None:
    assert dds_type_name(ros) == dds
    assert ros_type_name(dds) == ros


@pytest.mark.parametrize("bad", ["PoseStamped", "geometry_msgs/PoseStamped", "a/b/c/d", "a/msg/"])
def test_bad_type_names(bad: str) -> None:
    with pytest.raises(Ros2NameError):
        dds_type_name(bad)
    assert ros_type_name(bad) is None


@pytest.mark.parametrize(("name", "namespace", "full"), [
    ("/phast/ee_target", "/", "/phast/ee_target"),
    ("ee_target", "/", "/ee_target"),
    ("ee_target", "/arm", "/arm/ee_target"),
    ("/tf", "/arm", "/tf"),
])
def test_fully_qualified(name: str, namespace: str, full: str) -> None:
    assert fully_qualified_topic(name, namespace) == full


@pytest.mark.parametrize(("name", "why"), [
    ("", "non-empty"), ("/", "no name"), ("/a//b", "'//'"), ("/a/", "ends with"),
    ("/a b", "contains"), ("/1abc", "digit"), ("~/private", "not supported"), ("/ä", "contains"),
    ("/" + "a" * 300, "longer"),
])
def test_invalid_topic_names_say_why(name: str, why: str) -> None:
    with pytest.raises(Ros2NameError, match=why):
        fully_qualified_topic(name)


def test_node_names_namespaces_domains() -> None:
    assert validate_node_name("phast_sim") == "phast_sim"
    for bad in ["", "1node", "a/b", "a-b"]:
        with pytest.raises(Ros2NameError):
            validate_node_name(bad)
    assert validate_namespace("/") == "/"
    for bad in ["arm", "/arm/", "//"]:
        with pytest.raises(Ros2NameError):
            validate_namespace(bad)
    assert validate_domain_id(232) == 232
    for bad in [-1, 233, True, 1.0]:
        with pytest.raises(Ros2NameError):
            validate_domain_id(bad)  # type: ignore[arg-type]


def test_mangling_and_the_any_type_key() -> None:
    assert mangle("/phast/ee_target") == "%phast%ee_target"
    assert demangle("%phast%ee_target") == "/phast/ee_target"
    assert topic_wildcard_key_expr(3, "/phast/ee_pose") == "3/phast/ee_pose/*/*"
