"""One arithmetic, two callers: every component's maths, written once (docs/design.md §17).

The liquid, the kinematic arm, the input and safety stages, the palette's Conditions and
SCANs, the goal belief, the simulated operator, each task's step, perception and plan and the
baselines' policies are scalar functions over named records (:mod:`phast.arith.records`) and
tuples of floats (poses are ``((x, y, z), (w, x, y, z))``, :mod:`phast.geometry`). Two
engines call them:

* the **reference engine** (:mod:`phast.runtime`): plain Python calls them on the Python
  records its components own (:class:`~phast.sim.liquid.LiquidModel`,
  :class:`~phast.sim.kinematic.KinematicRobot`, the stages, the nodes' closures, ...), one
  trial at a time, with observers watching;
* the **batch engine** (:mod:`phast.kernels`): numba compiles the same functions into loops
  over many trials' rows of structured arrays.

What differs between the two is orchestration only. A function here is marked
:func:`jitable`: Python calls it as it is written, and the kernels compile it
(``numba.extending.register_jitable``) when they load. The rules that keep the two callers
equal to the bit: IEEE operations in the written order (no ``math.hypot``, no ``x ** 2``:
``math.sqrt(x * x + y * y)`` and ``x * x``), the C library's functions only (``sqrt``,
``sin``, ``acos``, ``atan2``, ``exp``), no ``min``/``max`` on values that may be NaN, flags
stored as ``1``/``0``, and a record's fields read and written by name only.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

F = TypeVar("F", bound=Callable[..., object])

_MARKED: list[Callable[..., object]] = []
_COMPILING: list[bool] = []
_ON_COMPILE: list[Callable[[], None]] = []


def jitable(fn: F) -> F:
    """Mark ``fn`` as arithmetic both engines call; returned unchanged.

    Importing numba costs a third of a second, which a command that never runs the batch
    engine should not pay; so the mark is registered with numba (``register_jitable``) only
    when the kernels load (:func:`register_marked`), or at once once they have.
    """
    _MARKED.append(fn)
    if _COMPILING:
        _register(fn)
    return fn


def _register(fn: Callable[..., object]) -> None:
    from numba.extending import register_jitable

    register_jitable(fn)


def when_compiling(register: Callable[[], None]) -> None:
    """Run ``register`` (which may import numba: an ``overload`` of a hook, a compiled form
    of a C call) when the kernels load, or at once if they have."""
    if _COMPILING:
        register()
    else:
        _ON_COMPILE.append(register)


def register_marked() -> None:
    """Register every function marked :func:`jitable` so far, and every later one as it is
    marked, and run what :func:`when_compiling` was given (called once, by
    :mod:`phast.kernels`)."""
    if _COMPILING:
        return
    for fn in _MARKED:
        _register(fn)
    _COMPILING.append(True)
    for register in _ON_COMPILE:
        register()


def marked() -> tuple[Callable[..., object], ...]:
    """The functions marked :func:`jitable` (for the architecture test and the cache key)."""
    return tuple(_MARKED)
