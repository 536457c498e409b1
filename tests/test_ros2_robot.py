"""Ros2Robot against a fake arm made with the same libraries, over a router on 127.0.0.1."""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
import zenoh
from rosbags.typesys import Stores, get_typestore

from phast.geometry import Pose, pose_compose, quat_from_axis_angle
from phast.interop.ros2 import (
    INVALID_VALUE,
    POSE_STAMPED,
    TF_MESSAGE,
    WRONG_FRAME,
    FrameTransform,
    Ros2ConfigError,
    Ros2Node,
    Ros2Settings,
    StampedPose,
    Transforms,
    ZenohRouter,
    free_loopback_endpoint,
    ros2_settings_from_dict,
)
from phast.interop.ros2.qos import LATCHED
from phast.interop.ros2.robot import Ros2Robot
from phast.robots import RealRobot, RobotFault
from phast.runtime.result import Counting
from phast.scene import load_scene
from test_ros2_typehash import rihs01_from_msg_text

pytestmark = pytest.mark.ros2
STORE = get_typestore(Stores.ROS2_JAZZY)
START = Pose((0.3, 0.38, 0.22), (1.0, 0.0, 0.0, 0.0))


def wait_until(predicate: Callable[[], bool], timeout_s: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.005)
    return True


class FakeArm:
    """An arm's driver: publishes its pose at 100 Hz (``PoseStamped``, or TF through a base
    frame), jumps to every target it receives; ``pause()`` stops it talking."""

    def __init__(self, endpoint: str, *, tf: bool = False, frame: str = "world") -> None:
        self.node = Ros2Node("fake_arm", endpoint=endpoint)
        self.node.require_router(5.0)
        self.pose = START
        self.frame = frame
        self.targets: list[StampedPose] = []
        self.node.subscription("/phast/ee_target", POSE_STAMPED, lambda r: self._on_target(r.value))
        self.tf = tf
        if tf:
            self.base = Pose((0.1, 0.0, 0.05), quat_from_axis_angle((0.0, 0.0, 1.0), 0.3))
            self.tf_pub = self.node.publisher("/tf", TF_MESSAGE)
            static = self.node.publisher("/tf_static", TF_MESSAGE, qos=LATCHED)
            static.publish(Transforms((FrameTransform("world", "base_link", 0, self.base),)))
        else:
            self.pub = self.node.publisher("/phast/ee_pose", POSE_STAMPED)
        self.talking = threading.Event()
        self.talking.set()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _on_target(self, target: StampedPose) -> None:
        self.targets.append(target)
        self.pose = target.pose

    def _run(self) -> None:
        while not self._stop.wait(0.01):
            if not self.talking.is_set():
                continue
            if self.tf:
                # the pose in base_link: base⁻¹ ∘ pose
                (bx, by, bz), bq = self.base
                inv_q = (bq[0], -bq[1], -bq[2], -bq[3])
                local = pose_compose(Pose((0.0, 0.0, 0.0), inv_q),
                                     Pose((self.pose.position[0] - bx, self.pose.position[1] - by,
                                           self.pose.position[2] - bz), self.pose.quat))
                now = time.time_ns()
                self.tf_pub.publish(Transforms((FrameTransform("base_link", "tool0", now, local),)))
            else:
                self.pub.publish(StampedPose(self.frame, time.time_ns(), self.pose))

    def close(self) -> None:
        self._stop.set()
        self._thread.join()
        self.node.close()


@pytest.fixture
def router() -> Iterator[ZenohRouter]:
    with ZenohRouter([free_loopback_endpoint()]) as r:
        yield r


@pytest.fixture
def world():
    return load_scene().build_world()


def settings(endpoint: str, **table: object) -> Ros2Settings:
    return ros2_settings_from_dict({"zenoh": endpoint, **table})


def test_it_is_a_real_robot_that_counts() -> None:
    robot = Ros2Robot()
    assert isinstance(robot, RealRobot) and isinstance(robot, Counting)
    assert robot.state_timeout_s == 0.1


