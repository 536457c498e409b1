"""The closed loop for a batch of trials (:mod:`phast.runtime.loop`), one time chunk at a time.

:func:`run_chunk` advances every live trial from tick ``k0`` to tick ``k1`` (or to its end):
per tick the operator's noise, its reading (the task's perception and plan through the hooks
of :mod:`phast.kernels.task`, the participant's draws), the input stage, the controller, the
safety stage, the arm, the task's step and the loop's metrics (path, effort, phase time and
phase transitions), in the reference loop's order. Trials run one after
another inside the chunk (each trial's state stays in the cache); a trial that ends is
marked ``done`` and skipped from then on. The chunk's noise arrays hold ticks
``k0 .. k1 - 1``, so memory does not grow with the trial length.

The arrays a chunk is given are *borrowed* (:func:`~phast.kernels.mathlib.borrow`): the
caller holds them for the call, and the kernel's views and calls then count no references.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from phast.kernels.mathlib import borrow
from phast.kernels.operator import next_switch, operator_read
from phast.kernels.policy import hand_input, policy_tick
from phast.kernels.records import ENDED_BY_TASK, FAULT, SAMPLE_FIELDS, TICKS_USED_UP, Record
from phast.kernels.robot import robot_step
from phast.kernels.stages import input_update, safety_apply
from phast.kernels.task import task_step

_SAMPLE = 0
_NOISE = _SAMPLE + SAMPLE_FIELDS
_ZERO_U = _NOISE + 9
_HU = _ZERO_U + 6
_FV = _HU + 6


def work_space(n_features: int) -> np.ndarray:
    """The scratch space of :func:`run_chunk` for a controller of ``n_features`` features: a
    sample, a tick's noise, a zero input, the controller's input and the feature values.

    The caller allocates it and holds it for the call: an array allocated inside the kernel
    and borrowed would be freed after its last use as an array of its own, and the next
    allocation could take its memory.
    """
    return np.zeros(_FV + max(1, n_features))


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
def _lapsed(i: int, s: Record, k: int, lapses: np.ndarray, n_lapses: np.ndarray) -> bool:
    n = n_lapses[i]
    while s.lapse_next < n and lapses[i, s.lapse_next, 1] <= k:
        s.lapse_next += 1
    return s.lapse_next < n and lapses[i, s.lapse_next, 0] <= k


@njit(cache=True)
def _spurious(i: int, s: Record, t: float, spurious_s: np.ndarray,
              n_spurious: np.ndarray) -> bool:
    """Whether the next unmeant switch is due at ``t`` (one a tick, as the reference pops
    them); it is then used up."""
    j = s.spurious_next
    if j < n_spurious[i] and t >= spurious_s[i, j]:
        s.spurious_next = j + 1
        return True
    return False


@njit(cache=True)
def run_chunk(prog, live: np.ndarray, k0: int, k1: int, state: np.ndarray,  # type: ignore[no-untyped-def]
              trial: np.ndarray, oper: np.ndarray, task_params: np.ndarray,
              task_state: np.ndarray, data: np.ndarray, obj: np.ndarray, radius: np.ndarray,
              keypoints: np.ndarray, phase_time: np.ndarray, obs_ring: np.ndarray,
              send_ring: np.ndarray, motor: np.ndarray, signal: np.ndarray,
              decoder: np.ndarray, tremor: np.ndarray, drops: np.ndarray,
              n_drops: np.ndarray, person, work: np.ndarray) -> int:
    """Advance the trials ``live`` (indices) from tick ``k0`` to at most ``k1``; returns how
    many of them are still running. ``prog`` is the controller's
    :class:`~phast.eval.batch.program.ProgramArrays`, ``person`` the participants' draws
    (:class:`~phast.eval.batch.person.PersonArrays`), ``work`` the kernel's scratch space
    (:func:`work_space`)."""
    work = borrow(work)
    sample = work[_SAMPLE:_NOISE]
    noise = work[_NOISE:_ZERO_U]
    zero_u = work[_ZERO_U:_HU]
    hu = work[_HU:_FV]  # the controller's input (world frame)
    fv = work[_FV:]
    mode = prog.mode
    frame = prog.frame
    feat_i, cond_i, cond_v = borrow(prog.feat_i), borrow(prog.cond_i), borrow(prog.cond_v)
    scan_i, scan_f = borrow(prog.scan_i), borrow(prog.scan_f)
    groups, trans = borrow(prog.groups), borrow(prog.trans)
    live, state, trial, oper = borrow(live), borrow(state), borrow(trial), borrow(oper)
    task_params, task_state, data = borrow(task_params), borrow(task_state), borrow(data)
    obj, radius, keypoints = borrow(obj), borrow(radius), borrow(keypoints)
    phase_time, obs_ring, send_ring = borrow(phase_time), borrow(obs_ring), borrow(send_ring)
    motor, signal, decoder = borrow(motor), borrow(signal), borrow(decoder)
    tremor, drops, n_drops = borrow(tremor), borrow(drops), borrow(n_drops)
    switch_s, switch_fail = borrow(person.switch_s), borrow(person.switch_fail)
    spurious_s, n_spurious = borrow(person.spurious_s), borrow(person.n_spurious)
    lapses, n_lapses = borrow(person.lapses), borrow(person.n_lapses)
    running = 0
    for idx in range(live.shape[0]):
        i = live[idx]
        s = state[i]
        if s.done:
            continue
        sc = trial[i]
        op = oper[i]
        tp = task_params[i]
        ts = task_state[i]
        o = obj[i]
        rad = radius[i]
        kps = keypoints[i]
        obs = obs_ring[i]
        sent = send_ring[i]
        sw_s = switch_s[i]
        sw_fail = switch_fail[i]
        lapsing = n_lapses[i] > 0
        c = sc.controlled
        dt = sc.dt
        n_ticks = sc.n_ticks
        end = k1 if k1 < n_ticks else n_ticks
        k = s.k
        while k < end:
            t = k * dt
            _noise(i, k - k0, s, op, motor, signal, decoder, tremor, k, noise)
            dropped = _dropped(i, s, k, drops, n_drops) if n_drops[i] > 0 else False
            lapsed = _lapsed(i, s, k, lapses, n_lapses) if lapsing else False
            spurious = _spurious(i, s, t, spurious_s, n_spurious)
            d_switch, fails = next_switch(s, op, sw_s, sw_fail)
            operator_read(s, op, tp, ts, k, t, obs, sent, o, c, noise, dropped, lapsed,
                          spurious, d_switch, fails, data, sample)
            ok = input_update(s, sc, t, sample[0] != 0.0, int(sample[1]), sample, t)
            if ok:
                hand_input(frame, o, c, s.u, s.u_dims, hu)
                active, cmd = policy_tick(mode, feat_i, cond_i, cond_v, scan_i, scan_f, groups,
                                          trans, s, sc, o, rad, kps, hu, s.u_dims, dt, fv,
                                          data)
                command = safety_apply(s, sc, cmd)
            else:
                active, cmd = policy_tick(mode, feat_i, cond_i, cond_v, scan_i, scan_f, groups,
                                          trans, s, sc, o, rad, kps, zero_u, 3, dt, fv, data)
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
            over = task_step(tp, ts, o, c, dt, data)
            phase_time[i, active + 1] += dt
            if active != s.prev_active:
                if s.prev_active != -2:
                    s.phase_transitions += 1
                s.prev_active = active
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
            if over:
                s.reason = ENDED_BY_TASK
                s.end_s = t + dt
                s.done = 1
                k += 1
                break
            k += 1
        s.k = k
        if not s.done and k >= n_ticks:
            s.done = 1
            s.reason = TICKS_USED_UP
            s.end_s = k * dt
        if not s.done:
            running += 1
    return running
