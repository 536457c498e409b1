"""Clearances and the collision watch: the arithmetic both engines use (docs/design.md §7).

A **clearance** is MuJoCo's signed distance between two convex geoms (``mj_geomDistance``:
GJK for the distance, EPA for the penetration depth) on a two-geom pair model
(:class:`phast.collision.ClearanceQuery` makes one per pair of shapes). The moving geom is
placed by :func:`place_geom`; :func:`pair_distance` writes it into the pair's data and asks
MuJoCo. Both engines call the same C function with the same numbers: plain Python through
``ctypes``, the compiled kernels through a symbol bound to it (:func:`_compiled`), each given
the model's and the data's addresses: :func:`write_geom` places a geom,
:func:`geom_distance` asks.

The **collision watch** (:data:`WATCH`, :data:`WATCH_STATE`, :func:`watch_step`) keeps, every
tick, the smallest clearance between the controlled object's shape and every obstacle of the
scene (and the table top, the height of the object's lowest point above it), the obstacle
closest and the first one hit. A pair whose bounding spheres are further apart than the
smallest clearance so far (and than zero) by :data:`SKIP_MARGIN_M` cannot lower it nor touch,
so its distance is not asked: exactly the numbers of asking every tick, for less. A watch
whose task shows the clearance now (``report_now``) asks every pair every tick instead; without
it ``now_m`` is the clearance of the pairs asked (infinite when none was).
"""

from __future__ import annotations

import ctypes
import math
import os
from functools import lru_cache
from typing import Any

from phast.arith import NUMBA_OPTIONS, jitable, when_compiling
from phast.arith.records import F8, I8, INF, RecordType, field

MAX_DISTANCE_M = 100.0
"""Distances beyond this are reported as this (no scene is that large)."""
MAX_OBSTACLES = 8
"""Obstacles a collision watch measures its clearance to, at most."""
SKIP_MARGIN_M = 1e-4
"""How far (m) beyond the smallest clearance so far a pair's bounding spheres must be apart
for its distance to be left unasked in a tick (well above MuJoCo's distance tolerance)."""
TABLE_HIT = MAX_OBSTACLES
"""The index a watch reports the table top under (``closest``, ``hit``)."""

WATCH = RecordType("Watch", [
    field("n_obst", I8),
    # per obstacle: its pair model's model, data, geom_xpos and geom_xmat addresses, the
    # obstacle geom's centre and bounding radius
    field("obst_addr", I8, (MAX_OBSTACLES, 4)), field("obst_centre", F8, (MAX_OBSTACLES, 3)),
    field("obst_bound", F8, MAX_OBSTACLES),
    # the moving shape: its geom centre on the body z axis, its bounding radius
    field("geom_off"), field("geom_bound"),
    # the table top, for a cylinder: its height and the cylinder's radius and ends
    field("table", I8), field("table_z"), field("cyl_r"), field("cyl_bottom"),
    field("cyl_top"),
    # 1: every pair every tick (now_m exact)
    field("report_now", I8),
], "What a collision watch measures: the obstacles' pair models, the table top.")

WATCH_STATE = RecordType("WatchState", [
    field("min_clearance_m", default=INF), field("now_m", default=INF),
    field("closest", I8, default=-1), field("hit", I8, default=-1),
], "A collision watch's state: the clearance now and the smallest so far (m), the obstacle "
   "closest then and the first one hit (indices; TABLE_HIT the table, -1 none).")


@jitable
def geom_centre(pose: Any, off: float) -> tuple[float, float, float]:
    """The centre of the geom of a body at ``pose`` whose geom centre is ``off`` along the
    body z axis (:func:`place_geom`'s first part)."""
    (px, py, pz), (w, x, y, z) = pose
    return (px + off * (2.0 * (x * z + w * y)), py + off * (2.0 * (y * z - w * x)),
            pz + off * (1.0 - 2.0 * (x * x + y * y)))


@jitable
def place_geom(pose: Any, off: float) -> tuple[tuple[float, float, float],
                                              tuple[float, float, float, float, float, float,
                                                    float, float, float]]:
    """The geom's centre and row-major rotation matrix for a body at ``pose`` whose geom
    centre is ``off`` along the body z axis (a cylinder's is not at its origin)."""
    (px, py, pz), (w, x, y, z) = pose
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz, wx, wy, wz = x * y, x * z, y * z, w * x, w * y, w * z
    m02 = 2.0 * (xz + wy)
    m12 = 2.0 * (yz - wx)
    m22 = 1.0 - 2.0 * (xx + yy)
    mat = (1.0 - 2.0 * (yy + zz), 2.0 * (xy - wz), m02,
           2.0 * (xy + wz), 1.0 - 2.0 * (xx + zz), m12,
           2.0 * (xz - wy), 2.0 * (yz + wx), m22)
    return (px + off * m02, py + off * m12, pz + off * m22), mat


