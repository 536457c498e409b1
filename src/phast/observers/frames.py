"""Rendered frames of a trial, for reports: :class:`FrameObserver`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from phast.robots.base import Renderable
from phast.runtime.observer import Observer, RunningTrial

if TYPE_CHECKING:
    from phast.runtime.result import TrialResult


@dataclass(frozen=True)
class Frame:
    """One rendered frame: when (s), what it shows in words, the RGB array."""

    t: float
    label: str
    rgb: np.ndarray


class FrameObserver(Observer):
    """Renders the simulation at the start, when a phase is entered for the first time, when
    the task's :meth:`~phast.tasks.base.Task.moment` first shows something, and at the end.

    Works with robots that are :class:`~phast.robots.Renderable` (the MuJoCo robot); with
    others it records nothing. The task's markers (a stream of liquid) are drawn in. At most
    ``max_frames`` frames, each costing one offscreen render (about a tenth of a second on a
    CPU).
    """

    def __init__(self, width: int = 640, height: int = 480, max_frames: int = 6) -> None:
        self.width = width
        self.height = height
        self.max_frames = max_frames
        self.frames: list[Frame] = []
        self.error: str | None = None
        self._seen: set[int] = set()
        self._moments: set[str] = set()
        self._names: list[str] = []

    def _grab(self, trial: RunningTrial, label: str) -> None:
        robot = trial.robot
        if not isinstance(robot, Renderable) or self.error is not None \
                or len(self.frames) >= self.max_frames:
            return
        try:
            rgb = robot.render(self.width, self.height, markers=trial.task.markers())
        except Exception as exc:  # a renderer that cannot start must not end the trial
            self.error = f"{type(exc).__name__}: {exc}"
            return
        self.frames.append(Frame(trial.t, label, np.asarray(rgb)))

    def on_start(self, trial: RunningTrial) -> None:
        self._names = list(trial.policy.phase_names)
        self._grab(trial, "start")

    def on_tick(self, trial: RunningTrial) -> None:
        tick = trial.tick
        if tick is None:
            return
        moment = trial.task.moment()
        if moment is not None and moment not in self._moments \
                and len(self.frames) < self.max_frames - 1:
            self._moments.add(moment)
            self._grab(trial, moment)
            return
        if tick.active in self._seen:
            return
        self._seen.add(tick.active)
        if trial.k == 0:  # the start frame already shows the first phase's state
            return
        if len(self.frames) < self.max_frames - 1:  # keep one for the end
            name = self._names[tick.active] if tick.active >= 0 else "no phase (hold)"
            self._grab(trial, f"enters {name}")

    def on_end(self, trial: RunningTrial, result: TrialResult) -> None:
        self._grab(trial, f"end: {result.reason}")
