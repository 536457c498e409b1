"""A finished batch trial as the reference engine reports it: a
:class:`~phast.runtime.trial.TrialResult` (rounded as ``run_trial`` rounds) and its
``trials.csv`` row (:func:`phast.eval.trials.result_row`)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from phast.eval.batch.layout import REASONS, TARGET_REACHED, Record
from phast.eval.batch.program import Program
from phast.eval.trials import TrialSpec, result_row
from phast.runtime.trial import TrialResult


def trial_result(spec: TrialSpec, program: Program, s: Record, phase_time: np.ndarray,
                 dt: float, target_ml: float) -> TrialResult:
    """The result of a trial the kernels ran to its end (state ``s``)."""
    ticks = int(s["k"])
    time_s = ticks * dt
    phase_s = {name: round(float(phase_time[i + 1]), 6)
               for i, name in enumerate(program.phase_names)}
    phase_s["none"] = round(float(phase_time[0]), 6)
    min_clear = float(s["min_clear_m"])
    return TrialResult(
        controller=program.name,
        operator=spec.operator,
        seed=spec.seed,
        sim=spec.sim,
        rate_hz=spec.rate_hz,
        success=int(s["reason"]) == TARGET_REACHED,
        reason=REASONS[int(s["reason"])],
        time_s=round(time_s, 6),
        poured_ml=round(float(s["poured_ml"]), 3),
        spilled_ml=round(float(s["spilled_ml"]), 3),
        left_bottle_ml=round(float(s["left_ml"]), 3),
        target_ml=target_ml,
        ticks=ticks,
        phase_time_s=phase_s,
        no_phase_s=phase_s["none"],
        rejected_inputs=int(s["rejected"]),
        stale_ticks=int(s["stale_ticks"]),
        held_ticks=int(s["held"]),
        limited_commands=int(s["limited"]),
        rejected_commands=int(s["rejected_commands"]),
        mode_switches=int(s["mode_switches"]),
        path_m=round(float(s["path_m"]), 4),
        input_effort=round(float(s["effort"]), 4),
        max_tilt_deg=round(float(s["max_tilt_deg"]), 3),
        distance_at_max_tilt_m=round(float(s["dist_at_max_m"]), 4),
        max_tilt_far_deg=round(float(s["max_tilt_far_deg"]), 3),
        min_rim_clearance_m=None if min_clear == math.inf else round(min_clear, 4),
        tick_us={"median": 0.0, "p99": 0.0, "max": 0.0},
    )


def batch_row(spec: TrialSpec, result: TrialResult) -> dict[str, Any]:
    """The ``trials.csv`` row of a batch trial."""
    return result_row(spec, result)
