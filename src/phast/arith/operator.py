"""The simulated operator's arithmetic: its noise, its input interface and its reading.

:class:`~phast.inputs.operators.SimulatedOperator` describes the operator (docs/design.md §8)
and :mod:`phast.inputs.interfaces` the interfaces; this is what both engines compute with
them, once per tick (:func:`operator_read`):

1. what it **sees**: the task's observation now (``task_perceive``) into a ring of
   ``see + 1`` rows, so that it acts on what it saw ``see`` ticks ago;
2. what it **wants**: every ``every`` ticks (or, working by move and wait, when its last move
   is done and visible) the task's plan decides on the observation it sees
   (``task_decide``), which writes the intent into the operator's record (``intent_v``,
   ``intent_w``, ``intent_push``: :func:`~phast.arith.tasks.intend`);
3. how its **interface** turns the intent into three axes (:func:`interface_axes`): assisted
   (``v / v_full + push / ω_full``), modal (translation or rotation, with the operator's or
   the system's mode switches, the rotation in the world's or the hand's frame) or six-axis;
   what a participant adds (an attention lapse: no motion meant; an unmeant switch; a
   switch's drawn duration and failure);
4. how its **hand and device add error**: the decoder's low-pass (started afresh in a new
   mode), the hand's additive noise and the signal-dependent noise, both growing with
   fatigue, clipped to [-1, 1]; a drop-out sends nothing; the uplink delays the sample by
   ``send`` ticks (a ring of ``send + 1`` samples).

A sample is a row ``(present, dims, u0 … u5)`` (:data:`SAMPLE_FIELDS`). The noise of a tick
comes in as unit draws (:class:`~phast.inputs.noise.TrialNoise` draws them a chunk at a time)
and is filtered here (:func:`noise_tick`: the low-pass of the hand's noise and the decoder's
AR(1), the recursions ``scipy.signal.lfilter`` computes).
"""

from __future__ import annotations

import math
from typing import Any

from phast.arith import jitable
from phast.arith.records import F8, I8, RecordType, field
from phast.arith.tasks import task_decide, task_perceive

TRANSLATE, ROTATE = 0, 1
SAMPLE_FIELDS = 8
"""A sample: present (0/1), dims (3 or 6), then 6 components."""

OPERATOR = RecordType("Operator", [
    field("see", I8), field("send", I8), field("every", I8, default=1),
    field("move_wait", I8), field("loop_delay_s"),
    # noise: the hand's (low-pass white), tremor, signal-dependent, the decoder's AR(1)
    field("motor", I8), field("motor_filtered", I8), field("motor_a", default=1.0),
    field("motor_c"), field("motor_scale"), field("motor_sigma"), field("tremor", I8),
    field("signal", I8), field("signal_noise"), field("decoder", I8), field("decoder_phi"),
    field("decoder_drive"), field("decoder_sigma"), field("decoding", I8),
    field("decoder_alpha", default=1.0),
    field("fatigue"),  # growth of the hand's and the decoder's noise, per s of trial time
    field("dt"),  # the period the intended effort integrates over
    # the input interface: modal (a mode button), hand (rotation about the controlled
    # object's axes), auto (the system switches the mode), six (simultaneous 6-D)
    field("modal", I8), field("hand", I8), field("auto", I8), field("six", I8),
    field("k_v"), field("k_w"), field("switch_time_s"), field("dominance"),
    field("min_demand"),
    field("switch_draws", I8),  # switches with a drawn duration and failure
], "A simulated operator's constants: delays (ticks), noise filters, fatigue, the interface.")

OPERATOR_STATE = RecordType("OperatorState", [
    # the intent (m/s, rad/s) and move-and-wait
    field("intent_v", F8, 3), field("intent_w", F8, 3), field("intent_push", F8, 3),
    field("hold_until", default=-1.0), field("wait_until", default=-1.0),
    # the interface
    field("mode", I8), field("next_mode", I8), field("switch_until", default=-math.inf),
    field("mode_switches", I8), field("switch_i", I8), field("switch_s"),
    field("spurious_switches", I8), field("auto_switches", I8),
    field("tv", F8, 3), field("rw", F8, 3),  # a six-axis interface's translation, rotation
    # the noise filters; the mode the decoder's low-pass ran in
    field("seen_mode", I8), field("lp", F8, 3), field("motor_z", F8, 3),
    field("decoder_z", F8, 3),
    # cursors into the participant's draws, and what the operator logs
    field("drop_next", I8), field("spurious_next", I8), field("lapse_next", I8),
    field("intent_effort"),
], "A simulated operator's state: its intent, its interface, its noise filters, its log.")


@jitable
def saturate(x: float, y: float, z: float) -> tuple[float, float, float]:
    """``(x, y, z)`` shortened to unit length if longer."""
    n = math.sqrt(x * x + y * y + z * z)
    if n > 1.0:
        return (x / n, y / n, z / n)
    return (x, y, z)


@jitable
def clip(x: float) -> float:
    return -1.0 if x < -1.0 else (1.0 if x > 1.0 else x)


