"""MCAP recordings: what is recorded, reading back, and surviving SIGKILL."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader

from phast.baselines.registry import load_controller
from phast.formats.recording import RecordingError, read_recording, summarize_recording
from phast.observers.recorder import Recorder
from phast.runtime import TrialConfig, run_trial
from phast.runtime.observer import Observer

ROOT = Path(__file__).resolve().parents[1]
POUR = ROOT / "activities" / "pour.xml"
JSON_TOPICS = {"/input", "/input/filtered", "/tree/structure", "/tree/status", "/liquid",
               "/events"}
FOXGLOVE_TOPICS = {"/command/tree": "foxglove.PoseInFrame", "/command": "foxglove.PoseInFrame",
                   "/pose/ee": "foxglove.PoseInFrame", "/pose/bottle": "foxglove.PoseInFrame",
                   "/pose/cup": "foxglove.PoseInFrame", "/tf": "foxglove.FrameTransforms",
                   "/scene": "foxglove.SceneUpdate", "/log": "foxglove.Log"}


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    path = tmp_path_factory.mktemp("rec") / "pour.mcap"
    result = run_trial(TrialConfig(load_controller(POUR), operator="joystick", seed=2),
                       observers=[Recorder(path)])
    return path, result


def test_every_tick_is_recorded_on_foxglove_and_json_schema_channels(recorded):
    path, result = recorded
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
        topics = {ch.topic: ch for ch in summary.channels.values()}
        assert set(topics) == JSON_TOPICS | set(FOXGLOVE_TOPICS)
        for topic in JSON_TOPICS:
            ch = topics[topic]
            assert ch.message_encoding == "json"
            schema = summary.schemas[ch.schema_id]
            assert schema.encoding == "jsonschema"
            json.loads(schema.data)
        for topic, name in FOXGLOVE_TOPICS.items():
            ch = topics[topic]
            assert ch.message_encoding == "protobuf"
            assert summary.schemas[ch.schema_id].name == name
        counts = summary.statistics.channel_message_counts
        for topic in ("/tree/status", "/liquid", "/command", "/input/filtered"):
            assert counts[topics[topic].id] == result.ticks
        assert counts[topics["/tf"].id] == result.ticks + 1  # and once at the start
        assert counts[topics["/scene"].id] == 1


@pytest.mark.slow
def test_log_times_are_wall_clock_and_trial_times_are_kept(recorded):
    path, _ = recorded
    with open(path, "rb") as f:
        times = [m.log_time for _, _, m in make_reader(f).iter_messages()]
    now = time.time_ns()
    # The trial's start plus its time: dated now (not 1970), within the trial's length of it.
    assert all(abs(now - t) < 60e9 for t in times)
    rec = read_recording(path)
    status = rec.messages("/tree/status")
    assert [t for t, _ in status] == pytest.approx([m["t"] for _, m in status], abs=1e-6)
    assert rec.metadata["trial"]["start_ns"] == str(rec.start_ns)


@pytest.mark.slow
def test_reading_back_matches_the_result(recorded):
    path, result = recorded
    rec = read_recording(path)
    assert not rec.truncated
    s = summarize_recording(rec)
    assert s["ticks"] == result.ticks
    assert s["duration_s"] == pytest.approx(result.time_s)
    assert s["poured_ml"] == pytest.approx(result["poured_ml"], abs=1e-3)
    assert s["task"] == "pour" and rec.metadata["trial"]["task_channel"] == "/liquid"
    assert rec.metadata["trial"]["target_ml"] == "150.0"
    assert s["end"] == {"reason": result.reason, "success": result.success}
    for phase, seconds in result.phase_time_s.items():
        assert s["phase_time_s"][phase] == pytest.approx(seconds, abs=1e-6)
    status = rec.messages("/tree/status")[0][1]
    structure = rec.messages("/tree/structure")[0][1]
    assert len(status["statuses"]) == len(structure["nodes"])
    assert rec.metadata["trial"]["controller"] == "pour"
    pose = rec.messages("/pose/bottle")[-1][1]["pose"]
    assert set(pose) == {"position", "orientation"}


def test_bad_input_is_recorded_readably(tmp_path):
    from phast.inputs.replay import ReplaySource

    rows = [(0.0, (0.1, 0.0, 0.0)), (0.05, (float("nan"), 0.0, 0.0)),
            (0.1, (float("inf"), 0.0, 0.0))]
    path = tmp_path / "bad.mcap"
    run_trial(TrialConfig(load_controller(POUR), operator=ReplaySource(rows), duration_s=0.5),
              observers=[Recorder(path)])
    rec = read_recording(path)
    raw = [s["u"][0] for _, m in rec.messages("/input") for s in m["samples"]]
    assert raw == [0.1, None, None]  # JSON has no NaN: a value that was not finite is null
    assert b"NaN" not in path.read_bytes() and b"Infinity" not in path.read_bytes()
    warnings = [m["message"] for _, m in rec.messages("/log") if m.get("level") == "WARNING"]
    assert any("input rejected" in w for w in warnings)
    assert summarize_recording(rec)["rejected_inputs"] == 2


def test_a_file_cut_short_is_read_up_to_its_last_flush(recorded, tmp_path):
    path, result = recorded
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    rec = read_recording(cut)
    assert rec.truncated
    status = rec.messages("/tree/status")
    assert 0 < len(status) < result.ticks
    times = [t for t, _ in status]
    assert times == sorted(times)


def test_the_recorder_flushes_while_running(tmp_path):
    path = tmp_path / "live.mcap"
    recorder = Recorder(path, flush_s=0.0)  # flush after every tick

    seen: list[int] = []

    class Tap(Observer):
        def on_tick(self, trial):
            if trial.k == 9:  # the file as another process would see it now
                seen.append(len(read_recording(path).messages("/tree/status")))

    run_trial(TrialConfig(load_controller(POUR), duration_s=0.2), observers=[recorder, Tap()])
    assert seen == [10]  # the recorder saw ticks 0-9 before the tap, all on disk
    assert not read_recording(path).truncated  # the trial closed its observers


def test_not_a_recording(tmp_path):
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"this is not mcap at all")
    with pytest.raises(RecordingError, match="not an MCAP"):
        read_recording(junk)
    with pytest.raises(RecordingError, match="no such file"):
        read_recording(tmp_path / "missing.mcap")


@pytest.mark.slow
def test_a_run_killed_with_sigkill_leaves_a_readable_file(tmp_path):
    path = tmp_path / "killed.mcap"
    cmd = [sys.executable, "-c", "from phast.cli import main; main()", "run", str(POUR),
           "--operator", "joystick",
           "--realtime", "--duration", "30", "--record", str(path)]
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)
    try:
        # Wait until the recording holds more than 1.5 s of the trial, then kill.
        deadline = time.monotonic() + 60.0
        seen = 0.0
        while time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.2)
            if path.exists():
                try:
                    status = read_recording(path).messages("/tree/status")
                except RecordingError:  # nothing committed yet: not a recording so far
                    continue
                seen = status[-1][0] if status else 0.0
                if seen > 1.5:
                    break
        assert proc.poll() is None, proc.stderr.read().decode() if proc.stderr else ""
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == -signal.SIGKILL
    rec = read_recording(path)
    assert rec.truncated
    status = rec.messages("/tree/status")
    assert status[-1][0] >= seen > 1.5
    ticks = [m["t"] for _, m in status]
    assert ticks == pytest.approx([0.01 * (k + 1) for k in range(len(ticks))])
    summary = summarize_recording(rec)
    assert summary["truncated"] and summary["ticks"] == len(status)


@pytest.mark.mujoco
@pytest.mark.slow
def test_a_mujoco_trial_recorded_for_foxglove(tmp_path):
    """The arm, the table, the cup and the bottle in Foxglove's 3D panel: every body's frame,
    the scene's entities, joint states, the phase changes in the log; every message valid
    against its channel's schema; dated now."""
    from test_foxglove import check_every_message

    path = tmp_path / "mujoco.mcap"
    result = run_trial(TrialConfig(load_controller(POUR), operator="ideal", sim="mujoco",
                                   rate_hz=50.0), observers=[Recorder(path)])
    assert result.success
    topics = check_every_message(path)
    now = time.time_ns()
    assert all(abs(now - t) < 60e9 for msgs in topics.values() for t, _ in msgs)

    from phast.scene import load_scene
    from phast.sim.mujoco_scene import build_scene_model

    model = build_scene_model(load_scene()).model
    bodies = {f"body/{model.body(b).name}" for b in range(1, model.nbody)}
    arm = {b for b in bodies if "/b_" in b or b.startswith("body/hand/")}
    assert {"body/b_1", "body/b_6", "body/hand/hand"} <= arm
    for _, msg in topics["/tf"]:
        frames = {x["child_frame_id"] for x in msg["transforms"]}
        assert frames in (bodies, {"ee", "bottle", "cup"})
    assert sum(1 for _, m in topics["/tf"]
               if {x["child_frame_id"] for x in m["transforms"]} == bodies) == result.ticks + 1
    [(_, scene)] = topics["/scene"]
    entities = {e["id"] for e in scene["entities"]}
    assert {"cup", "bottle", "table", "b_1", "hand/hand"} <= entities
    assert len(topics["/joint_states"]) == result.ticks + 1
    lines = [m["message"] for _, m in topics["/log"]]
    phase_lines = [x for x in lines if x.startswith("phase: ")]
    assert phase_lines[0] == "phase: free_motion"
    assert {"phase: approach", "phase: tip", "phase: pour"} <= set(phase_lines)
    assert lines[-1].startswith("end: target reached")
