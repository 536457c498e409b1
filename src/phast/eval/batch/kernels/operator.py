"""The simulated operator (:mod:`phast.inputs.operators`, :mod:`phast.inputs.devices`) for
one trial of a batch: what it sees (delayed observations), what it wants (the pouring plan),
how its device and hand turn that into a sample (assisted or modal device, decoder
low-pass, additive and signal-dependent noise, drop-outs) and the uplink delay.

An observation is a row of :data:`~phast.eval.batch.layout.OBS_FIELDS` numbers kept in a
ring of ``see + 1`` rows; a sample waiting for the uplink is a row of
:data:`~phast.eval.batch.layout.SAMPLE_FIELDS` in a ring of ``send + 1`` rows.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from phast.eval.batch.kernels.liquid import pour_onset_deg
from phast.eval.batch.kernels.mathlib import hypot, py_square
from phast.eval.batch.layout import Record

RAD_TO_DEG = 180.0 / math.pi
DEG_TO_RAD = math.pi / 180.0
TRANSLATE, ROTATE = 0, 1
# Observation row layout.
O_CENTRE, O_AXIS, O_IN_BOTTLE, O_POURED, O_SPILLED, O_HEAD, O_FLOW, O_INTO_CUP, \
    O_HAS_LANDING, O_LANDING = 0, 3, 6, 7, 8, 9, 10, 11, 12, 13


@njit(cache=True)
def observe(ring: np.ndarray, r: int, s: Record, obj: np.ndarray, c: int) -> None:
    """What the operator sees now (``phast.inputs.operators.observe``) of the bottle
    ``obj[c]``, into row ``r`` of ``ring`` (indexed, not sliced: no views on the hot path)."""
    w, x, y, z = obj[c, 3], obj[c, 4], obj[c, 5], obj[c, 6]
    ring[r, 0] = obj[c, 0]
    ring[r, 1] = obj[c, 1]
    ring[r, 2] = obj[c, 2]
    ring[r, 3] = 2.0 * (x * z + w * y)
    ring[r, 4] = 2.0 * (y * z - w * x)
    ring[r, 5] = 1.0 - 2.0 * (x * x + y * y)
    ring[r, O_IN_BOTTLE] = s.in_bottle_ml
    ring[r, O_POURED] = s.poured_ml
    ring[r, O_SPILLED] = s.spilled_ml
    ring[r, O_HEAD] = s.head_m
    ring[r, O_FLOW] = s.flow_ml_s
    ring[r, O_INTO_CUP] = s.into_cup
    ring[r, O_HAS_LANDING] = s.has_landing
    ring[r, O_LANDING] = s.landing[0]
    ring[r, O_LANDING + 1] = s.landing[1]


@njit(cache=True)
def _lean(a0: float, a1: float, a2: float, h0: float, h1: float,
          gain: float) -> tuple[float, float, float]:
    """The rotation that removes the bottle's sideways lean (``PouringPlan._lean``)."""
    px, py = -h1, h0
    side = a0 * px + a1 * py
    dx, dy, dz = a0 - side * px, a1 - side * py, a2
    n = math.sqrt(dx * dx + dy * dy + dz * dz)
    if n < 1e-6 or abs(side) < 1e-3:
        return (0.0, 0.0, 0.0)
    dx, dy, dz = dx / n, dy / n, dz / n
    return (gain * (a1 * dz - a2 * dy), gain * (a2 * dx - a0 * dz), gain * (a0 * dy - a1 * dx))


@njit(cache=True)
def _intent(s: Record, vx: float, vy: float, vz: float, tilt: float,
            lean: tuple[float, float, float], h: np.ndarray) -> None:
    s.i_v[0] = vx
    s.i_v[1] = vy
    s.i_v[2] = vz
    s.i_tilt = tilt
    s.i_lean[0] = lean[0]
    s.i_lean[1] = lean[1]
    s.i_lean[2] = lean[2]
    s.i_toward[0] = h[0]
    s.i_toward[1] = h[1]
    s.i_toward[2] = h[2]


