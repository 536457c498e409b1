"""Ros2Node over a Zenoh router on 127.0.0.1: what goes on the wire, what comes back, faults.

A plain Zenoh session (``raw``) watches the wire independently of the node: key expressions are
checked against hashes computed here from the message definitions, payloads are decoded with
rosbags' Jazzy type store, attachments are parsed byte by byte.
"""

from __future__ import annotations

import math
import struct
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from typing import Any

import pytest
import zenoh
from rosbags.typesys import Stores, get_typestore

from phast.geometry import Pose
from phast.interop.ros2 import (
    BAD_ATTACHMENT,
    INVALID_VALUE,
    LATCHED,
    MALFORMED_CDR,
    POSE_STAMPED,
    WRONG_FRAME,
    WRONG_TYPE,
    JoyInput,
    MessageCodec,
    Received,
    Ros2ConnectionError,
    Ros2Error,
    Ros2Node,
    StampedPose,
    ZenohRouter,
    free_loopback_endpoint,
)
from test_ros2_codecs import SAMPLES
from test_ros2_typehash import rihs01_from_msg_text

pytestmark = pytest.mark.ros2
STORE = get_typestore(Stores.ROS2_JAZZY)
POSE = "geometry_msgs/msg/PoseStamped"
POSE_KEY_TAIL = "geometry_msgs::msg::dds_::PoseStamped_/" + rihs01_from_msg_text(POSE)


def wait_until(predicate: Callable[[], bool], timeout_s: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.005)
    return True


def a_pose(x: float = 0.4, frame: str = "world") -> StampedPose:
    return StampedPose(frame, time.time_ns(), Pose((x, 0.0, 0.3), (1.0, 0.0, 0.0, 0.0)))


@pytest.fixture
def router() -> Iterator[ZenohRouter]:
    with ZenohRouter([free_loopback_endpoint()]) as r:
        yield r


@pytest.fixture
def raw(router: ZenohRouter) -> Iterator[zenoh.Session]:
    config = zenoh.Config()
    config.insert_json5("mode", '"client"')
    config.insert_json5("connect/endpoints", f'["{router.endpoint}"]')
    config.insert_json5("scouting/multicast/enabled", "false")
    session = zenoh.open(config)
    yield session
    session.close()


@pytest.fixture
def nodes(router: ZenohRouter) -> Iterator[Callable[..., Ros2Node]]:
    made: list[Ros2Node] = []

    def make(name: str, **kw: Any) -> Ros2Node:
        node = Ros2Node(name, endpoint=router.endpoint, **kw)
        made.append(node)
        node.require_router(5.0)
        return node

    yield make
    for node in made:
        node.close()


def capture(raw: zenoh.Session, key: str) -> tuple[list[zenoh.Sample], Any]:
    got: list[zenoh.Sample] = []
    return got, raw.declare_subscriber(key, got.append)


@pytest.mark.parametrize(("codec", "value"), SAMPLES, ids=[c.name for c, _ in SAMPLES])
@pytest.mark.slow
def test_every_type_goes_over_the_wire_as_rmw_zenoh_sends_it(
        nodes: Callable[..., Ros2Node], raw: zenoh.Session, codec: MessageCodec, value: object) -> None:
    talker, listener = nodes("talker"), nodes("listener")
    topic = f"/phast/test_{codec.name}"
    wire, _sub = capture(raw, "0/phast/**")
    received: list[Received] = []
    sub = listener.subscription(topic, codec, received.append)
    pub = talker.publisher(topic, codec)
    assert wait_until(lambda: _matched(raw, topic, 2))
    before = time.time_ns()
    for _ in range(3):
        pub.publish(value)
    assert wait_until(lambda: len(received) == 3 and len(wire) == 3)
    assert [r.value for r in received] == [value] * 3
    assert sub.stats().accepted == 3 and sub.stats().rejected_total == 0

    # The key expression, with the hash computed here from the message definition.
    dds = codec.ros_type.split("/")[0] + "::msg::dds_::" + codec.ros_type.split("/")[2] + "_"
    expected_key = f"0/phast/test_{codec.name}/{dds}/{rihs01_from_msg_text(codec.ros_type)}"
    assert {str(s.key_expr) for s in wire} == {expected_key}
    for seq, sample in enumerate(wire, start=1):
        payload = sample.payload.to_bytes()
        assert STORE.deserialize_cdr(payload, codec.ros_type).__msgtype__ == codec.ros_type
        attachment = sample.attachment.to_bytes()  # type: ignore[union-attr]
        got_seq, stamp, gid_len = struct.unpack_from("<qqB", attachment)
        assert (len(attachment), got_seq, gid_len) == (33, seq, 16)
        assert attachment[17:] == pub.entity.gid()
        assert before - 10**9 <= stamp <= time.time_ns() + 10**9