@jitable
def to_body(q: Any, vx: float, vy: float, vz: float) -> tuple[float, float, float]:
    """``v`` (world frame) in the frame of orientation ``q``: ``R(q)ᵀ v``."""
    w, x, y, z = q
    x, y, z = -x, -y, -z
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    return (vx + w * tx + (y * tz - z * ty), vy + w * ty + (z * tx - x * tz),
            vz + w * tz + (x * ty - y * tx))


@jitable
def _noise_axis(s: Any, op: Any, k: int, j: int, motor: float, signal: float, decoder: float,
                tremor: float) -> tuple[float, float, float]:
    """Axis ``j`` of :func:`noise_tick` from its unit draws (a stream the operator lacks is
    not read)."""
    m = 0.0
    if op.motor:
        if op.motor_filtered:
            y = s.motor_z[j] + op.motor_a * motor
            s.motor_z[j] = y * op.motor_c
            m = y * op.motor_scale
        else:
            m = op.motor_sigma * motor
    additive = m + (tremor if op.tremor else 0.0)
    scaled = signal * op.signal_noise if op.signal else 0.0
    d = 0.0
    if op.decoder:
        drive = op.decoder_sigma * decoder if k == 0 else op.decoder_drive * decoder
        d = s.decoder_z[j] + drive
        s.decoder_z[j] = d * op.decoder_phi
    return additive, scaled, d


@jitable
def noise_tick(s: Any, op: Any, k: int, motor: Any, signal: Any, decoder: Any,
               tremor: Any) -> tuple[float, float, float, float, float, float, float, float,
                                     float]:
    """Tick ``k``'s noise from its unit draws (rows of 3), advancing the filters: the hand's
    additive noise and tremor (3), the scaled signal-dependent draws (3), the decoder's
    noise (3)."""
    a0, g0, d0 = _noise_axis(s, op, k, 0, motor[0], signal[0], decoder[0], tremor[0])
    a1, g1, d1 = _noise_axis(s, op, k, 1, motor[1], signal[1], decoder[1], tremor[1])
    a2, g2, d2 = _noise_axis(s, op, k, 2, motor[2], signal[2], decoder[2], tremor[2])
    return (a0, a1, a2, g0, g1, g2, d0, d1, d2)


@jitable
def interval_cursor(intervals: Any, n: int, cursor: int, k: int) -> tuple[int, bool]:
    """The first of the ``n`` tick intervals ``[a, b)`` (rows of ``intervals``, in order)
    from ``cursor`` on that has not ended at tick ``k`` (the next call's cursor), and whether
    tick ``k`` is inside it."""
    while cursor < n and intervals[cursor][1] <= k:
        cursor += 1
    return cursor, cursor < n and intervals[cursor][0] <= k


@jitable
def next_switch(s: Any, op: Any, durations: Any, fails: Any) -> tuple[float, bool]:
    """The duration (s) of the operator's next mode switch and whether it fails to take: the
    trial's draws in turn, then the interface's fixed time."""
    i = s.switch_i
    if i < op.switch_draws:
        return durations[i], fails[i]
    return op.switch_time_s, False


@jitable
def interface_spurious(s: Any, op: Any, t: float) -> None:
    """An unmeant switch at ``t``: a modal interface's mode flips at once, unless a switch is
    under way; nothing for the other interfaces."""
    if not op.modal or t < s.switch_until:
        return
    s.mode = ROTATE if s.mode == TRANSLATE else TRANSLATE
    s.next_mode = s.mode
    s.spurious_switches += 1


@jitable
def interface_axes(s: Any, op: Any, t: float, still: bool, quat: Any, switch_s: float,
                   switch_fails: bool) -> tuple[bool, float, float, float]:
    """The interface's three axes for the intent (``still``: no motion meant, an attention
    lapse); ``False`` while a mode switch is under way. ``quat`` is the controlled object's
    orientation (a hand-frame interface's frame); ``switch_s`` and ``switch_fails`` the
    duration and failure of the operator's next switch."""
    if still:
        v0 = v1 = v2 = 0.0
        w0 = w1 = w2 = 0.0
        p0 = p1 = p2 = 0.0
    else:
        v, w, p = s.intent_v, s.intent_w, s.intent_push
        v0, v1, v2 = v[0], v[1], v[2]
        w0, w1, w2 = w[0], w[1], w[2]
        p0, p1, p2 = p[0], p[1], p[2]
    kv = op.k_v
    kw = op.k_w
    if not op.modal and not op.six:
        x, y, z = saturate(v0 * kv + p0 * kw, v1 * kv + p1 * kw, v2 * kv + p2 * kw)
        return True, x, y, z
    if op.six:
        tv, rw = s.tv, s.rw
        tv[0], tv[1], tv[2] = saturate(v0 * kv, v1 * kv, v2 * kv)
        rw[0], rw[1], rw[2] = saturate(w0 * kw, w1 * kw, w2 * kw)
        if norm3(tv[0], tv[1], tv[2]) >= norm3(rw[0], rw[1], rw[2]):
            return True, tv[0], tv[1], tv[2]
        return True, rw[0], rw[1], rw[2]
    if t < s.switch_until:
        return False, 0.0, 0.0, 0.0
    s.mode = s.next_mode
    t0, t1, t2 = v0 * kv, v1 * kv, v2 * kv
    r0, r1, r2 = w0 * kw, w1 * kw, w2 * kw
    if op.hand:
        r0, r1, r2 = to_body(quat, r0, r1, r2)
    dv = norm3(t0, t1, t2)
    dr = norm3(r0, r1, r2)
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
        x, y, z = saturate(t0, t1, t2)
    else:
        x, y, z = saturate(r0, r1, r2)
    return True, x, y, z