# --- the C call, from Python --------------------------------------------------------------

@lru_cache(maxsize=1)
def libmujoco() -> Any:
    """MuJoCo's shared library, the one the ``mujoco`` package loads."""
    import mujoco

    folder = os.path.dirname(mujoco.__file__)
    names = sorted(n for n in os.listdir(folder) if n.startswith("libmujoco.so")
                   or (n.startswith("libmujoco.") and n.endswith((".dylib", ".dll"))))
    if not names:  # pragma: no cover - a MuJoCo wheel without its shared library
        raise RuntimeError(f"no libmujoco shared library in {folder}")
    lib = ctypes.CDLL(os.path.join(folder, names[-1]))
    fn = lib.mj_geomDistance
    fn.restype = ctypes.c_double
    fn.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int, ctypes.c_int,
                   ctypes.c_double, ctypes.c_void_p]
    return lib


@lru_cache(maxsize=4096)
def doubles_at(address: int, n: int) -> Any:
    """``n`` doubles at ``address`` as a ctypes array, indexed to Python floats (the last few
    thousand kept: the same rows are written every tick)."""
    return (ctypes.c_double * n).from_address(address)


def write_geom(xpos: int, xmat: int, row: int, pos: Any, mat: Any) -> None:
    """Write geom ``row``'s centre ``pos`` (3) and rotation ``mat`` (9) into a pair's data
    (its ``geom_xpos`` at address ``xpos``, ``geom_xmat`` at ``xmat``)."""
    p = doubles_at(xpos + 24 * row, 3)
    p[0], p[1], p[2] = pos[0], pos[1], pos[2]
    doubles_at(xmat + 72 * row, 9)[:] = mat


def geom_distance(model: int, data: int, fromto: int) -> float:
    """``mj_geomDistance`` of the pair model at address ``model`` with data ``data``
    (geoms 0 and 1, up to :data:`MAX_DISTANCE_M`; the closest points into the 6 doubles at
    ``fromto`` unless it is 0)."""
    return float(libmujoco().mj_geomDistance(model, data, 0, 1, MAX_DISTANCE_M,
                                             fromto or None))


@jitable
def pair_distance(model: int, data: int, xpos: int, xmat: int, pos: Any, mat: Any) -> float:
    """The clearance (m) of a pair with its first geom placed at ``pos`` / ``mat`` (the second
    stays where it was placed)."""
    write_geom(xpos, xmat, 0, pos, mat)
    return geom_distance(model, data, 0)


@jitable
def clearance(addr: Any, off_a: float, off_b: float, pose_a: Any, pose_b: Any,
              fromto: int) -> tuple[float, tuple[float, float, float],
                                    tuple[float, float, float]]:
    """The clearance (m) of the pair at ``addr`` (model, data, geom_xpos, geom_xmat
    addresses) with its shapes at ``pose_a`` and ``pose_b`` (their geom centres ``off_a``,
    ``off_b`` up their body z axes), and the two geom centres; the closest points into
    ``fromto`` unless it is 0."""
    pa, ma = place_geom(pose_a, off_a)
    pb, mb = place_geom(pose_b, off_b)
    write_geom(addr[2], addr[3], 0, pa, ma)
    write_geom(addr[2], addr[3], 1, pb, mb)
    return geom_distance(addr[0], addr[1], fromto), pa, pb


# --- the C call, compiled ------------------------------------------------------------------

_SYMBOL = "phast_mj_geomDistance"


def _compiled() -> None:
    """The compiled forms of :func:`write_geom` and :func:`geom_distance`: the same C function
    bound to a symbol of the compiled code (the kernels name the symbol, not an address, so
    their disk cache stays valid from one process to the next)."""
    import llvmlite.binding as llvm
    from llvmlite import ir
    from numba import types
    from numba.core import cgutils
    from numba.extending import intrinsic, overload

    llvm.add_symbol(_SYMBOL, ctypes.cast(libmujoco().mj_geomDistance, ctypes.c_void_p).value)

    @intrinsic
    def _distance(typingctx, model, data, distmax, fromto):  # type: ignore[no-untyped-def]
        sig = types.float64(types.int64, types.int64, types.float64, types.int64)

        def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
            byte_ptr = ir.IntType(8).as_pointer()
            double = ir.DoubleType()
            i32 = ir.IntType(32)
            fnty = ir.FunctionType(double, [byte_ptr, byte_ptr, i32, i32, double,
                                            double.as_pointer()])
            fn = cgutils.get_or_insert_function(builder.module, fnty, _SYMBOL)
            m = builder.inttoptr(args[0], byte_ptr)
            d = builder.inttoptr(args[1], byte_ptr)
            ft = builder.inttoptr(args[3], double.as_pointer())
            return builder.call(fn, [m, d, ir.Constant(i32, 0), ir.Constant(i32, 1), args[2],
                                     ft])

        return sig, codegen

    @intrinsic
    def _store(typingctx, address, value):  # type: ignore[no-untyped-def]
        """``value`` (a double) at the memory ``address``."""
        sig = types.void(types.int64, types.float64)

        def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
            builder.store(args[1], builder.inttoptr(args[0], ir.DoubleType().as_pointer()))
            return context.get_dummy_value()

        return sig, codegen

    @overload(write_geom, jit_options=NUMBA_OPTIONS)
    def _write(xpos, xmat, row, pos, mat):  # type: ignore[no-untyped-def]
        def impl(xpos, xmat, row, pos, mat):  # type: ignore[no-untyped-def]
            at = xpos + 24 * row
            for j in range(3):
                _store(at + 8 * j, pos[j])
            at = xmat + 72 * row
            for j in range(9):
                _store(at + 8 * j, mat[j])

        return impl

    @overload(geom_distance, jit_options=NUMBA_OPTIONS)
    def _geom_distance(model, data, fromto):  # type: ignore[no-untyped-def]
        def impl(model, data, fromto):  # type: ignore[no-untyped-def]
            return _distance(model, data, MAX_DISTANCE_M, fromto)

        return impl