def _matched(raw: zenoh.Session, topic: str, count: int) -> bool:
    mangled = topic.replace("/", "%")
    tokens = [str(r.ok.key_expr) for r in raw.liveliness().get("@ros2_lv/0/**") if r.ok]
    return sum(f"/{mangled}/" in t for t in tokens) >= count


def test_the_graph_sees_the_node_and_its_endpoints(
        nodes: Callable[..., Ros2Node], raw: zenoh.Session) -> None:
    node = nodes("phast")
    pub = node.publisher("/phast/ee_target", POSE)
    sub = node.subscription("/phast/ee_pose", POSE)
    zid = node.session_id
    expected = {
        f"@ros2_lv/0/{zid}/0/0/NN/%/%/phast",
        f"@ros2_lv/0/{zid}/0/1/MP/%/%/phast/%phast%ee_target/{POSE_KEY_TAIL}/::,10:,:,:,,",
        f"@ros2_lv/0/{zid}/0/2/MS/%/%/phast/%phast%ee_pose/{POSE_KEY_TAIL}/::,10:,:,:,,",
    }
    assert wait_until(lambda: expected <= _tokens(raw))
    assert wait_until(lambda: {e.token_key_expr() for e in node.graph()} >= expected)
    assert pub.key_expr == f"0/phast/ee_target/{POSE_KEY_TAIL}"
    assert sub.key_expr == f"0/phast/ee_pose/{POSE_KEY_TAIL}"
    node.close()
    assert wait_until(lambda: not (expected & _tokens(raw)))
    with pytest.raises(Ros2Error, match="closed"):
        node.publisher("/x", POSE)


def _tokens(raw: zenoh.Session) -> set[str]:
    return {str(r.ok.key_expr) for r in raw.liveliness().get("@ros2_lv/**") if r.ok}


def test_namespaces_domains_and_qos_in_the_keys(nodes: Callable[..., Ros2Node], raw: zenoh.Session) -> None:
    node = nodes("arm_bridge", domain=5, namespace="/arm")
    pub = node.publisher("ee_target", POSE, qos=LATCHED)
    assert pub.key_expr == f"5/arm/ee_target/{POSE_KEY_TAIL}"
    tail = f"/%arm/arm_bridge/%arm%ee_target/{POSE_KEY_TAIL}/:1:,1:,:,:,,"
    assert pub.entity.token_key_expr().endswith(tail)
    assert wait_until(lambda: pub.entity.token_key_expr() in _tokens(raw))


def test_domains_are_isolated(nodes: Callable[..., Ros2Node]) -> None:
    talker, other = nodes("talker", domain=0), nodes("other", domain=1)
    pub = talker.publisher("/phast/ee_pose", POSE)
    sub = other.subscription("/phast/ee_pose", POSE)
    same = nodes("same", domain=0).subscription("/phast/ee_pose", POSE)
    time.sleep(0.2)
    for _ in range(5):
        pub.publish(a_pose())
    assert wait_until(lambda: same.stats().accepted == 5)
    assert sub.stats().received == 0


def test_latched_samples_reach_late_subscriptions(nodes: Callable[..., Ros2Node]) -> None:
    pub = nodes("static").publisher("/phast/cup_pose", POSE, qos=LATCHED)
    pub.publish(a_pose(0.55))
    time.sleep(0.1)
    late = nodes("late").subscription("/phast/cup_pose", POSE, qos=LATCHED)
    assert wait_until(lambda: late.latest() is not None)
    assert late.latest().value.pose.position[0] == 0.55  # type: ignore[union-attr]


