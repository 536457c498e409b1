"""The simulated operator (:mod:`phast.inputs.operators`, :mod:`phast.inputs.interfaces`)
for one trial of a batch: what it sees (the task's observations, delayed), what it wants (the
task's plan), how its interface and hand turn that into a sample (assisted or modal
interface, decoder low-pass, additive and signal-dependent noise, drop-outs) and the uplink
delay.

An observation is a row of the task's width kept in a ring of ``see + 1`` rows
(:func:`~phast.kernels.task.task_perceive` fills it, :func:`~phast.kernels.task.task_decide`
reads it); a sample waiting for the uplink is a row of
:data:`~phast.kernels.records.SAMPLE_FIELDS` in a ring of ``send + 1`` rows.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from phast.kernels.mathlib import py_square
from phast.kernels.records import Record
from phast.kernels.task import task_decide, task_perceive

TRANSLATE, ROTATE = 0, 1


@njit(cache=True)
def _saturate(x: float, y: float, z: float) -> tuple[float, float, float]:
    n = math.sqrt(x * x + y * y + z * z)
    if n > 1.0:
        return (x / n, y / n, z / n)
    return (x, y, z)


@njit(cache=True)
def device_axes(s: Record, op: Record, t: float) -> tuple[bool, float, float, float]:
    """The interface's three axes for the current intent; ``False`` while a mode switch is
    under way (``AssistedInterface.axes`` / ``ModalInterface.axes``)."""
    kv = op.k_v
    v = s.i_v
    h = s.i_toward
    if not op.modal:
        kt = s.i_tilt * op.k_w
        x, y, z = _saturate(v[0] * kv + kt * h[0], v[1] * kv + kt * h[1], v[2] * kv)
        return True, x, y, z
    if t < s.switch_until:
        return False, 0.0, 0.0, 0.0
    s.mode = s.next_mode
    t0, t1, t2 = v[0] * kv, v[1] * kv, v[2] * kv
    kw = op.k_w
    tilt = s.i_tilt
    lean = s.i_lean
    r0 = (-h[1] * tilt + lean[0]) * kw
    r1 = (h[0] * tilt + lean[1]) * kw
    r2 = lean[2] * kw
    dv = math.sqrt(py_square(t0) + py_square(t1) + py_square(t2))
    dr = math.sqrt(py_square(r0) + py_square(r1) + py_square(r2))
    other = dr if s.mode == TRANSLATE else dv
    here = dv if s.mode == TRANSLATE else dr
    if other > op.min_demand and other > op.dominance * here:
        s.next_mode = ROTATE if s.mode == TRANSLATE else TRANSLATE
        s.switch_until = t + op.switch_time_s
        s.mode_switches += 1
        return False, 0.0, 0.0, 0.0
    if s.mode == TRANSLATE:
        x, y, z = _saturate(t0, t1, t2)
    else:
        x, y, z = _saturate(r0, r1, r2)
    return True, x, y, z


@njit(cache=True)
def _put(sample: np.ndarray, present: bool, modal: int, mode: int, x: float, y: float,
         z: float) -> None:
    """An interface's sample (``interface.sample``) into ``sample``: present, dims, 6
    components."""
    sample[0] = 1.0 if present else 0.0
    if not modal:
        sample[1] = 3.0
        sample[2] = x
        sample[3] = y
        sample[4] = z
        return
    sample[1] = 6.0
    for j in range(2, 8):
        sample[j] = 0.0
    at = 2 if mode == TRANSLATE else 5
    sample[at] = x
    sample[at + 1] = y
    sample[at + 2] = z


@njit(cache=True)
def operator_read(s: Record, op: Record, tp: Record, ts: Record, k: int, t: float,
                  obs_ring: np.ndarray, send_ring: np.ndarray, obj: np.ndarray, c: int,
                  noise: np.ndarray, dropped: bool, data: np.ndarray, out: np.ndarray) -> None:
    """The operator's reading at tick ``k`` (time ``t``): the sample that reaches the input
    stage now, written to ``out`` (present, dims, 6 components) (``SimulatedOperator.read``).

    ``noise`` holds this tick's additive noise (3), signal-dependent draws scaled (3) and
    decoder noise (3); ``tp``, ``ts`` and ``data`` are the task's (its perception and plan).
    """
    see = op.see
    task_perceive(tp, ts, obj, c, obs_ring, k % (see + 1))
    seen = (k - see) % (see + 1) if k >= see else 0
    if op.move_wait:
        if t >= s.wait_until:
            hold = task_decide(tp, ts, s, obs_ring, seen, t, data)
            s.hold_until = t + hold
            s.wait_until = s.hold_until + op.loop_delay_s + 0.1
        elif t >= s.hold_until:
            for j in range(3):
                s.i_v[j] = 0.0
                s.i_lean[j] = 0.0
            s.i_tilt = 0.0
    elif k % op.every == 0:
        task_decide(tp, ts, s, obs_ring, seen, t, data)
    moving, x, y, z = device_axes(s, op, t)
    if not moving:
        _put(out, True, op.modal, s.mode, 0.0, 0.0, 0.0)
    else:
        if op.decoding:
            a = op.decoder_alpha
            lp = s.lp
            lp[0] = lp[0] + a * (x + noise[6] - lp[0])
            lp[1] = lp[1] + a * (y + noise[7] - lp[1])
            lp[2] = lp[2] + a * (z + noise[8] - lp[2])
            x, y, z = lp[0], lp[1], lp[2]
        mag = math.sqrt(x * x + y * y + z * z)
        x += noise[0] + mag * noise[3]
        y += noise[1] + mag * noise[4]
        z += noise[2] + mag * noise[5]
        x = -1.0 if x < -1.0 else (1.0 if x > 1.0 else x)
        y = -1.0 if y < -1.0 else (1.0 if y > 1.0 else y)
        z = -1.0 if z < -1.0 else (1.0 if z > 1.0 else z)
        _put(out, not dropped, op.modal, s.mode, x, y, z)
    send = op.send
    if send > 0:
        slot = k % (send + 1)
        for j in range(8):
            send_ring[slot, j] = out[j]
        if k < send:
            out[0] = 0.0
            return
        slot = (k - send) % (send + 1)
        for j in range(8):
            out[j] = send_ring[slot, j]
