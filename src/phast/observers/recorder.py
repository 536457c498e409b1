"""Recording trials with Foxglove's schemas: :class:`Recorder`, an observer (``phast run
--record FILE.mcap``), which also serves the same channels live (``--foxglove PORT``).

Messages go through :class:`phast.interop.foxglove.FoxgloveOutput`: foxglove-sdk's MCAP writer
for the file, its websocket server for a live Foxglove. Channels (docs/design.md §14):

=====================  =========================  ============================================
``/tf``                foxglove.FrameTransforms   every world object's frame (``ee`` and the
                                                  scene's objects) each tick, and every body of
                                                  a MuJoCo model (``body/NAME``)
``/scene``             foxglove.SceneUpdate       the scene's entities, once: the MuJoCo model's
                                                  geoms (arm links, table, objects), else the
                                                  scene model's shapes
``/joint_states``      foxglove.JointStates       a MuJoCo arm's joints each tick
``/command/tree``      foxglove.PoseInFrame       the end-effector pose the controller asked for
``/command``           foxglove.PoseInFrame       the pose sent after the safety stage
``/pose/NAME``         foxglove.PoseInFrame       every object's pose at the start; the end
                                                  effector's and the controlled object's after
                                                  every step
``/log``               foxglove.Log               the events, as lines for people
``/events``            phast.Event (JSON)         the events as data: phase changes, rejected
                                                  input, watchdog holds, mode switches, end
``/input``             phast.InputSamples (JSON)  the raw samples that arrived (a value that is
                                                  not a finite number is ``null``; a sample with
                                                  no values is a source's hold): what
                                                  ``--input replay:FILE.mcap`` plays back
``/input/filtered``    phast.FilteredInput        the input stage's output and whether it held
``/tree/structure``    phast.TreeStructure        the nodes (name, kind, phase), at the start
``/tree/status``       phast.TreeStatus           the active phase and every node's status
the task's channel     the task's schema          the task's state each tick (pouring:
                                                  ``/liquid``)
=====================  =========================  ============================================

Log times are wall-clock nanoseconds: the trial's start (``time.time_ns()``) plus its time, so
a recording plays back at the trial's pace and is dated when it happened; JSON messages also
carry the trial time ``t`` (s). No message holds a non-finite number. The metadata ``trial``
names the controller, operator, seed, rate, simulation, scene, the task and its channel and
the task's settings, and ``start_ns``; ``result`` holds the result. The file is flushed at
least every ``flush_s`` seconds of wall time (0.5 s by default), so a run that is killed —
even with SIGKILL — leaves a file that :func:`phast.formats.recording.read_recording` reads
up to its last flush.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from phast.bt.status import Status
from phast.formats.recording import (
    COMMAND,
    COMMAND_TREE,
    EVENTS,
    FILTERED_INPUT,
    POSE_PREFIX,
    RAW_INPUT,
    TREE_STATUS,
    TREE_STRUCTURE,
    RecordingError,
)
from phast.interop.foxglove.capabilities import MujocoBacked
from phast.interop.foxglove.finite import json_safe
from phast.interop.foxglove.output import FoxgloveError, FoxgloveOutput
from phast.interop.foxglove.world_view import WorldView
from phast.runtime.observer import Observer, RunningTrial

if TYPE_CHECKING:
    from phast.runtime.result import TrialResult

_NUM = {"type": "number"}
_NUM_OR_NULL = {"type": ["number", "null"]}
SCHEMAS: dict[str, dict[str, Any]] = {
    RAW_INPUT: {
        "title": "phast.InputSamples",
        "description": "The input samples that arrived in a tick; a component that was not a "
                       "finite number is null (the input stage rejected the sample). A sample "
                       "without values is a source's hold.",
        "type": "object",
        "properties": {"t": _NUM, "samples": {"type": "array", "items": {
            "type": "object",
            "properties": {"t": _NUM_OR_NULL, "u": {"type": "array", "items": _NUM_OR_NULL}},
            "required": ["t", "u"]}}},
        "required": ["t", "samples"],
    },
    FILTERED_INPUT: {
        "title": "phast.FilteredInput",
        "type": "object",
        "properties": {"t": _NUM, "u": {"type": "array", "items": _NUM},
                       "ok": {"type": "boolean"}, "stale": {"type": "boolean"}},
        "required": ["t", "u", "ok", "stale"],
    },
    TREE_STRUCTURE: {
        "title": "phast.TreeStructure",
        "description": "The controller's phases in priority order and its nodes in the order "
                       "of /tree/status.",
        "type": "object",
        "properties": {
            "tree": {"type": "string"},
            "phases": {"type": "array", "items": {"type": "string"}},
            "nodes": {"type": "array", "items": {
                "type": "object",
                "properties": {"name": {"type": "string"},
                               "kind": {"enum": ["root", "phase", "condition", "scan"]},
                               "phase": {"type": "integer"}},
                "required": ["name", "kind", "phase"]}},
            "statuses": {"type": "object", "additionalProperties": {"type": "string"}},
        },
        "required": ["tree", "phases", "nodes"],
    },
    TREE_STATUS: {
        "title": "phast.TreeStatus",
        "description": "One tick: the active phase (-1 and null: none) and every node's "
                       "status (0 not ticked, 1 success, 2 failure, 3 running).",
        "type": "object",
        "properties": {"t": _NUM, "active": {"type": "integer", "minimum": -1},
                       "phase": {"type": ["string", "null"]},
                       "statuses": {"type": "array",
                                    "items": {"type": "integer", "minimum": 0, "maximum": 3}}},
        "required": ["t", "active", "phase", "statuses"],
    },
    EVENTS: {
        "title": "phast.Event",
        "type": "object",
        "properties": {"t": _NUM, "kind": {"type": "string"}, "data": {"type": "object"}},
        "required": ["t", "kind", "data"],
    },
}

_LEVELS = {"input_rejected": "warning", "watchdog_hold": "warning"}


def event_line(kind: str, data: dict[str, Any]) -> str:
    """An event in words, for the log."""
    if kind == "phase":
        return f"phase: {data.get('phase') or 'none (hold)'}"
    if kind == "input_rejected":
        return f"input rejected: {data.get('count')} sample(s), {data.get('total')} in all"
    if kind == "watchdog_hold":
        return "input stale: holding"
    if kind == "watchdog_clear":
        return "input back: moving again"
    if kind == "mode_switch":
        return f"mode switch ({data.get('total')} in all)"
    if kind == "end":
        return f"end: {data.get('reason')} ({'success' if data.get('success') else 'failure'})"
    if kind == "start":
        return "start"
    return f"{kind}: {json.dumps(json_safe(data))}"


class Recorder(Observer):
    """Writes a trial to ``path`` (MCAP) and/or serves it live on ``serve`` (a port; 0 for any
    free one) at ``host`` (see the module docstring). Raises
    :class:`~phast.formats.recording.RecordingError` if the file cannot be written and
    :class:`~phast.interop.foxglove.FoxgloveError` if the server cannot listen."""

    def __init__(self, path: str | Path | None = None, *, serve: int | None = None,
                 host: str = "127.0.0.1", flush_s: float = 0.5) -> None:
        self.path = None if path is None else Path(path)
        try:
            self.output = FoxgloveOutput(record=self.path, serve=serve, host=host,
                                         flush_s=flush_s)
        except FoxgloveError as exc:
            if self.path is not None and str(self.path) in str(exc):
                raise RecordingError(str(exc)) from None
            raise
        for topic, schema in SCHEMAS.items():
            self.output.json_channel(topic, schema)
        # Made now, not on first use: a live client that connects before the trial starts
        # finds them in the server's first advertisement.
        for topic in (COMMAND_TREE, COMMAND):
            self.output.pose_channel(topic)
        self._t0_ns = time.time_ns()
        self._task_topic = ""
        self._ee_topic = self._controlled_topic = ""
        self._world_view: WorldView | None = None
        self._mujoco: Any = None  # a MujocoView for a MuJoCo-backed robot
        self._closed = False

    @property
    def port(self) -> int | None:
        """The live server's port, if serving."""
        return self.output.port

    @property
    def messages(self) -> int:
        return self.output.messages

    def _ns(self, t: float) -> int:
        return self._t0_ns + round(t * 1e9)

    # --- observer interface ---------------------------------------------------------------
    def on_start(self, trial: RunningTrial) -> None:
        out = self.output
        cfg = trial.config
        task = trial.task
        world = trial.world
        self._t0_ns = t0 = time.time_ns()
        self._task_topic = task.CHANNEL
        if task.CHANNEL:
            schema = {"title": f"phast.task.{task.NAME}", **task.STATE_SCHEMA}
            out.json_channel(task.CHANNEL, schema)
        out.write_metadata("trial", {
            "controller": cfg.controller.name, "operator": cfg.operator_name,
            "seed": str(cfg.seed), "rate_hz": str(cfg.rate_hz), "sim": cfg.sim,
            "scene": trial.scene.source, "task": task.NAME, "task_channel": task.CHANNEL,
            "start_ns": str(t0),
            **{k: str(v) for k, v in trial.scene.task_settings.items()},
        })
        policy = trial.policy
        out.log_json(TREE_STRUCTURE, {
            "tree": cfg.controller.name,
            "phases": list(policy.phase_names),
            "nodes": [{"name": n.name, "kind": n.kind, "phase": n.phase} for n in policy.nodes],
            "statuses": {str(int(s)): s.name for s in Status},
        }, t0)
        self._ee_topic = POSE_PREFIX + world.ee.name
        self._controlled_topic = POSE_PREFIX + world.controlled
        self._controlled = world.get(world.controlled)
        for name, obj in world.objects.items():
            out.log_pose(POSE_PREFIX + name, obj.pose, t0)
        self._world_view = WorldView.of_scene(world, trial.scene)
        robot = trial.robot
        if isinstance(robot, MujocoBacked):
            from phast.interop.foxglove.mujoco_view import MujocoView

            self._mujoco = MujocoView(robot.model)
            out.log_scene(self._mujoco.scene_update(t0), t0)
        else:
            out.log_scene(self._world_view.scene_update(t0), t0)
        self._log_frames(trial, t0)
        self.on_event(trial, "start", {})
        out.flush()

    def _log_frames(self, trial: RunningTrial, t_ns: int) -> None:
        out = self.output
        view = self._world_view
        if view is not None:
            out.log_transforms(view.transforms(t_ns), t_ns)
        mj = self._mujoco
        if mj is not None:
            data = trial.robot.data  # type: ignore[attr-defined]
            out.log_transforms(mj.transforms(data, t_ns), t_ns)
            out.log_joint_states(mj.joint_states(data, t_ns), t_ns)

    def on_tick(self, trial: RunningTrial) -> None:
        out = self.output
        t = trial.t
        t_ns = self._t0_ns + round(t * 1e9)
        tick = trial.tick
        assert tick is not None and trial.command is not None
        out.log_json(RAW_INPUT, {"t": t, "samples": [
            {"t": ts, "u": list(values)} for ts, values in trial.samples]}, t_ns)
        out.log_json(FILTERED_INPUT, {"t": t, "u": list(trial.u), "ok": trial.ok,
                                      "stale": trial.inputs.stale}, t_ns)
        out.log_pose(COMMAND_TREE, tick.command, t_ns)
        out.log_pose(COMMAND, trial.command, t_ns)
        out.log_pose(self._ee_topic, trial.world.ee_pose, t_ns)
        if self._controlled_topic != self._ee_topic:
            out.log_pose(self._controlled_topic, self._controlled.pose, t_ns)
        active = tick.active
        out.log_json(TREE_STATUS, {
            "t": t, "active": active,
            "phase": trial.policy.phase_names[active] if active >= 0 else None,
            "statuses": tick.statuses}, t_ns)
        if self._task_topic:
            state = trial.task.channel_state()
            state["t"] = t
            out.log_json(self._task_topic, state, t_ns)
        self._log_frames(trial, t_ns)
        out.maybe_flush()

    def on_event(self, trial: RunningTrial, kind: str, data: dict[str, Any]) -> None:
        t_ns = self._ns(trial.t)
        self.output.log_json(EVENTS, {"t": trial.t, "kind": kind, "data": data}, t_ns)
        level = _LEVELS.get(kind, "warning" if kind == "end" and not data.get("success")
                            else "info")
        self.output.log_event(event_line(kind, data), t_ns, level=level)

    def on_end(self, trial: RunningTrial, result: TrialResult) -> None:
        summary = {k: (json.dumps(json_safe(v)) if not isinstance(v, str) else v)
                   for k, v in result.to_json().items()}
        self.output.write_metadata("result", summary)

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        self.output.close()
