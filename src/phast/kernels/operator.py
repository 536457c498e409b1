"""The simulated operator (:mod:`phast.inputs.operators`, :mod:`phast.inputs.interfaces`)
for one trial of a batch: what it sees (the task's observations, delayed), what it wants (the
task's plan), how its interface and hand turn that into a sample (the assisted, modal —
world or hand frame, the operator's or the system's switches — and six-axis interfaces,
decoder low-pass, additive and signal-dependent noise growing with fatigue, drop-outs), what
a virtual participant adds (switch durations and failures, unmeant switches, attention
lapses: :mod:`phast.eval.batch.person`), what it logs (intended effort, switch time) and the
uplink delay.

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
def _to_body(w: float, x: float, y: float, z: float, vx: float, vy: float,
             vz: float) -> tuple[float, float, float]:
    """``v`` (world frame) in the frame of orientation ``q``: ``R(q)ᵀ v``
    (``phast.inputs.interfaces._to_body``)."""
    x, y, z = -x, -y, -z
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    return (vx + w * tx + (y * tz - z * ty), vy + w * ty + (z * tx - x * tz),
            vz + w * tz + (x * ty - y * tx))


@njit(cache=True)
def _norm(x: float, y: float, z: float) -> float:
    return math.sqrt(x * x + y * y + z * z)


@njit(cache=True)
def _clip(x: float) -> float:
    return -1.0 if x < -1.0 else (1.0 if x > 1.0 else x)


@njit(cache=True)
def device_spurious(s: Record, op: Record, t: float) -> None:
    """An unmeant switch at ``t`` (``ModalInterface.spurious``): a modal interface's mode
    flips at once, unless a switch is under way; nothing for the other interfaces."""
    if not op.modal or t < s.switch_until:
        return
    s.mode = ROTATE if s.mode == TRANSLATE else TRANSLATE
    s.next_mode = s.mode
    s.spurious_switches += 1


@njit(cache=True)
def device_axes(s: Record, op: Record, t: float, still: bool, obj: np.ndarray, c: int,
                switch_s: float, switch_fails: bool) -> tuple[bool, float, float, float]:
    """The interface's three axes for the current intent (``still``: no motion wanted, the
    intent's ``toward`` kept: an attention lapse); ``False`` while a mode switch is under way
    (``AssistedInterface.axes`` / ``ModalInterface.axes`` / ``SixAxisInterface.axes``).

    ``obj[c]`` is the controlled object's pose now (a hand-frame interface's orientation);
    ``switch_s`` and ``switch_fails`` the duration (s) of the operator's next switch and
    whether it fails to take (``s.switch_i`` counts the switches drawn so far).
    """
    kv = op.k_v
    h = s.i_toward
    if still:
        v0 = v1 = v2 = 0.0
        tilt = 0.0
        l0 = l1 = l2 = 0.0
    else:
        v = s.i_v
        lean = s.i_lean
        v0, v1, v2 = v[0], v[1], v[2]
        tilt = s.i_tilt
        l0, l1, l2 = lean[0], lean[1], lean[2]
    if not op.modal and not op.six:
        kt = tilt * op.k_w
        x, y, z = _saturate(v0 * kv + kt * h[0], v1 * kv + kt * h[1], v2 * kv)
        return True, x, y, z
    kw = op.k_w
    if op.six:
        tv, rw = s.tv, s.rw
        tv[0], tv[1], tv[2] = _saturate(v0 * kv, v1 * kv, v2 * kv)
        rw[0], rw[1], rw[2] = _saturate((-h[1] * tilt + l0) * kw, (h[0] * tilt + l1) * kw,
                                        l2 * kw)
        if _norm(tv[0], tv[1], tv[2]) >= _norm(rw[0], rw[1], rw[2]):
            return True, tv[0], tv[1], tv[2]
        return True, rw[0], rw[1], rw[2]
    if t < s.switch_until:
        return False, 0.0, 0.0, 0.0
    s.mode = s.next_mode
    t0, t1, t2 = v0 * kv, v1 * kv, v2 * kv
    # Tilt about ẑ × toward = (−h_y, h_x, 0) tips the top towards the target.
    r0 = (-h[1] * tilt + l0) * kw
    r1 = (h[0] * tilt + l1) * kw
    r2 = l2 * kw
    if op.hand:
        r0, r1, r2 = _to_body(obj[c, 3], obj[c, 4], obj[c, 5], obj[c, 6], r0, r1, r2)
    dv = math.sqrt(py_square(t0) + py_square(t1) + py_square(t2))
    dr = math.sqrt(py_square(r0) + py_square(r1) + py_square(r2))
    other = dr if s.mode == TRANSLATE else dv
    here = dv if s.mode == TRANSLATE else dr
    if other > op.min_demand and other > op.dominance * here:
        target = ROTATE if s.mode == TRANSLATE else TRANSLATE
        if op.auto:
            s.mode = target
            s.next_mode = target
            s.auto_switches += 1
        else:
            s.switch_i += 1
            s.next_mode = s.mode if switch_fails else target
            s.switch_until = t + switch_s
            s.switch_s += switch_s
            s.mode_switches += 1
            return False, 0.0, 0.0, 0.0
    if s.mode == TRANSLATE:
        x, y, z = _saturate(t0, t1, t2)
    else:
        x, y, z = _saturate(r0, r1, r2)
    return True, x, y, z


@njit(cache=True)
def device_sample(sample: np.ndarray, present: bool, s: Record, op: Record, x: float,
                  y: float, z: float) -> None:
    """An interface's sample of the axes ``(x, y, z)`` (``interface.sample``) into ``sample``:
    present, dims, 6 components."""
    sample[0] = 1.0 if present else 0.0
    if not op.modal and not op.six:
        sample[1] = 3.0
        sample[2] = x
        sample[3] = y
        sample[4] = z
        sample[5] = 0.0
        sample[6] = 0.0
        sample[7] = 0.0
        return
    sample[1] = 6.0
    if op.six:
        tv, rw = s.tv, s.rw
        if _norm(tv[0], tv[1], tv[2]) >= _norm(rw[0], rw[1], rw[2]):
            sample[2] = x
            sample[3] = y
            sample[4] = z
            sample[5] = _clip(rw[0] + (x - tv[0]))
            sample[6] = _clip(rw[1] + (y - tv[1]))
            sample[7] = _clip(rw[2] + (z - tv[2]))
        else:
            sample[2] = _clip(tv[0] + (x - rw[0]))
            sample[3] = _clip(tv[1] + (y - rw[1]))
            sample[4] = _clip(tv[2] + (z - rw[2]))
            sample[5] = x
            sample[6] = y
            sample[7] = z
        return
    for j in range(2, 8):
        sample[j] = 0.0
    at = 2 if s.mode == TRANSLATE else 5
    sample[at] = x
    sample[at + 1] = y
    sample[at + 2] = z


@njit(cache=True)
def next_switch(s: Record, op: Record, switch_s: np.ndarray,
                switch_fail: np.ndarray) -> tuple[float, bool]:
    """The duration (s) of the operator's next mode switch and whether it fails to take: the
    trial's draws (``switch_s``, ``switch_fail``) in turn, then the interface's fixed time
    (``ModalInterface.set_draws``)."""
    i = s.switch_i
    if i < op.switch_draws:
        return switch_s[i], switch_fail[i]
    return op.switch_time_s, False


@njit(cache=True)
def operator_read(s: Record, op: Record, tp: Record, ts: Record, k: int, t: float,
                  obs_ring: np.ndarray, send_ring: np.ndarray, obj: np.ndarray, c: int,
                  noise: np.ndarray, dropped: bool, lapsed: bool, spurious: bool,
                  switch_s: float, switch_fails: bool, data: np.ndarray,
                  out: np.ndarray) -> None:
    """The operator's reading at tick ``k`` (time ``t``): the sample that reaches the input
    stage now, written to ``out`` (present, dims, 6 components) (``SimulatedOperator.read``).

    ``noise`` holds this tick's additive noise (3), signal-dependent draws scaled (3) and
    decoder noise (3); ``tp``, ``ts`` and ``data`` are the task's (its perception and plan);
    ``obj[c]`` is the controlled object's pose now. This tick's draws of the participant
    (:class:`~phast.eval.batch.person.PersonArrays`, read by the loop): whether the sample is
    ``dropped``, the operator ``lapsed``, an unmeant switch is due (``spurious``), and its
    next switch's duration and failure (:func:`next_switch`).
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
    if spurious:
        device_spurious(s, op, t)
    moving, x, y, z = device_axes(s, op, t, lapsed, obj, c, switch_s, switch_fails)
    if s.mode != s.seen_mode:
        s.seen_mode = s.mode
        lp = s.lp
        lp[0] = 0.0  # the decoder starts afresh in the new mode
        lp[1] = 0.0
        lp[2] = 0.0
    if not moving:
        device_sample(out, True, s, op, 0.0, 0.0, 0.0)
    else:
        mag = math.sqrt(x * x + y * y + z * z)
        s.intent_effort += mag * op.dt
        grow = 1.0 + op.fatigue * t
        if op.decoding:
            a = op.decoder_alpha
            lp = s.lp
            lp[0] = lp[0] + a * (x + grow * noise[6] - lp[0])
            lp[1] = lp[1] + a * (y + grow * noise[7] - lp[1])
            lp[2] = lp[2] + a * (z + grow * noise[8] - lp[2])
            x, y, z = lp[0], lp[1], lp[2]
            mag = math.sqrt(x * x + y * y + z * z)
        x += grow * (noise[0] + mag * noise[3])
        y += grow * (noise[1] + mag * noise[4])
        z += grow * (noise[2] + mag * noise[5])
        x = -1.0 if x < -1.0 else (1.0 if x > 1.0 else x)
        y = -1.0 if y < -1.0 else (1.0 if y > 1.0 else y)
        z = -1.0 if z < -1.0 else (1.0 if z > 1.0 else z)
        device_sample(out, not dropped, s, op, x, y, z)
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