@jitable
def norm3(x: float, y: float, z: float) -> float:
    return math.sqrt(x * x + y * y + z * z)


@jitable
def interface_sample(out: Any, present: bool, s: Any, op: Any, x: float, y: float,
                     z: float) -> None:
    """The interface's sample of the (noisy) axes ``(x, y, z)`` into ``out``: an assisted
    interface sends them; a modal one in the half of its mode, the other half zero; a
    six-axis one the larger command with them, the other with the same error."""
    out[0] = 1.0 if present else 0.0
    if not op.modal and not op.six:
        out[1] = 3.0
        out[2] = x
        out[3] = y
        out[4] = z
        out[5] = 0.0
        out[6] = 0.0
        out[7] = 0.0
        return
    out[1] = 6.0
    if op.six:
        tv, rw = s.tv, s.rw
        if norm3(tv[0], tv[1], tv[2]) >= norm3(rw[0], rw[1], rw[2]):
            out[2] = x
            out[3] = y
            out[4] = z
            out[5] = clip(rw[0] + (x - tv[0]))
            out[6] = clip(rw[1] + (y - tv[1]))
            out[7] = clip(rw[2] + (z - tv[2]))
        else:
            out[2] = clip(tv[0] + (x - rw[0]))
            out[3] = clip(tv[1] + (y - rw[1]))
            out[4] = clip(tv[2] + (z - rw[2]))
            out[5] = x
            out[6] = y
            out[7] = z
        return
    for j in range(2, 8):
        out[j] = 0.0
    at = 2 if s.mode == TRANSLATE else 5
    out[at] = x
    out[at + 1] = y
    out[at + 2] = z


@jitable
def operator_read(s: Any, op: Any, tp: Any, ts: Any, k: int, t: float, pose: Any,
                  obs_ring: Any, send_ring: Any, noise: Any, dropped: bool, lapsed: bool,
                  spurious: bool, switch_s: float, switch_fails: bool, data: Any,
                  out: Any) -> None:
    """The operator's reading at tick ``k`` (time ``t``, the controlled object at ``pose``):
    the sample that reaches the input stage now into ``out`` (module docstring).

    ``tp``, ``ts`` and ``data`` are the task's (its perception and plan); ``noise`` the
    tick's (:func:`noise_tick`); this tick's draws of the participant: whether the sample is
    ``dropped``, the operator ``lapsed``, an unmeant switch is due (``spurious``), and the
    duration and failure of its next switch (:func:`next_switch`).
    """
    see = op.see
    task_perceive(tp, ts, pose, obs_ring, k % (see + 1))
    seen = (k - see) % (see + 1) if k >= see else 0
    if op.move_wait:
        if t >= s.wait_until:
            hold = task_decide(tp, ts, s, obs_ring, seen, t, data)
            s.hold_until = t + hold
            s.wait_until = s.hold_until + op.loop_delay_s + 0.1
        elif t >= s.hold_until:
            for j in range(3):
                s.intent_v[j] = 0.0
                s.intent_w[j] = 0.0
                s.intent_push[j] = 0.0
    elif k % op.every == 0:
        task_decide(tp, ts, s, obs_ring, seen, t, data)
    if spurious:
        interface_spurious(s, op, t)
    moving, x, y, z = interface_axes(s, op, t, lapsed, pose[1], switch_s, switch_fails)
    if s.mode != s.seen_mode:
        s.seen_mode = s.mode
        lp = s.lp
        lp[0] = 0.0  # the decoder starts afresh in the new mode
        lp[1] = 0.0
        lp[2] = 0.0
    if not moving:
        interface_sample(out, True, s, op, 0.0, 0.0, 0.0)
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
        x = clip(x + grow * (noise[0] + mag * noise[3]))
        y = clip(y + grow * (noise[1] + mag * noise[4]))
        z = clip(z + grow * (noise[2] + mag * noise[5]))
        interface_sample(out, not dropped, s, op, x, y, z)
    send = op.send
    if send > 0:
        row = send_ring[k % (send + 1)]
        for j in range(SAMPLE_FIELDS):
            row[j] = out[j]
        if k < send:
            out[0] = 0.0
            return
        row = send_ring[(k - send) % (send + 1)]
        for j in range(SAMPLE_FIELDS):
            out[j] = row[j]
