"""The liquid (:mod:`phast.sim.liquid`) for one trial of a batch.

The free surface comes from the same tabulated geometry (the surface table: height above the
base centre on the grid tilt × fill, interpolated bilinearly), the outflow from Torricelli's
law at the lip, the stream from the ballistic landing on the cup's rim plane; volume lands in
the step it leaves. Tables live in a task's flat ``data`` array: the surface table at offset
``surface_at`` (row-major, tilt × fill), the pouring-onset table (the tilt at which each fill
starts to pour, which the simulated operator consults) at ``onset_at``.

``lp`` holds the liquid's constants and ``ls`` its state: the fields of the pouring task's
records (:mod:`phast.tasks.pour_compiled`), read by name. Records that also have the other
cups' fields (``n_others`` of them: ``other_rim``, ``other_r``, ``other_h``,
``other_capacity_ml`` in ``lp``, ``other_ml`` in ``ls``; :mod:`phast.tasks.pour_choice_compiled`)
count what lands in those cups apart, as ``LiquidModel.others`` does; for records without
them the other cups' test compiles to nothing.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types
from numba.extending import overload

from phast.kernels.records import Record

N_TILT = 361
N_VOLUME = 257
TILT_STEP_DEG = 0.5
RAD_TO_DEG = 180.0 / math.pi
ML_PER_M3 = 1e6


@njit(cache=True)
def surface_height(data: np.ndarray, at: int, tilt_rad: float, fill: float) -> float:
    """Height of the free surface above the base centre (``_interp_surface``)."""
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
    h0 = data[r0] + b * (data[r0 + 1] - data[r0])
    h1 = data[r1] + b * (data[r1 + 1] - data[r1])
    return h0 + a * (h1 - h0)


@njit(cache=True)
def onset_deg(data: np.ndarray, at: int, volume_ml: float, capacity_ml: float) -> float:
    """The tilt at which a bottle holding ``volume_ml`` starts to pour (deg), from the onset
    table (``phast.sim.liquid.pour_onset_deg``)."""
    f = volume_ml / capacity_ml
    f = f if not f < 0.0 else 0.0
    f = 1.0 if f > 1.0 else f
    f = f * (N_VOLUME - 1)
    j = int(f)
    if j > N_VOLUME - 2:
        j = N_VOLUME - 2
    return data[at + j] + (f - j) * (data[at + j + 1] - data[at + j])


def into_other_cup(lp: Record, ls: Record, lip0: float, lip1: float, lip2: float,
                   speed: float, ax: float, ay: float, az: float, ml: float) -> bool:
    """Whether the ``ml`` that missed the cup poured into land in one of the other cups
    (then counted there, what overflows it spilled); the stream leaves the lip at ``speed``
    along the axis ``a``. Compiled per record type (:func:`_into_other_cup`)."""
    raise NotImplementedError


@overload(into_other_cup)
def _into_other_cup(lp, ls, lip0, lip1, lip2, speed, ax, ay, az, ml):  # type: ignore[no-untyped-def]
    if not (isinstance(lp, types.Record) and "n_others" in lp.fields):
        def none(lp, ls, lip0, lip1, lip2, speed, ax, ay, az, ml):  # type: ignore[no-untyped-def]
            return False

        return none

    def others(lp, ls, lip0, lip1, lip2, speed, ax, ay, az, ml):  # type: ignore[no-untyped-def]
        g = lp.gravity
        for i in range(lp.n_others):
            rim = lp.other_rim[i]
            r = lp.other_r[i]
            r2 = r * r
            drop = lip2 - rim[2]
            if drop < 0.0:
                dx = lip0 - rim[0]
                dy = lip1 - rim[1]
                inside = dx * dx + dy * dy < r2 and lip2 > rim[2] - lp.other_h[i]
            else:
                vz = speed * az
                tf = (vz + math.sqrt(vz * vz + 2.0 * g * drop)) / g
                dx = lip0 + speed * ax * tf - rim[0]
                dy = lip1 + speed * ay * tf - rim[1]
                inside = dx * dx + dy * dy < r2
            if inside:
                room = lp.other_capacity_ml[i] - ls.other_ml[i]
                room = 0.0 if room < 0.0 else room
                kept = room if room < ml else ml
                ls.other_ml[i] += kept
                ls.spilled_ml += ml - kept
                return True
        return False

    return others


@njit(cache=True)
def liquid_step(lp: Record, ls: Record, obj: np.ndarray, c: int, dt: float,
                data: np.ndarray) -> None:
    """Advance the liquid by ``dt`` with the bottle at pose ``obj[c]`` (``LiquidModel.step``;
    ``dt = 0`` only updates the tilt and the head)."""
    w, x, y, z = obj[c, 3], obj[c, 4], obj[c, 5], obj[c, 6]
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
        surf = surface_height(data, lp.surface_at, tilt, ls.volume_m3 / lp.capacity_m3)
        ls.head_m = surf - lip_h
    if ls.head_m <= 1e-7 or ls.volume_m3 <= 0.0 or dt <= 0.0:
        ls.flow_ml_s = 0.0
        ls.has_landing = 0
        ls.into_cup = 0
        return
    g = lp.gravity
    speed = math.sqrt(2.0 * g * ls.head_m)
    q = lp.outflow_k * speed
    dv = q * dt
    if dv > ls.volume_m3:
        dv = ls.volume_m3
    ls.volume_m3 -= dv
    ml = dv * ML_PER_M3
    ls.in_bottle_ml = ls.volume_m3 * ML_PER_M3
    ls.flow_ml_s = ml / dt
    ls.left_ml += ml
    if sin_t > 1e-9:
        bx = az * ax / sin_t
        by = az * ay / sin_t
        bz = (az * az - 1.0) / sin_t
    else:
        bx = 0.0
        by = 0.0
        bz = 0.0
    base = lp.base_offset
    b0, b1, b2 = base[0], base[1], base[2]
    tx = 2.0 * (y * b2 - z * b1)
    ty = 2.0 * (z * b0 - x * b2)
    tz = 2.0 * (x * b1 - y * b0)
    bw0 = b0 + w * tx + (y * tz - z * ty)
    bw1 = b1 + w * ty + (z * tx - x * tz)
    bw2 = b2 + w * tz + (x * ty - y * tx)
    lip0 = obj[c, 0] + bw0 + hgt * ax + rn * bx
    lip1 = obj[c, 1] + bw1 + hgt * ay + rn * by
    lip2 = obj[c, 2] + bw2 + hgt * az + rn * bz
    rim = lp.cup_rim
    r2 = lp.cup_r * lp.cup_r
    drop = lip2 - rim[2]
    if drop < 0.0:
        ls.has_landing = 0
        dx = lip0 - rim[0]
        dy = lip1 - rim[1]
        inside = dx * dx + dy * dy < r2 and lip2 > rim[2] - lp.cup_h
    else:
        vz = speed * az
        tf = (vz + math.sqrt(vz * vz + 2.0 * g * drop)) / g
        land0 = lip0 + speed * ax * tf
        land1 = lip1 + speed * ay * tf
        ls.has_landing = 1
        ls.landing[0] = land0
        ls.landing[1] = land1
        dx = land0 - rim[0]
        dy = land1 - rim[1]
        inside = dx * dx + dy * dy < r2
    ls.into_cup = 1 if inside else 0
    if inside:
        room = lp.cup_capacity_ml - ls.poured_ml
        if ml <= room:
            ls.poured_ml += ml
        else:
            kept = 0.0 if room < 0.0 else room
            ls.poured_ml += kept
            ls.spilled_ml += ml - kept
    elif not into_other_cup(lp, ls, lip0, lip1, lip2, speed, ax, ay, az, ml):
        ls.spilled_ml += ml
