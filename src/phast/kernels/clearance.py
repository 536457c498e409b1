"""Clearances in the kernels, computed as :class:`phast.collision.ClearanceQuery` computes them
(docs/design.md §7 and docs/design.md §17).

A clearance is MuJoCo's signed distance between two convex geoms (``mj_geomDistance``) on
the two-geom pair model of the reference's query. The kernels call the same C function on
the same model and data as the reference task object's query, with the moving shape's geom
placed by the same arithmetic (:func:`place_geom`, operation for operation
``ClearanceQuery._place``), so the number is the same bits.

The C function is bound to a symbol of the compiled code once per process
(:func:`bind_geom_distance`), like the C library's ``pow`` in :mod:`phast.kernels.mathlib`:
the compiled kernels name the symbol, not an address, so their disk cache stays valid from
one process to the next. The model, the data and the data's ``geom_xpos`` / ``geom_xmat``
arrays are passed as addresses (integers) in a task's records; the reference task object
that owns them is kept alive by the batch while the kernels run.
"""

from __future__ import annotations

import ctypes
import math
import os

import llvmlite.binding as llvm
import numpy as np
from llvmlite import ir
from numba import carray, njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from phast.collision import MAX_DISTANCE_M, ClearanceQuery, _mujoco
from phast.shapes import Cuboid, Cylinder, Shape

_SYMBOL = "phast_batch_mj_geomDistance"
_bound: list[bool] = []


def bind_geom_distance() -> None:
    """Make ``mj_geomDistance`` of the MuJoCo the reference imports callable from the
    kernels (once per process)."""
    if _bound:
        return
    mujoco = _mujoco()
    folder = os.path.dirname(mujoco.__file__)
    names = sorted(n for n in os.listdir(folder) if n.startswith("libmujoco.so"))
    if not names:  # pragma: no cover - a MuJoCo wheel without its shared library
        raise RuntimeError(f"no libmujoco shared library in {folder}")
    lib = ctypes.CDLL(os.path.join(folder, names[-1]))
    llvm.add_symbol(_SYMBOL, ctypes.cast(lib.mj_geomDistance, ctypes.c_void_p).value)
    _bound.append(True)


bind_geom_distance()


@intrinsic
def _geom_distance(typingctx, model, data, distmax):  # type: ignore[no-untyped-def]
    """``mj_geomDistance(model, data, 0, 1, distmax, NULL)`` with addresses as integers."""
    sig = types.float64(types.int64, types.int64, types.float64)

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        byte_ptr = ir.IntType(8).as_pointer()
        double = ir.DoubleType()
        i32 = ir.IntType(32)
        fnty = ir.FunctionType(double, [byte_ptr, byte_ptr, i32, i32, double,
                                        double.as_pointer()])
        fn = cgutils.get_or_insert_function(builder.module, fnty, _SYMBOL)
        m = builder.inttoptr(args[0], byte_ptr)
        d = builder.inttoptr(args[1], byte_ptr)
        null = ir.Constant(double.as_pointer(), None)
        return builder.call(fn, [m, d, ir.Constant(i32, 0), ir.Constant(i32, 1), args[2],
                                 null])

    return sig, codegen


@intrinsic
def _doubles_at(typingctx, address):  # type: ignore[no-untyped-def]
    """The address (an integer) as a pointer to doubles."""
    sig = types.CPointer(types.float64)(types.int64)

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        return builder.inttoptr(args[0], context.get_value_type(signature.return_type))

    return sig, codegen


@njit(cache=True)
def place_geom(pose: np.ndarray, off: float, pos: np.ndarray, mat: np.ndarray) -> None:
    """The geom's centre ``pos`` (3) and row-major rotation ``mat`` (9) for a body at ``pose``
    ``(x, y, z, qw, qx, qy, qz)`` whose geom centre is ``off`` along the body z axis
    (``ClearanceQuery._place``)."""
    px, py, pz = pose[0], pose[1], pose[2]
    w, x, y, z = pose[3], pose[4], pose[5], pose[6]
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz, wx, wy, wz = x * y, x * z, y * z, w * x, w * y, w * z
    m02 = 2.0 * (xz + wy)
    m12 = 2.0 * (yz - wx)
    m22 = 1.0 - 2.0 * (xx + yy)
    mat[0] = 1.0 - 2.0 * (yy + zz)
    mat[1] = 2.0 * (xy - wz)
    mat[2] = m02
    mat[3] = 2.0 * (xy + wz)
    mat[4] = 1.0 - 2.0 * (xx + zz)
    mat[5] = m12
    mat[6] = 2.0 * (xz - wy)
    mat[7] = 2.0 * (yz + wx)
    mat[8] = m22
    pos[0] = px + off * m02
    pos[1] = py + off * m12
    pos[2] = pz + off * m22


@njit(cache=True)
def pair_distance(model: int, data: int, xpos: int, xmat: int, pos: np.ndarray,
                  mat: np.ndarray) -> float:
    """The clearance (m) of the pair model ``model`` with data ``data`` when its first geom is
    at ``pos`` / ``mat`` (the second stays where it was placed): writes the first geom's row
    of ``geom_xpos`` (address ``xpos``) and ``geom_xmat`` (``xmat``) and asks MuJoCo."""
    p = carray(_doubles_at(xpos), (3,))  # type: ignore[call-arg]
    m = carray(_doubles_at(xmat), (9,))
    for j in range(3):
        p[j] = pos[j]
    for j in range(9):
        m[j] = mat[j]
    return _geom_distance(model, data, MAX_DISTANCE_M)


def query_addresses(query: ClearanceQuery) -> tuple[int, int, int, int]:
    """A reference query's model, data, ``geom_xpos`` and ``geom_xmat`` addresses."""
    data = query._data
    return (int(query._model._address), int(data._address),
            int(data.geom_xpos.ctypes.data), int(data.geom_xmat.ctypes.data))


def bounding_radius(shape: Shape) -> float:
    """The radius (m) of the smallest sphere about a shape's geom centre that holds it."""
    if isinstance(shape, Cuboid):
        x, y, z = shape.size_m
        return 0.5 * math.sqrt(x * x + y * y + z * z)
    if isinstance(shape, Cylinder):
        return math.hypot(shape.radius_m, 0.5 * shape.height_m)
    return shape.radius_m


__all__ = ["bind_geom_distance", "bounding_radius", "pair_distance", "place_geom",
           "query_addresses"]