def test_targets_go_out_and_measured_poses_come_in(router: ZenohRouter, world) -> None:
    arm = FakeArm(router.endpoint)
    robot = Ros2Robot(settings(router.endpoint))
    raw_targets: list[zenoh.Sample] = []
    sub = arm.node.session.declare_subscriber("0/phast/ee_target/**", raw_targets.append)
    try:
        robot.connect(world)
        assert world.ee.pose == START
        assert world.pose_of("bottle").position == pytest.approx(START.position)
        goal = Pose((0.32, 0.36, 0.25), quat_from_axis_angle((0.0, 1.0, 0.0), 0.2))
        robot.command(goal)
        robot.step(0.01)
        assert wait_until(lambda: arm.targets and arm.targets[-1].pose.position == goal.position)
        assert arm.targets[-1].frame_id == "world"
        assert wait_until(lambda: (robot.step(0.01), world.ee.pose.position == goal.position)[1])
        assert robot.state().ee_pose.position == goal.position
        sample = raw_targets[-1]
        assert str(sample.key_expr) == ("0/phast/ee_target/geometry_msgs::msg::dds_::PoseStamped_/"
                                        + rihs01_from_msg_text("geometry_msgs/msg/PoseStamped"))
        msg = STORE.deserialize_cdr(sample.payload.to_bytes(), "geometry_msgs/msg/PoseStamped")
        assert msg.header.frame_id == "world"
        assert (msg.pose.orientation.w, msg.pose.orientation.y) == pytest.approx(
            (math.cos(0.1), math.sin(0.1)))
        counts = robot.counts()
        assert counts["targets_sent"] >= 2 and counts["router_connected"] is True
        assert counts["topics"]["/phast/ee_pose"]["accepted"] > 0
    finally:
        sub.undeclare()
        robot.close()
        arm.close()


def test_a_silent_arm_ends_the_trial_with_a_hold(router: ZenohRouter, world) -> None:
    arm = FakeArm(router.endpoint)
    robot = Ros2Robot(settings(router.endpoint))
    try:
        robot.connect(world)
        robot.command(START)
        robot.step(0.01)
        last = arm.pose
        arm.talking.clear()
        with pytest.raises(RobotFault, match=r"no end-effector state from /phast/ee_pose for 0\.1\d s"):
            deadline = time.monotonic() + 5.0
            while time.monotonic() < deadline:
                robot.step(0.01)
                time.sleep(0.01)
        counts = robot.counts()
        assert counts["state_faults"] == 1
        assert 0.1 < counts["fault_state_age_s"] <= 0.2
        n = len(arm.targets)
        robot.hold()
        assert wait_until(lambda: len(arm.targets) > n)
        assert arm.targets[-1].pose == last  # the hold: the last measured pose
        assert robot.counts()["holds_sent"] == 1
    finally:
        robot.close()
        arm.close()


@pytest.mark.slow
def test_no_state_at_all_is_a_clear_fault(router: ZenohRouter, world) -> None:
    robot = Ros2Robot(settings(router.endpoint), connect_timeout_s=0.3)
    with pytest.raises(RobotFault, match=r"no end-effector state from /phast/ee_pose within 0\.3 s"):
        robot.connect(world)
    assert robot.node is None  # closed again


@pytest.mark.slow
def test_no_router_is_a_clear_fault(world) -> None:
    endpoint = free_loopback_endpoint()
    robot = Ros2Robot(settings(endpoint), connect_timeout_s=0.3)
    with pytest.raises(RobotFault, match=f"no Zenoh router at {endpoint}"):
        robot.connect(world)


