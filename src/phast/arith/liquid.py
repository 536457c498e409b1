"""The liquid's arithmetic: a step of the bottle's outflow and where it lands (docs/design.md §7).

The model is :mod:`phast.sim.liquid`'s (its docstring derives it): the free surface from
the tabulated geometry (height above the base centre on the grid tilt × fill, interpolated
bilinearly), Torricelli's outflow at the lip, the ballistic stream crossing the rim plane of
the cup poured into or of one of the other cups; volume lands in the step it leaves, and
what a cup cannot hold overflows as spill. :class:`~phast.sim.liquid.LiquidModel` owns one
:data:`LIQUID` and one :data:`LIQUID_STATE` record and calls :func:`liquid_step`; the batch
kernels call it on the rows of their task's records.

Tables live in a flat array (a Python list for the reference engine, the batch's data array
for the kernels): the surface table from ``surface_at`` (row-major, tilt × fill).
"""

from __future__ import annotations

import math
from typing import Any

from phast.arith import jitable
from phast.arith.records import F8, I8, RecordType, field

N_TILT = 361
"""Tilt grid of the surface table: 0 … 180° in 0.5° steps."""
N_VOLUME = 257
"""Volume grid of the surface table: 256 steps of the capacity."""
TILT_STEP_DEG = 0.5
RAD_TO_DEG = 180.0 / math.pi
ML_PER_M3 = 1e6
MAX_OTHER_CUPS = 8
"""Cups besides the one poured into whose volumes the liquid counts apart, at most."""

LIQUID = RecordType("Liquid", [
    field("bottle_h"), field("neck_r"), field("capacity_m3"), field("outflow_k"),
    field("base_offset", F8, 3), field("gravity", default=9.81), field("surface_at", I8),
    # the cup poured into (has_cup 0: nothing to pour into, all that leaves is spilled)
    field("has_cup", I8), field("cup_rim", F8, 3), field("cup_r"), field("cup_h"),
    field("cup_capacity_ml"),
    # the other cups
    field("n_others", I8), field("other_rim", F8, (MAX_OTHER_CUPS, 3)),
    field("other_r", F8, MAX_OTHER_CUPS), field("other_h", F8, MAX_OTHER_CUPS),
    field("other_capacity_ml", F8, MAX_OTHER_CUPS),
], "A liquid's constants: the bottle (m, m³; outflow_k = C_d π r_n²), the cups' rims (world "
   "frame, m) and capacities (ml), the surface table's offset.")

LIQUID_STATE = RecordType("LiquidState", [
    field("volume_m3"), field("in_bottle_ml"), field("poured_ml"), field("spilled_ml"),
    field("left_ml"), field("flow_ml_s"), field("head_m"), field("tilt_deg"),
    field("landing", F8, 2), field("has_landing", I8), field("into_cup", I8),
    field("other_ml", F8, MAX_OTHER_CUPS),
], "A liquid's state after a step: volumes (ml; volume_m3 in the bottle), the flow (ml/s), "
   "the head over the lip (m), the tilt (deg), where the stream crosses the cup's rim plane.")


@jitable
def surface_height(table: Any, at: int, tilt_rad: float, fill: float) -> float:
    """Height of the free surface above the base centre (m), interpolated in the table."""
    fi = tilt_rad * RAD_TO_DEG / TILT_STEP_DEG
    i = int(fi)
    if i >= N_TILT - 1:
        i = N_TILT - 2
        a = 1.0
    else:
        a = fi - i
    f = fill if not fill < 0.0 else 0.0
    f = 1.0 if f > 1.0 else f
    fj = f * (N_VOLUME - 1)
    j = int(fj)
    if j >= N_VOLUME - 1:
        j = N_VOLUME - 2
        b = 1.0
    else:
        b = fj - j
    r0 = at + i * N_VOLUME + j
    r1 = r0 + N_VOLUME
    h0 = table[r0] + b * (table[r0 + 1] - table[r0])
    h1 = table[r1] + b * (table[r1 + 1] - table[r1])
    return h0 + a * (h1 - h0)


@jitable
def onset_deg(table: Any, at: int, volume_ml: float, capacity_ml: float) -> float:
    """The tilt (deg) at which a bottle holding ``volume_ml`` starts to pour, from the onset
    table at ``at`` (the critical tilt on the volume grid)."""
    f = volume_ml / capacity_ml
    f = f if not f < 0.0 else 0.0
    f = 1.0 if f > 1.0 else f
    f = f * (N_VOLUME - 1)
    j = int(f)
    if j > N_VOLUME - 2:
        j = N_VOLUME - 2
    return table[at + j] + (f - j) * (table[at + j + 1] - table[at + j])


