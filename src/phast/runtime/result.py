"""The outcome of a trial: :class:`TrialResult` (``phast run --json`` prints its
:meth:`~TrialResult.to_json`)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable


@runtime_checkable
class Counting(Protocol):
    """A part of a trial (its robot, its input source) that counts what went wrong on its link:
    samples rejected by reason, connections lost and regained. The counts go into the result
    (``counts`` in ``phast run --json``, keyed ``robot`` and ``input``)."""

    def counts(self) -> Mapping[str, Any]:
        """Names → counts (and a few words: the last rejection's reason), JSON-ready."""


@dataclass(frozen=True)
class TrialResult:
    """The outcome and metrics of a trial.

    Times are seconds. ``metrics`` are the task's (e.g. ``poured_ml``; see the task's
    ``METRICS``); the rest is the loop's: ``path_m`` the controlled object's path length,
    ``input_effort`` the integral of the filtered input's magnitude (full deflection × s),
    ``phase_time_s`` seconds per phase name plus ``none`` (no phase active, the robot held),
    the input stage's ``rejected_inputs``, ``stale_ticks`` and ``source_holds`` (samples by
    which the source itself said hold, :data:`~phast.inputs.base.HOLD`), ``held_ticks``
    (ticks in which the robot was held for want of valid input), the safety stage's ``limited_commands`` and
    ``rejected_commands``, the input source's ``mode_switches``, the loop step's cost
    ``tick_us`` and, in real time, ``missed_deadlines`` and ``lateness_us``.
    """

    controller: str
    operator: str
    seed: int
    sim: str
    rate_hz: float
    task: str
    success: bool
    reason: str
    time_s: float
    ticks: int
    phase_time_s: dict[str, float]
    no_phase_s: float
    rejected_inputs: int
    stale_ticks: int
    held_ticks: int
    limited_commands: int
    rejected_commands: int
    mode_switches: int
    path_m: float
    input_effort: float
    tick_us: dict[str, float]
    metrics: Mapping[str, Any] = field(default_factory=dict)
    outcome_metrics: tuple[str, ...] = ()
    realtime: bool = False
    missed_deadlines: int = 0
    lateness_us: dict[str, float] = field(default_factory=dict)
    wall_s: float = 0.0
    source_holds: int = 0
    counts: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)

    def __getitem__(self, name: str) -> Any:
        """A task metric by name (``result["poured_ml"]``)."""
        return self.metrics[name]

    def to_json(self) -> dict[str, Any]:
        """One flat object: the trial, the task's outcome metrics, the loop's metrics, the
        task's other metrics, the timing."""
        outcome = {k: self.metrics[k] for k in self.outcome_metrics}
        detail = {k: v for k, v in self.metrics.items() if k not in outcome}
        return {
            "controller": self.controller, "operator": self.operator, "seed": self.seed,
            "sim": self.sim, "rate_hz": self.rate_hz, "task": self.task,
            "success": self.success, "reason": self.reason, "time_s": self.time_s,
            **outcome,
            "ticks": self.ticks, "phase_time_s": dict(self.phase_time_s),
            "no_phase_s": self.no_phase_s, "rejected_inputs": self.rejected_inputs,
            "stale_ticks": self.stale_ticks, "source_holds": self.source_holds,
            "held_ticks": self.held_ticks,
            "limited_commands": self.limited_commands,
            "rejected_commands": self.rejected_commands, "mode_switches": self.mode_switches,
            "path_m": self.path_m, "input_effort": self.input_effort,
            **detail,
            "tick_us": dict(self.tick_us), "realtime": self.realtime,
            "missed_deadlines": self.missed_deadlines, "lateness_us": dict(self.lateness_us),
            "wall_s": self.wall_s,
            **({"counts": {k: dict(v) for k, v in self.counts.items()}} if self.counts else {}),
        }
