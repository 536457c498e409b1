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

from phast.kernels.records import Record
from phast.kernels.task import DataBank, implement_hooks
from phast.tasks import pour_compiled
from phast.tasks.pour_choice import PourChoiceTask
from phast.tasks.pour_compiled import PourCompiled, decide, perceive, pour_step

F8 = "f8"
I8 = "i8"
MAX_OTHERS = 7
"""Cups not meant whose volumes a compiled trial counts apart, at most (eight cups in all)."""


def _fields(dtype: np.dtype) -> list[tuple[Any, ...]]:
    return [(name, dtype.fields[name][0]) for name in dtype.names or ()]  # type: ignore[index]


# The cups not meant come first: with pouring's fields at other offsets, numba does not take
# these records for a subtype of pouring's (which would let a function compiled for pouring's
# records accept them).
PARAMS = np.dtype([
    ("n_others", I8), ("other_rim", F8, (MAX_OTHERS, 3)), ("other_r", F8, (MAX_OTHERS,)),
    ("other_h", F8, (MAX_OTHERS,)), ("other_capacity_ml", F8, (MAX_OTHERS,)),
    *_fields(pour_compiled.PARAMS),
], align=True)
"""The ``n_others`` cups not meant: rim centre (world, m), radius and height (m), capacity
(ml); and pouring's constants (:data:`phast.tasks.pour_compiled.PARAMS`)."""

STATE = np.dtype([("other_ml", F8, (MAX_OTHERS,)), *_fields(pour_compiled.STATE)], align=True)
"""What each cup not meant holds (ml); and pouring's state
(:data:`phast.tasks.pour_compiled.STATE`)."""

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

    def unsupported(self, task: PourChoiceTask) -> str | None:  # type: ignore[override]
        liquid = task.liquid
        if liquid.cup is None:
            return "the compiled liquid pours into a cup"
        if len(liquid.others) > MAX_OTHERS:
            return (f"the compiled liquid counts {MAX_OTHERS} cups not meant at most, the "
                    f"scene has {len(liquid.others)}")
        return self._watch_unsupported(task)

    def fill(self, tp: Record, ts: Record, task: PourChoiceTask,  # type: ignore[override]
             plan_settings: Mapping[str, float], bank: DataBank) -> None:
        super().fill(tp, ts, task, plan_settings, bank)
        liquid = task.liquid
        tp["n_others"] = len(liquid.others)
        for i, other in enumerate(liquid.others):
            tp["other_rim"][i] = other.rim_centre
            tp["other_r"][i] = other.radius_m
            tp["other_h"][i] = other.height_m
            tp["other_capacity_ml"][i] = other.capacity_ml
            ts["other_ml"][i] = liquid.other_ml[i]

    def result(self, task: PourChoiceTask, tp: Record, ts: Record,  # type: ignore[override]
               ended: bool, end_s: float) -> tuple[tuple[bool, str] | None, dict[str, Any]]:
        liquid = task.liquid
        liquid.other_ml = [float(ts["other_ml"][i]) for i in range(len(liquid.others))]
        return super().result(task, tp, ts, ended, end_s)


POUR_CHOICE_COMPILED = PourChoiceCompiled()
"""The compiled form of pouring into the cup meant."""
