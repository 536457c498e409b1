"""How a task joins both engines' loops: three hooks over its own records (docs/design.md §7).

A task's constants and state are records of its own types (its ``PARAMS`` and ``STATE``); its
tables (a liquid's surface, obstacles, paths) are in a flat ``data`` array. Both engines call
three hooks with them, the task's arithmetic written once:

``task_step(tp, ts, pose, dt, data) -> bool``
    every tick after the arm moved, ``pose`` the controlled object's: what the task owns
    advances; ``True`` ends the trial;
``task_perceive(tp, ts, pose, ring, r)``
    what an operator sees now, into row ``r`` of ``ring`` (observations kept for its delays);
``task_decide(tp, ts, s, ring, r, now, data) -> float``
    the operator's plan on the observation ``ring[r]`` at ``now`` (s): its intent into the
    operator's record ``s`` (:func:`intend`), and how long a move-and-wait operator holds it.

:func:`implement_hooks` names a task's three functions for its state type. Plain Python
calls a hook on Python records by looking it up on the record's type; the batch kernels
compile the call into the task's function, picked by the state row's dtype (an ``overload``
per task).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from phast.arith import NUMBA_OPTIONS, jitable, when_compiling
from phast.arith.records import RecordType


@dataclass(frozen=True)
class TaskHooks:
    """A task's three hooks (see the module docstring)."""

    step: Callable[..., bool]
    perceive: Callable[..., None]
    decide: Callable[..., float]


def task_step(tp: Any, ts: Any, pose: Any, dt: float, data: Any) -> bool:
    """Hook: advance the task by ``dt``; ``True`` ends the trial."""
    return ts.TYPE.hooks.step(tp, ts, pose, dt, data)


def task_perceive(tp: Any, ts: Any, pose: Any, ring: Any, r: int) -> None:
    """Hook: what the operator sees, into ``ring[r]``."""
    ts.TYPE.hooks.perceive(tp, ts, pose, ring, r)


def task_decide(tp: Any, ts: Any, s: Any, ring: Any, r: int, now: float, data: Any) -> float:
    """Hook: the operator's intent into ``s``; returns how long it is held (s)."""
    return ts.TYPE.hooks.decide(tp, ts, s, ring, r, now, data)


def implement_hooks(state: RecordType, step: Callable[..., bool],
                    perceive: Callable[..., None], decide: Callable[..., float]) -> None:
    """Make ``step``, ``perceive`` and ``decide`` (functions marked
    :func:`~phast.arith.jitable`) the hooks of tasks whose state is a ``state`` record."""
    state.hooks = TaskHooks(step, perceive, decide)
    when_compiling(lambda: _overload(state, step, perceive, decide))


def _overload(state: RecordType, step: Callable[..., bool], perceive: Callable[..., None],
              decide: Callable[..., float]) -> None:
    from numba import types
    from numba.extending import overload

    dtype = state.dtype

    def ours(ts: Any) -> bool:
        return isinstance(ts, types.Record) and ts.dtype == dtype

    @overload(task_step, jit_options=NUMBA_OPTIONS)
    def _step(tp, ts, pose, dt, data):  # type: ignore[no-untyped-def]
        if not ours(ts):
            return None
        return lambda tp, ts, pose, dt, data: step(tp, ts, pose, dt, data)

    @overload(task_perceive, jit_options=NUMBA_OPTIONS)
    def _perceive(tp, ts, pose, ring, r):  # type: ignore[no-untyped-def]
        if not ours(ts):
            return None
        return lambda tp, ts, pose, ring, r: perceive(tp, ts, pose, ring, r)

    @overload(task_decide, jit_options=NUMBA_OPTIONS)
    def _decide(tp, ts, s, ring, r, now, data):  # type: ignore[no-untyped-def]
        if not ours(ts):
            return None
        return lambda tp, ts, s, ring, r, now, data: decide(tp, ts, s, ring, r, now, data)


@jitable
def intend(s: Any, v0: float, v1: float, v2: float, w0: float, w1: float, w2: float,
           p0: float, p1: float, p2: float) -> None:
    """The operator's intent into its record ``s``: the linear velocity ``v`` (m/s), the
    angular velocity ``w`` (rad/s, a world-frame rotation vector) and ``push``, how a
    3-axis assisted interface expresses the rotation (rad/s along a horizontal direction:
    pushing towards a target tips towards it; docs/design.md §5)."""
    iv = s.intent_v
    iv[0] = v0
    iv[1] = v1
    iv[2] = v2
    iw = s.intent_w
    iw[0] = w0
    iw[1] = w1
    iw[2] = w2
    ip = s.intent_push
    ip[0] = p0
    ip[1] = p1
    ip[2] = p2