@jitable
def lands_in(rim0: float, rim1: float, rim2: float, radius: float, height: float,
             lip0: float, lip1: float, lip2: float, v0: float, v1: float, v2: float,
             gravity: float) -> tuple[bool, bool, float, float]:
    """Whether a stream leaving the lip with velocity ``v`` goes into the cup of rim centre
    ``rim``, and where it crosses the rim plane (flagged; not when the lip is below it)."""
    r2 = radius * radius
    drop = lip2 - rim2
    if drop < 0.0:
        dx = lip0 - rim0
        dy = lip1 - rim1
        return dx * dx + dy * dy < r2 and lip2 > rim2 - height, False, 0.0, 0.0
    tf = (v2 + math.sqrt(v2 * v2 + 2.0 * gravity * drop)) / gravity
    land0 = lip0 + v0 * tf
    land1 = lip1 + v1 * tf
    dx = land0 - rim0
    dy = land1 - rim1
    return dx * dx + dy * dy < r2, True, land0, land1


@jitable
def liquid_step(lp: Any, ls: Any, pose: Any, dt: float, table: Any) -> None:
    """Advance the liquid ``ls`` (constants ``lp``) by ``dt`` with the bottle at ``pose``
    (world frame); ``dt = 0`` only updates the tilt and the head (a look)."""
    (p0, p1, p2), (w, x, y, z) = pose
    # The bottle's axis (body z) in the world.
    ax = 2.0 * (x * z + w * y)
    ay = 2.0 * (y * z - w * x)
    az = 1.0 - 2.0 * (x * x + y * y)
    az = 1.0 if az > 1.0 else (-1.0 if az < -1.0 else az)
    tilt = math.acos(az)
    ls.tilt_deg = tilt * RAD_TO_DEG
    one_minus = 1.0 - az * az
    sin_t = math.sqrt(one_minus if one_minus > 0.0 else 0.0)
    hgt = lp.bottle_h
    rn = lp.neck_r
    lip_h = hgt * az - rn * sin_t
    if ls.volume_m3 <= 0.0:
        ls.head_m = -hgt
    else:
        surf = surface_height(table, lp.surface_at, tilt, ls.volume_m3 / lp.capacity_m3)
        ls.head_m = surf - lip_h
    if ls.head_m <= 1e-7 or ls.volume_m3 <= 0.0 or dt <= 0.0:
        ls.flow_ml_s = 0.0
        ls.has_landing = 0
        ls.into_cup = 0
        return
    g = lp.gravity
    speed = math.sqrt(2.0 * g * ls.head_m)
    dv = lp.outflow_k * speed * dt
    if dv > ls.volume_m3:
        dv = ls.volume_m3
    ls.volume_m3 -= dv
    ml = dv * ML_PER_M3
    ls.in_bottle_ml = ls.volume_m3 * ML_PER_M3
    ls.flow_ml_s = ml / dt
    ls.left_ml += ml
    # The lip: the neck's centre plus r_n along the downhill direction in the neck's plane,
    # b = (−ẑ + (ẑ·a) a) / sin θ (upside down, any point of the rim is lowest).
    if sin_t > 1e-9:
        bx = az * ax / sin_t
        by = az * ay / sin_t
        bz = (az * az - 1.0) / sin_t
    else:
        bx = 0.0
        by = 0.0
        bz = 0.0
    # The neck's centre: origin + R(q)·base + H·a.
    base = lp.base_offset
    b0, b1, b2 = base[0], base[1], base[2]
    tx = 2.0 * (y * b2 - z * b1)
    ty = 2.0 * (z * b0 - x * b2)
    tz = 2.0 * (x * b1 - y * b0)
    lip0 = p0 + (b0 + w * tx + (y * tz - z * ty)) + hgt * ax + rn * bx
    lip1 = p1 + (b1 + w * ty + (z * tx - x * tz)) + hgt * ay + rn * by
    lip2 = p2 + (b2 + w * tz + (x * ty - y * tx)) + hgt * az + rn * bz
    if not lp.has_cup:
        ls.has_landing = 0
        ls.into_cup = 0
        ls.spilled_ml += ml
        return
    v0 = speed * ax
    v1 = speed * ay
    v2 = speed * az
    rim = lp.cup_rim
    inside, landed, land0, land1 = lands_in(rim[0], rim[1], rim[2], lp.cup_r, lp.cup_h,
                                            lip0, lip1, lip2, v0, v1, v2, g)
    ls.has_landing = 1 if landed else 0
    if landed:
        ls.landing[0] = land0
        ls.landing[1] = land1
    ls.into_cup = 1 if inside else 0
    if inside:
        room = lp.cup_capacity_ml - ls.poured_ml
        if ml <= room:
            ls.poured_ml += ml
        else:
            kept = 0.0 if room < 0.0 else room
            ls.poured_ml += kept
            ls.spilled_ml += ml - kept
        return
    for i in range(lp.n_others):
        rim = lp.other_rim[i]
        into = lands_in(rim[0], rim[1], rim[2], lp.other_r[i], lp.other_h[i], lip0, lip1,
                        lip2, v0, v1, v2, g)[0]
        if into:
            room = lp.other_capacity_ml[i] - ls.other_ml[i]
            room = 0.0 if room < 0.0 else room
            kept = room if room < ml else ml
            ls.other_ml[i] += kept
            ls.spilled_ml += ml - kept
            return
    ls.spilled_ml += ml
