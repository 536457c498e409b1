"""How a task joins the compiled loop: four hooks and a compiled form.

The loop (:mod:`phast.kernels.loop`) knows no task. It calls three hooks, each with the
task's constants ``tp`` and state ``ts`` (rows of the task's own record types), the trial's
objects ``obj`` (``c`` the controlled one) and ``data``, a flat array of the task's tables:

``task_step(tp, ts, obj, c, dt, data) -> bool``
    every tick after the arm moved; ``True`` ends the trial
    (:meth:`Task.step <phast.tasks.base.Task.step>`);
``task_perceive(tp, ts, obj, c, ring, r)``
    what the operator sees now, into row ``r`` of ``ring``
    (:meth:`Task.perceive <phast.tasks.base.Task.perceive>`);
``task_decide(tp, ts, s, ring, r, now, data) -> float``
    the operator's plan on the observation ``ring[r]`` at time ``now``: writes the intent
    into the trial's state ``s`` (``i_v``, ``i_tilt``, ``i_lean``, ``i_toward``) and returns
    how long a move-and-wait operator holds it (``OperatorPlan.decide``).

A task's compiled form (:class:`CompiledTask`) implements the hooks for its state record type
(:func:`implement_hooks`: :func:`numba.extending.overload` on that type), and fills the
records from the reference task object of the trial after its
:meth:`~phast.tasks.base.Task.start`. Numba picks the implementation by the record type when
it compiles the loop.
"""

from __future__ import annotations

from collections.abc import Hashable, Mapping
from typing import Any, Protocol

import numpy as np
from numba import types
from numba.extending import overload

from phast.kernels.records import Record


def task_step(tp: Record, ts: Record, obj: np.ndarray, c: int, dt: float,
              data: np.ndarray) -> bool:
    """Hook: advance the task by ``dt``; ``True`` ends the trial (implemented per task)."""
    raise NotImplementedError


def task_perceive(tp: Record, ts: Record, obj: np.ndarray, c: int, ring: np.ndarray,
                  r: int) -> None:
    """Hook: what the operator sees, into ``ring[r]`` (implemented per task)."""
    raise NotImplementedError


def task_decide(tp: Record, ts: Record, s: Record, ring: np.ndarray, r: int, now: float,
                data: np.ndarray) -> float:
    """Hook: the operator's intent into ``s``; returns the hold time (implemented per task)."""
    raise NotImplementedError


def implement_hooks(state: np.dtype, step: Any, perceive: Any, decide: Any) -> None:
    """Make the jitable ``step``, ``perceive`` and ``decide`` the hooks of tasks whose state
    record has the dtype ``state`` (numba picks them by the record type)."""

    def ours(ts: Any) -> bool:
        return isinstance(ts, types.Record) and ts.dtype == state

    @overload(task_step)
    def _step(tp, ts, obj, c, dt, data):  # type: ignore[no-untyped-def]
        if not ours(ts):
            return None
        return lambda tp, ts, obj, c, dt, data: step(tp, ts, obj, c, dt, data)

    @overload(task_perceive)
    def _perceive(tp, ts, obj, c, ring, r):  # type: ignore[no-untyped-def]
        if not ours(ts):
            return None
        return lambda tp, ts, obj, c, ring, r: perceive(tp, ts, obj, c, ring, r)

    @overload(task_decide)
    def _decide(tp, ts, s, ring, r, now, data):  # type: ignore[no-untyped-def]
        if not ours(ts):
            return None
        return lambda tp, ts, s, ring, r, now, data: decide(tp, ts, s, ring, r, now, data)


class DataBank:
    """The flat ``data`` array of a batch: each distinct table once, found by its offset."""

    def __init__(self) -> None:
        self._offsets: dict[Hashable, int] = {}
        self._parts: list[np.ndarray] = []
        self._size = 0

    def offset(self, key: Hashable, make: Any) -> int:
        """The offset of table ``key`` (``make()`` builds it, as a float array, the first
        time)."""
        if key not in self._offsets:
            part = np.ascontiguousarray(make(), dtype=float).ravel()
            self._offsets[key] = self._size
            self._parts.append(part)
            self._size += part.size
        return self._offsets[key]

    def array(self) -> np.ndarray:
        return np.concatenate(self._parts) if self._parts else np.zeros(1)


class CompiledTask(Protocol):
    """A task's compiled form (registered in :data:`phast.tasks.registry.COMPILED_TASKS`).

    ``TASK`` is the task class it compiles; ``SEEDED_START`` whether its ``start(seed)`` draws
    from the trial's seed (then every trial gets a task object of its own, else trials of one
    scene share one); ``PARAMS`` and ``STATE`` are the dtypes of its per-trial records,
    ``OBS_FIELDS`` the width of an observation. The reference task object of the trial is
    made as for a trial of the reference engine, so both engines start from the same numbers.
    """

    TASK: type
    SEEDED_START: bool
    PARAMS: np.dtype
    STATE: np.dtype
    OBS_FIELDS: int

    def unsupported(self, task: Any) -> str | None:
        """Why this trial's task object (its scene) is beyond the compiled form, or ``None``."""
        ...

    def fill(self, tp: Record, ts: Record, task: Any, plan_settings: Mapping[str, float],
             bank: DataBank) -> None:
        """Write a trial's constants ``tp`` and start state ``ts`` from its task object (the
        operator's plan with ``plan_settings``); tables go into ``bank``."""
        ...

    def result(self, task: Any, tp: Record, ts: Record, ended: bool,
               end_s: float) -> tuple[tuple[bool, str] | None, dict[str, Any]]:
        """The outcome (``(success, reason)`` when the task ended the trial at ``end_s``,
        else ``None``) and the task's metrics, as the reference task reports them."""
        ...
