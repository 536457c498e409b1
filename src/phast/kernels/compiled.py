"""How the kernels are compiled: :func:`kernel`, numba's ``njit`` without reference counts.

Numba counts references to every array a compiled function is handed, at every call that
passes it on: a kernel tick hands a few dozen arrays to a few dozen calls, and the counting
cost more than the arithmetic. The kernels allocate nothing (every array is the caller's,
held for the whole call, or a view of one), so they are compiled without numba's runtime
(``_nrt=False``): no counts, and an allocation in a kernel fails to compile instead of
leaking. The arithmetic both engines call (:func:`phast.jit.jitable`) is compiled the same
way.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar, cast

from numba import njit

from phast.jit import NUMBA_OPTIONS

F = TypeVar("F", bound=Callable[..., Any])


def kernel(fn: F | None = None, *, inline: bool = False) -> Any:
    """Compile ``fn`` as a kernel function: cached on disk, without reference counts;
    ``inline`` inlines it into its callers (numba's IR inlining: a function whose many array
    arguments would otherwise be passed at every call)."""
    options = dict(NUMBA_OPTIONS, cache=True, inline="always" if inline else "never")

    def wrap(f: F) -> F:
        return cast(F, cast(Any, njit)(**options)(f))

    return wrap(fn) if fn is not None else wrap
