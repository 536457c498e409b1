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

from phast.geometry import Pose
from phast.interop.foxglove import (
    COMMAND,
    JOINT_STATES,
    LOG,
    SCENE,
    TF,
    TREE_STATUS,
    TREE_STRUCTURE,
    FoxgloveOutput,
    MujocoView,
    WorldView,
    json_safe,
    pour_shapes,
)
from phast.interop.foxglove.reader import FoxgloveReadError, read_foxglove
from phast.scene import load_scene

FOXGLOVE_SCHEMAS = {TF: "foxglove.FrameTransforms", SCENE: "foxglove.SceneUpdate",
                    LOG: "foxglove.Log", COMMAND: "foxglove.PoseInFrame",
                    JOINT_STATES: "foxglove.JointStates"}


def test_json_safe_replaces_every_non_finite_number() -> None:
    import numpy as np

    value = {"a": math.nan, "b": [1.0, math.inf, {"c": -math.inf}], "d": np.float64("nan"),
             "e": np.array([1.0, np.nan]), "f": (2, "x"), "g": True}
    safe = json_safe(value)
    assert safe == {"a": None, "b": [1.0, None, {"c": None}], "d": None, "e": [1.0, None],
                    "f": [2, "x"], "g": True}
    json.dumps(safe, allow_nan=False)


def _check_every_message(path: Path) -> dict[str, Any]:
    """Every message decodes against (protobuf) or validates against (JSON) its channel's
    schema; returns the recording."""
    rec = read_foxglove(path)
    for topic, info in rec.channels.items():
        if info.message_encoding == "json":
            assert info.schema_encoding == "jsonschema"
            schema = json.loads(info.schema_data)
            jsonschema.Draft202012Validator.check_schema(schema)
            for _, msg in rec.messages(topic):
                jsonschema.validate(msg, schema)
        else:
            assert info.message_encoding == "protobuf" and info.schema_encoding == "protobuf"
            assert info.schema_name.startswith("foxglove.")
    for topic, name in FOXGLOVE_SCHEMAS.items():
        if topic in rec.channels:
            assert rec.channels[topic].schema_name == name
    # Raw check with the plain standard reader as well: no JSON message carries NaN.
    with open(path, "rb") as f:
        for _, channel, message in make_reader(f).iter_messages():
            if channel.message_encoding == "json":
                assert b"NaN" not in message.data and b"nan" not in message.data.lower()
    return {"rec": rec}


@pytest.mark.mujoco
def test_mujoco_recording_reads_back(tmp_path: Path) -> None:
    from phast.sim.mujoco_robot import MujocoRobot

    scene = load_scene()
    robot = MujocoRobot(scene)
    world = scene.build_world()
    robot.reset(world)
    view = MujocoView(robot.model)
    path = tmp_path / "trial.mcap"
    t0 = time.time_ns()
    with FoxgloveOutput(record=path) as out:
        out.log_scene(view.scene_update(t0), t0)
        out.log_tree_structure("Pour", ["free_motion"], [
            ("pour", "root", -1), ("free_motion", "phase", 0), ("far", "condition", 0),
            ("move", "scan", 0), ("spare", "scan", 0)], t0)
        out.log_event("phase free_motion", t0)
        for k in range(20):
            robot.command(world.ee_pose)
            robot.step(0.01)
            now = time.time_ns()
            out.log_transforms(view.transforms(robot.data, now), now)
            out.log_joint_states(view.joint_states(robot.data, now), now)
            out.log_pose(COMMAND, world.ee_pose, now)
            out.log_tree_status(0.01 * (k + 1), 0, "free_motion", [1, 1, 1, 1, 0], now)
        out.log_pose(COMMAND, Pose((math.nan, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)), now)
        out.log_tree_status(0.21, -1, None, [2, 2, 2, 0, 0], now)
        out.log_event("phase none", now, level="warning")
        assert out.dropped[COMMAND] == 1

    rec = _check_every_message(path)["rec"]
    end = time.time_ns()
    # Wall-clock log times: within a minute of now.
    for _, t, _ in rec.all_messages():
        assert abs(t - end) < 60e9

    tf = rec.messages(TF)
    assert len(tf) == 20
    frames = {x["child_frame_id"] for x in tf[-1][1]["transforms"]}
    arm = {f"body/{robot.model.body(b).name}" for b in range(1, robot.model.nbody)}
    assert arm <= frames
    assert {"body/b_1", "body/b_6", "body/hand/hand", "body/bottle", "body/cup"} <= frames
    hand = next(x for x in tf[-1][1]["transforms"] if x["child_frame_id"] == "body/hand/hand")
    assert hand["parent_frame_id"] == "world"
    hid = robot.model.body("hand/hand").id
    assert hand["translation"]["x"] == pytest.approx(float(robot.data.xpos[hid][0]))

    scenes = rec.messages(SCENE)
    assert len(scenes) == 1
    entities = {e["id"]: e for e in scenes[0][1]["entities"]}
    assert {"table", "cup", "bottle", "b_1", "b_2", "hand/hand"} <= set(entities)
    assert all(e["frame_locked"] for e in entities.values())
    assert entities["cup"]["frame_id"] == "body/cup" and entities["table"]["frame_id"] == "world"
    assert len(entities["table"]["cubes"]) == 5  # top and four legs
    assert len(entities["bottle"]["cylinders"]) == 3
    link = entities["b_2"]["triangles"][0]
    assert len(link["indices"]) % 3 == 0 and len(link["indices"]) > 100
    assert max(link["indices"]) < len(link["points"])

    joints = rec.messages(JOINT_STATES)[-1][1]["joints"]
    assert [j["name"] for j in joints][:6] == [f"joint_{i}" for i in range(1, 7)]
    assert len(rec.messages(COMMAND)) == 20  # the NaN pose never reached the file

    logs = rec.messages(LOG)
    assert [m["message"] for _, m in logs] == ["phase free_motion", "phase none"]
    assert logs[1][1]["level"] == "WARNING"
    assert rec.messages(TREE_STRUCTURE)[0][1]["nodes"][2] == {
        "name": "far", "kind": "condition", "phase": 0}
    status = rec.messages(TREE_STATUS)
    assert status[-1][1] == {"t_s": 0.21, "active": -1, "phase": None,
                             "statuses": [2, 2, 2, 0, 0]}