@njit(cache=True)
def decide(s: Record, op: Record, ring: np.ndarray, r: int, now: float,
           onset: np.ndarray) -> float:
    """The plan's decision at ``now`` on the observation ``ring[r]`` (``PouringPlan.decide``):
    sets the intent, returns how long a move-and-wait operator holds it (s)."""
    cc = op.cup_centre
    c0, c1, c2 = ring[r, 0], ring[r, 1], ring[r, 2]
    hx = cc[0] - c0
    hy = cc[1] - c1
    n = hypot(hx, hy)
    h = s.toward
    if n > 1e-6:
        h[0] = hx / n
        h[1] = hy / n
        h[2] = 0.0
    back = op.stance_back_m
    g0 = cc[0] - back * h[0] + s.offset[0]
    g1 = cc[1] - back * h[1] + s.offset[1]
    g2 = cc[2] + op.stance_up_m
    ex, ey, ez = g0 - c0, g1 - c1, g2 - c2
    err = math.sqrt(ex * ex + ey * ey + ez * ez)
    if err < op.near_m:
        s.in_position = 1
    elif err > op.far_m:
        s.in_position = 0
    flow = ring[r, O_FLOW]
    flowing = flow > 0.0
    lean = _lean(ring[r, 3], ring[r, 4], ring[r, 5], h[0], h[1], op.lean_gain)
    w_full = op.nominal_rate
    since = now - s.last_decision
    elapsed = since if since > 0.0 else 0.0
    s.last_decision = now
    if ring[r, O_POURED] >= op.target_ml:
        _intent(s, 0.0, 0.0, 0.0, -op.tilt_fast * w_full, lean, h)
        return 0.5
    if flowing and not ring[r, O_INTO_CUP]:
        if ring[r, O_HAS_LANDING]:
            mx = ring[r, O_LANDING] - cc[0]
            my = ring[r, O_LANDING + 1] - cc[1]
            o = s.offset[0] - 0.02 * mx
            o = -0.05 if o < -0.05 else o
            s.offset[0] = 0.05 if o > 0.05 else o
            o = s.offset[1] - 0.02 * my
            o = -0.05 if o < -0.05 else o
            s.offset[1] = 0.05 if o > 0.05 else o
        _intent(s, 0.0, 0.0, 0.0, -op.tilt_slow * w_full, lean, h)
        return 0.3
    if not (s.in_position or flowing):
        r = err / op.slow_m
        speed = op.nominal_speed * (r if r < 1.0 else 1.0)
        k = speed / err if err > 1e-9 else 0.0
        _intent(s, ex * k, ey * k, ez * k, 0.0, lean, h)
        return 0.95 * err / (1e-9 if speed < 1e-9 else speed)
    a2 = ring[r, 5]
    a2 = a2 if a2 > -1.0 else -1.0
    a2 = a2 if a2 < 1.0 else 1.0
    tilt = math.acos(a2) * RAD_TO_DEG
    onset_deg = pour_onset_deg(onset, ring[r, O_IN_BOTTLE], op.capacity_ml)
    if not flowing:
        to_go = onset_deg - tilt
        if to_go > op.caution_deg:
            rate = op.tilt_fast * w_full
            _intent(s, 0.0, 0.0, 0.0, rate, lean, h)
            return (to_go - 0.5 * op.caution_deg) * DEG_TO_RAD / rate
        rate = op.tilt_slow * w_full
        _intent(s, 0.0, 0.0, 0.0, rate, lean, h)
        return op.step_rad / rate
    if flow < op.flow_low_ml_s:
        m = s.margin_deg + op.margin_rate_deg_s * elapsed
        s.margin_deg = 10.0 if m > 10.0 else m
    elif flow > op.flow_high_ml_s:
        m = s.margin_deg - op.margin_rate_deg_s * elapsed
        s.margin_deg = 0.0 if m < 0.0 else m
    error = onset_deg + s.margin_deg - tilt
    e = error / op.track_deg
    e = e if e < 1.0 else 1.0
    e = e if e > -1.0 else -1.0
    rate = e * op.tilt_slow * w_full
    _intent(s, 0.0, 0.0, 0.0, rate, lean, h)
    return abs(error) * DEG_TO_RAD / abs(rate) if rate != 0.0 else 0.0


@njit(cache=True)
def _saturate(x: float, y: float, z: float) -> tuple[float, float, float]:
    n = math.sqrt(x * x + y * y + z * z)
    if n > 1.0:
        return (x / n, y / n, z / n)
    return (x, y, z)


@njit(cache=True)
def device_axes(s: Record, op: Record, t: float) -> tuple[bool, float, float, float]:
    """The device's three axes for the current intent; ``False`` while a mode switch is
    under way (``AssistedDevice.axes`` / ``ModalDevice.axes``)."""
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
    """A device sample (``device.sample``) into ``sample``: present, dims, 6 components."""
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
def operator_read(s: Record, op: Record, k: int, t: float, obs_ring: np.ndarray,
                  send_ring: np.ndarray, obj: np.ndarray, c: int, noise: np.ndarray,
                  dropped: bool, onset: np.ndarray, out: np.ndarray) -> None:
    """The operator's reading at tick ``k`` (time ``t``): the sample that reaches the input
    stage now, written to ``out`` (present, dims, 6 components) (``SimulatedOperator.read``).

    ``noise`` holds this tick's additive noise (3), unit signal-dependent draws scaled (3)
    and decoder noise (3). ``obj[c]`` is the bottle.
    """
    see = op.see
    observe(obs_ring, k % (see + 1), s, obj, c)
    seen = (k - see) % (see + 1) if k >= see else 0
    if op.move_wait:
        if t >= s.wait_until:
            hold = decide(s, op, obs_ring, seen, t, onset)
            s.hold_until = t + hold
            s.wait_until = s.hold_until + op.loop_delay_s + 0.1
        elif t >= s.hold_until:
            for j in range(3):
                s.i_v[j] = 0.0
                s.i_lean[j] = 0.0
            s.i_tilt = 0.0
    elif k % op.every == 0:
        decide(s, op, obs_ring, seen, t, onset)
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
