"""Marking arithmetic both engines call, without importing numba (docs/design.md §17).

:func:`jitable` marks a function: Python calls it as it is written; the batch kernels compile
it (``numba.extending.register_jitable``) when they load (:func:`register_marked`).
:func:`when_compiling` defers what needs numba (an ``overload`` of a hook, the compiled form
of a C call) to the same moment. The arithmetic itself is :mod:`phast.arith`'s and
:mod:`phast.geometry`'s.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar, overload

F = TypeVar("F", bound=Callable[..., object])

_MARKED: list[Callable[..., object]] = []
_COMPILING: list[bool] = []
_ON_COMPILE: list[Callable[[], None]] = []


_INLINE: set[Callable[..., object]] = set()

NUMBA_OPTIONS: Any = {"_nrt": False}
"""The numba options of everything the kernels compile: no reference counts (the kernels
and the arithmetic allocate nothing; :mod:`phast.kernels.compiled`)."""


@overload
def jitable(fn: F, /) -> F: ...


@overload
def jitable(*, inline: bool) -> Callable[[F], F]: ...


def jitable(fn: F | None = None, /, *, inline: bool = False) -> F | Callable[[F], F]:
    """Mark ``fn`` as arithmetic both engines call; returned unchanged. ``inline`` (as
    ``@jitable(inline=True)``): the kernels inline it into its callers (a small function
    called every tick with arrays, whose passing would cost more than its arithmetic).

    Importing numba costs a third of a second, which a command that never runs the batch
    engine should not pay; so the mark is registered with numba (``register_jitable``) only
    when the kernels load (:func:`register_marked`), or at once once they have. Like the
    kernels, it is compiled without numba's reference counts (:mod:`phast.kernels.compiled`):
    the arithmetic allocates nothing.
    """

    def mark(f: F) -> F:
        _MARKED.append(f)
        if inline:
            _INLINE.add(f)
        if _COMPILING:
            _register(f)
        return f

    return mark(fn) if fn is not None else mark


def _register(fn: Callable[..., object]) -> None:
    from numba.extending import register_jitable

    register_jitable(inline="always" if fn in _INLINE else "never", **NUMBA_OPTIONS)(fn)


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
