"""Scalar maths for the kernels, rounding exactly as the reference engine's Python does.

The reference engine is plain CPython on floats; the kernels must give the same bits. Most
operations already do (IEEE arithmetic in the same order, the same C library for ``sin``,
``acos``, ``atan2``...), two do not and are reproduced here:

* ``math.hypot`` in CPython is not the C library's ``hypot`` but an accurately rounded
  vector norm (scaling by a power of two, exact squares, compensated sums, one
  differential correction of the square root); :func:`hypot` follows the same steps.
* ``x ** 2`` on a float calls the C library's ``pow`` (which is not always ``x * x`` in the
  last bit); :func:`py_square` calls the same ``pow`` through a symbol bound at import, so
  the compiler cannot turn it into a multiplication.

Poses are 7-tuples ``(x, y, z, qw, qx, qy, qz)`` (metres, unit quaternion), as
:mod:`phast.geometry` writes them out.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import math
from collections.abc import Callable
from typing import TypeVar

import llvmlite.binding as llvm
import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

_POW_SYMBOL = "phast_batch_libm_pow"


def _bind_pow() -> None:
    name = ctypes.util.find_library("m") or "libm.so.6"
    try:
        libm = ctypes.CDLL(name)
    except OSError:  # pragma: no cover - a platform without a separate libm
        libm = ctypes.CDLL(None)
    llvm.add_symbol(_POW_SYMBOL, ctypes.cast(libm.pow, ctypes.c_void_p).value)


_bind_pow()


@intrinsic
def _libm_pow(typingctx, x, y):  # type: ignore[no-untyped-def]
    sig = types.float64(types.float64, types.float64)

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        fnty = ir.FunctionType(ir.DoubleType(), [ir.DoubleType(), ir.DoubleType()])
        fn = cgutils.get_or_insert_function(builder.module, fnty, _POW_SYMBOL)
        return builder.call(fn, args)

    return sig, codegen


@njit(cache=True)
def py_square(v: float) -> float:
    """``v ** 2`` as CPython computes it for a float (its special cases, then ``pow``)."""
    if v == 0.0:
        return 0.0
    if v < 0.0:
        v = -v
    if v == 1.0:
        return 1.0
    return _libm_pow(v, 2.0)  # type: ignore[call-arg]


@njit(cache=True)
def _two_product(a: float, b: float) -> tuple[float, float]:
    """``a·b`` and its exact rounding error (Veltkamp–Dekker splitting)."""
    p = a * b
    t = a * 134217729.0
    ah = t - (t - a)
    al = a - ah
    t = b * 134217729.0
    bh = t - (t - b)
    bl = b - bh
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


@njit(cache=True)
def _scaled_norm(x: float, y: float, m: float) -> float:
    """CPython's ``vector_norm`` for two non-negative finite values, ``m`` the larger."""
    _, e = math.frexp(m)
    scale = math.ldexp(1.0, -e)
    csum = 1.0
    frac1 = 0.0
    frac2 = 0.0
    v = x * scale
    hi, lo = _two_product(v, v)
    s = csum + hi
    frac2 += (csum - s) + hi
    csum = s
    frac1 += lo
    v = y * scale
    hi, lo = _two_product(v, v)
    s = csum + hi
    frac2 += (csum - s) + hi
    csum = s
    frac1 += lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2))
    hi, lo = _two_product(-h, h)
    s = csum + hi
    frac2 += (csum - s) + hi
    csum = s
    frac1 += lo
    d = csum - 1.0 + (frac1 + frac2)
    h += d / (2.0 * h)
    return h / scale


_DBL_MIN = 2.2250738585072014e-308


@njit(cache=True)
def hypot(x: float, y: float) -> float:
    """``math.hypot(x, y)`` of CPython, to the bit."""
    x = abs(x)
    y = abs(y)
    m = x if x > y else y
    if math.isinf(m):
        return m
    if math.isnan(x) or math.isnan(y):
        return math.nan
    if m == 0.0:
        return m
    _, e = math.frexp(m)
    if e < -1023:
        # Far below the normal range: CPython scales by DBL_MIN first.
        return _DBL_MIN * _scaled_norm(x / _DBL_MIN, y / _DBL_MIN, m / _DBL_MIN)
    return _scaled_norm(x, y, m)


@njit(cache=True)
def rotated(w: float, x: float, y: float, z: float, vx: float, vy: float,
                vz: float) -> tuple[float, float, float]:
    """``q v q*`` (:func:`phast.geometry.quat_rotate`)."""
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    return (vx + w * tx + (y * tz - z * ty),
            vy + w * ty + (z * tx - x * tz),
            vz + w * tz + (x * ty - y * tx))


@njit(cache=True)
def hamilton(aw: float, ax: float, ay: float, az: float, bw: float, bx: float, by: float,
             bz: float) -> tuple[float, float, float, float]:
    """Hamilton product ``a ⊗ b`` (:func:`phast.geometry.quat_mul`)."""
    return (aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw)


@njit(cache=True)
def composed(px: float, py: float, pz: float, qw: float, qx: float, qy: float, qz: float,
                 b: np.ndarray) -> tuple[float, float, float, float, float, float, float]:
    """``a ∘ b`` with ``b`` a 7-array (:func:`phast.geometry.pose_compose`)."""
    rx, ry, rz = rotated(qw, qx, qy, qz, b[0], b[1], b[2])
    w, x, y, z = hamilton(qw, qx, qy, qz, b[3], b[4], b[5], b[6])
    return (px + rx, py + ry, pz + rz, w, x, y, z)


@njit(cache=True)
def quat_axis_angle(ax: float, ay: float, az: float,
                    angle: float) -> tuple[float, float, float, float]:
    """Rotation of ``angle`` about the unit ``axis`` (:func:`phast.geometry.quat_from_axis_angle`)."""
    half = 0.5 * angle
    s = math.sin(half)
    return (math.cos(half), ax * s, ay * s, az * s)


@njit(cache=True)
def unit_quat(w: float, x: float, y: float,
                   z: float) -> tuple[float, float, float, float]:
    n = math.sqrt(w * w + x * x + y * y + z * z)
    return (w / n, x / n, y / n, z / n)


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
