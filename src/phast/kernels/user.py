"""Nodes of your own in the kernels: their arithmetic compiled and called through its address.

A user's SCAN with a ``STEP`` or Condition with a ``MEASURE`` (functions marked
:func:`phast.arith.jitable`; :mod:`phast.palette.base`) is compiled once per process into a
C-callable wrapper of a fixed signature (:func:`step_address`, :func:`measure_address`), and
the kernels' tree interpreter calls it through its address (:func:`call_step`,
:func:`call_measure`): the kernels themselves are compiled once for every node there is, and
their disk cache stays valid whatever nodes a user adds.

The wrappers' signatures (pointers to doubles, as integers):

``step(pose, u, dims, dt, args, n_args, objects, n_objects)``
    ``pose`` 7 doubles ``(x, y, z, w, x, y, z)``, read and written; ``u`` 6; ``objects``
    ``n_objects × 7``;
``measure(args, n_args, objects, n_objects) -> double``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from numba import carray, cfunc, types
from numba.extending import intrinsic

_I8 = types.int64
_F8 = types.float64
_P = types.CPointer(types.float64)
STEP_SIGNATURE = types.void(_P, _P, _I8, _F8, _P, _I8, _P, _I8)
MEASURE_SIGNATURE = _F8(_P, _I8, _P, _I8)

_COMPILED: dict[Callable[..., Any], Any] = {}


def step_address(step: Callable[..., Any]) -> int:
    """The address of ``step``'s C wrapper (compiled on first use in this process)."""
    if step not in _COMPILED:

        def wrapper(pose, u, dims, dt, args, n_args, objects, n_objects):  # type: ignore[no-untyped-def]
            p = carray(pose, (7,))
            a = carray(args, (n_args,))
            o = carray(objects, (n_objects, 7))
            (x, y, z), (w, qx, qy, qz) = step(((p[0], p[1], p[2]), (p[3], p[4], p[5], p[6])),
                                              carray(u, (6,)), dims, dt, a, o)
            p[0], p[1], p[2], p[3], p[4], p[5], p[6] = x, y, z, w, qx, qy, qz

        _COMPILED[step] = cfunc(STEP_SIGNATURE)(wrapper)
    return int(_COMPILED[step].address)


def measure_address(measure: Callable[..., float]) -> int:
    """The address of ``measure``'s C wrapper (compiled on first use in this process)."""
    if measure not in _COMPILED:

        def wrapper(args, n_args, objects, n_objects):  # type: ignore[no-untyped-def]
            return measure(carray(args, (n_args,)), carray(objects, (n_objects, 7)))

        _COMPILED[measure] = cfunc(MEASURE_SIGNATURE)(wrapper)
    return int(_COMPILED[measure].address)


def _call_step(typingctx, address, pose, u, dims, dt, args, n_args, objects,  # type: ignore[no-untyped-def]
              n_objects):
    """Call the step wrapper at ``address`` (pointers as integers)."""
    sig = types.void(_I8, _I8, _I8, _I8, _F8, _I8, _I8, _I8, _I8)

    def codegen(context, builder, signature, a):  # type: ignore[no-untyped-def]
        from llvmlite import ir

        dp = ir.DoubleType().as_pointer()
        i8 = ir.IntType(64)
        fnty = ir.FunctionType(ir.VoidType(), [dp, dp, i8, ir.DoubleType(), dp, i8, dp, i8])
        fn = builder.inttoptr(a[0], fnty.as_pointer())
        builder.call(fn, [builder.inttoptr(a[1], dp), builder.inttoptr(a[2], dp), a[3], a[4],
                          builder.inttoptr(a[5], dp), a[6], builder.inttoptr(a[7], dp), a[8]])
        return context.get_dummy_value()

    return sig, codegen


def _call_measure(typingctx, address, args, n_args, objects, n_objects):  # type: ignore[no-untyped-def]
    """Call the measure wrapper at ``address`` (pointers as integers)."""
    sig = _F8(_I8, _I8, _I8, _I8, _I8)

    def codegen(context, builder, signature, a):  # type: ignore[no-untyped-def]
        from llvmlite import ir

        dp = ir.DoubleType().as_pointer()
        i8 = ir.IntType(64)
        fnty = ir.FunctionType(ir.DoubleType(), [dp, i8, dp, i8])
        fn = builder.inttoptr(a[0], fnty.as_pointer())
        return builder.call(fn, [builder.inttoptr(a[1], dp), a[2], builder.inttoptr(a[3], dp),
                                 a[4]])

    return sig, codegen


call_step: Callable[..., None] = intrinsic(_call_step)
"""Call the step wrapper at ``address`` (pointers as integers), from compiled code."""
call_measure: Callable[..., float] = intrinsic(_call_measure)
"""Call the measure wrapper at ``address`` (pointers as integers), from compiled code."""
