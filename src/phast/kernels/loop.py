"""The closed loop for a batch of trials (:mod:`phast.runtime.loop`), one time chunk at a time.

:func:`run_chunk` advances every live trial from tick ``k0`` to tick ``k1`` (or to its end):
per tick the operator's noise, its reading (the task's perception and plan through the hooks
of :mod:`phast.arith.tasks`, the participant's draws), the input stage, the controller, the
safety stage, the arm, the task's step and the loop's metrics (path, effort, phase time and
phase transitions), in the reference loop's order. Trials run one after
another inside the chunk (each trial's state stays in the cache); a trial that ends is
marked ``done`` and skipped from then on. The chunk's noise arrays hold ticks
``k0 .. k1 - 1``, so memory does not grow with the trial length.

The arrays a chunk is given are the caller's, held for the call; the kernels allocate
nothing and count no references (:mod:`phast.kernels.compiled`).
"""

from __future__ import annotations

import math

import numpy as np

from phast.arith.operator import (
    SAMPLE_FIELDS,
    interval_cursor,
    next_switch,
    noise_tick,
    operator_read,
)
from phast.arith.tasks import task_step
from phast.kernels.compiled import kernel
from phast.kernels.policy import SCRATCH, hand_input, policy_tick
from phast.kernels.records import (
    ENDED_BY_TASK,
    FAULT,
    TICKS_USED_UP,
    pose_at,
)
from phast.kernels.robot import robot_step
from phast.kernels.stages import input_update, safety_apply

_SAMPLE = 0
_HU = _SAMPLE + SAMPLE_FIELDS
_GOALS = _HU + 6


def work_space() -> np.ndarray:
    """The scratch space of :func:`run_chunk`: a sample, the controller's input (zero while the
    input stage holds) and the controller's own (:data:`~phast.kernels.policy.SCRATCH`).

    The caller allocates it: the kernels allocate nothing (:mod:`phast.kernels.compiled`).
    """
    return np.zeros(_GOALS + SCRATCH)


@kernel
def _row(buffer: np.ndarray, kk: int) -> int:
    """Row ``kk`` of a chunk's noise buffer, or its one row (a stream the trials lack)."""
    return kk if buffer.shape[0] > 1 else 0


@kernel
def run_chunk(prog, live: np.ndarray, k0: int, k1: int, state: np.ndarray,  # type: ignore[no-untyped-def]
              trial: np.ndarray, oper: np.ndarray, task_params: np.ndarray,
              task_state: np.ndarray, data: np.ndarray, obj: np.ndarray, radius: np.ndarray,
              keypoints: np.ndarray, phase_time: np.ndarray, obs_ring: np.ndarray,
              send_ring: np.ndarray, motor: np.ndarray, signal: np.ndarray,
              decoder: np.ndarray, tremor: np.ndarray, drops: np.ndarray,
              n_drops: np.ndarray, person, nodes, work: np.ndarray) -> int:
    """Advance the trials ``live`` (indices) from tick ``k0`` to at most ``k1``; returns how
    many of them are still running. ``prog`` is the controller's
    :class:`~phast.kernels.records.ProgramArrays`, ``person`` the participants' draws
    (:class:`~phast.eval.batch.person.PersonArrays`), ``nodes`` the trials' node arrays
    (:class:`~phast.kernels.policy.NodeArrays`), ``work`` the kernel's scratch space
    (:func:`work_space`)."""
    sample = work[_SAMPLE:_HU]
    hu = work[_HU:_GOALS]  # the controller's input (world frame)
    scratch = work[_GOALS:]
    frame = prog.frame
    switch_s, switch_fail = person.switch_s, person.switch_fail
    spurious_s, n_spurious = person.spurious_s, person.n_spurious
    lapses, n_lapses = person.lapses, person.n_lapses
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
        dr = drops[i]
        nd = n_drops[i]
        la = lapses[i]
        nl = n_lapses[i]
        sp = spurious_s[i]
        n_sp = n_spurious[i]
        mo, si, de, tr = motor[i], signal[i], decoder[i], tremor[i]
        while k < end:
            t = k * dt
            kk = k - k0
            noise = noise_tick(s, op, k, mo[_row(mo, kk)], si[_row(si, kk)], de[_row(de, kk)],
                               tr[_row(tr, kk)])
            dropped = False
            if nd > 0:
                s.drop_next, dropped = interval_cursor(dr, nd, s.drop_next, k)
            lapsed = False
            if lapsing:
                s.lapse_next, lapsed = interval_cursor(la, nl, s.lapse_next, k)
            spurious = False
            j = s.spurious_next
            if j < n_sp and t >= sp[j]:
                s.spurious_next = j + 1
                spurious = True
            d_switch, fails = next_switch(s, op, sw_s, sw_fail)
            operator_read(s, op, tp, ts, k, t, pose_at(o[c]), obs, sent, noise, dropped,
                          lapsed, spurious, d_switch, fails, data, sample)
            ok = input_update(s, sc, t, sample[0] != 0.0, int(sample[1]), sample, t)
            if ok:
                hand_input(frame, o, c, s.u, s.u_dims, hu)
                dims = s.u_dims
            else:
                for j in range(6):
                    hu[j] = 0.0
                dims = 3
            active, cmd = policy_tick(prog, s, sc, o, rad, kps, i, nodes, hu, dims, dt,
                                      scratch, data)
            if ok:
                command = safety_apply(s, sc, cmd)
            else:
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
            over = task_step(tp, ts, pose_at(o[c]), dt, data)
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
