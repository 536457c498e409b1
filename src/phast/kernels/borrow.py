"""Borrowed arrays: the kernels' views of the arrays they are given, without reference counts.

Numba counts references to an array at every call that passes it on; each count is an atomic
operation, and a kernel tick passes arrays to a few dozen calls. A kernel borrows the arrays
it was given (the caller holds them for the whole call) so that its views and calls cost no
atomics (:func:`borrow`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

from numba import types
from numba.core import cgutils
from numba.extending import intrinsic


def _borrow(typingctx, arr):  # type: ignore[no-untyped-def]
    """The array ``arr`` without its reference count: a view that numba does not count.

    Numba counts references to an array at every call that passes it on; each count is an
    atomic operation, and a kernel tick passes arrays to a few dozen calls. A kernel borrows
    the arrays it was given (the caller holds them for the whole call) so that its views and
    calls cost no atomics. The view must not outlive the kernel call, and ``arr`` must be
    held by the caller: an array allocated in the kernel itself is freed after its last use
    (its borrowed view then points at memory the next allocation may take).
    """
    if not isinstance(arr, types.Array):
        return None
    sig = arr(arr)

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        src = context.make_array(arr)(context, builder, value=args[0])
        out = context.make_array(arr)(context, builder)
        out.meminfo = cgutils.get_null_value(out.meminfo.type)
        out.parent = cgutils.get_null_value(out.parent.type)
        out.nitems = src.nitems
        out.itemsize = src.itemsize
        out.data = src.data
        out.shape = src.shape
        out.strides = src.strides
        return out._getvalue()

    return sig, codegen


_T = TypeVar("_T")
borrow: Callable[[_T], _T] = intrinsic(_borrow)  # type: ignore[assignment]