when_compiling(_compiled)


@jitable
def outward(d: float, fromto: Any, pa: Any, pb: Any) -> tuple[float, float, float]:
    """The outward unit direction for the first geom from a signed distance ``d`` and the
    closest points ``fromto`` (``from`` on the first geom, ``to`` on the second):
    ``(from − to) / d``; when the shapes just touch (or the points say nothing), the
    direction from the second geom's centre ``pb`` to the first's ``pa``."""
    if abs(d) > 1e-9:
        nx = (fromto[0] - fromto[3]) / d
        ny = (fromto[1] - fromto[4]) / d
        nz = (fromto[2] - fromto[5]) / d
        n = math.sqrt(nx * nx + ny * ny + nz * nz)
        if n > 0.5:
            return (nx / n, ny / n, nz / n)
    dx, dy, dz = pa[0] - pb[0], pa[1] - pb[1], pa[2] - pb[2]
    n = math.sqrt(dx * dx + dy * dy + dz * dz)
    if n < 1e-12:
        return (0.0, 0.0, 1.0)
    return (dx / n, dy / n, dz / n)


# --- the collision watch -------------------------------------------------------------------

@jitable
def lowest_above(pose: Any, radius: float, bottom: float, top: float, top_z: float) -> float:
    """The height (m) of the lowest point of an upright-in-its-body cylinder (``radius``,
    its ends at ``bottom`` and ``top`` on the body z axis) at ``pose`` above ``top_z``: of
    the two end discs, the lower one's lowest rim point."""
    (_, _, pz), (_, x, y, _) = pose
    az = 1.0 - 2.0 * (x * x + y * y)  # the body z axis's world z
    q = 1.0 - az * az
    side = math.sqrt(q if q > 0.0 else 0.0) * radius
    lo = pz + bottom * az
    hi = pz + top * az
    return (lo if lo < hi else hi) - side - top_z


@jitable
def watch_step(wp: Any, ws: Any, pose: Any) -> bool:
    """Measure the clearances of the watched object at ``pose`` (module docstring); ``True``
    when it touches or overlaps an obstacle or the table."""
    now = math.inf
    which = -1
    n = wp.n_obst
    if n > 0:
        centre = geom_centre(pose, wp.geom_off)
        placed = False
        pos, mat = place_geom(((0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)), 0.0)
        floor = ws.min_clearance_m
        floor = 0.0 if floor < 0.0 else floor
        for j in range(n):
            if not wp.report_now:
                oc = wp.obst_centre[j]
                dx, dy, dz = centre[0] - oc[0], centre[1] - oc[1], centre[2] - oc[2]
                apart = (math.sqrt(dx * dx + dy * dy + dz * dz) - wp.geom_bound
                         - wp.obst_bound[j])
                if apart > floor + SKIP_MARGIN_M:
                    continue
            if not placed:  # the geom's matrix only for a pair that is measured
                pos, mat = place_geom(pose, wp.geom_off)
                placed = True
            a = wp.obst_addr[j]
            d = pair_distance(a[0], a[1], a[2], a[3], pos, mat)
            if d < now:
                now = d
                which = j
    if wp.table:
        d = lowest_above(pose, wp.cyl_r, wp.cyl_bottom, wp.cyl_top, wp.table_z)
        if d < now:
            now = d
            which = TABLE_HIT
    ws.now_m = now
    if now < ws.min_clearance_m:
        ws.min_clearance_m = now
        ws.closest = which
    if now < 0.0 and ws.hit < 0:
        ws.hit = which
    return now < 0.0
