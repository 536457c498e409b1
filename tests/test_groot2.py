"""The Groot2 monitor: BT.CPP 4.8's protocol, spoken by a client written here from the
protocol's layout and by btview's Groot2 client, against a server fed by PHAST ticks."""

from __future__ import annotations

import struct
import xml.etree.ElementTree as ET
from pathlib import Path

import msgpack
import pytest
import zmq

from phast.formats.btcpp import read_tree
from phast.geometry import Pose
from phast.interop.groot2 import (
    Groot2Error,
    Groot2Server,
    MonitoredTreeError,
    feature_blackboard,
    monitored_tree,
    parse_transitions,
)
from phast.scene import load_scene
from phast.tree import CompiledTree, NodeInfo, PhastTree
from phast.world import World

# BT.CPP NodeStatus bytes.
IDLE, SUCCESS, FAILURE = 0, 2, 3


class ProtocolClient:
    """A Groot2 client written from groot2_protocol.h: 6-byte request header
    (uint8 protocol=2, uint8 type, uint32 id, little-endian), 22-byte reply header."""

    def __init__(self, port: int) -> None:
        self.ctx = zmq.Context()
        self.req = self.ctx.socket(zmq.REQ)
        self.req.setsockopt(zmq.RCVTIMEO, 3000)
        self.req.setsockopt(zmq.LINGER, 0)
        self.req.connect(f"tcp://127.0.0.1:{port}")
        self.next_id = 0x01020304

    def request(self, kind: str, *payload: bytes) -> list[bytes]:
        self.next_id += 1
        self.req.send_multipart([struct.pack("<BBI", 2, ord(kind), self.next_id), *payload])
        frames = self.req.recv_multipart()
        if frames[0] == b"error":
            return frames
        assert len(frames[0]) == 22
        protocol, echoed, unique_id = struct.unpack("<BBI", frames[0][:6])
        assert (protocol, echoed, unique_id) == (2, ord(kind), self.next_id)
        return frames

    def statuses(self) -> dict[int, int]:
        buf = self.request("S")[1]
        assert len(buf) % 3 == 0
        return {struct.unpack_from("<H", buf, i)[0]: buf[i + 2] for i in range(0, len(buf), 3)}

    def close(self) -> None:
        self.ctx.destroy(linger=0)


def _place_bottle(world: World, position: tuple[float, float, float]) -> None:
    world.set_ee_pose(world.ee_command_for(Pose(position, (1.0, 0.0, 0.0, 0.0))))


@pytest.fixture
def pour() -> tuple[PhastTree, World, CompiledTree]:
    tree = read_tree(Path(__file__).resolve().parents[1] / "activities" / "pour.xml")
    world = load_scene().build_world()
    return tree, world, tree.compile(world)


def _uid_of(xml: str, name: str) -> int:
    for el in ET.fromstring(xml).iter():
        if el.get("name") == name:
            return int(el.get("_uid", "0"))
    raise KeyError(name)


def test_tree_xml_has_uids_in_tick_order(pour: tuple[PhastTree, World, CompiledTree]) -> None:
    tree, _, compiled = pour
    mt = monitored_tree(compiled.nodes, tree_id=tree.name, tree=tree)
    root = ET.fromstring(mt.xml)
    assert root.get("BTCPP_format") == "4"
    bt = root.find("BehaviorTree")
    assert bt is not None and bt.get("ID") == "Pour" and bt.get("_fullpath") == ""
    # Depth-first order is BT.CPP's creation order: the uids count up from 1.
    uids = [int(el.get("_uid", "-1")) for el in bt.iter() if el.get("_uid")]
    assert uids == list(range(1, len(compiled.nodes) + 1)) == list(mt.uids)
    names = [el.get("name") for el in bt.iter() if el.get("_uid")]
    assert names == [n.name for n in compiled.nodes]
    near = next(el for el in bt.iter() if el.get("name") == "far_from_cup")
    assert near.tag == "Distance" and near.get("value") == "0.3" and near.get("op") == "gt"
    model = root.find("TreeNodesModel")
    assert model is not None and {m.get("ID") for m in model} >= {"Distance", "RotateAbout"}


def test_monitored_tree_rejects_nodes_of_another_tree(
        pour: tuple[PhastTree, World, CompiledTree]) -> None:
    tree, _, compiled = pour
    other = [*compiled.nodes[:-1], NodeInfo(len(compiled.nodes) - 1, "renamed", "scan", 3)]
    with pytest.raises(MonitoredTreeError):
        monitored_tree(other, tree_id="Pour", tree=tree)
    with pytest.raises(MonitoredTreeError):
        monitored_tree(compiled.nodes[1:], tree_id="Pour")


