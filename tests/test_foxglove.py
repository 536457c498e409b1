"""Foxglove recordings and the live server: Foxglove's typed schemas from foxglove-sdk, read
back with MCAP's standard reader, and a websocket client of Foxglove's protocol."""

from __future__ import annotations

import asyncio
import json
import math
import struct
import threading
import time
from pathlib import Path
from typing import Any

import jsonschema
import pytest
from mcap.reader import make_reader

from phast.formats.recording import read_recording
from phast.geometry import Pose
from phast.interop.foxglove import (
    JOINT_STATES,
    LOG,
    SCENE,
    TF,
    FoxgloveOutput,
    MujocoView,
    WorldView,
    json_safe,
)
from phast.scene import load_scene

FOXGLOVE_SCHEMAS = {TF: "foxglove.FrameTransforms", SCENE: "foxglove.SceneUpdate",
                    LOG: "foxglove.Log", "/command": "foxglove.PoseInFrame",
                    JOINT_STATES: "foxglove.JointStates"}


def test_json_safe_replaces_every_non_finite_number() -> None:
    import numpy as np

    value = {"a": math.nan, "b": [1.0, math.inf, {"c": -math.inf}], "d": np.float64("nan"),
             "e": np.array([1.0, np.nan]), "f": (2, "x"), "g": True}
    safe = json_safe(value)
    assert safe == {"a": None, "b": [1.0, None, {"c": None}], "d": None, "e": [1.0, None],
                    "f": [2, "x"], "g": True}
    json.dumps(safe, allow_nan=False)


def check_every_message(path: Path) -> dict[str, list[tuple[int, Any]]]:
    """Read ``path`` with MCAP's standard reader: every protobuf message decodes with its
    channel's schema (foxglove-sdk's FileDescriptorSet), every JSON message validates against
    its channel's JSON schema and holds no NaN. Returns decoded messages per topic."""
    from google.protobuf.json_format import MessageToDict
    from mcap_protobuf.decoder import DecoderFactory

    out: dict[str, list[tuple[int, Any]]] = {}
    validators: dict[int, Any] = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            assert schema is not None
            if channel.message_encoding == "json":
                assert schema.encoding == "jsonschema"
                if channel.id not in validators:
                    spec = json.loads(schema.data)
                    jsonschema.Draft202012Validator.check_schema(spec)
                    validators[channel.id] = jsonschema.Draft202012Validator(spec)
                assert b"NaN" not in message.data and b"Infinity" not in message.data
                msg = json.loads(message.data)
                validators[channel.id].validate(msg)
            else:
                assert channel.message_encoding == "protobuf"
                assert schema.encoding == "protobuf" and schema.name.startswith("foxglove.")
                if channel.topic in FOXGLOVE_SCHEMAS:
                    assert schema.name == FOXGLOVE_SCHEMAS[channel.topic]
                decoder = DecoderFactory().decoder_for("protobuf", schema)
                assert decoder is not None
                msg = MessageToDict(decoder(message.data), preserving_proto_field_name=True)
            out.setdefault(channel.topic, []).append((message.log_time, msg))
    return out


@pytest.mark.mujoco
@pytest.mark.slow
def test_mujoco_views_read_back(tmp_path: Path) -> None:
    from phast.sim.mujoco_robot import MujocoRobot

    scene = load_scene()
    robot = MujocoRobot(scene)
    world = scene.build_world()
    robot.connect(world)
    view = MujocoView(robot.model)
    path = tmp_path / "views.mcap"
    t0 = time.time_ns()
    with FoxgloveOutput(record=path) as out:
        out.log_scene(view.scene_update(t0), t0)
        for _ in range(5):
            robot.command(world.ee_pose)
            robot.step(0.01)
            now = time.time_ns()
            out.log_transforms(view.transforms(robot.data, now), now)
            out.log_joint_states(view.joint_states(robot.data, now), now)
            out.log_pose("/command", world.ee_pose, now)
        out.log_pose("/command", Pose((math.nan, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)), now)
        assert out.dropped["/command"] == 1
    topics = check_every_message(path)
    assert len(topics["/command"]) == 5  # the NaN pose never reached the file
    frames = {x["child_frame_id"] for x in topics[TF][-1][1]["transforms"]}
    assert frames == {f"body/{robot.model.body(b).name}" for b in range(1, robot.model.nbody)}
    hand = next(x for x in topics[TF][-1][1]["transforms"]
                if x["child_frame_id"] == "body/hand/hand")
    assert hand["parent_frame_id"] == "world"
    hid = robot.model.body("hand/hand").id
    assert hand["translation"]["x"] == pytest.approx(float(robot.data.xpos[hid][0]))
    entities = {e["id"]: e for e in topics[SCENE][0][1]["entities"]}
    assert {"table", "cup", "bottle", "b_1", "b_2", "hand/hand"} <= set(entities)
    assert all(e["frame_locked"] for e in entities.values())
    assert entities["cup"]["frame_id"] == "body/cup" and entities["table"]["frame_id"] == "world"
    assert len(entities["table"]["cubes"]) == 5  # top and four legs
    link = entities["b_2"]["triangles"][0]
    assert len(link["indices"]) % 3 == 0 and len(link["indices"]) > 100
    assert max(link["indices"]) < len(link["points"])
    joints = topics[JOINT_STATES][-1][1]["joints"]
    assert [j["name"] for j in joints][:6] == [f"joint_{i}" for i in range(1, 7)]


