"""Recording trials to MCAP: :class:`Recorder`, an observer (``phast run --record``).

Every tick is recorded on JSON channels with JSON-schema schemas, which Foxglove opens
directly (poses use Foxglove's ``foxglove.PoseInFrame`` schema, so its 3D panel shows them):

=====================  ==============================================================
``/input``             the raw samples that arrived this tick (non-finite values as
                       the strings ``"nan"``, ``"inf"``, ``"-inf"``)
``/input/filtered``    the input stage's output ``u`` and whether it held
``/command/tree``      the end-effector pose the controller asked for
``/command``           the pose sent to the robot after the safety stage
``/pose/NAME``         every object's pose at the start (``ee``, the scene's objects);
                       the end effector's and the controlled object's after every step
``/tree/structure``    the nodes (name, kind, phase), once at the start
``/tree/status``       the active phase and every node's status (docs/design.md §3.2)
the task's channel     the task's state each tick (pouring: ``/liquid``, the liquid's
                       poured, spilled, flow, head, tilt, landing)
``/events``            phase changes, rejected input, watchdog holds, mode switches, end
=====================  ==============================================================

The metadata ``trial`` names the controller, operator, seed, rate, simulation, scene, the
task and its channel (``task_channel``) and the task's settings; ``result`` holds the result.
Log times are the trial's simulated time in nanoseconds. Chunks are flushed to the file at
least every ``flush_s`` seconds of wall time (0.5 s by default), so a run that is killed —
even with SIGKILL — leaves a file that :func:`phast.formats.recording.read_recording` reads up
to its last flush.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

from mcap.writer import CompressionType, Writer

from phast.bt.status import Status
from phast.formats.recording import (
    EVENTS,
    FILTERED_INPUT,
    RAW_INPUT,
    TREE_STATUS,
    TREE_STRUCTURE,
    RecordingError,
)
from phast.runtime.observer import Observer, RunningTrial

if TYPE_CHECKING:
    from phast.geometry import Pose
    from phast.runtime.result import TrialResult


_NUM = {"type": "number"}
_VEC3 = {"type": "array", "items": _NUM, "minItems": 3, "maxItems": 3}
_TIME = {"type": "object", "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}}
_POSE_IN_FRAME = {
    "title": "foxglove.PoseInFrame",
    "type": "object",
    "properties": {
        "timestamp": _TIME,
        "frame_id": {"type": "string"},
        "pose": {
            "type": "object",
            "properties": {
                "position": {"type": "object", "properties": {k: _NUM for k in "xyz"}},
                "orientation": {"type": "object", "properties": {k: _NUM for k in "xyzw"}},
            },
        },
    },
}
_SCHEMAS: dict[str, tuple[str, dict[str, Any]]] = {
    RAW_INPUT: ("phast.InputSamples", {
        "type": "object",
        "properties": {"t": _NUM, "samples": {"type": "array", "items": {
            "type": "object", "properties": {
                "t": _NUM, "u": {"type": "array", "items": {"type": ["number", "string"]}}}}}},
    }),
    FILTERED_INPUT: ("phast.FilteredInput", {
        "type": "object",
        "properties": {"t": _NUM, "u": {"type": "array", "items": _NUM},
                       "ok": {"type": "boolean"}, "stale": {"type": "boolean"}},
    }),
    "/command/tree": ("foxglove.PoseInFrame", _POSE_IN_FRAME),
    "/command": ("foxglove.PoseInFrame", _POSE_IN_FRAME),
    TREE_STRUCTURE: ("phast.TreeStructure", {
        "type": "object",
        "properties": {"tree": {"type": "string"}, "phases": {"type": "array",
                                                              "items": {"type": "string"}},
                       "nodes": {"type": "array", "items": {"type": "object", "properties": {
                           "name": {"type": "string"}, "kind": {"type": "string"},
                           "phase": {"type": "integer"}}}},
                       "statuses": {"type": "object"}},
    }),
    TREE_STATUS: ("phast.TreeStatus", {
        "type": "object",
        "properties": {"t": _NUM, "active": {"type": "integer"},
                       "phase": {"type": ["string", "null"]},
                       "statuses": {"type": "array", "items": {"type": "integer"}}},
    }),
    EVENTS: ("phast.Event", {
        "type": "object",
        "properties": {"t": _NUM, "kind": {"type": "string"}, "data": {"type": "object"}},
    }),
}


def _num(v: Any) -> Any:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return str(v)
    if math.isfinite(f):
        return f
    return "nan" if math.isnan(f) else ("inf" if f > 0 else "-inf")


def _pose_msg(pose: Pose, t: float, frame: str = "world") -> dict[str, Any]:
    p = pose.position
    q = pose.quat
    sec = int(t)
    return {
        "timestamp": {"sec": sec, "nsec": round((t - sec) * 1e9)},
        "frame_id": frame,
        "pose": {"position": {"x": _num(p[0]), "y": _num(p[1]), "z": _num(p[2])},
                 "orientation": {"x": _num(q[1]), "y": _num(q[2]), "z": _num(q[3]),
                                 "w": _num(q[0])}},
    }


class Recorder(Observer):
    """An observer writing the trial to an MCAP file (see the module docstring)."""

    def __init__(self, path: str | Path, *, flush_s: float = 0.5,
                 chunk_size: int = 256 * 1024) -> None:
        self.path = Path(path)
        try:
            self._file: IO[bytes] = open(self.path, "wb")  # noqa: SIM115 (closed in close())
        except OSError as exc:
            raise RecordingError(f"{path}: cannot write the recording: {exc}") from None
        self._writer = Writer(self._file, chunk_size=chunk_size,
                              compression=CompressionType.ZSTD)
        self._writer.start(profile="", library="phast")
        self._channels: dict[str, int] = {}
        self._schema_ids: dict[str, int] = {}
        for topic, (name, schema) in _SCHEMAS.items():
            self._channel(topic, name, schema)
        self._ee_topic = self._controlled_topic = self._task_topic = ""
        self.flush_s = flush_s
        self._last_flush = time.monotonic()
        self._closed = False
        self.messages = 0
        self._writer.flush()

    def _channel(self, topic: str, name: str, schema: dict[str, Any]) -> None:
        if name not in self._schema_ids:
            self._schema_ids[name] = self._writer.register_schema(
                name=name, encoding="jsonschema", data=json.dumps(schema).encode())
        if topic not in self._channels:
            self._channels[topic] = self._writer.register_channel(
                topic=topic, message_encoding="json", schema_id=self._schema_ids[name])

    def _write(self, topic: str, t: float, msg: dict[str, Any]) -> None:
        ns = round(t * 1e9)
        self._writer.add_message(self._channels[topic], log_time=ns, publish_time=ns,
                                 data=json.dumps(msg, separators=(",", ":")).encode())
        self.messages += 1

    def _maybe_flush(self) -> None:
        now = time.monotonic()
        if now - self._last_flush >= self.flush_s:
            self._writer.flush()
            self._last_flush = now

    # --- observer interface ---------------------------------------------------------------
    def on_start(self, trial: RunningTrial) -> None:
        cfg = trial.config
        task = trial.task
        world = trial.world
        self._task_topic = task.CHANNEL
        if task.CHANNEL:
            self._channel(task.CHANNEL, f"phast.task.{task.NAME}", task.STATE_SCHEMA)
        for name in world.names():
            self._channel(f"/pose/{name}", "foxglove.PoseInFrame", _POSE_IN_FRAME)
        self._ee_topic = f"/pose/{world.ee.name}"
        self._controlled_topic = f"/pose/{world.controlled}"
        self._controlled = world.get(world.controlled)
        self._writer.add_metadata("trial", {
            "controller": cfg.controller.name, "operator": cfg.operator_name,
            "seed": str(cfg.seed), "rate_hz": str(cfg.rate_hz), "sim": cfg.sim,
            "scene": trial.scene.source, "task": task.NAME, "task_channel": task.CHANNEL,
            **{k: str(v) for k, v in trial.scene.task_settings.items()},
        })
        policy = trial.policy
        self._write(TREE_STRUCTURE, 0.0, {
            "tree": cfg.controller.name,
            "phases": list(policy.phase_names),
            "nodes": [{"name": n.name, "kind": n.kind, "phase": n.phase} for n in policy.nodes],
            "statuses": {str(int(s)): s.name for s in Status},
        })
        for name, obj in world.objects.items():
            self._write(f"/pose/{name}", 0.0, _pose_msg(obj.pose, 0.0))
        self._write(EVENTS, 0.0, {"t": 0.0, "kind": "start", "data": {}})
        self._writer.flush()

    def on_tick(self, trial: RunningTrial) -> None:
        t = trial.t
        tick = trial.tick
        assert tick is not None and trial.command is not None
        self._write(RAW_INPUT, t, {"t": t, "samples": [
            {"t": _num(ts), "u": [_num(v) for v in values]} for ts, values in trial.samples]})
        self._write(FILTERED_INPUT, t, {"t": t, "u": list(trial.u), "ok": trial.ok,
                                        "stale": trial.inputs.stale})
        self._write("/command/tree", t, _pose_msg(tick.command, t))
        self._write("/command", t, _pose_msg(trial.command, t))
        self._write(self._ee_topic, t, _pose_msg(trial.world.ee_pose, t))
        if self._controlled_topic != self._ee_topic:
            self._write(self._controlled_topic, t, _pose_msg(self._controlled.pose, t))
        active = tick.active
        self._write(TREE_STATUS, t, {
            "t": t, "active": active,
            "phase": trial.policy.phase_names[active] if active >= 0 else None,
            "statuses": list(tick.statuses)})
        if self._task_topic:
            state = trial.task.state()
            state["t"] = t
            self._write(self._task_topic, t, state)
        self._maybe_flush()

    def on_event(self, trial: RunningTrial, kind: str, data: dict[str, Any]) -> None:
        self._write(EVENTS, trial.t, {"t": trial.t, "kind": kind, "data": data})

    def on_end(self, trial: RunningTrial, result: TrialResult) -> None:
        summary = {k: (json.dumps(v) if not isinstance(v, str) else v)
                   for k, v in result.to_json().items()}
        self._writer.add_metadata("result", summary)

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        try:
            self._writer.finish()
        finally:
            self._file.close()
