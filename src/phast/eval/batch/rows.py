"""A finished batch trial as the reference engine reports it: a
:class:`~phast.runtime.result.TrialResult` (rounded as ``run_trial`` rounds; the task's
outcome and metrics from the task itself) and its ``trials.csv`` row
(:func:`phast.eval.trials.result_row`)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from phast.eval.batch.program import Program
from phast.eval.trials import BATCH, TrialSpec, result_row
from phast.kernels.records import ENDED_BY_TASK, Record
from phast.runtime.result import TrialResult
from phast.tasks.base import Task

NO_TICK_TIMES = {"median": 0.0, "p99": 0.0, "max": 0.0}
"""``tick_us`` of a trial whose ticks were not timed (``run_trial`` with ``time_ticks``
off, as in a sweep)."""


def trial_result(spec: TrialSpec, program: Program, task: type[Task], s: Record,
                 phase_time: np.ndarray, dt: float, limit_is_duration: bool,
                 outcome: tuple[bool, str] | None, metrics: Mapping[str, Any]) -> TrialResult:
    """The result of a trial the kernels ran to its end (generic state ``s``; the task's
    ``outcome`` when it ended the trial, and its ``metrics``)."""
    ticks = int(s["k"])
    phase_s = {name: round(float(phase_time[i + 1]), 6)
               for i, name in enumerate(program.phase_names)}
    phase_s["none"] = round(float(phase_time[0]), 6)
    if int(s["reason"]) == ENDED_BY_TASK and outcome is not None:
        success, reason = outcome
    else:
        success = False
        reason = "time limit" if limit_is_duration else "duration over"
    return TrialResult(
        controller=program.name,
        operator=spec.preset.name if spec.preset is not None else spec.operator,
        seed=spec.seed,
        sim=spec.sim,
        rate_hz=spec.rate_hz,
        task=task.NAME,
        success=success,
        reason=reason,
        time_s=round(ticks * dt, 6),
        ticks=ticks,
        phase_time_s=phase_s,
        no_phase_s=phase_s["none"],
        rejected_inputs=int(s["rejected"]),
        stale_ticks=int(s["stale_ticks"]),
        held_ticks=int(s["held"]),
        limited_commands=int(s["limited"]),
        rejected_commands=int(s["rejected_commands"]),
        mode_switches=int(s["mode_switches"]),
        phase_transitions=int(s["phase_transitions"]),
        path_m=round(float(s["path_m"]), 4),
        input_effort=round(float(s["effort"]), 4),
        tick_us=dict(NO_TICK_TIMES),
        metrics=dict(metrics),
        outcome_metrics=tuple(m.name for m in task.METRICS if m.place == "outcome"),
        counts={"input": operator_counts(s)},
    )


def operator_counts(s: Record) -> dict[str, float | int]:
    """What the operator logged (``SimulatedOperator.counts``): the effort it meant (full
    deflection × s), the time its mode switches took (s), its unmeant and the system's
    switches."""
    return {"intent_effort": round(float(s["intent_effort"]), 4),
            "mode_switch_s": round(float(s["switch_s"]), 4),
            "spurious_switches": int(s["spurious_switches"]),
            "auto_switches": int(s["auto_switches"])}


def batch_row(spec: TrialSpec, result: TrialResult) -> dict[str, Any]:
    """The ``trials.csv`` row of a batch trial."""
    return result_row(spec, result, BATCH)