def test_kinematic_world_recording(tmp_path: Path) -> None:
    scene = load_scene()
    world = scene.build_world()
    view = WorldView.of_scene(world, scene)
    path = tmp_path / "world.mcap"
    now = time.time_ns()
    with FoxgloveOutput(record=path) as out:
        out.log_scene(view.scene_update(now), now)
        out.log_transforms(view.transforms(now), now)
        world.set_ee_pose(Pose((math.inf, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)))
        out.log_transforms(view.transforms(now), now)
        assert out.dropped[TF] == 1
        out.json_channel("/numbers", {"title": "test.Numbers", "type": "object",
                                      "properties": {"x": {"type": "number"}}})
        out.log_json("/numbers", {"x": math.nan}, now)
    rec = read_recording(path)
    entities = {e["id"]: e for e in rec.messages(SCENE)[0][1]["entities"]}
    assert set(entities) == {"table", "cup", "bottle", "ee"}
    cup = entities["cup"]["cylinders"][0]
    assert cup["size"]["z"] == pytest.approx(scene.object("cup").cylinder().height_m)
    frames = {x["child_frame_id"] for x in rec.messages(TF)[0][1]["transforms"]}
    assert frames == {"ee", "bottle", "cup"}
    assert len(rec.messages(TF)) == 1
    # The NaN went out as null, which the schema (a number) refuses: the guard keeps the file
    # valid JSON, and checking against the schema finds the message that lost a value.
    assert rec.messages("/numbers")[0][1] == {"x": None}
    with pytest.raises(jsonschema.ValidationError):
        check_every_message(path)


def test_output_needs_a_sink() -> None:
    with pytest.raises(ValueError):
        FoxgloveOutput()


async def receive_from_server(port: int, topics: set[str], timeout_s: float) -> dict[str, int]:
    """Connect to a Foxglove server (``foxglove.sdk.v1``), subscribe to ``topics`` once all are
    advertised, and count the messages that arrive on each until every one has some."""
    import websockets

    got: dict[str, int] = {}
    async with websockets.connect(f"ws://127.0.0.1:{port}",
                                  subprotocols=["foxglove.sdk.v1"]) as ws:  # type: ignore[list-item]
        advertised: dict[str, int] = {}
        subs: dict[int, str] = {}
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and set(got) != topics:
            try:
                raw = await asyncio.wait_for(ws.recv(), timeout=max(0.05, deadline - time.monotonic()))
            except (TimeoutError, websockets.ConnectionClosed):
                break
            if isinstance(raw, str):
                msg = json.loads(raw)
                if msg.get("op") == "advertise":
                    for ch in msg["channels"]:
                        advertised.setdefault(ch["topic"], ch["id"])
                    if not subs and topics <= set(advertised):
                        subs = {k + 1: t for k, t in enumerate(sorted(topics))}
                        await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                            {"id": sid, "channelId": advertised[t]} for sid, t in subs.items()]}))
            elif raw[0] == 0x01:  # message data: opcode, subscription id, log time, payload
                sid, log_time = struct.unpack_from("<IQ", raw, 1)
                topic = subs[sid]
                assert abs(log_time - time.time_ns()) < 60e9
                assert len(raw) > 13
                got[topic] = got.get(topic, 0) + 1
    return got


def test_live_server_sends_the_3d_channels() -> None:
    scene = load_scene()
    world = scene.build_world()
    view = WorldView.of_scene(world, scene)
    out = FoxgloveOutput(serve=0)
    stop = threading.Event()

    def run() -> None:
        now = time.time_ns()
        out.log_scene(view.scene_update(now), now)
        for _ in range(1000):  # at most 10 s of ticks
            if stop.is_set():
                return
            now = time.time_ns()
            out.log_transforms(view.transforms(now), now)
            out.log_pose("/command", world.ee_pose, now)
            time.sleep(0.01)

    ticker = threading.Thread(target=run)
    ticker.start()
    try:
        assert out.port is not None and out.port > 0
        got = asyncio.run(receive_from_server(out.port, {TF, SCENE, "/command"}, 8.0))
    finally:
        stop.set()
        ticker.join()
        out.close()
    assert got.get(TF, 0) >= 1 and got.get(SCENE, 0) >= 1 and got.get("/command", 0) >= 1
