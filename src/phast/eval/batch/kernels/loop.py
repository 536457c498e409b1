"""The closed loop for a batch of trials (``phast.runtime.trial``), one time chunk at a time.

:func:`run_chunk` advances every live trial from tick ``k0`` to tick ``k1`` (or to its
end): per tick the operator's noise, its reading, the input stage, the controller, the
safety stage, the arm, the liquid, the metrics and the end conditions, in the reference
loop's order. Trials run one after another inside the chunk (each trial's state stays in
the cache); a trial that ends is marked ``done`` and skipped from then on. The chunk's
noise arrays hold ticks ``k0 .. k1 - 1``, so memory does not grow with the trial length.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from phast.eval.batch.kernels.liquid import liquid_step
from phast.eval.batch.kernels.mathlib import borrow
from phast.eval.batch.kernels.operator import observe, operator_read
from phast.eval.batch.kernels.policy import policy_tick
from phast.eval.batch.kernels.robot import robot_step
from phast.eval.batch.kernels.stages import input_update, safety_apply
from phast.eval.batch.layout import (
    AFTER_LIMIT,
    BOTTLE_EMPTY,
    DURATION_OVER,
    FAULT,
    TARGET_REACHED,
    TIME_LIMIT,
    TOO_MUCH_SPILLED,
    Record,
)

_RIM_ANGLES = tuple(math.radians(a) for a in (-30.0, -15.0, 0.0, 15.0, 30.0, 180.0))


@njit(cache=True)
def rim_clearance(obj: np.ndarray, c: int, half_h: float, radius: float, cup: np.ndarray,
                  cup_r: float) -> float:
    """Smallest distance from the cup's rim to the body of the bottle ``obj[c]``
    (``rim_clearance_m``)."""
    w, x, y, z = obj[c, 3], obj[c, 4], obj[c, 5], obj[c, 6]
    ax = 2.0 * (x * z + w * y)
    ay = 2.0 * (y * z - w * x)
    az = 1.0 - 2.0 * (x * x + y * y)
    p0, p1, p2 = obj[c, 0], obj[c, 1], obj[c, 2]
    face = math.atan2(p1 - cup[1], p0 - cup[0])
    bx, by, bz = p0 - half_h * ax, p1 - half_h * ay, p2 - half_h * az
    length = 2.0 * half_h
    best = math.inf
    for off in _RIM_ANGLES:
        qx = cup[0] + cup_r * math.cos(face + off) - bx
        qy = cup[1] + cup_r * math.sin(face + off) - by
        qz = cup[2] - bz
        s = qx * ax + qy * ay + qz * az
        s = 0.0 if s < 0.0 else (length if s > length else s)
        dx, dy, dz = qx - s * ax, qy - s * ay, qz - s * az
        d = dx * dx + dy * dy + dz * dz
        if d < best:
            best = d
    return math.sqrt(best) - radius


@njit(cache=True)
def start_trials(state: np.ndarray, scene: np.ndarray, obj: np.ndarray,
                 surface: np.ndarray) -> None:
    """The liquid's first look at the bottle (``LiquidModel.look``) for every trial."""
    for i in range(state.shape[0]):
        sc = scene[i]
        liquid_step(state[i], sc, obj[i], sc.controlled, 0.0, surface[sc.shape])


@njit(cache=True)
def _noise(i: int, kk: int, s: Record, op: Record, motor: np.ndarray, signal: np.ndarray,
           decoder: np.ndarray, tremor: np.ndarray, k: int, out: np.ndarray) -> None:
    """This tick's noise (``draw_noise`` row ``k``), advancing the noise filters."""
    for j in range(3):
        m = 0.0
        if op.motor:
            e = motor[i, kk, j]
            if op.motor_filtered:
                y = s.motor_z[j] + op.motor_a * e
                s.motor_z[j] = y * op.motor_c
                m = y * op.motor_scale
            else:
                m = op.motor_sigma * e
        tr = tremor[i, kk, j] if op.tremor else 0.0
        out[j] = m + tr
        out[3 + j] = signal[i, kk, j] * op.signal_noise if op.signal else 0.0
        d = 0.0
        if op.decoder:
            e = decoder[i, kk, j]
            drive = op.decoder_sigma * e if k == 0 else op.decoder_drive * e
            d = s.decoder_z[j] + drive
            s.decoder_z[j] = d * op.decoder_phi
        out[6 + j] = d


@njit(cache=True)
def _dropped(i: int, s: Record, k: int, drops: np.ndarray, n_drops: np.ndarray) -> bool:
    n = n_drops[i]
    while s.drop_next < n and drops[i, s.drop_next, 1] <= k:
        s.drop_next += 1
    return s.drop_next < n and drops[i, s.drop_next, 0] <= k