@pytest.mark.slow
def test_faults_are_rejected_with_their_reason_and_counted(
        nodes: Callable[..., Ros2Node], raw: zenoh.Session) -> None:
    node = nodes("phast")
    errors: list[Received] = []

    def broken(r: Received) -> None:
        errors.append(r)
        raise RuntimeError("a bug in the callback")

    sub = node.subscription("/phast/ee_pose", POSE, broken, frame_id="world")
    talker = nodes("talker")
    good = talker.publisher("/phast/ee_pose", POSE)
    joy = talker.publisher("/phast/ee_pose", "sensor_msgs/msg/Joy")
    assert wait_until(lambda: _matched(raw, "/phast/ee_pose", 3))
    good.publish(a_pose(0.1))
    assert wait_until(lambda: sub.stats().accepted == 1)

    key = sub.key_expr
    attachment = struct.pack("<qqB16s", 1, time.time_ns(), 16, b"\x01" * 16)
    nan_pose = bytes(STORE.serialize_cdr(STORE.deserialize_cdr(POSE_STAMPED.encode(a_pose()), POSE), POSE))
    nan_pose = nan_pose.replace(struct.pack("<d", 0.3), struct.pack("<d", math.nan))
    raw.put(key, b"\x00\x01\x00\x00garbage", attachment=attachment)      # malformed CDR
    raw.put(key, nan_pose, attachment=attachment)                          # NaN in the pose
    raw.put(key, POSE_STAMPED.encode(a_pose()))                             # no attachment
    raw.put(key, POSE_STAMPED.encode(a_pose()), attachment=b"\x00" * 5)     # a broken one
    joy.publish(JoyInput(0, (0.0,), ()))                                    # another type
    other_def = key.rsplit("/", 1)[0] + "/TypeHashNotSupported"             # a Humble publisher
    raw.put(other_def, POSE_STAMPED.encode(a_pose()), attachment=attachment)
    good.publish(a_pose(0.2, frame="map"))                                  # another frame
    expected = {MALFORMED_CDR: 1, INVALID_VALUE: 1, BAD_ATTACHMENT: 2, WRONG_TYPE: 2, WRONG_FRAME: 1}
    assert wait_until(lambda: sub.stats().rejected_total == 7)
    stats = sub.stats()
    assert dict(stats.rejected) == expected
    assert (stats.received, stats.accepted, stats.callback_errors) == (8, 1, 1)
    assert sub.latest().value.pose.position[0] == 0.1  # type: ignore[union-attr]  # the last good one

    good.publish(a_pose(0.3))
    assert wait_until(lambda: sub.stats().accepted == 2)
    assert sub.latest().value.pose.position[0] == 0.3  # type: ignore[union-attr]
    good.publish(a_pose(0.2, frame="map"))
    assert wait_until(lambda: sub.stats().rejected[WRONG_FRAME] == 2)
    assert sub.stats().last_rejection == "wrong frame: frame 'map', expected 'world'"


def test_wrong_type_details_name_both_types(nodes: Callable[..., Ros2Node], raw: zenoh.Session) -> None:
    sub = nodes("phast").subscription("/phast/ee_pose", POSE)
    assert wait_until(lambda: _matched(raw, "/phast/ee_pose", 1))
    raw.put(sub.key_expr.rsplit("/", 1)[0] + "/RIHS01_" + "0" * 64, b"")
    assert wait_until(lambda: sub.stats().rejected_total == 1)
    assert "another definition" in sub.stats().last_rejection
    joy = nodes("joy").publisher("/phast/ee_pose", "sensor_msgs/msg/Joy")
    time.sleep(0.2)
    joy.publish(JoyInput(0, (), ()))
    assert wait_until(lambda: sub.stats().rejected_total == 2)
    assert sub.stats().last_rejection == (
        "wrong type: /phast/ee_pose carries sensor_msgs/msg/Joy, expected geometry_msgs/msg/PoseStamped")


@pytest.mark.slow
def test_no_router_is_a_clear_error() -> None:
    endpoint = free_loopback_endpoint()  # nothing listens there
    with Ros2Node("lonely", endpoint=endpoint) as node:
        assert not node.router_connected()
        with pytest.raises(Ros2ConnectionError, match=f"no Zenoh router at {endpoint}"):
            node.require_router(0.3)


def _start_router(endpoint: str) -> subprocess.Popen[str]:
    proc = subprocess.Popen([sys.executable, "-m", "phast", "zenoh-router", "--listen", endpoint],
                            stderr=subprocess.PIPE, text=True)
    assert proc.stderr is not None
    assert proc.stderr.readline().startswith("phast: zenoh router listening on")
    return proc


@pytest.mark.slow
def test_the_router_goes_away_and_comes_back() -> None:
    endpoint = free_loopback_endpoint()
    router = _start_router(endpoint)
    talker = Ros2Node("talker", endpoint=endpoint)
    listener = Ros2Node("listener", endpoint=endpoint)
    try:
        talker.require_router(5.0)
        listener.require_router(5.0)
        sub = listener.subscription("/phast/ee_pose", POSE)
        pub = talker.publisher("/phast/ee_pose", POSE)
        time.sleep(0.3)
        pub.publish(a_pose())
        assert wait_until(lambda: sub.stats().accepted == 1)

        router.terminate()
        router.wait(10)
        assert wait_until(lambda: not talker.router_connected() and not listener.router_connected())
        assert talker.connection_stats().router_losses == 1
        # rmw_zenoh's peers keep their direct link: samples still flow without the router.
        pub.publish(a_pose())
        assert wait_until(lambda: sub.stats().accepted == 2)

        router = _start_router(endpoint)
        assert talker.wait_for_router(10.0) and listener.wait_for_router(10.0)
        stats = talker.connection_stats()
        assert (stats.router_connected, stats.router_connects, stats.router_losses) == (True, 2, 1)
        # A node that starts now finds the others through the new router.
        with Ros2Node("late", endpoint=endpoint) as late:
            late.require_router(5.0)
            late_sub = late.subscription("/phast/ee_pose", POSE)
            assert wait_until(lambda: (pub.publish(a_pose()), late_sub.stats().accepted > 0)[1])
    finally:
        talker.close()
        listener.close()
        router.terminate()
        router.wait(10)
