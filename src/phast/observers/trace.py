"""The per-tick record of a trial: :class:`Trace`, filled by :class:`TraceObserver`.

A trace is what reports and the evaluation's figures are drawn from: time, the active phase,
the controlled object's position, the filtered input, the input source's mode switches, and
the task's series (:attr:`~phast.tasks.base.Task.SERIES`, e.g. distance, tilt, poured) — one
sample before the first tick, then one every ``every`` ticks, and one at the end.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from phast.geometry import Vec3
from phast.palette.base import ThresholdCondition
from phast.runtime.observer import Observer, RunningTrial
from phast.tasks.base import Series

if TYPE_CHECKING:
    from phast.controller import Policy
    from phast.runtime.result import TrialResult


@dataclass
class Trace:
    """Per-tick samples of a trial (SI units: s, m; the task's series in their units).

    ``phase`` holds the active phase index (-1: none, the robot held); ``values`` one tuple of
    the task's series per sample; ``thresholds`` the tree's condition thresholds per feature
    (``{"distance": [(0.3, "near_cup"), ...]}``), for marking on plots.
    """

    controller: str = ""
    operator: str = ""
    controlled: str = ""
    phase_names: list[str] = field(default_factory=list)
    series: tuple[Series, ...] = ()
    thresholds: dict[str, list[tuple[float, str]]] = field(default_factory=dict)
    t: list[float] = field(default_factory=list)
    phase: list[int] = field(default_factory=list)
    position: list[Vec3] = field(default_factory=list)
    u: list[tuple[float, ...]] = field(default_factory=list)
    switches: list[int] = field(default_factory=list)
    values: list[tuple[float, ...]] = field(default_factory=list)
    events: list[tuple[float, str, dict[str, Any]]] = field(default_factory=list)

    def column(self, name: str) -> list[float]:
        """The samples of the task's series ``name``."""
        for i, s in enumerate(self.series):
            if s.name == name:
                return [v[i] for v in self.values]
        raise KeyError(f"the trace has no series {name!r} "
                       f"(series: {', '.join(s.name for s in self.series)})")

    def arrays(self) -> dict[str, np.ndarray]:
        """The samples as arrays, the task's series by name. The sample taken before the
        first tick belongs to no tick: it gets the first tick's phase."""
        phase = np.asarray(self.phase, dtype=int)
        if len(phase) > 1 and phase[0] == -1:
            phase[0] = phase[1]
        out = {
            "t": np.asarray(self.t), "position": np.asarray(self.position).reshape(-1, 3),
            "phase": phase, "switches": np.asarray(self.switches, dtype=int),
        }
        values = np.asarray(self.values, dtype=float).reshape(-1, len(self.series))
        for i, s in enumerate(self.series):
            out[s.name] = values[:, i]
        return out

    def phase_label(self, index: int) -> str:
        return self.phase_names[index] if 0 <= index < len(self.phase_names) else "none (hold)"

    def first_entries(self) -> list[tuple[float, int]]:
        """(time, phase index) of the first tick in each phase, in time order."""
        seen: dict[int, float] = {}
        for t, p in zip(self.t, self.phase, strict=True):
            if p not in seen:
                seen[p] = t
        return sorted(((t, p) for p, t in seen.items()), key=lambda x: x[0])


def tree_thresholds(policy: Policy) -> dict[str, list[tuple[float, str]]]:
    """The thresholds of a tree's threshold conditions per feature, each value once."""
    out: dict[str, list[tuple[float, str]]] = {}
    for phase in policy.tree.phases if policy.tree is not None else []:
        for cond in phase.conditions:
            if isinstance(cond, ThresholdCondition):
                entries = out.setdefault(cond.FEATURE, [])
                if all(abs(v - cond.value) > 1e-12 for v, _ in entries):
                    entries.append((cond.value, cond.name))
    return out


class TraceObserver(Observer):
    """Records a :class:`Trace` every ``every`` ticks (1: every tick)."""

    def __init__(self, every: int = 1) -> None:
        self.every = max(1, every)
        self.trace = Trace()
        self.result: TrialResult | None = None

    def on_start(self, trial: RunningTrial) -> None:
        tr = self.trace
        tr.controller = trial.config.controller.name
        tr.operator = trial.config.operator_name
        tr.controlled = trial.world.controlled
        tr.phase_names = list(trial.policy.phase_names)
        tr.series = trial.task.SERIES
        tr.thresholds = tree_thresholds(trial.policy)
        self._controlled = trial.world.get(trial.world.controlled)
        self._sample(trial, -1)

    def _sample(self, trial: RunningTrial, phase: int) -> None:
        tr = self.trace
        tr.t.append(trial.t)
        tr.phase.append(phase)
        tr.position.append(self._controlled.pose.position)
        tr.u.append(tuple(trial.u))
        tr.switches.append(int(trial.source.mode_switches))
        tr.values.append(trial.task.sample())

    def on_tick(self, trial: RunningTrial) -> None:
        if trial.k % self.every == 0 and trial.tick is not None:
            self._sample(trial, trial.tick.active)

    def on_event(self, trial: RunningTrial, kind: str, data: dict[str, Any]) -> None:
        self.trace.events.append((trial.t, kind, dict(data)))

    def on_end(self, trial: RunningTrial, result: TrialResult) -> None:
        self.result = result
        if trial.tick is not None and (not self.trace.t or self.trace.t[-1] != trial.t):
            self._sample(trial, trial.tick.active)