@njit(cache=True)
def run_chunk(prog, live: np.ndarray, k0: int, k1: int, state: np.ndarray,  # type: ignore[no-untyped-def]
              scene: np.ndarray, oper: np.ndarray, obj: np.ndarray, radius: np.ndarray,
              keypoints: np.ndarray, phase_time: np.ndarray, obs_ring: np.ndarray,
              send_ring: np.ndarray, motor: np.ndarray, signal: np.ndarray,
              decoder: np.ndarray, tremor: np.ndarray, drops: np.ndarray,
              n_drops: np.ndarray, surface: np.ndarray, onset: np.ndarray) -> int:
    """Advance the trials ``live`` (indices) from tick ``k0`` to at most ``k1``; returns how
    many of them are still running."""
    sample = borrow(np.zeros(8))
    noise = borrow(np.zeros(9))
    zero_u = borrow(np.zeros(6))
    mode = prog.mode
    feat_i, cond_i, cond_v = borrow(prog.feat_i), borrow(prog.cond_i), borrow(prog.cond_v)
    fv = borrow(np.zeros(max(1, feat_i.shape[0])))
    scan_i, scan_f = borrow(prog.scan_i), borrow(prog.scan_f)
    groups, trans = borrow(prog.groups), borrow(prog.trans)
    live, state, scene, oper = borrow(live), borrow(state), borrow(scene), borrow(oper)
    obj, radius, keypoints = borrow(obj), borrow(radius), borrow(keypoints)
    phase_time, obs_ring, send_ring = borrow(phase_time), borrow(obs_ring), borrow(send_ring)
    motor, signal, decoder = borrow(motor), borrow(signal), borrow(decoder)
    tremor, drops, n_drops = borrow(tremor), borrow(drops), borrow(n_drops)
    surface, onset = borrow(surface), borrow(onset)
    running = 0
    for idx in range(live.shape[0]):
        i = live[idx]
        s = state[i]
        if s.done:
            continue
        sc = scene[i]
        op = oper[i]
        o = obj[i]
        rad = radius[i]
        kps = keypoints[i]
        obs = obs_ring[i]
        sent = send_ring[i]
        c = sc.controlled
        table = surface[sc.shape]
        onset_table = onset[op.shape]
        dt = sc.dt
        n_ticks = sc.n_ticks
        end = k1 if k1 < n_ticks else n_ticks
        k = s.k
        while k < end:
            t = k * dt
            _noise(i, k - k0, s, op, motor, signal, decoder, tremor, k, noise)
            dropped = _dropped(i, s, k, drops, n_drops) if n_drops[i] > 0 else False
            operator_read(s, op, k, t, obs, sent, o, c, noise, dropped, onset_table, sample)
            ok = input_update(s, sc, t, sample[0] != 0.0, int(sample[1]), sample, t)
            if ok:
                active, cmd = policy_tick(mode, feat_i, cond_i, cond_v, scan_i, scan_f, groups,
                                          trans, s, sc, o, rad, kps, s.u, s.u_dims, dt, fv)
                command = safety_apply(s, sc, cmd)
            else:
                active, cmd = policy_tick(mode, feat_i, cond_i, cond_v, scan_i, scan_f, groups,
                                          trans, s, sc, o, rad, kps, zero_u, 3, dt, fv)
                s.held += 1
                ee = s.ee
                command = (ee[0], ee[1], ee[2], ee[3], ee[4], ee[5], ee[6])
            px, py, pz, qw, qx, qy, qz = command
            n2 = qw * qw + qx * qx + qy * qy + qz * qz
            if not (math.isfinite(px + py + pz) and math.isfinite(n2)) or n2 < 1e-12:
                s.reason = FAULT
                s.done = 1
                break
            tg = s.target
            for j in range(7):
                tg[j] = command[j]
            if not robot_step(s, sc, o):
                s.reason = FAULT
                s.done = 1
                break
            liquid_step(s, sc, o, c, dt, table)
            phase_time[i, active + 1] += dt
            b0, b1, b2 = o[c, 0], o[c, 1], o[c, 2]
            last = s.last_pos
            dx, dy, dz = b0 - last[0], b1 - last[1], b2 - last[2]
            s.path_m += math.sqrt(dx * dx + dy * dy + dz * dz)
            last[0] = b0
            last[1] = b1
            last[2] = b2
            if ok:
                u = s.u
                if s.u_dims == 3:
                    s.effort += math.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) * dt
                else:
                    acc = u[0] * u[0]
                    for j in range(1, 6):
                        acc += u[j] * u[j]
                    s.effort += math.sqrt(acc) * dt
            cup = sc.cup_pos
            hx, hy = b0 - cup[0], b1 - cup[1]
            if hx * hx + hy * hy < sc.near_h2:
                clear = rim_clearance(o, c, sc.half_h, sc.bottle_r, cup, sc.cup_r)
                if clear < s.min_clear_m:
                    s.min_clear_m = clear
            tilt = s.tilt_deg
            if tilt > s.max_tilt_far_deg:
                cx, cy, cz = b0 - cup[0], b1 - cup[1], b2 - cup[2]
                d2 = cx * cx + cy * cy + cz * cz
                if tilt > s.max_tilt_deg:
                    s.max_tilt_deg = tilt
                    s.dist_at_max_m = math.sqrt(d2)
                if d2 > sc.far2:
                    s.max_tilt_far_deg = tilt
            if s.poured_ml >= sc.target_ml:
                within = t + dt <= sc.time_limit_s + 1e-9
                spill_ok = s.spilled_ml <= sc.max_spill_fraction * s.left_ml + 1e-9
                s.reason = (TARGET_REACHED if within and spill_ok else
                            TOO_MUCH_SPILLED if within else AFTER_LIMIT)
                s.done = 1
                k += 1
                break
            if s.in_bottle_ml <= 0.0:
                s.reason = BOTTLE_EMPTY
                s.done = 1
                k += 1
                break
            k += 1
        s.k = k
        if not s.done and k >= n_ticks:
            s.done = 1
            s.reason = TIME_LIMIT if sc.limit_is_duration else DURATION_OVER
        if not s.done:
            running += 1
    return running


__all__ = ["observe", "rim_clearance", "run_chunk", "start_trials"]