def test_kinematic_world_recording(tmp_path: Path) -> None:
    scene = load_scene()
    world = scene.build_world()
    view = WorldView(world, pour_shapes(scene))
    path = tmp_path / "world.mcap"
    now = time.time_ns()
    with FoxgloveOutput(record=path) as out:
        out.log_scene(view.scene_update(now), now)
        out.log_transforms(view.transforms(now), now)
        world.set_ee_pose(Pose((math.inf, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)))
        out.log_transforms(view.transforms(now), now)
        assert out.dropped[TF] == 1
        out.log_json(TREE_STATUS, {"t_s": math.nan, "active": 0, "phase": "x",
                                   "statuses": [1]}, now)
    rec = read_foxglove(path)
    entities = {e["id"]: e for e in rec.messages(SCENE)[0][1]["entities"]}
    assert set(entities) == {"table", "cup", "bottle", "ee"}
    cup = entities["cup"]["cylinders"][0]
    assert cup["size"]["z"] == pytest.approx(scene.cup.height_m)
    frames = {x["child_frame_id"] for x in rec.messages(TF)[0][1]["transforms"]}
    assert frames == {"ee", "bottle", "cup"}
    assert len(rec.messages(TF)) == 1
    # The NaN time went out as null, which the schema (a number) refuses: the guard keeps the
    # file valid JSON, and the schema check catches a message that lost a value.
    msg = rec.messages(TREE_STATUS)[0][1]
    assert msg["t_s"] is None
    schema = json.loads(rec.channels[TREE_STATUS].schema_data)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(msg, schema)


def test_reader_refuses_what_is_not_mcap(tmp_path: Path) -> None:
    bad = tmp_path / "x.mcap"
    bad.write_bytes(b"not an mcap file at all")
    with pytest.raises(FoxgloveReadError):
        read_foxglove(bad)
    with pytest.raises(FoxgloveReadError):
        read_foxglove(tmp_path / "missing.mcap")


def test_output_needs_a_sink() -> None:
    with pytest.raises(ValueError):
        FoxgloveOutput()


async def _receive_from_server(port: int, topics: set[str], timeout_s: float) -> dict[str, int]:
    import websockets

    got: dict[str, int] = {}
    async with websockets.connect(f"ws://127.0.0.1:{port}",
                                  subprotocols=["foxglove.sdk.v1"]) as ws:  # type: ignore[list-item]
        channels: dict[int, str] = {}
        subs: dict[int, str] = {}
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and set(got) != topics:
            try:
                raw = await asyncio.wait_for(ws.recv(), timeout=max(0.05, deadline - time.monotonic()))
            except TimeoutError:
                break
            if isinstance(raw, str):
                msg = json.loads(raw)
                if msg.get("op") == "advertise":
                    new = []
                    for ch in msg["channels"]:
                        channels[ch["id"]] = ch["topic"]
                        if ch["topic"] in topics:
                            sid = len(subs) + 1
                            subs[sid] = ch["topic"]
                            new.append({"id": sid, "channelId": ch["id"]})
                    if new:
                        await ws.send(json.dumps({"op": "subscribe", "subscriptions": new}))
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
    view = WorldView(world, pour_shapes(scene))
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
            out.log_pose(COMMAND, world.ee_pose, now)
            time.sleep(0.01)

    ticker = threading.Thread(target=run)
    ticker.start()
    try:
        assert out.port is not None and out.port > 0
        got = asyncio.run(_receive_from_server(out.port, {TF, SCENE, COMMAND}, 8.0))
    finally:
        stop.set()
        ticker.join()
        out.close()
    assert got.get(TF, 0) >= 1 and got.get(SCENE, 0) >= 1 and got.get(COMMAND, 0) >= 1