def test_generic_policy_nodes_are_served_with_models() -> None:
    nodes = [NodeInfo(0, "machine", "root", -1), NodeInfo(1, "carry", "phase", 0),
             NodeInfo(2, "carry:near", "condition", 0), NodeInfo(3, "move", "scan", 0)]
    mt = monitored_tree(nodes, tree_id="Machine")
    root = ET.fromstring(mt.xml)
    assert [el.tag for el in root.iter() if el.get("_uid")] == [
        "Fallback", "Sequence", "PhastCondition", "PhastScan"]
    model = root.find("TreeNodesModel")
    assert model is not None
    assert {(m.tag, m.get("ID")) for m in model} >= {("Condition", "PhastCondition"),
                                                     ("Action", "PhastScan")}


def test_protocol_client_sees_tree_phases_and_port_values(
        pour: tuple[PhastTree, World, CompiledTree]) -> None:
    tree, world, compiled = pour
    mt = monitored_tree(compiled.nodes, tree_id=tree.name, tree=tree)
    with Groot2Server(mt, port=0, blackboard=feature_blackboard(tree, world)) as server:
        client = ProtocolClient(server.port)
        try:
            frames = client.request("T")
            xml = frames[1].decode()
            assert xml == mt.xml
            free_seq = _uid_of(xml, "free_motion")
            approach_seq = _uid_of(xml, "approach")
            far = _uid_of(xml, "far_from_cup")

            # Before any tick every node is IDLE.
            assert set(client.statuses().values()) == {IDLE}

            # Far from the cup: free motion is the active phase.
            server.update(compiled.tick((0.0, 0.0, 0.0), 0.01).statuses)
            first = client.statuses()
            assert first[free_seq] == SUCCESS and first[approach_seq] == IDLE

            # 0.2 m from the cup and upright: the approach phase.
            cup = world.pose_of("cup").position
            _place_bottle(world, (cup[0] - 0.2, cup[1], cup[2] + 0.05))
            server.update(compiled.tick((0.0, 0.0, 0.0), 0.01).statuses)
            second = client.statuses()
            assert second[free_seq] == FAILURE and second[far] == FAILURE
            assert second[approach_seq] == SUCCESS
            assert first != second

            # Port values: the threshold in the XML, the live feature on the blackboard.
            frames = client.request("B", tree.name.encode())
            board = msgpack.unpackb(frames[1], raw=False)
            distance = board["Pour"]["far_from_cup.distance_m"]
            assert distance == pytest.approx(world.distance_m("bottle", "cup"))
            assert distance < 0.3
            assert client.request("B", b"NoSuchTree")[1] == msgpack.packb({})
            assert client.request("B")[0] == b"error"
        finally:
            client.close()


def test_recording_and_transitions(pour: tuple[PhastTree, World, CompiledTree]) -> None:
    tree, world, compiled = pour
    mt = monitored_tree(compiled.nodes, tree_id=tree.name, tree=tree)
    with Groot2Server(mt, port=0) as server:
        client = ProtocolClient(server.port)
        try:
            server.update(compiled.tick((0.0, 0.0, 0.0), 0.01).statuses)
            start = client.request("r", b"start")
            assert int(start[1].decode()) > 1_600_000_000_000_000  # µs since the epoch
            server.update(compiled.tick((0.0, 0.0, 0.0), 0.01).statuses)  # no change
            cup = world.pose_of("cup").position
            _place_bottle(world, (cup[0] - 0.2, cup[1], cup[2] + 0.05))
            server.update(compiled.tick((0.0, 0.0, 0.0), 0.01).statuses)
            records = parse_transitions(client.request("t")[1])
            changed = {uid: status for _, uid, status in records}
            assert changed[_uid_of(mt.xml, "free_motion")] == FAILURE
            assert changed[_uid_of(mt.xml, "approach")] == SUCCESS
            assert changed[_uid_of(mt.xml, "pour")] == FAILURE  # not ticked before
            assert _uid_of(mt.xml, "tip") not in changed  # not ticked before nor after
            assert client.request("t")[1] == b""  # nothing new since
            assert len(client.request("r", b"stop")) == 1
        finally:
            client.close()


