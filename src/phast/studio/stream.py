"""The run view's stream: an observer turning a trial into websocket messages (docs/design.md §13).

:class:`FrameStream` is attached to a studio run like any observer (docs/design.md §2) and
never changes the trial. It publishes, as JSON text:

``start``
    once, before the first tick: the controller and its nodes (slot, name, kind, phase,
    node type), the phases and their colours, the scene (:func:`~phast.studio.scene_view.
    scene_json`), the task's series and panels with the tree's thresholds per feature, the
    tick rate, the duration and the input interface, and the ``targets`` the readouts give the
    direction and offset to;
``frame``
    every ``stride`` ticks (about ``frame_hz`` a second of trial time): the tick's index
    ``k`` and time ``t`` (s), the active phase (index, ``-1`` none, and name), every node's
    status (:class:`~phast.bt.status.Status` as ints, in the nodes' order), the poses of the
    world's objects (the end effector ``ee`` among them), the arm's chain when the simulation
    has one and the poses of its meshed bodies (``arm_bodies``; the ``start`` message's
    ``arm_meshes`` holds the JACO's meshes, :func:`~phast.studio.scene_view.arm_meshes`),
    the task's markers (a stream of liquid: ``[x, y, z, radius]``), the task's series now and
    its state (``task``: what recordings write on the task's channel, pouring's liquid), the
    filtered input ``u`` and whether it was usable (``ok``; false: the robot held), and
    ``ignored``: the input has been given for :data:`IGNORED_TICKS` ticks or more while the
    controlled object stayed where it was (the active phase turns it into no motion; the
    ``start`` message's ``phase_hints`` say what each phase answers to,
    :mod:`~phast.studio.hints`);
``event``
    every event of the trial (``phase``, ``input_rejected``, ``watchdog_hold``, ...).

Messages are encoded in the trial's thread and handed to ``publish(kind, text)``, which must
not block (the studio passes them to its event loop).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from typing import Any

from phast.colours import phase_colours
from phast.geometry import Vec3
from phast.observers.trace import tree_thresholds
from phast.runtime.observer import Observer, RunningTrial
from phast.studio.hints import phase_hints
from phast.studio.scene_view import arm_meshes, arm_reader, pose_list, scene_json

FRAME_HZ = 30.0
"""Frames a second of trial time the stream aims at (the run view's target is ≥ 20 Hz)."""
IGNORED_TICKS = 10
"""Ticks of input without motion before a frame says the input is ignored."""
INPUT_GIVEN = 0.2
"""The input's norm above which it counts as given (full deflection is 1 per axis)."""
STILL_M = 1e-6
"""A controlled object that moved less than this in a tick (m, and rad of rotation) stayed."""


def _finite(x: float) -> float | None:
    return x if math.isfinite(x) else None


class FrameStream(Observer):
    """Publishes a trial as ``start``, ``frame`` and ``event`` messages (module docstring)."""

    def __init__(self, publish: Callable[[str, str], None], frame_hz: float = FRAME_HZ) -> None:
        self.publish = publish
        self.frame_hz = frame_hz
        self.stride = 1
        self.frames = 0
        self.last_t = 0.0
        """The trial time of the newest frame (s)."""
        self._names: tuple[str, ...] = ()
        self._arm: Callable[[], list[Vec3]] | None = None
        self._arm_bodies: Callable[[], list[list[float]]] | None = None
        self._last_pose: tuple[float, ...] = ()
        self._still = 0

    def on_start(self, trial: RunningTrial) -> None:
        config = trial.config
        self.stride = max(1, round(config.rate_hz / self.frame_hz))
        world = trial.world
        self._names = tuple(world.names())
        self._arm = arm_reader(trial.robot)
        meshes = arm_meshes(trial.robot)
        self._arm_bodies = meshes[1] if meshes is not None else None
        policy = trial.policy
        ids: list[str] = []
        if policy.tree is not None:
            ids.append(policy.tree.root_name or policy.tree.name)
            for phase in policy.tree.phases:
                ids.append("Sequence")
                ids.extend(n.ID for n in (*phase.conditions, *phase.scans))
        nodes = [{"slot": n.slot, "name": n.name, "kind": n.kind, "phase": n.phase,
                  "id": ids[n.slot] if n.slot < len(ids) and n.slot > 0 else ""}
                 for n in policy.nodes]
        colours = phase_colours(policy.phase_names)
        task = trial.task
        views = task.views(trial.scene)
        panels = [_panel(p) for f in views.figures for p in f.panels]
        self.publish("start", json.dumps({
            "type": "start",
            "controller": config.controller.name,
            "interface": config.controller.interface,
            "operator": config.operator_name,
            "sim": config.sim if config.robot is None else trial.robot.name,
            "rate_hz": config.rate_hz,
            "duration_s": config.duration_s if config.duration_s is not None
            else trial.scene.time_limit_s,
            "frame_every": self.stride,
            "nodes": nodes,
            "phases": list(policy.phase_names),
            "phase_colours": [colours[n] for n in policy.phase_names],
            "no_phase_colour": colours[None],
            "scene": scene_json(trial.scene),
            "controlled": world.controlled,
            "targets": _targets(trial.scene),
            "arm": "links" if self._arm is not None else "schematic",
            "arm_meshes": meshes[0] if meshes is not None else None,
            "task": task.NAME,
            "task_channel": task.CHANNEL,
            "series": [{"name": s.name, "label": s.label, "unit": s.unit,
                        "feature": s.feature, "digits": _digits(s.fmt)} for s in task.SERIES],
            "panels": panels,
            "thresholds": {k: [[v, name] for v, name in items]
                           for k, items in tree_thresholds(policy).items()},
            "phase_hints": phase_hints(policy.tree),
            "deadband": trial.inputs.deadband,
            "watchdog_s": trial.inputs.timeout_s,
        }))
        self._frame(trial, -1, [])

    def on_tick(self, trial: RunningTrial) -> None:
        self._watch_input(trial)
        if trial.k % self.stride == 0 and trial.tick is not None:
            self._frame(trial, trial.tick.active, trial.tick.statuses)

    def on_event(self, trial: RunningTrial, kind: str, data: dict[str, Any]) -> None:
        self.publish("event", json.dumps({"type": "event", "kind": kind, "t": trial.t, "data": data},
                                default=str))

    def on_end(self, trial: RunningTrial, result: Any) -> None:
        if trial.tick is not None:
            self._frame(trial, trial.tick.active, trial.tick.statuses)

    def _watch_input(self, trial: RunningTrial) -> None:
        """Count the ticks in a row with input given and the controlled object still."""
        pose = trial.world.get(trial.world.controlled).pose
        now = (*pose.position, *pose.quat)
        last, self._last_pose = self._last_pose, now
        u = trial.u
        given = trial.ok and math.sqrt(sum(float(c) * c for c in u)) > INPUT_GIVEN
        if not given or not last:
            self._still = 0
            return
        moved = max(abs(a - b) for a, b in zip(now, last, strict=True))
        self._still = self._still + 1 if moved < STILL_M else 0

    def _frame(self, trial: RunningTrial, active: int, statuses: list[int]) -> None:
        world = trial.world
        poses = {name: pose_list(world.get(name).pose) for name in self._names}
        markers = [[c[0], c[1], c[2], r] for c, r, _ in trial.task.markers()]
        names = trial.policy.phase_names
        self.frames += 1
        self.last_t = trial.t
        self.publish("frame", json.dumps({
            "type": "frame",
            "k": trial.k,
            "t": trial.t,
            "active": active,
            "phase": names[active] if 0 <= active < len(names) else None,
            "status": list(statuses),
            "poses": poses,
            "arm": self._arm() if self._arm is not None else None,
            "arm_bodies": self._arm_bodies() if self._arm_bodies is not None else None,
            "markers": markers,
            "sample": [_finite(float(v)) for v in trial.task.sample()],
            "task": trial.task.channel_state(),
            "u": [_finite(float(v)) for v in trial.u],
            "ok": trial.ok,
            "ignored": self._still >= IGNORED_TICKS,
        }, default=float))


def _targets(scene: Any) -> list[str]:
    """What the readouts give the direction and offset to: the scene's goals, else the first
    object that is not held."""
    if scene.goals:
        return list(scene.goals)
    others = [o.name for o in scene.objects if o.name != scene.grasped]
    return others[:1]


def _digits(fmt: str) -> int:
    """The decimals a series' format shows (``".2f"`` → 2), 3 when it does not say."""
    digits = fmt.lstrip(".").rstrip("f")
    return int(digits) if digits.isdigit() else 3


def _panel(panel: Any) -> dict[str, Any]:
    return {"ylabel": panel.ylabel, "feature": panel.feature, "feature_unit": panel.feature_unit,
            "lines": [{"series": ln.series, "label": ln.label, "colour": ln.colour,
                       "scale": ln.scale} for ln in panel.lines],
            "references": [{"value": r.value, "label": r.label, "colour": r.colour}
                           for r in panel.references]}
