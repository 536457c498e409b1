"""Pouring into the cup meant, compiled: :mod:`phast.tasks.pour_choice` for the batch kernels
(docs/design.md §17).

The task is pouring's with more cups, so its compiled form is pouring's
(:mod:`phast.tasks.pour_compiled`) on records that add the other cups:

* the liquid counts what lands in each cup not meant apart, what overflows it spilled
  (``LiquidModel.others``; :func:`phast.kernels.liquid.into_other_cup`, up to
  :data:`MAX_OTHERS` cups);
* the trial is over also when another cup holds the target (``PourChoiceTask.step``);
* the operator's plan is pouring's aimed at the cup meant; the cups not meant are among the
  obstacles it sees and the ones the bottle may hit.

The cup meant is the reference task object's after its ``start(seed)`` (the scene's
``meant_goal``, else drawn from the trial's seed): every trial gets a task object of its own
(:attr:`PourChoiceCompiled.SEEDED_START`), which fills the records and, handed the end state,
reports the outcome and the metrics (``wrong_cup_ml``, ``goal_index``, ``right_cup``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numba.extending import register_jitable

from phast.arith.liquid import MAX_OTHER_CUPS
from phast.arith.records import I8, field, merged
from phast.kernels.records import Record
from phast.kernels.task import DataBank, implement_hooks
from phast.tasks import pour_compiled
from phast.tasks.pour_choice import PourChoiceTask
from phast.tasks.pour_compiled import PourCompiled, decide, perceive, pour_step

MAX_OTHERS = MAX_OTHER_CUPS
"""Cups not meant whose volumes a compiled trial counts apart, at most."""

PARAMS = pour_compiled.PARAMS
"""Pouring's constants (:data:`phast.tasks.pour_compiled.PARAMS`): the liquid's hold the cups
not meant."""

# The cup meant first: a field of its own makes these records a type apart from pouring's,
# so that numba picks this task's hooks for them.
STATE = merged("PourChoiceState", [field("goal_index", I8)], pour_compiled.STATE_TYPE).dtype
"""The index of the cup meant; and pouring's state (:data:`phast.tasks.pour_compiled.STATE`)."""

OBS_FIELDS = pour_compiled.OBS_FIELDS


@register_jitable
def choice_step(tp: Record, ts: Record, obj: np.ndarray, c: int, dt: float,
                data: np.ndarray) -> bool:
    """Pouring's step; over also when a cup not meant holds the target
    (``PourChoiceTask.step``)."""
    over = pour_step(tp, ts, obj, c, dt, data)
    n = tp.n_others
    if n == 0:
        return over
    most = ts.other_ml[0]
    for i in range(1, n):
        if ts.other_ml[i] > most:
            most = ts.other_ml[i]
    return over or most >= tp.target_ml


implement_hooks(STATE, choice_step, perceive, decide)


class PourChoiceCompiled(PourCompiled):
    """The :class:`~phast.kernels.task.CompiledTask` of pouring into the cup meant."""

    TASK = PourChoiceTask
    SEEDED_START = True  # PourChoiceTask.start draws the cup meant from the seed
    PARAMS = PARAMS
    STATE = STATE
    OBS_FIELDS = OBS_FIELDS

    def fill(self, tp: Record, ts: Record, task: PourChoiceTask,  # type: ignore[override]
             plan_settings: Mapping[str, float], bank: DataBank) -> None:
        super().fill(tp, ts, task, plan_settings, bank)
        ts["goal_index"] = task.goal_index

    def result(self, task: PourChoiceTask, tp: Record, ts: Record,  # type: ignore[override]
               ended: bool, end_s: float) -> tuple[tuple[bool, str] | None, dict[str, Any]]:
        return super().result(task, tp, ts, ended, end_s)


POUR_CHOICE_COMPILED = PourChoiceCompiled()
"""The compiled form of pouring into the cup meant."""