@pytest.mark.slow
def test_bad_states_are_refused_and_named_in_the_fault(router: ZenohRouter, world) -> None:
    arm = FakeArm(router.endpoint, frame="map")  # the wrong frame
    robot = Ros2Robot(settings(router.endpoint), connect_timeout_s=0.5)
    try:
        with pytest.raises(RobotFault, match="the last sample refused: wrong frame: frame 'map'"):
            robot.connect(world)
    finally:
        robot.close()
    arm.frame = "world"
    robot = Ros2Robot(settings(router.endpoint))
    try:
        robot.connect(world)
        arm.talking.clear()
        time.sleep(0.05)
        bad = arm.node.publisher("/phast/ee_pose", POSE_STAMPED)
        raw = bad._publisher  # a NaN pose, bypassing the codec's own refusal
        payload = bytearray(POSE_STAMPED.encode(StampedPose("world", 0, START)))
        payload[-8:] = bytes.fromhex("000000000000f87f")  # w = NaN
        from phast.interop.ros2.attachment import encode_attachment

        for seq in range(1, 30):
            raw.put(bytes(payload), attachment=encode_attachment(seq, time.time_ns(), bad.gid))
            time.sleep(0.01)
        with pytest.raises(RobotFault, match="invalid value: pose has a non-finite value"):
            for _ in range(50):
                robot.step(0.01)
                time.sleep(0.01)
        counts = robot.counts()
        assert counts["rejected"][INVALID_VALUE] >= 10
        assert counts["rejected"][WRONG_FRAME] == 0
        assert world.ee.pose == START  # never moved by the NaN
    finally:
        robot.close()
        arm.close()


def test_state_from_tf_through_a_static_base_and_twists(router: ZenohRouter, world) -> None:
    arm = FakeArm(router.endpoint, tf=True)
    robot = Ros2Robot(settings(router.endpoint, state="tf", frames={"ee": "tool0"},
                               topics={"ee_twist": "/servo/delta_twist_cmds"}))
    twists: list = []
    twist_sub = arm.node.subscription("/servo/delta_twist_cmds", "geometry_msgs/msg/TwistStamped",
                                      twists.append)
    try:
        robot.connect(world)
        assert world.ee.pose.position == pytest.approx(START.position, abs=1e-9)
        step = Pose((START.position[0] + 0.002, START.position[1], START.position[2]), START.quat)
        time.sleep(0.2)
        robot.command(step)
        robot.step(0.01)
        assert wait_until(lambda: len(twists) >= 1)
        first = twists[0].value
        assert first.frame_id == "world"
        assert first.linear_m_s == pytest.approx((0.2, 0.0, 0.0), abs=1e-6)
        assert first.angular_rad_s == pytest.approx((0.0, 0.0, 0.0), abs=1e-6)
        assert twist_sub.stats().rejected_total == 0
        assert wait_until(lambda: (robot.step(0.01),
                                   abs(world.ee.pose.position[0] - step.position[0]) < 1e-9)[1])
    finally:
        robot.close()
        arm.close()


def test_configuration_errors_name_the_file_and_key(tmp_path: Path) -> None:
    scene = tmp_path / "lab.toml"
    text = (Path(__file__).resolve().parents[1] / "src/phast/data/default_scene.toml").read_text()
    scene.write_text(text + '\n[robot.ros2]\nstate = "joints"\n\n[robot.ros2.topics]\nee_pose = "/a b"\n')
    loaded = load_scene(scene)
    assert loaded.robot_settings["ros2"]["state"] == "joints"
    with pytest.raises(Ros2ConfigError) as info:
        Ros2Robot.from_scene(loaded)
    text = str(info.value)
    assert f"{scene}: [robot.ros2] state must be one of 'pose', 'tf'" in text
    assert f"{scene}: [robot.ros2.topics] ee_pose" in text
    robot = Ros2Robot.from_scene(load_scene(), zenoh="tcp/127.0.0.1:1")
    assert robot.settings.zenoh == "tcp/127.0.0.1:1"


def test_tracked_objects_must_exist_and_not_be_held(router: ZenohRouter, world) -> None:
    for objects, why in [({"teapot": "/t"}, "does not have"), ({"bottle": "/b"}, "in the gripper")]:
        robot = Ros2Robot(settings(router.endpoint, topics={"objects": objects}))
        with pytest.raises(RobotFault, match=why):
            robot.connect(world)
