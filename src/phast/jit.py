"""Marking arithmetic both engines call, without importing numba (docs/design.md §17).

:func:`jitable` marks a function: Python calls it as it is written; the batch kernels compile
it (``numba.extending.register_jitable``) when they load (:func:`register_marked`).
:func:`when_compiling` defers what needs numba (an ``overload`` of a hook, the compiled form
of a C call) to the same moment. The arithmetic itself is :mod:`phast.arith`'s and
:mod:`phast.geometry`'s.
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
