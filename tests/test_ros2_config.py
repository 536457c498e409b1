"""``[robot.ros2]``: defaults, and every problem reported with its file and key."""

from __future__ import annotations

from pathlib import Path

import pytest

from phast.interop.ros2 import Ros2ConfigError, Ros2Settings, load_ros2_settings, ros2_settings_from_dict

FULL = """
[robot]
max_speed_m_s = 0.5

[robot.ros2]
domain = 7
zenoh = "tcp/192.0.2.10:7447"
mode = "client"
node = "phast_pour"
namespace = "/lab"
state = "tf"
state_timeout_s = 0.05

[robot.ros2.topics]
ee_target = "ee_target"
ee_twist = "/servo_node/delta_twist_cmds"
tf = "/tf"
objects = { cup = "/perception/cup" }

[robot.ros2.frames]
world = "base_link"
ee = "tool0"
twist = "tool0"
objects = { cup = "cup_frame", bottle = "bottle_frame" }
"""


def test_defaults_reach_rmw_zenohs_router_on_loopback() -> None:
    s = ros2_settings_from_dict(None)
    assert s == ros2_settings_from_dict({})
    assert (s.domain, s.zenoh, s.mode, s.listen) == (0, "tcp/localhost:7447", "peer", ("tcp/localhost:0",))
    assert (s.topics.ee_target, s.topics.ee_pose) == ("/phast/ee_target", "/phast/ee_pose")
    assert s.topics.ee_twist == ""
    assert s.state == "pose" and s.state_timeout_s == 0.1
    assert s.frames.world == "world" and s.frames.twist_frame == "world"


def test_a_full_table(tmp_path: Path) -> None:
    path = tmp_path / "lab.toml"
    path.write_text(FULL)
    s = load_ros2_settings(path)
    assert (s.domain, s.zenoh, s.mode, s.node, s.namespace, s.state) == (
        7, "tcp/192.0.2.10:7447", "client", "phast_pour", "/lab", "tf")
    assert s.topics.ee_target == "/lab/ee_target"  # relative names join the namespace
    assert s.topics.ee_twist == "/servo_node/delta_twist_cmds"
    assert dict(s.topics.objects) == {"cup": "/perception/cup"}
    assert dict(s.frames.objects) == {"cup": "cup_frame", "bottle": "bottle_frame"}
    assert s.frames.twist_frame == "tool0"
    assert s.source == str(path)


def test_every_problem_is_located(tmp_path: Path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text("""
[robot.ros2]
domain = 300
zenoh = "localhost:7447"
state = "joints"
state_timeout_s = 0
nod = "x"

[robot.ros2.topics]
ee_target = "/phast/ee pose"
ee_pose = 5
task_state = "/joy"

[robot.ros2.frames]
world = "/world"
ee = "world"
""")
    with pytest.raises(Ros2ConfigError) as info:
        load_ros2_settings(path)
    by_key = {p.key: p for p in info.value.problems}
    src = str(path)
    assert all(p.source == src for p in info.value.problems)
    assert "outside [0, 232]" in by_key["robot.ros2.domain"].message
    assert "not a Zenoh endpoint" in by_key["robot.ros2.zenoh"].message
    assert "'pose', 'tf'" in by_key["robot.ros2.state"].message
    assert "outside" in by_key["robot.ros2.state_timeout_s"].message
    assert "did you mean 'node'" in by_key["robot.ros2.nod"].message
    assert "contains ' '" in by_key["robot.ros2.topics.ee_target"].message
    assert "must be a string" in by_key["robot.ros2.topics.ee_pose"].message
    assert "read its own output" in by_key["robot.ros2.topics.task_state"].message
    assert "not a TF frame id" in by_key["robot.ros2.frames.world"].message
    text = str(info.value)
    assert f"{src}: [robot.ros2.topics] ee_pose must be a string" in text
    assert f"{src}: [robot.ros2] domain is 300" in text


@pytest.mark.parametrize(("table", "key", "why"), [
    ({"listen": []}, "robot.ros2.listen", "non-empty list"),
    ({"listen": ["tcp/localhost:99999"]}, "robot.ros2.listen", "outside [0, 65535]"),
    ({"mode": "router"}, "robot.ros2.mode", "'peer' or 'client'"),
    ({"node": "1st"}, "robot.ros2.node", "not valid"),
    ({"namespace": "lab"}, "robot.ros2.namespace", "absolute"),
    ({"domain": True}, "robot.ros2.domain", "integer"),
    ({"topics": "x"}, "robot.ros2.topics", "must be a table"),
    ({"topics": {"objects": {"cup": "/phast/ee_target"}}}, "robot.ros2.topics.ee_target", "same topic"),
    ({"topics": {"objects": {"2cup": "/c"}}}, "robot.ros2.topics.objects.2cup", "object name"),
    ({"frames": {"objects": {"cup": "world"}}}, "robot.ros2.frames.objects.cup", "world frame"),
    ({"frames": {"colour": "red"}}, "robot.ros2.frames.colour", "not a known key"),
])
def test_single_problems(table: dict, key: str, why: str) -> None:
    with pytest.raises(Ros2ConfigError) as info:
        ros2_settings_from_dict(table, "scene.toml")
    assert [p.key for p in info.value.problems] == [key]
    assert why in info.value.problems[0].message


def test_the_zenoh_override() -> None:
    s = Ros2Settings().with_endpoint("tcp/127.0.0.1:17447")
    assert s.zenoh == "tcp/127.0.0.1:17447"
    with pytest.raises(Ros2ConfigError, match="--zenoh"):
        Ros2Settings().with_endpoint("127.0.0.1")


def test_unreadable_files(tmp_path: Path) -> None:
    with pytest.raises(Ros2ConfigError, match="no such file"):
        load_ros2_settings(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[robot.ros2\n")
    with pytest.raises(Ros2ConfigError, match="not valid TOML"):
        load_ros2_settings(bad)
