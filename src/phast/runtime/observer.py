"""Observers: what watches a trial — recorders, traces, live views, monitors, streams.

An :class:`Observer` is attached to a trial (``run_trial(config, observers=[...])``) and called
at its start, after every tick, on every event, at its end, and — whatever happened — closed.
Observers only read: they see the trial through :class:`RunningTrial` and never change it.
Nothing is called when no observer is attached, so the loop costs nothing for them then.

Events (``on_event(trial, kind, data)``): ``phase`` (``{"phase": name or None}``, when the
active phase changes), ``input_rejected`` (``{"count", "total"}``), ``watchdog_hold`` and
``watchdog_clear``, ``mode_switch`` (``{"total"}``) and ``end`` (``{"reason", "success"}``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from phast.geometry import Pose
from phast.inputs.base import InputSource, Sample
from phast.tree import Tick

if TYPE_CHECKING:
    from phast.controller import Policy
    from phast.robots.base import Simulation
    from phast.runtime.config import TrialConfig
    from phast.runtime.input_stage import InputStage
    from phast.runtime.result import TrialResult
    from phast.runtime.safety import SafetyStage
    from phast.scene.model import Scene
    from phast.tasks.base import Task
    from phast.world import World


class RunningTrial:
    """What observers see of a trial in progress.

    The parts: ``config``, ``scene``, ``world``, ``task``, ``policy`` (the bound controller),
    ``robot``, ``source``, ``inputs`` and ``safety`` (the stages). The per-tick fields describe
    the tick just done: ``k`` its index, ``t`` the time at its end (s), ``samples`` the input
    that arrived, ``u`` and ``ok`` the input stage's output, ``tick`` the controller's
    :class:`~phast.tree.Tick`, ``command`` the pose sent to the robot after the safety stage;
    ``world`` and ``task`` are already advanced.
    """

    def __init__(self, config: TrialConfig, scene: Scene, world: World, task: Task,
                 policy: Policy, robot: Simulation, source: InputSource, inputs: InputStage,
                 safety: SafetyStage) -> None:
        self.config = config
        self.scene = scene
        self.world = world
        self.task = task
        self.policy = policy
        self.robot = robot
        self.source = source
        self.inputs = inputs
        self.safety = safety
        self.k = 0
        self.t = 0.0
        self.samples: Sequence[Sample] = ()
        self.u: tuple[float, ...] = (0.0, 0.0, 0.0)
        self.ok = False
        self.tick: Tick | None = None
        self.command: Pose | None = None


class Observer:
    """Sees a trial; subclasses override what they need (every method does nothing here)."""

    def on_start(self, trial: RunningTrial) -> None:
        """The parts are ready, before the first tick."""

    def on_tick(self, trial: RunningTrial) -> None:
        """After every tick."""

    def on_event(self, trial: RunningTrial, kind: str, data: dict[str, Any]) -> None:
        """Something happened in the tick just done (see the module docstring)."""

    def on_end(self, trial: RunningTrial, result: TrialResult) -> None:
        """The trial is over; ``result`` is what :func:`~phast.runtime.trial.run_trial`
        returns."""

    def close(self) -> None:
        """Release what the observer holds (files, displays); called even after an error."""