def test_hooks_are_refused_and_unknown_requests_get_errors(
        pour: tuple[PhastTree, World, CompiledTree]) -> None:
    tree, _, compiled = pour
    with Groot2Server(monitored_tree(compiled.nodes, tree_id="Pour", tree=tree), port=0) as srv:
        client = ProtocolClient(srv.port)
        try:
            hook = b'{"uid": 3, "position": 0, "enabled": true, "mode": 0, "once": false,' \
                   b' "desired_status": "SUCCESS"}'
            assert client.request("I", hook)[0] == b"error"
            assert client.request("D")[1] == b"[]"
            assert len(client.request("A")) == 1
            assert len(client.request("X")) == 1
            assert client.request("Z")[0] == b"error"
            # A malformed header gets BT.CPP's error reply, and the server carries on.
            client.req.send_multipart([b"\x02S"])
            assert client.req.recv_multipart()[0] == b"error"
            assert len(client.request("T")) == 2
        finally:
            client.close()


def test_btview_groot2_client(pour: tuple[PhastTree, World, CompiledTree]) -> None:
    from btview.client import Groot2Client

    tree, world, compiled = pour
    mt = monitored_tree(compiled.nodes, tree_id=tree.name, tree=tree)
    with Groot2Server(mt, port=0, blackboard=feature_blackboard(tree, world)) as server:
        client = Groot2Client(port=server.port, timeout_ms=3000)
        try:
            model = client.fetch_tree()
            root = model.roots[0]
            assert root.registration == "Fallback" and root.uid == 1
            phases = [c.name for c in root.children]
            assert phases == compiled.phase_names
            far = root.children[0].children[0]
            assert far.name == "far_from_cup" and far.ports["value"] == "0.3"
            server.update(compiled.tick((0.0, 0.0, 0.0), 0.01).statuses)
            poll = client.poll()
            assert poll is not None
            assert poll.statuses[root.children[0].uid].raw == SUCCESS
            board = client.fetch_blackboard([tree.name])
            assert board is not None and "tilted.tilt_deg" in board["Pour"]
        finally:
            client.close()


def test_taken_port_is_a_clear_error(pour: tuple[PhastTree, World, CompiledTree]) -> None:
    tree, _, compiled = pour
    mt = monitored_tree(compiled.nodes, tree_id="Pour", tree=tree)
    with Groot2Server(mt, port=0) as first:
        with pytest.raises(Groot2Error, match="two consecutive free ports"):
            Groot2Server(mt, port=first.port).start()
        with pytest.raises(Groot2Error, match="two consecutive free ports"):
            Groot2Server(mt, port=first.port - 1).start()  # its port + 1 is taken
    with pytest.raises(Groot2Error, match="not a valid TCP port"):
        Groot2Server(mt, port=70000)


def test_update_without_clients_and_after_close(
        pour: tuple[PhastTree, World, CompiledTree]) -> None:
    tree, _, compiled = pour
    server = Groot2Server(monitored_tree(compiled.nodes, tree_id="Pour", tree=tree), port=0)
    server.start()
    for _ in range(100):
        server.update(compiled.tick((0.1, 0.0, 0.0), 0.01).statuses)
    server.close()
    server.close()
    server.update(compiled.tick((0.1, 0.0, 0.0), 0.01).statuses)  # harmless once closed
    assert server.requests == 0


def test_observer_serves_a_baseline_with_generic_nodes() -> None:
    from phast.baselines.registry import load_controller
    from phast.interop.groot2.observer import Groot2Observer
    from phast.runtime import TrialConfig, run_trial
    from phast.runtime.observer import Observer

    seen: dict[str, object] = {}

    class Probe(Observer):
        def __init__(self, port: int) -> None:
            self.port = port

        def on_tick(self, trial) -> None:  # type: ignore[no-untyped-def]
            if trial.k == 2 and not seen:
                client = ProtocolClient(self.port)
                try:
                    seen["xml"] = client.request("T")[1].decode()
                    seen["statuses"] = client.statuses()
                finally:
                    client.close()

    groot = Groot2Observer(0)
    run_trial(TrialConfig(load_controller("direct"), duration_s=0.1),
              observers=[groot, Probe(groot.port)])
    root = ET.fromstring(str(seen["xml"]))
    assert [el.tag for el in root.iter() if el.get("_uid")] == ["Fallback", "Sequence", "PhastScan"]
    assert seen["statuses"] == {1: SUCCESS, 2: SUCCESS, 3: SUCCESS}
