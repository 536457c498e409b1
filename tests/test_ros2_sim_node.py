"""End to end over the bridge: ``phast sim-node`` and ``phast run --robot ros2`` on a Zenoh
router started here on 127.0.0.1, every message on the wire watched by a plain Zenoh session.

What is checked on the wire is computed here, not taken from the code under test: the key
expression of each sample (with the RIHS01 hash from the message definition), its payload
(decoded with rosbags' Jazzy type store), its attachment (33 bytes; sequence numbers counting
up from 1 for each publisher).
"""

from __future__ import annotations

import json
import struct
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
import zenoh
from rosbags.typesys import Stores, get_typestore

from phast.interop.ros2 import TASK_STATE, ZenohRouter, free_loopback_endpoint
from phast.interop.ros2.names import ros_type_name
from test_ros2_typehash import rihs01_from_msg_text

pytestmark = pytest.mark.ros2
ROOT = Path(__file__).resolve().parents[1]
POUR = str(ROOT / "activities" / "pour.xml")
STORE = get_typestore(Stores.ROS2_JAZZY)


def wait_until(predicate: Callable[[], bool], timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


class Wire:
    """Every sample of domain 0 and every liveliness token, as a plain Zenoh client sees them."""

    def __init__(self, endpoint: str) -> None:
        config = zenoh.Config()
        config.insert_json5("mode", '"client"')
        config.insert_json5("connect/endpoints", f'["{endpoint}"]')
        config.insert_json5("scouting/multicast/enabled", "false")
        self.session = zenoh.open(config)
        self.lock = threading.Lock()
        self.samples: list[tuple[str, bytes, bytes | None]] = []
        self.tokens: set[str] = set()
        self._sub = self.session.declare_subscriber("0/**", self._on_sample)
        self._lv = self.session.liveliness().declare_subscriber("@ros2_lv/0/**", self._on_token,
                                                                history=True)

    def _on_sample(self, s: zenoh.Sample) -> None:
        att = None if s.attachment is None else s.attachment.to_bytes()
        with self.lock:
            self.samples.append((str(s.key_expr), s.payload.to_bytes(), att))

    def _on_token(self, s: zenoh.Sample) -> None:
        if s.kind == zenoh.SampleKind.PUT:
            with self.lock:
                self.tokens.add(str(s.key_expr))

    def on(self, topic: str) -> list[tuple[str, bytes, bytes | None]]:
        prefix = "0/" + topic.strip("/") + "/"
        with self.lock:
            depth = prefix.count("/") + 1
            return [x for x in self.samples if x[0].startswith(prefix) and x[0].count("/") == depth]

    def close(self) -> None:
        self.session.close()


@pytest.fixture
def router() -> Iterator[ZenohRouter]:
    with ZenohRouter([free_loopback_endpoint()]) as r:
        yield r


@pytest.fixture
def wire(router: ZenohRouter) -> Iterator[Wire]:
    w = Wire(router.endpoint)
    yield w
    w.close()


def patient_scene(tmp_path: Path) -> str:
    """The default scene, but a trial ends only after 0.5 s without state (not 0.1 s) and has
    three minutes (not one): on a machine busy with other work a process can stall for more
    than 0.1 s, and real time runs slower; these tests are about the pour over the bridge, the
    0.1 s rule is the kill test's."""
    path = tmp_path / "patient.toml"
    text = (ROOT / "src/phast/data/default_scene.toml").read_text(encoding="utf-8")
    assert "\ntime_limit_s = 60.0" in text
    text = text.replace("\ntime_limit_s = 60.0", "\ntime_limit_s = 180.0")
    path.write_text(text + "\n[robot.ros2]\nstate_timeout_s = 0.5\n", encoding="utf-8")
    return str(path)


def start_sim_node(endpoint: str, sim: str = "kinematic", *extra: str) -> subprocess.Popen[str]:
    proc = subprocess.Popen([sys.executable, "-m", "phast", "sim-node", "--sim", sim, "--zenoh", endpoint,
                             "--json", *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stderr is not None
    line = proc.stderr.readline()
    assert line.rstrip().endswith("; ready"), line + proc.stderr.read()
    return proc


def stop(proc: subprocess.Popen[str]) -> str:
    proc.terminate()
    out, _ = proc.communicate(timeout=30)
    return out


def run_pour(endpoint: str, *extra: str) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-m", "phast", "run", POUR, "--robot", "ros2", "--operator",
                             "joystick", "--zenoh", endpoint, "--json", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def check_every_sample(wire: Wire) -> dict[str, int]:
    """Key expressions, hashes, payloads and attachments of everything seen; counts per topic."""
    per_topic: dict[str, int] = {}
    sequences: dict[bytes, list[int]] = {}
    with wire.lock:
        samples = list(wire.samples)
    assert samples
    for key, payload, attachment in samples:
        domain, *topic, dds, type_hash = key.split("/")
        ros_type = ros_type_name(dds)
        assert domain == "0" and ros_type is not None, key
        assert type_hash == rihs01_from_msg_text(ros_type), key
        msg = STORE.deserialize_cdr(payload, ros_type)
        assert msg.__msgtype__ == ros_type
        assert attachment is not None and len(attachment) == 33 and attachment[16] == 16, key
        seq, _stamp = struct.unpack_from("<qq", attachment)
        sequences.setdefault(attachment[17:], []).append(seq)
        name = "/" + "/".join(topic)
        per_topic[name] = per_topic.get(name, 0) + 1
    for seqs in sequences.values():
        assert seqs == list(range(1, len(seqs) + 1))  # a late joiner of a latched topic starts at 1 too
    return per_topic


def _pose(payload: bytes) -> tuple[tuple[float, ...], tuple[float, ...]]:
    msg = STORE.deserialize_cdr(payload, "geometry_msgs/msg/PoseStamped")
    p, o = msg.pose.position, msg.pose.orientation
    return (p.x, p.y, p.z), (o.x, o.y, o.z, o.w)


@pytest.mark.slow
def test_the_pour_succeeds_over_the_bridge(router: ZenohRouter, wire: Wire, tmp_path: Path) -> None:
    scene = patient_scene(tmp_path)
    sim = start_sim_node(router.endpoint, "kinematic", "--scene", scene)
    try:
        run = run_pour(router.endpoint, "--scene", scene)
        out, err = run.communicate(timeout=300)
        assert run.returncode == 0, err
    finally:
        summary = json.loads(stop(sim))
    result = json.loads(out)
    assert result["success"], result["reason"]
    assert result["reason"] == "target reached" and result["sim"] == "ros2" and result["realtime"]
    assert result["poured_ml"] >= 150.0
    robot = result["counts"]["robot"]
    assert robot["targets_sent"] == result["ticks"] and robot["state_faults"] == 0
    assert robot["topics"]["/phast/ee_pose"]["rejected"] == 0 and robot["router_connected"]
    assert summary["reason"] == "stopped" and summary["targets"]["accepted"] >= result["ticks"] - 5
    assert summary["targets"]["received"] == summary["targets"]["accepted"]

    per_topic = check_every_sample(wire)
    assert per_topic["/phast/ee_target"] == robot["targets_sent"] + robot["holds_sent"]
    assert {"/phast/ee_pose", "/tf", "/phast/task_state"} <= set(per_topic)
    states = [TASK_STATE.decode(p).fields for _, p, _ in wire.on("/phast/task_state")]
    assert states[-1]["task"] == "pour" and max(s["poured_ml"] for s in states) >= 150.0
    tf = [STORE.deserialize_cdr(p, "tf2_msgs/msg/TFMessage") for _, p, _ in wire.on("/tf")]
    assert {t.child_frame_id for t in tf[-1].transforms} == {"phast_ee", "bottle"}
    assert {t.header.frame_id for t in tf[-1].transforms} == {"world"}
    # the ROS graph sees both nodes and their endpoints
    tokens = wire.tokens
    assert any(t.endswith("/NN/%/%/phast") for t in tokens)
    assert any(t.endswith("/NN/%/%/phast_sim") for t in tokens)
    target_hash = rihs01_from_msg_text("geometry_msgs/msg/PoseStamped")
    assert any(f"/MP/%/%/phast/%phast%ee_target/geometry_msgs::msg::dds_::PoseStamped_/{target_hash}/" in t
               for t in tokens)
    assert any("/MS/%/%/phast_sim/%phast%ee_target/" in t for t in tokens)
    latched = "/MP/%/%/phast_sim/%tf_static/tf2_msgs::msg::dds_::TFMessage_/"
    assert any(latched in t and t.endswith("/:1:,1:,:,:,,") for t in tokens)


@pytest.mark.slow
def test_killing_the_sim_node_ends_the_run_with_a_hold(router: ZenohRouter, wire: Wire) -> None:
    sim = start_sim_node(router.endpoint)
    run = run_pour(router.endpoint)
    try:
        assert wait_until(lambda: len(wire.on("/phast/ee_target")) >= 150, 60.0)
        sim.kill()
        sim.wait(10)
        out, err = run.communicate(timeout=60)
    finally:
        if run.poll() is None:
            run.kill()
    assert run.returncode == 0, err
    result = json.loads(out)
    assert not result["success"]
    assert result["reason"].startswith("robot fault: no end-effector state from /phast/ee_pose for 0.1")
    assert "the arm's driver or the link to it stopped" in result["reason"]
    robot = result["counts"]["robot"]
    assert 0.1 < robot["fault_state_age_s"] <= 0.2  # the run ended within 0.2 s of the last state
    assert robot["holds_sent"] == 1 and robot["state_faults"] == 1
    check_every_sample(wire)
    held = _pose(wire.on("/phast/ee_target")[-1][1])
    last_poses = [_pose(p) for _, p, _ in wire.on("/phast/ee_pose")[-5:]]
    assert held in last_poses  # the hold is where the arm was last seen


@pytest.mark.slow
@pytest.mark.mujoco
def test_the_pour_succeeds_with_the_mujoco_arm_behind_the_bridge(router: ZenohRouter, wire: Wire,
                                                                tmp_path: Path) -> None:
    scene = patient_scene(tmp_path)
    sim = start_sim_node(router.endpoint, "mujoco", "--scene", scene)
    try:
        run = run_pour(router.endpoint, "--scene", scene)
        out, err = run.communicate(timeout=300)
        assert run.returncode == 0, err
    finally:
        summary = json.loads(stop(sim))
    result = json.loads(out)
    assert result["success"], result["reason"]
    assert summary["sim"] == "mujoco" and summary["published"]["/joint_states"] > 0
    joints = STORE.deserialize_cdr(wire.on("/joint_states")[-1][1], "sensor_msgs/msg/JointState")
    assert list(joints.name) == [f"joint_{i}" for i in range(1, 7)] and len(joints.position) == 6
    check_every_sample(wire)


@pytest.mark.slow
def test_command_line_errors() -> None:
    def phast(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run([sys.executable, "-m", "phast", *args], capture_output=True, text=True,
                              timeout=120)

    done = phast("sim-node", "--sim", "ros2")
    assert done.returncode == 2 and "not a simulation" in done.stderr
    done = phast("sim-node", "--zenoh", "nowhere")
    assert done.returncode == 2 and "not a Zenoh endpoint" in done.stderr
    done = phast("run", POUR, "--robot", "gazebo")
    assert done.returncode == 2 and "unknown robot" in done.stderr
    done = phast("run", POUR, "--zenoh", "tcp/127.0.0.1:7447")
    assert done.returncode == 2 and "--zenoh is for --robot ros2" in done.stderr
    assert "Traceback" not in done.stderr


@pytest.mark.slow
def test_bad_robot_settings_are_located(tmp_path: Path) -> None:
    scene = tmp_path / "lab.toml"
    text = (ROOT / "src/phast/data/default_scene.toml").read_text()
    scene.write_text(text + '\n[robot.ros2]\ndomain = 300\n')
    for args in (("sim-node", "--scene", str(scene)),
                 ("run", POUR, "--robot", "ros2", "--scene", str(scene))):
        done = subprocess.run([sys.executable, "-m", "phast", *args], capture_output=True, text=True,
                              timeout=120)
        assert done.returncode == 1
        assert f"{scene}: [robot.ros2] domain is 300, outside [0, 232]" in done.stderr
        assert "Traceback" not in done.stderr


@pytest.mark.slow
def test_no_router_ends_the_run_with_the_reason() -> None:
    endpoint = free_loopback_endpoint()
    done = subprocess.run([sys.executable, "-m", "phast", "run", POUR, "--robot", "ros2", "--zenoh", endpoint,
                           "--json"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    assert not result["success"]
    assert result["reason"].startswith(f"robot fault: no Zenoh router at {endpoint}")
